// The report page's script: reads the embedded data, builds the 3D viewer,
// its controls and the plots, then sets window.mcReport.ready (two animation
// frames after the first render) for whoever waits on it (the browser test).
import css from './report.css';
import { loadReportData, linkColor } from './data.js';
import { Viewer } from './viewer.js';
import { timelinePlot, linePlot, barPlot } from './plots.js';

const report = { ready: false, error: null };
window.mcReport = report;

function h(tag, attributes = {}, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attributes)) {
    if (k.startsWith('on')) node.addEventListener(k.slice(2), v);
    else node.setAttribute(k, v);
  }
  for (const child of children) node.append(child);
  return node;
}

function plotContainer(section) { return document.querySelector(`.plot[data-plot="${section}"]`); }

function buildControls(viewer, data) {
  const slider = h('input', { type: 'range', min: 0, max: Math.max(0, data.frames - 1), value: 0, step: 1, id: 'frame-slider', 'aria-label': 'frame' });
  const play = h('button', { id: 'play', type: 'button' }, 'Play');
  const speed = h('select', { id: 'speed', 'aria-label': 'speed' },
    ...[0.1, 0.25, 0.5, 1, 2, 4].map((s) => { const o = h('option', { value: s }, `${s}×`); if (s === 1) o.selected = true; return o; }));
  const readout = h('span', { id: 'frame-readout', class: 'readout' });
  const markerSelect = h('select', { id: 'marker-select', 'aria-label': 'marker' }, h('option', { value: -1 }, 'select a marker…'));
  if (data.markers) data.markers.names.forEach((name, m) => markerSelect.append(h('option', { value: m }, name)));
  const info = h('div', { id: 'marker-info', class: 'readout' });
  const bar = h('div', { class: 'controls' }, play, slider, readout, h('label', {}, 'speed ', speed), markerSelect);
  const legend = h('div', { class: 'viewer-legend' });
  legend.innerHTML = '<span class="swatch solid"></span>measured marker (colour: link) <span class="swatch wire"></span>gap-filled ' +
    '<span class="swatch point"></span>unlabeled point <span class="swatch bone"></span>skeleton <span class="swatch cam"></span>camera ' +
    '<span class="swatch vol"></span>capture volume · drag to orbit, right-drag to pan, wheel to zoom, click a marker';
  viewer.container.after(bar, info, legend);

  const frameIndex = data.frame_index;
  viewer.onFrame((t) => {
    slider.value = t;
    readout.textContent = `frame ${frameIndex[t]} (${t + 1}/${data.frames}) · ${(t / data.rate_hz).toFixed(2)} s`;
    describe();
  });
  function describe() {
    const m = viewer.selected;
    if (m < 0 || !data.markers) { info.textContent = data.markers ? 'no marker selected' : ''; return; }
    const state = ['missing', 'measured', 'gap-filled'][viewer.markerState(viewer.frame, m)];
    const p = viewer.markerPosition(viewer.frame, m);
    const link = data.markers.link[m] >= 0 && data.links ? data.links.names[data.markers.link[m]] : 'not in the model';
    info.innerHTML = '';
    info.append(h('b', { style: `color:${linkColor(data.markers.link[m])}` }, data.markers.names[m]),
      ` on ${link}: ${state}` + (p ? ` at (${p.x.toFixed(3)}, ${p.y.toFixed(3)}, ${p.z.toFixed(3)}) m` : '') + ' · trajectory in white');
  }
  slider.addEventListener('input', () => { stop(); viewer.setFrame(Number(slider.value)); });
  markerSelect.addEventListener('change', () => viewer.select(Number(markerSelect.value)));

  // Playback at the capture rate times the speed: the frame shown follows the
  // clock, so a slow machine drops frames rather than slowing down.
  let playing = false, startTime = 0, startFrame = 0;
  function tick(now) {
    if (!playing) return;
    const rate = data.rate_hz * Number(speed.value);
    let t = startFrame + Math.floor((now - startTime) / 1000 * rate);
    if (t >= data.frames) { startFrame = 0; startTime = now; t = 0; }
    if (t !== viewer.frame) {
      // Falling behind (frames skipped): draw fewer pixels while playing
      // rather than fewer frames (software WebGL; a GPU never gets here).
      skipped = 0.9 * skipped + 0.1 * (t - viewer.frame > 1 && t > viewer.frame ? 1 : 0);
      if (skipped > 0.3 && viewer.resolution > 0.5) { viewer.setResolution(viewer.resolution - 0.25); skipped = 0; }
      const begin = performance.now();
      viewer.setFrame(t);
      report.stepTimes.push(performance.now() - begin);
      report.framesShown += 1;
    }
    requestAnimationFrame(tick);
  }
  let skipped = 0;
  function start() {
    if (playing) return;
    playing = true; play.textContent = 'Pause';
    startTime = performance.now(); startFrame = viewer.frame >= data.frames - 1 ? 0 : viewer.frame;
    requestAnimationFrame(tick);
  }
  function stop() {
    playing = false; play.textContent = 'Play'; skipped = 0;
    if (viewer.resolution !== 1) viewer.setResolution(1);
  }
  play.addEventListener('click', () => (playing ? stop() : start()));
  speed.addEventListener('change', () => { if (playing) { stop(); start(); } });
  report.play = start;
  report.pause = stop;
  return { describe, markerSelect };
}

function buildPlots(viewer, data) {
  const charts = [];
  const pick = (t) => viewer.setFrame(t);
  const series = data.series || {};
  const at = (values) => (t) => values[t];
  let c;
  if ((c = plotContainer('timeline')) && data.markers) {
    const chart = timelinePlot(c, data, pick, (m) => viewer.select(m));
    charts.push(chart);
    report.timeline = chart;
  }
  if ((c = plotContainer('label_residual')) && series.label_residual_mm) {
    charts.push(linePlot(c, data, { yLabel: 'residual (mm)', yMin: 0, onPick: pick,
      series: [{ name: 'RMS of labeled markers vs the tracking pose', values: at(series.label_residual_mm), always: true }] }));
  }
  if ((c = plotContainer('ik_residual')) && series.ik_rms_mm) {
    charts.push(linePlot(c, data, { yLabel: 'residual (mm)', yMin: 0, onPick: pick,
      series: [{ name: 'RMS', values: at(series.ik_rms_mm) }, { name: 'max', values: at(series.ik_max_mm) }] }));
  }
  if ((c = plotContainer('joint_angles')) && data.coordinates) {
    const { names, deg, chosen } = data.coordinates;
    const K = names.length;
    const holder = h('div');
    const picker = h('details', { class: 'picker' }, h('summary', {}, 'choose coordinates'));
    const selected = new Set(chosen);
    names.forEach((name, i) => {
      const box = h('input', { type: 'checkbox', value: i });
      box.checked = selected.has(i);
      box.addEventListener('change', () => { box.checked ? selected.add(i) : selected.delete(i); draw(); });
      picker.append(h('label', {}, box, name));
    });
    c.append(holder, picker);
    let chart = null;
    function draw() {
      holder.innerHTML = '';
      const list = [...selected].sort((a, b) => a - b);
      chart = linePlot(holder, data, { yLabel: 'angle (deg)', onPick: pick,
        series: list.map((i) => ({ name: names[i], values: (t) => deg[t * K + i] })) });
      chart.setCursor(viewer.frame);
      charts[jointIndex] = chart;
    }
    const jointIndex = charts.length;
    charts.push(null);
    draw();
  }
  if ((c = plotContainer('centroids')) && data.centroid_counts) {
    const counts = data.centroid_counts, T = data.frames;
    charts.push(linePlot(c, data, { yLabel: 'centroids (count)', yMin: 0, onPick: pick,
      series: data.camera_ids.map((id, k) => ({ name: id, values: (t) => counts[k * T + t] })) }));
  }
  if ((c = plotContainer('reprojection'))) {
    if (series.point_residual_px) {
      charts.push(linePlot(c, data, { yLabel: 'residual (px)', yMin: 0, onPick: pick,
        series: [{ name: "median of the frame's points' RMS reprojection error", values: at(series.point_residual_px), always: true }] }));
    }
    if (data.camera_reprojection_rms_px) {
      c.append(h('p', { class: 'caption' }, 'Per camera: RMS distance between each ray\'s centroid and its point projected by the calibration'));
      barPlot(c, { labels: data.camera_ids, values: data.camera_reprojection_rms_px.map((v) => (v === null ? NaN : v)), yLabel: 'RMS (px)' });
    }
  }
  if ((c = plotContainer('calibration')) && data.calibration_report) {
    const nulls = (values) => values.map((v) => (v === null ? NaN : v));
    c.append(h('p', { class: 'caption' }, 'Per camera: reprojection RMS of the wand calibration'));
    barPlot(c, { labels: data.camera_ids, values: nulls(data.calibration_report.rms_px), yLabel: 'RMS (px)' });
    c.append(h('p', { class: 'caption' }, 'Per camera: share of the image grid the wand covered'));
    barPlot(c, { labels: data.camera_ids, values: nulls(data.calibration_report.coverage_pct), yLabel: 'coverage (%)' });
  }
  viewer.onFrame((t) => { for (const chart of charts) if (chart) chart.setCursor(t); });
  return charts;
}

async function main() {
  const style = document.createElement('style');
  style.textContent = css;
  document.head.append(style);
  const timings = { start_ms: performance.now() };
  const data = await loadReportData();
  timings.data_ms = performance.now();
  const viewer = new Viewer(document.getElementById('viewer'), data);
  timings.viewer_ms = performance.now();
  const controls = buildControls(viewer, data);
  const charts = buildPlots(viewer, data);
  timings.plots_ms = performance.now();
  viewer.onSelect = (m) => {
    controls.markerSelect.value = m;
    controls.describe();
    if (report.timeline) report.timeline.highlight(m);
  };
  viewer.setFrame(0);
  Object.assign(report, {
    data, viewer, charts, timings, stepTimes: [], framesShown: 0,
    setFrame: (t) => viewer.setFrame(t),
    projectMarkers: () => {
      const rect = viewer.renderer.domElement.getBoundingClientRect();
      return viewer.projectMarkers().map((p) => ({ ...p, x: p.x + rect.left + window.scrollX, y: p.y + rect.top + window.scrollY }));
    },
    // Each plot's data elements (lines, bars, timeline runs), by section.
    plotData: () => Object.fromEntries([...document.querySelectorAll('.plot')].map((p) => [p.dataset.plot, p.querySelectorAll('.data').length])),
    // Time to update and draw `count` consecutive frames (ms each), finished on the GPU.
    measureSteps: (count) => {
      const gl = viewer.renderer.getContext();
      const times = [];
      for (let i = 0; i < count; ++i) {
        const begin = performance.now();
        viewer.setFrame((viewer.frame + 1) % data.frames);
        gl.finish();
        times.push(performance.now() - begin);
      }
      return times;
    },
  });
  requestAnimationFrame(() => {
    timings.first_frame_ms = performance.now();
    requestAnimationFrame(() => {
      report.readyMs = performance.now();
      report.ready = true;
    });
  });
}

main().catch((error) => {
  report.error = String(error && error.stack ? error.stack : error);
  console.error('mc-report: the page failed to start:', error);
  const p = document.createElement('p');
  p.className = 'missing';
  p.textContent = `The viewer failed to start: ${error}`;
  document.getElementById('viewer')?.append(p);
});
