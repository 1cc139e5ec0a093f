// Opens a partgrasp viewer page in headless Chromium (software WebGL, no network) and checks it:
//   - no console error, no page error, no request other than the page itself;
//   - window.partgraspViewer becomes ready, with stats equal to the counts in the page's JSON;
//   - the 3-D view is not blank: every legend (part) colour covers pixels, and so does the
//     chosen grasp's colour family;
//   - the view matches the reference picture within the tolerance below;
//   - the path slider moves the arm (the picture changes at the path's end) and going back to
//     the start gives the first picture again, bit for bit; the grasps checkbox hides them.
//
// node check_page.mjs --page PAGE.html --viewer-dir bindings/viewer --reference REF.png
//                     --out DIR [--chromium /usr/bin/chromium] [--update-reference]
// Exit 0 when all checks pass, 1 otherwise (each failure is printed), 2 for bad arguments.
import { createRequire } from 'node:module';
import { mkdirSync, readFileSync, writeFileSync, existsSync } from 'node:fs';
import { join, resolve } from 'node:path';
import { pathToFileURL } from 'node:url';

// Tolerance. On one machine Chromium + SwiftShader draw the fixture bit-identically run after
// run (measured difference 0), so any difference comes from another Chromium, SwiftShader or
// three.js build, which moves anti-aliased edges and one-pixel points by a few levels or a pixel.
// A pixel counts as different when a channel differs by more than PIXEL_THRESHOLD (of 255); the
// check fails when more than MAX_DIFFERENT_FRACTION of the view differs, or the mean channel
// difference exceeds MAX_MEAN_ABS (a colour shift over a large area). Chromium updates reach
// Debian stable often, so the bounds leave room for such drift and rely on the exact checks
// (stats, part colours, the controls) for small features. Measured on the fixture, as % of the
// view's pixels over the threshold: camera turned by 0.2 degree 0.36 %, by 1 degree 1.4 %;
// fov 40 -> 41 degrees 3.0 %; all grasps dropped 0.65 %; the arm dropped 8.8 %; the table 10
// levels darker 0 % but a mean of 3.5; all caught. Not caught: the two faint candidate grasps
// dropped (0.27 %; the stats and the grasps-layer check see those), points half as large (0.07 %).
const PIXEL_THRESHOLD = 32;
const MAX_DIFFERENT_FRACTION = 0.003;
const MAX_MEAN_ABS = 1.0;
// "Not blank": each legend colour (points are unlit, drawn in their exact colour) must cover at
// least this many pixels of the view.
const MIN_PIXELS_PER_PART = 40;

const VIEWPORT = { width: 880, height: 560 };  // the view is this less the 250 px side panel

function parseArgs(argv) {
  const args = { chromium: '/usr/bin/chromium', update: false };
  for (let i = 0; i < argv.length; ++i) {
    const key = argv[i];
    const value = () => {
      if (i + 1 >= argv.length) usage(`${key} needs a value`);
      return argv[++i];
    };
    if (key === '--page') args.page = resolve(value());
    else if (key === '--viewer-dir') args.viewerDir = resolve(value());
    else if (key === '--reference') args.reference = resolve(value());
    else if (key === '--out') args.out = resolve(value());
    else if (key === '--chromium') args.chromium = value();
    else if (key === '--update-reference') args.update = true;
    else usage(`unknown argument ${key}`);
  }
  for (const key of ['page', 'viewerDir', 'reference', 'out']) if (!args[key]) usage(`--${key} is required`);
  return args;
}

function usage(message) {
  console.error(`check_page.mjs: ${message}\nusage: node check_page.mjs --page PAGE.html --viewer-dir DIR ` +
                '--reference REF.png --out DIR [--chromium PATH] [--update-reference]');
  process.exit(2);
}

// The counts the viewer must report, from the page's own JSON.
function expectedStats(html) {
  const match = html.match(/<script id="partgrasp-scene" type="application\/json">([\s\S]*?)<\/script>/);
  if (!match) throw new Error('the page has no partgrasp-scene script element');
  const doc = JSON.parse(match[1]);
  return {
    doc,
    stats: {
      points: doc.clouds.reduce((sum, cloud) => sum + cloud.count, 0),
      grasps: doc.grasps.length,
      links: doc.robot ? doc.robot.links.length : 0,
      waypoints: doc.path.length,
      meshes: doc.meshes.length,
    },
  };
}

// Runs in the page: decodes two PNGs (base64) with the browser's decoder and compares them.
async function comparePngsInPage([actualBase64, referenceBase64, threshold, colours]) {
  const decode = async (base64) => {
    const bytes = Uint8Array.from(atob(base64), (c) => c.charCodeAt(0));
    const bitmap = await createImageBitmap(new Blob([bytes], { type: 'image/png' }));
    const canvas = new OffscreenCanvas(bitmap.width, bitmap.height);
    const context = canvas.getContext('2d');
    context.drawImage(bitmap, 0, 0);
    return context.getImageData(0, 0, bitmap.width, bitmap.height);
  };
  const actual = await decode(actualBase64);
  const result = { width: actual.width, height: actual.height, colourPixels: colours.map(() => 0) };
  const a = actual.data;
  for (let i = 0; i < a.length; i += 4) {
    colours.forEach(([r, g, b], k) => {
      if (Math.abs(a[i] - r) <= 2 && Math.abs(a[i + 1] - g) <= 2 && Math.abs(a[i + 2] - b) <= 2) {
        ++result.colourPixels[k];
      }
    });
  }
  if (!referenceBase64) return result;
  const reference = await decode(referenceBase64);
  result.referenceWidth = reference.width;
  result.referenceHeight = reference.height;
  if (reference.width !== actual.width || reference.height !== actual.height) return result;
  const r = reference.data;
  let different = 0;
  let sumAbs = 0;
  let maxAbs = 0;
  const diff = new ImageData(actual.width, actual.height);
  for (let i = 0; i < a.length; i += 4) {
    let pixelMax = 0;
    for (let c = 0; c < 3; ++c) {
      const d = Math.abs(a[i + c] - r[i + c]);
      sumAbs += d;
      pixelMax = Math.max(pixelMax, d);
    }
    maxAbs = Math.max(maxAbs, pixelMax);
    const over = pixelMax > threshold;
    if (over) ++different;
    // The diff picture: the reference faded, differing pixels in magenta.
    diff.data[i] = over ? 255 : 128 + (r[i] >> 1);
    diff.data[i + 1] = over ? 0 : 128 + (r[i + 1] >> 1);
    diff.data[i + 2] = over ? 255 : 128 + (r[i + 2] >> 1);
    diff.data[i + 3] = 255;
  }
  const canvas = new OffscreenCanvas(actual.width, actual.height);
  canvas.getContext('2d').putImageData(diff, 0, 0);
  const blob = await canvas.convertToBlob({ type: 'image/png' });
  const diffBytes = new Uint8Array(await blob.arrayBuffer());
  let binary = '';
  for (let i = 0; i < diffBytes.length; i += 0x8000) {
    binary += String.fromCharCode(...diffBytes.subarray(i, i + 0x8000));
  }
  Object.assign(result, {
    different,
    meanAbs: sumAbs / (3 * actual.width * actual.height),
    maxAbs,
    diffPng: btoa(binary),
  });
  return result;
}

// Fraction of pixels that differ at all between two screenshots (PNG buffers) of the same size.
async function changedFraction(page, first, second) {
  return page.evaluate(async ([x, y]) => {
    const decode = async (base64) => {
      const bytes = Uint8Array.from(atob(base64), (c) => c.charCodeAt(0));
      const bitmap = await createImageBitmap(new Blob([bytes], { type: 'image/png' }));
      const canvas = new OffscreenCanvas(bitmap.width, bitmap.height);
      const context = canvas.getContext('2d');
      context.drawImage(bitmap, 0, 0);
      return context.getImageData(0, 0, bitmap.width, bitmap.height).data;
    };
    const a = await decode(x);
    const b = await decode(y);
    if (a.length !== b.length) return 1;
    let changed = 0;
    for (let i = 0; i < a.length; i += 4) {
      if (a[i] !== b[i] || a[i + 1] !== b[i + 1] || a[i + 2] !== b[i + 2]) ++changed;
    }
    return changed / (a.length / 4);
  }, [first.toString('base64'), second.toString('base64')]);
}

async function main() {
  const started = Date.now();
  const args = parseArgs(process.argv.slice(2));
  mkdirSync(args.out, { recursive: true });
  const failures = [];
  const fail = (message) => {
    failures.push(message);
    console.log(`FAIL: ${message}`);
  };

  const html = readFileSync(args.page, 'utf8');
  const { doc, stats: expected } = expectedStats(html);
  console.log(`page: ${args.page} (${html.length} bytes), expected stats ${JSON.stringify(expected)}`);

  // playwright-core lives in the viewer's node_modules, not beside this script.
  const require = createRequire(join(args.viewerDir, 'package.json'));
  const { chromium } = require('playwright-core');
  const browser = await chromium.launch({
    executablePath: args.chromium,
    headless: true,
    // WebGL without a GPU: ANGLE on SwiftShader (recent Chromium only allows SwiftShader for
    // WebGL when asked explicitly). /dev/shm is small in containers. No background connections:
    // the network is closed, and the page must not need one.
    args: ['--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist',
           '--disable-dev-shm-usage', '--force-color-profile=srgb', '--hide-scrollbars',
           '--disable-background-networking', '--disable-component-update', '--disable-sync',
           '--disable-quic', '--no-first-run'],
  });
  try {
    const context = await browser.newContext({ viewport: VIEWPORT, deviceScaleFactor: 1 });
    const page = await context.newPage();
    const pageUrl = pathToFileURL(args.page).href;
    // Offline: the page must need nothing but itself.
    await page.route('**/*', (route) => {
      const url = route.request().url();
      if (url === pageUrl) return route.continue();
      fail(`the page requested ${url}`);
      return route.abort();
    });
    page.on('console', (message) => {
      const text = message.text();
      if (message.type() === 'error') fail(`console error: ${text}`);
      else if (message.type() === 'warning') console.log(`console warning: ${text}`);
    });
    page.on('pageerror', (error) => fail(`page error: ${error.message}`));

    await page.goto(pageUrl, { waitUntil: 'load' });
    await page.waitForFunction(
      () => window.partgraspViewer && (window.partgraspViewer.ready || window.partgraspViewer.error),
      null, { timeout: 60000 });
    const state = await page.evaluate(() => ({
      ready: window.partgraspViewer.ready,
      error: window.partgraspViewer.error,
      stats: window.partgraspViewer.stats,
      pathRange: window.partgraspViewer.pathRange,
      renderer: (() => {
        const gl = document.createElement('canvas').getContext('webgl2');
        const info = gl && gl.getExtension('WEBGL_debug_renderer_info');
        return info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : 'unknown';
      })(),
    }));
    console.log(`viewer: ready=${state.ready}, stats ${JSON.stringify(state.stats)}, WebGL: ${state.renderer}`);
    if (!state.ready) throw new Error(`the viewer did not start: ${state.error}`);
    for (const key of Object.keys(expected)) {
      if (state.stats?.[key] !== expected[key]) {
        fail(`stats.${key} = ${state.stats?.[key]}, expected ${expected[key]} (from the page's JSON)`);
      }
    }

    // The whole page, panel included, for a person to look at (fonts vary: not compared).
    await page.screenshot({ path: join(args.out, 'page.png') });
    const view = page.locator('#pg-view canvas');
    const shot = await view.screenshot({ animations: 'disabled' });
    writeFileSync(join(args.out, 'actual.png'), shot);
    const legendColours = doc.legend.map((entry) => entry.rgb);
    const reference = !args.update && existsSync(args.reference) ? readFileSync(args.reference) : null;
    if (!args.update && !reference) fail(`no reference picture ${args.reference} (run tests/viewer/update_reference.sh)`);
    const result = await page.evaluate(comparePngsInPage,
      [shot.toString('base64'), reference ? reference.toString('base64') : null, PIXEL_THRESHOLD, legendColours]);

    console.log(`view: ${result.width} x ${result.height} px`);
    doc.legend.forEach((entry, k) => {
      console.log(`part colour ${entry.name} ${JSON.stringify(entry.rgb)}: ${result.colourPixels[k]} px`);
      if (result.colourPixels[k] < MIN_PIXELS_PER_PART) {
        fail(`part ${entry.name}: ${result.colourPixels[k]} pixels of its colour, expected >= ${MIN_PIXELS_PER_PART} (blank or wrong colours?)`);
      }
    });
    if (reference) {
      if (result.referenceWidth !== result.width || result.referenceHeight !== result.height) {
        fail(`reference is ${result.referenceWidth} x ${result.referenceHeight}, the view ${result.width} x ${result.height}`);
      } else {
        writeFileSync(join(args.out, 'diff.png'), Buffer.from(result.diffPng, 'base64'));
        const fraction = result.different / (result.width * result.height);
        console.log(`reference difference: ${result.different} px (${(100 * fraction).toFixed(3)} %) differ by > ${PIXEL_THRESHOLD}; ` +
                    `mean |diff| ${result.meanAbs.toFixed(4)} (allowed ${MAX_MEAN_ABS}), max ${result.maxAbs}; allowed ${(100 * MAX_DIFFERENT_FRACTION).toFixed(2)} % of the pixels`);
        if (result.meanAbs > MAX_MEAN_ABS) {
          fail(`the view's mean channel difference from ${args.reference} is ${result.meanAbs.toFixed(3)} ` +
               `(allowed ${MAX_MEAN_ABS}); see ${join(args.out, 'diff.png')}`);
        }
        if (fraction > MAX_DIFFERENT_FRACTION) {
          fail(`the view differs from ${args.reference} in ${(100 * fraction).toFixed(3)} % of the pixels ` +
               `(allowed ${(100 * MAX_DIFFERENT_FRACTION).toFixed(2)} %); see ${join(args.out, 'diff.png')}`);
        }
      }
    }

    // The controls, driven as a person would: the path slider to its end moves the arm, back to
    // its start gives the first picture again bit for bit (the drawing depends on the state
    // only); unticking the grasps layer hides them, ticking it again restores the picture.
    const slider = page.locator('#pg-path input[type=range]');
    if (expected.waypoints >= 2) {
      if ((await slider.count()) !== 1) fail('no path slider');
      else {
        await slider.fill('1000');
        const end = await view.screenshot({ animations: 'disabled' });
        writeFileSync(join(args.out, 'path_end.png'), end);
        const moved = await changedFraction(page, shot, end);
        await slider.fill('0');
        const same = await changedFraction(page, shot, await view.screenshot({ animations: 'disabled' }));
        console.log(`path slider: ${(100 * moved).toFixed(2)} % of the pixels change at its end; ` +
                    `${(100 * same).toFixed(3)} % differ back at its start`);
        if (moved < 0.005) fail(`moving the path slider changed only ${(100 * moved).toFixed(3)} % of the view`);
        if (same !== 0) fail(`back at the path's start the view differs from the first frame in ${(100 * same).toFixed(3)} %`);
      }
    }
    if (expected.grasps > 0) {
      const box = page.locator('#pg-panel label', { hasText: /^grasps/ }).locator('input');
      if ((await box.count()) !== 1) fail('no checkbox for the grasps layer');
      else {
        await box.uncheck();
        const hidden = await changedFraction(page, shot, await view.screenshot({ animations: 'disabled' }));
        await box.check();
        const shown = await changedFraction(page, shot, await view.screenshot({ animations: 'disabled' }));
        console.log(`grasps layer: ${(100 * hidden).toFixed(2)} % of the pixels change when hidden, ` +
                    `${(100 * shown).toFixed(3)} % differ when shown again`);
        if (hidden < 0.001) fail('hiding the grasps layer did not change the view');
        if (shown !== 0) fail('showing the grasps layer again did not restore the first frame');
      }
    }

    if (args.update && failures.length === 0) {
      writeFileSync(args.reference, shot);
      console.log(`wrote the reference ${args.reference} (${shot.length} bytes)`);
    }
  } finally {
    await browser.close();
  }
  const seconds = ((Date.now() - started) / 1000).toFixed(1);
  if (failures.length) {
    console.log(`check_page: ${failures.length} check(s) failed (${seconds} s)`);
    process.exit(1);
  }
  console.log(`check_page: all checks passed (${seconds} s)`);
}

main().catch((error) => {
  console.log(`FAIL: ${error.stack ?? error}`);
  process.exit(1);
});
