// three.js objects for each part of the scene document. All poses arrive as 4x4 matrices in
// column-major order (Matrix4.fromArray's order), world frame W, metres.
import {
  BoxGeometry,
  BufferAttribute,
  BufferGeometry,
  CylinderGeometry,
  DoubleSide,
  EdgesGeometry,
  Group,
  Line,
  LineBasicMaterial,
  LineSegments,
  Matrix4,
  Mesh,
  MeshBasicMaterial,
  MeshLambertMaterial,
  Points,
  PointsMaterial,
  Quaternion,
  SphereGeometry,
  Vector3,
} from 'three';

import { float32Array, numbers, rgb, uint32Array, uint8Array } from './decode.js';

function matrixFrom(value, what) {
  return new Matrix4().fromArray(numbers(value, 16, what));
}

function colorOf(bytes) {
  return (bytes[0] << 16) | (bytes[1] << 8) | bytes[2];
}

export function makeCloud(cloud, index) {
  const what = `clouds[${index}]`;
  const count = cloud.count;
  if (!Number.isInteger(count) || count < 0) throw new Error(`${what}.count: expected an integer >= 0`);
  const geometry = new BufferGeometry();
  geometry.setAttribute('position',
    new BufferAttribute(float32Array(cloud.positions, 3 * count, `${what}.positions`), 3));
  // Normalised bytes: the colours reach the screen unchanged (colour management is off, main.js).
  geometry.setAttribute('color',
    new BufferAttribute(uint8Array(cloud.colors, 3 * count, `${what}.colors`), 3, true));
  geometry.computeBoundingBox();
  geometry.computeBoundingSphere();
  const size = cloud.point_size_m;
  if (typeof size !== 'number' || !(size > 0)) throw new Error(`${what}.point_size_m: expected > 0`);
  // sizeAttenuation: the size is in world units, so a dense map stays a surface when zoomed.
  const material = new PointsMaterial({ size, sizeAttenuation: true, vertexColors: true });
  const points = new Points(geometry, material);
  points.name = cloud.name;
  points.visible = cloud.visible !== false;
  return points;
}

export function makeMesh(mesh, index) {
  const what = `meshes[${index}]`;
  const vertexCount = mesh.vertex_count;
  const triangleCount = mesh.triangle_count;
  const geometry = new BufferGeometry();
  geometry.setAttribute('position', new BufferAttribute(
    float32Array(mesh.vertices, 3 * vertexCount, `${what}.vertices`), 3));
  const indices = uint32Array(mesh.triangles, 3 * triangleCount, `${what}.triangles`);
  for (let i = 0; i < indices.length; ++i) {
    if (indices[i] >= vertexCount) {
      throw new Error(`${what}.triangles: index ${indices[i]} >= ${vertexCount} vertices`);
    }
  }
  geometry.setIndex(new BufferAttribute(indices, 1));
  geometry.computeVertexNormals();
  geometry.computeBoundingBox();
  const opacity = mesh.opacity ?? 1;
  const material = new MeshLambertMaterial({
    color: colorOf(rgb(mesh.rgb, `${what}.rgb`)),
    side: DoubleSide,  // meshes from scans need not be closed or consistently wound
    transparent: opacity < 1,
    opacity,
    depthWrite: opacity >= 1,
  });
  const object = new Mesh(geometry, material);
  object.name = mesh.name;
  return object;
}

// A box [min_x, min_y, min_z, max_x, max_y, max_z] in its parent's frame.
function boxGeometry(bounds, what) {
  const [x0, y0, z0, x1, y1, z1] = numbers(bounds, 6, what);
  const geometry = new BoxGeometry(x1 - x0, y1 - y0, z1 - z0);
  geometry.translate(0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * (z0 + z1));
  return geometry;
}

const CHOSEN_COLOR = 0x19d94f;
// Candidates in a neutral slate: no part colour (engine's label palette) is near it.
const CANDIDATE_COLOR = 0x343a40;

// One glyph per grasp: the hand's boxes (two fingers, palm) in the gripper frame G, at X_WG.
// The chosen grasp is solid and bright; the other candidates faint, so they do not hide the map.
export function makeGrasps(grasps) {
  const group = new Group();
  group.name = 'grasps';
  grasps.forEach((grasp, index) => {
    const what = `grasps[${index}]`;
    const glyph = new Group();
    glyph.matrixAutoUpdate = false;
    glyph.matrix.copy(matrixFrom(grasp.X_WG, `${what}.X_WG`));
    const boxes = grasp.hand_boxes;
    if (!Array.isArray(boxes) || boxes.length === 0) throw new Error(`${what}.hand_boxes: expected boxes`);
    const fill = grasp.chosen
      ? new MeshLambertMaterial({ color: CHOSEN_COLOR })
      : new MeshBasicMaterial({ color: CANDIDATE_COLOR, transparent: true, opacity: 0.18, depthWrite: false });
    const edges = new LineBasicMaterial({
      color: grasp.chosen ? 0x0b5c22 : CANDIDATE_COLOR,
      transparent: !grasp.chosen,
      opacity: grasp.chosen ? 1 : 0.7,
    });
    boxes.forEach((bounds, b) => {
      const geometry = boxGeometry(bounds, `${what}.hand_boxes[${b}]`);
      glyph.add(new Mesh(geometry, fill));
      glyph.add(new LineSegments(new EdgesGeometry(geometry), edges));
    });
    glyph.renderOrder = grasp.chosen ? 0 : 1;  // faint ones after the solid ones
    group.add(glyph);
  });
  group.updateMatrixWorld(true);
  return group;
}

const LINK_COLORS = [0x8d96a3, 0xb9c0c9];

function shapeGeometry(shape, what) {
  const [sx, sy, sz] = numbers(shape.size, 3, `${what}.size`);
  switch (shape.kind) {
    case 'box':
      return new BoxGeometry(sx, sy, sz);
    case 'cylinder': {
      // CylinderGeometry runs along y; partgrasp's cylinders run along their own z.
      const geometry = new CylinderGeometry(sx, sx, sz, 32);
      geometry.rotateX(Math.PI / 2);
      return geometry;
    }
    case 'sphere':
      return new SphereGeometry(sx, 32, 16);
    default:
      throw new Error(`${what}.kind: ${JSON.stringify(shape.kind)}, expected box, cylinder or sphere`);
  }
}

// The arm: one group per link holding its collision shapes at X_LS; setTime() poses the links
// at a time along the path, interpolating between waypoints (position lerp, rotation slerp:
// a display approximation, exact at the waypoints).
export function makeRobot(robot, path) {
  const group = new Group();
  group.name = 'robot';
  const links = robot.links;
  if (!Array.isArray(links)) throw new Error('robot.links: expected an array');
  const linkGroups = links.map((link, l) => {
    const linkGroup = new Group();
    linkGroup.name = link.name;
    linkGroup.matrixAutoUpdate = false;
    const material = new MeshLambertMaterial({ color: LINK_COLORS[l % LINK_COLORS.length] });
    (link.shapes ?? []).forEach((shape, s) => {
      const what = `robot.links[${l}].shapes[${s}]`;
      const mesh = new Mesh(shapeGeometry(shape, what), material);
      mesh.matrixAutoUpdate = false;
      mesh.matrix.copy(matrixFrom(shape.X_LS, `${what}.X_LS`));
      linkGroup.add(mesh);
    });
    group.add(linkGroup);
    return linkGroup;
  });

  // Waypoint poses split into position + rotation once, for interpolation.
  const waypoints = path.map((point, k) => {
    const what = `path[${k}]`;
    if (!Array.isArray(point.X_WL) || point.X_WL.length !== links.length) {
      throw new Error(`${what}.X_WL: expected ${links.length} link poses`);
    }
    return point.X_WL.map((value, l) => {
      const position = new Vector3();
      const rotation = new Quaternion();
      matrixFrom(value, `${what}.X_WL[${l}]`).decompose(position, rotation, new Vector3());
      return { position, rotation };
    });
  });
  // Times: the path's own, or the waypoint index when they do not increase (one waypoint, or a
  // path written without timing).
  let times = path.map((point) => point.time_s);
  const increasing = times.every((t, k) => Number.isFinite(t) && (k === 0 || t >= times[k - 1]));
  const timed = increasing && times.length >= 2 && times[times.length - 1] > times[0];
  if (!timed) times = path.map((_, k) => k);

  const position = new Vector3();
  const rotation = new Quaternion();
  const unitScale = new Vector3(1, 1, 1);
  function setTime(t) {
    if (waypoints.length === 0) return;
    let k = 0;
    while (k + 1 < times.length - 1 && t >= times[k + 1]) ++k;
    const span = k + 1 < times.length ? times[k + 1] - times[k] : 0;
    const u = span > 0 ? Math.min(1, Math.max(0, (t - times[k]) / span)) : 0;
    const a = waypoints[k];
    const b = waypoints[Math.min(k + 1, waypoints.length - 1)];
    linkGroups.forEach((linkGroup, l) => {
      position.lerpVectors(a[l].position, b[l].position, u);
      rotation.slerpQuaternions(a[l].rotation, b[l].rotation, u);
      linkGroup.matrix.compose(position, rotation, unitScale);
    });
    group.updateMatrixWorld(true);
  }

  // The tool frame's origin at each waypoint, as a line: where the hand travels.
  let trail = null;
  if (waypoints.length >= 2 && Array.isArray(robot.X_LT)) {
    const X_LT = matrixFrom(robot.X_LT, 'robot.X_LT');
    const last = links.length - 1;
    const p = [];
    for (const point of path) {
      const X_WT = new Matrix4().fromArray(point.X_WL[last]).multiply(X_LT);
      const p_W = new Vector3().setFromMatrixPosition(X_WT);
      p.push(p_W.x, p_W.y, p_W.z);
    }
    const geometry = new BufferGeometry();
    geometry.setAttribute('position', new BufferAttribute(new Float32Array(p), 3));
    trail = new Line(geometry, new LineBasicMaterial({ color: 0xd6336c }));
    trail.name = 'tool path';
  }

  return {
    group,
    trail,
    setTime,
    startTime: times.length ? times[0] : 0,
    endTime: times.length ? times[times.length - 1] : 0,
    timed,  // false: times are waypoint indices
  };
}
