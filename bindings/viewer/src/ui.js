// The page around the 3-D view: a side panel with the title, the legend, one checkbox per layer
// and the path slider. The panel sits beside the view, never over it, so the view's pixels (what
// the screenshot test compares) do not depend on the fonts installed.
import { cssColor } from './decode.js';

const STYLE = `
html, body { margin: 0; height: 100%; overflow: hidden; }
body { display: flex; font: 13px/1.4 system-ui, sans-serif; color: #1d2430; background: #f4f5f7; }
#pg-panel { width: 250px; flex: none; box-sizing: border-box; padding: 12px 14px; overflow-y: auto;
  border-right: 1px solid #d5d9e0; background: #fff; }
#pg-panel h1 { font-size: 16px; margin: 0 0 10px; word-wrap: break-word; }
#pg-panel h2 { font-size: 11px; text-transform: uppercase; letter-spacing: .06em; color: #5b6676;
  margin: 14px 0 4px; }
#pg-panel label, #pg-panel .pg-entry { display: flex; align-items: center; gap: 6px; margin: 2px 0; }
.pg-swatch { width: 12px; height: 12px; border-radius: 2px; flex: none; border: 1px solid #0003; }
#pg-path input[type=range] { width: 100%; }
#pg-path .pg-row { display: flex; align-items: center; gap: 8px; }
#pg-path button { min-width: 56px; }
#pg-panel footer { margin-top: 16px; color: #8a93a1; font-size: 11px; }
#pg-view { flex: 1; position: relative; min-width: 0; }
#pg-view canvas { display: block; }
#pg-error { position: absolute; inset: 0; padding: 24px; color: #b00020; background: #fff; white-space: pre-wrap; }
`;

function element(tag, attributes = {}, text = null) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attributes)) node.setAttribute(key, value);
  if (text !== null) node.textContent = text;
  return node;
}

// Builds the panel and the view container; returns the container for the renderer's canvas.
export function makeLayout(title) {
  document.head.appendChild(element('style', {}, STYLE));
  const panel = element('aside', { id: 'pg-panel' });
  panel.appendChild(element('h1', {}, title || 'partgrasp plan'));
  const view = element('div', { id: 'pg-view' });
  document.body.appendChild(panel);
  document.body.appendChild(view);
  return { panel, view };
}

export function addLegend(panel, legend) {
  if (legend.length === 0) return;
  panel.appendChild(element('h2', {}, 'Parts'));
  for (const entry of legend) {
    const row = element('div', { class: 'pg-entry' });
    const swatch = element('span', { class: 'pg-swatch' });
    swatch.style.background = cssColor(entry.rgb);
    row.appendChild(swatch);
    row.appendChild(element('span', {}, entry.name));
    panel.appendChild(row);
  }
}

// layers: [{name, object}], the checkbox toggles object.visible and asks for a redraw.
export function addLayerSwitches(panel, layers, redraw) {
  if (layers.length === 0) return;
  panel.appendChild(element('h2', {}, 'Layers'));
  for (const layer of layers) {
    const label = element('label');
    const box = element('input', { type: 'checkbox' });
    box.checked = layer.object.visible;
    box.addEventListener('change', () => {
      layer.object.visible = box.checked;
      redraw();
    });
    label.appendChild(box);
    label.appendChild(element('span', {}, layer.name));
    panel.appendChild(label);
  }
}

// The path slider and play button. onTime(t) poses the arm; the slider has 1000 steps over
// [startTime, endTime]. Playing runs in real time (path seconds = wall seconds) and stops at the
// end; it only starts on a click, so the first frame never depends on the clock.
export function addPathControls(panel, robot, waypointCount, onTime) {
  const section = element('section', { id: 'pg-path' });
  section.appendChild(element('h2', {}, `Path (${waypointCount} waypoints)`));
  const slider = element('input', { type: 'range', min: '0', max: '1000', step: '1', value: '0' });
  const play = element('button', { type: 'button' }, 'Play');
  const label = element('span', {});
  const row = element('div', { class: 'pg-row' });
  row.appendChild(play);
  row.appendChild(label);
  section.appendChild(slider);
  section.appendChild(row);
  panel.appendChild(section);

  const span = robot.endTime - robot.startTime;
  const timeAt = (value) => robot.startTime + (span * value) / 1000;
  const show = (t) => {
    label.textContent = robot.timed ? `t = ${t.toFixed(2)} s` : `waypoint ${t.toFixed(1)}`;
    onTime(t);
  };
  slider.addEventListener('input', () => show(timeAt(Number(slider.value))));

  let playing = null;  // {wallStart, timeStart} while playing
  const stop = () => {
    playing = null;
    play.textContent = 'Play';
  };
  const step = (now) => {
    if (!playing) return;
    const t = Math.min(robot.endTime, playing.timeStart + (now - playing.wallStart) / 1000);
    slider.value = String(span > 0 ? Math.round(((t - robot.startTime) / span) * 1000) : 0);
    show(t);
    if (t >= robot.endTime) stop();
    else requestAnimationFrame(step);
  };
  play.addEventListener('click', () => {
    if (playing) return stop();
    let t = timeAt(Number(slider.value));
    if (t >= robot.endTime) t = robot.startTime;  // replay from the start
    playing = { wallStart: performance.now(), timeStart: t };
    play.textContent = 'Pause';
    requestAnimationFrame(step);
  });
  if (span <= 0) {
    slider.disabled = true;
    play.disabled = true;
  }
  label.textContent = robot.timed ? `t = ${robot.startTime.toFixed(2)} s` : 'waypoint 0';
  return { slider };
}

export function addFooter(panel, text) {
  panel.appendChild(element('footer', {}, text));
}

export function showError(message) {
  const host = document.getElementById('pg-view') ?? document.body;
  host.appendChild(element('div', { id: 'pg-error' }, `The plan cannot be shown:\n${message}`));
}
