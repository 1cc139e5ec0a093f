// The partgrasp plan viewer: reads the scene document from
// <script id="partgrasp-scene" type="application/json"> and draws it with three.js.
//
// When the first frame is drawn, window.partgraspViewer = {ready: true, stats: {points, grasps,
// links, waypoints, meshes}, ...}; on a bad document it holds {ready: false, error} and the error
// goes to the console and onto the page. The first frame depends only on the document and the
// window size: no randomness, no clock (playing the path starts on a click).
import {
  AmbientLight,
  Box3,
  ColorManagement,
  DirectionalLight,
  Group,
  LinearSRGBColorSpace,
  MathUtils,
  PerspectiveCamera,
  REVISION,
  Scene,
  Sphere,
  Vector3,
  WebGLRenderer,
} from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

import { checkDocument, numbers } from './decode.js';
import { makeCloud, makeGrasps, makeMesh, makeRobot } from './scene_objects.js';
import {
  addFooter, addLayerSwitches, addLegend, addPathControls, makeLayout, showError,
} from './ui.js';

// Colours in the document are the bytes to show (part label colours, scan RGB): no sRGB
// decoding on input and none on output, so a point's pixel has exactly its colour.
ColorManagement.enabled = false;

const DEFAULT_FOV_DEG = 40;
// Fitted view: from the front right, above (z up), as a person standing by the table.
const FIT_DIRECTION = new Vector3(0.9, -1.3, 0.9).normalize();

function readDocument() {
  const node = document.getElementById('partgrasp-scene');
  if (!node) throw new Error('no script element with id "partgrasp-scene" in the page');
  let doc;
  try {
    doc = JSON.parse(node.textContent);
  } catch (error) {
    throw new Error(`the scene JSON does not parse: ${error.message}`);
  }
  return checkDocument(doc);
}

function statsOf(doc) {
  return {
    points: doc.clouds.reduce((sum, cloud) => sum + cloud.count, 0),
    grasps: doc.grasps.length,
    links: doc.robot ? doc.robot.links.length : 0,
    waypoints: doc.path.length,
    meshes: doc.meshes.length,
  };
}

// How far from `target` along FIT_DIRECTION the camera must stand for every corner of `bounds`
// to be in view, with a 5 % margin: a corner at lateral offsets (x, y) and depth offset z
// towards the camera needs distance >= z + |x| / tan(half horizontal fov), and the same for y.
function fitDistance(camera, bounds, target, up) {
  if (bounds.isEmpty()) return 2;
  const back = FIT_DIRECTION;
  const right = new Vector3().crossVectors(up, back).normalize();
  const upInView = new Vector3().crossVectors(back, right);
  const tanVertical = Math.tan(MathUtils.degToRad(camera.fov) / 2);
  const tanHorizontal = tanVertical * camera.aspect;
  let distance = 0;
  const corner = new Vector3();
  for (let i = 0; i < 8; ++i) {
    corner.set(i & 1 ? bounds.max.x : bounds.min.x, i & 2 ? bounds.max.y : bounds.min.y,
      i & 4 ? bounds.max.z : bounds.min.z).sub(target);
    const depth = corner.dot(back);
    distance = Math.max(distance,
      depth + Math.abs(corner.dot(right)) / tanHorizontal,
      depth + Math.abs(corner.dot(upInView)) / tanVertical);
  }
  return 1.05 * Math.max(distance, 1e-3);
}

// The camera: the document's fixed view, else one that fits the bounds of everything drawn.
function placeCamera(camera, doc, bounds) {
  const sphere = bounds.isEmpty() ? new Sphere(new Vector3(), 1) : bounds.getBoundingSphere(new Sphere());
  const radius = Math.max(sphere.radius, 1e-3);
  let eye, target, up;
  if (doc.camera) {
    eye = new Vector3().fromArray(numbers(doc.camera.eye, 3, 'camera.eye'));
    target = new Vector3().fromArray(numbers(doc.camera.target, 3, 'camera.target'));
    up = new Vector3().fromArray(numbers(doc.camera.up, 3, 'camera.up'));
    camera.fov = doc.camera.fov_deg ?? DEFAULT_FOV_DEG;
  } else {
    camera.fov = DEFAULT_FOV_DEG;
    up = new Vector3(0, 0, 1);
    target = bounds.isEmpty() ? new Vector3() : bounds.getCenter(new Vector3());
    eye = target.clone().addScaledVector(FIT_DIRECTION, fitDistance(camera, bounds, target, up));
  }
  camera.up.copy(up);
  camera.position.copy(eye);
  camera.lookAt(target);
  const far = 4 * (eye.distanceTo(sphere.center) + radius);
  camera.near = far / 4000;
  camera.far = far;
  camera.updateProjectionMatrix();
  return target;
}

function start() {
  window.partgraspViewer = { ready: false, stats: null, error: null };
  let doc;
  let layout;
  try {
    doc = readDocument();
    layout = makeLayout(doc.title);
  } catch (error) {
    fail(error);
    return;
  }
  try {
    build(doc, layout);
  } catch (error) {
    fail(error);
  }
}

function fail(error) {
  window.partgraspViewer.error = String(error.message ?? error);
  console.error(`partgrasp viewer: ${window.partgraspViewer.error}`);
  showError(window.partgraspViewer.error);
}

function build(doc, { panel, view }) {
  const scene = new Scene();
  const content = new Group();  // what the camera fits; the lights stay out of it
  scene.add(content);
  const layers = [];

  doc.clouds.forEach((cloud, i) => {
    const points = makeCloud(cloud, i);
    content.add(points);
    layers.push({ name: `${cloud.name} (${cloud.count} points)`, object: points });
  });
  doc.meshes.forEach((mesh, i) => {
    const object = makeMesh(mesh, i);
    content.add(object);
    layers.push({ name: mesh.name, object });
  });
  if (doc.grasps.length) {
    const grasps = makeGrasps(doc.grasps);
    content.add(grasps);
    layers.push({ name: `grasps (${doc.grasps.length})`, object: grasps });
  }
  let robot = null;
  if (doc.robot && doc.path.length) {
    robot = makeRobot(doc.robot, doc.path);
    robot.setTime(robot.startTime);
    content.add(robot.group);
    layers.push({ name: `robot ${doc.robot.name ?? ''}`.trim(), object: robot.group });
    if (robot.trail) {
      content.add(robot.trail);
      layers.push({ name: 'tool path', object: robot.trail });
    }
  }

  scene.add(new AmbientLight(0xffffff, 1.4));
  // Physical light units: Lambert divides by π, so ~2 gives the full colour facing the light.
  const sun = new DirectionalLight(0xffffff, 2.0);
  sun.position.set(0.6, -0.8, 1.5);
  scene.add(sun);

  const renderer = new WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.outputColorSpace = LinearSRGBColorSpace;
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setClearColor(0xeef1f5, 1);
  const width = Math.max(1, view.clientWidth);
  const height = Math.max(1, view.clientHeight);
  renderer.setSize(width, height);
  view.appendChild(renderer.domElement);

  const camera = new PerspectiveCamera(DEFAULT_FOV_DEG, width / height, 0.01, 100);
  content.updateMatrixWorld(true);
  const bounds = new Box3().setFromObject(content);
  const target = placeCamera(camera, doc, bounds);

  const render = () => renderer.render(scene, camera);
  const controls = new OrbitControls(camera, renderer.domElement);
  controls.target.copy(target);
  controls.update();
  controls.addEventListener('change', render);

  addLegend(panel, doc.legend);
  addLayerSwitches(panel, layers, render);
  const setPathTime = (t) => {
    if (!robot) return;
    robot.setTime(t);
    render();
  };
  if (robot && doc.path.length >= 2) addPathControls(panel, robot, doc.path.length, setPathTime);
  addFooter(panel, `partgrasp viewer, three.js r${REVISION}`);

  new ResizeObserver(() => {
    const w = Math.max(1, view.clientWidth);
    const h = Math.max(1, view.clientHeight);
    if (w === renderer.domElement.clientWidth && h === renderer.domElement.clientHeight) return;
    renderer.setSize(w, h);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
    render();
  }).observe(view);

  render();
  const stats = statsOf(doc);
  // Ready once the browser has had a frame to put the drawing on screen.
  requestAnimationFrame(() => {
    Object.assign(window.partgraspViewer, {
      ready: true,
      stats,
      setPathTime,
      pathRange: robot ? [robot.startTime, robot.endTime] : null,
    });
  });
}

if (document.readyState === 'loading') document.addEventListener('DOMContentLoaded', start);
else start();
