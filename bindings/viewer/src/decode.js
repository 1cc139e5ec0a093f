// Reading the scene document ("partgrasp-viewer" version 1, README.md): base64 arrays and poses.
// Every check throws an Error naming the element, so a bad page says what is wrong instead of
// drawing a half scene.

export const FORMAT = 'partgrasp-viewer';
export const VERSION = 1;

function base64Bytes(text, what) {
  if (typeof text !== 'string') throw new Error(`${what}: expected a base64 string`);
  let binary;
  try {
    binary = atob(text);
  } catch {
    throw new Error(`${what}: not valid base64`);
  }
  const bytes = new Uint8Array(binary.length);
  for (let i = 0; i < binary.length; ++i) bytes[i] = binary.charCodeAt(i);
  return bytes;
}

// The file stores little-endian values; a DataView reads them right on any host.
export function float32Array(text, count, what) {
  const bytes = base64Bytes(text, what);
  if (bytes.length !== 4 * count) {
    throw new Error(`${what}: ${bytes.length} bytes, expected ${4 * count} (${count} float32)`);
  }
  const view = new DataView(bytes.buffer);
  const out = new Float32Array(count);
  for (let i = 0; i < count; ++i) out[i] = view.getFloat32(4 * i, true);
  return out;
}

export function uint32Array(text, count, what) {
  const bytes = base64Bytes(text, what);
  if (bytes.length !== 4 * count) {
    throw new Error(`${what}: ${bytes.length} bytes, expected ${4 * count} (${count} uint32)`);
  }
  const view = new DataView(bytes.buffer);
  const out = new Uint32Array(count);
  for (let i = 0; i < count; ++i) out[i] = view.getUint32(4 * i, true);
  return out;
}

export function uint8Array(text, count, what) {
  const bytes = base64Bytes(text, what);
  if (bytes.length !== count) throw new Error(`${what}: ${bytes.length} bytes, expected ${count}`);
  return bytes;
}

export function numbers(value, count, what) {
  if (!Array.isArray(value) || value.length !== count ||
      !value.every((x) => typeof x === 'number' && Number.isFinite(x))) {
    throw new Error(`${what}: expected ${count} finite numbers`);
  }
  return value;
}

export function rgb(value, what) {
  numbers(value, 3, what);
  if (!value.every((c) => Number.isInteger(c) && c >= 0 && c <= 255)) {
    throw new Error(`${what}: expected 3 integers in 0..255`);
  }
  return value;
}

// "#rrggbb" for CSS from [r, g, b].
export function cssColor([r, g, b]) {
  return '#' + [r, g, b].map((c) => c.toString(16).padStart(2, '0')).join('');
}

// The top-level checks; the builders check the parts they read.
export function checkDocument(doc) {
  if (doc === null || typeof doc !== 'object') throw new Error('scene: expected a JSON object');
  if (doc.format !== FORMAT) {
    throw new Error(`scene.format: ${JSON.stringify(doc.format)}, expected "${FORMAT}"`);
  }
  if (doc.version !== VERSION) {
    throw new Error(`scene.version: ${JSON.stringify(doc.version)}, expected ${VERSION}`);
  }
  for (const key of ['clouds', 'meshes', 'grasps', 'path', 'legend']) {
    if (!Array.isArray(doc[key])) throw new Error(`scene.${key}: expected an array`);
  }
  return doc;
}
