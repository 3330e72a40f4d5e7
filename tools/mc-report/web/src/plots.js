// The report's plots as inline SVG: axes with units, a legend, and a cursor
// at the viewer's frame; clicking a plot moves the viewer there. Long series
// are reduced to a min/max pair per pixel column, so that a 60 s trial draws
// no more than a few thousand vertices per line.
import { linkColor } from './data.js';

const SVG = 'http://www.w3.org/2000/svg';
const MARGIN = { left: 64, right: 16, top: 12, bottom: 40 };
const SERIES_COLORS = ['#4e9be6', '#e6794e', '#5cc27a', '#c45ce6', '#e6c84e', '#4ee6d8', '#e64e8c', '#9aa3b5',
  '#7f5ce6', '#b5e64e', '#e6a04e', '#4e6be6'];

function el(name, attributes = {}, parent = null) {
  const node = document.createElementNS(SVG, name);
  for (const [k, v] of Object.entries(attributes)) node.setAttribute(k, v);
  if (parent) parent.appendChild(node);
  return node;
}

// About `count` round tick values over [lo, hi].
function ticks(lo, hi, count) {
  if (!(hi > lo)) return [lo];
  const raw = (hi - lo) / count;
  const power = Math.pow(10, Math.floor(Math.log10(raw)));
  const step = [1, 2, 5, 10].map((s) => s * power).find((s) => s >= raw);
  const out = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  return out;
}

function label(value) {
  const a = Math.abs(value);
  return a >= 1000 || a === 0 ? value.toFixed(0) : a >= 10 ? value.toFixed(0) : a >= 1 ? value.toFixed(1) : value.toPrecision(2);
}

// A frame-indexed chart: x is time (s) from the first frame.
class Chart {
  constructor(container, { frames, rateHz, yLabel, height = 220, yMin = null, yMax = null, onPick }) {
    this.frames = frames;
    this.rate = rateHz;
    this.width = Math.max(400, container.clientWidth || 900);
    this.height = height;
    // The cursor is an HTML element over the SVG, moved by a transform: the
    // compositor moves it without repainting the chart (with software
    // rendering, repainting six charts per frame halved the playback rate).
    this.box = document.createElement('div');
    this.box.className = 'chart-box';
    container.appendChild(this.box);
    this.svg = el('svg', { width: this.width, height, viewBox: `0 0 ${this.width} ${height}`, class: 'chart' }, this.box);
    this.plotW = this.width - MARGIN.left - MARGIN.right;
    this.plotH = height - MARGIN.top - MARGIN.bottom;
    this.yLabel = yLabel;
    this.yMin = yMin;
    this.yMax = yMax;
    this.svg.addEventListener('click', (e) => {
      const rect = this.svg.getBoundingClientRect();
      const x = e.clientX - rect.left - MARGIN.left;
      if (onPick && x >= 0 && x <= this.plotW) onPick(Math.round(x / this.plotW * (this.frames - 1)));
    });
  }

  x(frame) { return MARGIN.left + (this.frames > 1 ? frame / (this.frames - 1) : 0) * this.plotW; }
  y(value) { return MARGIN.top + (1 - (value - this.lo) / (this.hi - this.lo)) * this.plotH; }

  axes(lo, hi) {
    if (!(hi > lo)) { lo -= 1; hi += 1; }
    this.lo = lo; this.hi = hi;
    const g = el('g', { class: 'axes' }, this.svg);
    el('rect', { x: MARGIN.left, y: MARGIN.top, width: this.plotW, height: this.plotH, class: 'frame' }, g);
    for (const v of ticks(lo, hi, 5)) {
      const y = this.y(v);
      el('line', { x1: MARGIN.left, x2: MARGIN.left + this.plotW, y1: y, y2: y, class: 'grid' }, g);
      el('text', { x: MARGIN.left - 6, y: y + 4, 'text-anchor': 'end' }, g).textContent = label(v);
    }
    const duration = (this.frames - 1) / this.rate;
    for (const s of ticks(0, duration, 8)) {
      const x = this.x(s * this.rate);
      el('line', { x1: x, x2: x, y1: MARGIN.top + this.plotH, y2: MARGIN.top + this.plotH + 4, class: 'tick' }, g);
      el('text', { x, y: MARGIN.top + this.plotH + 17, 'text-anchor': 'middle' }, g).textContent = label(s);
    }
    el('text', { x: MARGIN.left + this.plotW / 2, y: this.height - 6, 'text-anchor': 'middle', class: 'axis-label' }, g)
      .textContent = 'time (s)';
    el('text', { x: 14, y: MARGIN.top + this.plotH / 2, 'text-anchor': 'middle', class: 'axis-label',
      transform: `rotate(-90 14 ${MARGIN.top + this.plotH / 2})` }, g).textContent = this.yLabel;
  }

  // Line series: [{name, color, values(frame) -> number|NaN}]; NaN breaks the line.
  lines(series) {
    let lo = Infinity, hi = -Infinity;
    for (const s of series) for (let t = 0; t < this.frames; ++t) {
      const v = s.values(t);
      if (Number.isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
    }
    if (!Number.isFinite(lo)) { lo = 0; hi = 1; }
    if (hi === lo) hi = lo + (Math.abs(lo) > 0 ? Math.abs(lo) * 0.1 : 1);  // a flat series: still an axis around it
    if (this.yMin !== null) lo = Math.min(lo, this.yMin);
    if (this.yMax !== null) hi = Math.max(hi, this.yMax);
    const pad = (hi - lo) * 0.05;
    this.axes(lo - (this.yMin === 0 && lo >= 0 ? 0 : pad), hi + pad);
    const columns = Math.max(1, Math.floor(this.plotW));
    for (const s of series) {
      let d = '', points = 0, pen = false;
      const perColumn = this.frames / columns;
      if (perColumn <= 2) {
        for (let t = 0; t < this.frames; ++t) {
          const v = s.values(t);
          if (!Number.isFinite(v)) { pen = false; continue; }
          d += `${pen ? 'L' : 'M'}${this.x(t).toFixed(1)},${this.y(v).toFixed(1)}`;
          pen = true; ++points;
        }
      } else {
        for (let c = 0; c < columns; ++c) {
          let mn = Infinity, mx = -Infinity;
          for (let t = Math.floor(c * perColumn); t < Math.min(this.frames, Math.floor((c + 1) * perColumn)); ++t) {
            const v = s.values(t);
            if (Number.isFinite(v)) { mn = Math.min(mn, v); mx = Math.max(mx, v); }
          }
          if (!Number.isFinite(mn)) { pen = false; continue; }
          const x = (MARGIN.left + c + 0.5).toFixed(1);
          d += `${pen ? 'L' : 'M'}${x},${this.y(mn).toFixed(1)}L${x},${this.y(mx).toFixed(1)}`;
          pen = true; points += 2;
        }
      }
      el('path', { d, stroke: s.color, class: 'data line', 'data-series': s.name, 'data-points': points }, this.svg);
    }
    this.legend(series);
    this.addCursor();
  }

  legend(series) {
    if (series.length < 2 && !series[0]?.always) return;
    const g = el('g', { class: 'legend' }, this.svg);
    let x = MARGIN.left + 8;
    for (const s of series) {
      el('rect', { x, y: MARGIN.top + 6, width: 10, height: 10, fill: s.color }, g);
      const text = el('text', { x: x + 14, y: MARGIN.top + 15 }, g);
      text.textContent = s.name;
      x += 24 + 7 * s.name.length;
    }
  }

  addCursor() {
    this.cursor = document.createElement('div');
    this.cursor.className = 'cursor';
    this.cursor.style.top = `${MARGIN.top}px`;
    this.cursor.style.height = `${this.plotH}px`;
    this.box.appendChild(this.cursor);
    this.setCursor(0);
  }

  setCursor(frame) {
    if (this.cursor) this.cursor.style.transform = `translateX(${this.x(frame).toFixed(1)}px)`;
  }
}

// One row per marker: measured, gap-filled or missing in each frame.
export function timelinePlot(container, data, onPick, onSelectMarker) {
  const { names, state } = data.markers;
  const rowH = 11;
  const chart = new Chart(container, { frames: data.frames, rateHz: data.rate_hz, yLabel: '', height: MARGIN.top + MARGIN.bottom + rowH * names.length, onPick });
  chart.axes(0, 1);
  chart.svg.querySelectorAll('.axes .grid, .axes text:not(.axis-label)').forEach((n) => {
    if (n.getAttribute('text-anchor') === 'end' || n.classList.contains('grid')) n.remove();
  });
  const M = names.length;
  const colors = ['#c0392b', '#3cb371', '#f0b429'];  // missing, measured, gap-filled
  const frameW = chart.plotW / data.frames;
  for (let m = 0; m < M; ++m) {
    const y = MARGIN.top + m * rowH;
    const row = el('g', { class: 'row', 'data-marker': m }, chart.svg);
    row.addEventListener('click', (e) => { if (onSelectMarker) onSelectMarker(m); e.stopPropagation(); });
    let start = 0;
    for (let t = 1; t <= data.frames; ++t) {
      const s = state[start * M + m];
      if (t < data.frames && state[t * M + m] === s) continue;
      el('rect', { x: (MARGIN.left + start * frameW).toFixed(2), y: y + 1, width: Math.max(0.5, (t - start) * frameW).toFixed(2),
        height: rowH - 2, fill: colors[s] || colors[0], class: 'data' }, row);
      start = t;
    }
    const text = el('text', { x: MARGIN.left - 6, y: y + rowH - 2, 'text-anchor': 'end', class: 'row-label' }, chart.svg);
    text.textContent = names[m];
    text.setAttribute('fill', linkColor(data.markers.link[m]));
  }
  chart.legend([{ name: 'measured', color: colors[1] }, { name: 'gap-filled', color: colors[2] }, { name: 'missing', color: colors[0] }]);
  chart.svg.querySelector('.legend').setAttribute('transform', `translate(${chart.plotW - 300} ${chart.plotH + 16})`);
  chart.addCursor();
  chart.highlight = (m) => {
    chart.svg.querySelectorAll('.row-label').forEach((t, i) => t.classList.toggle('selected', i === m));
  };
  return chart;
}

export function linePlot(container, data, { yLabel, series, yMin = null, onPick }) {
  const chart = new Chart(container, { frames: data.frames, rateHz: data.rate_hz, yLabel, yMin, onPick });
  chart.lines(series.map((s, i) => ({ color: SERIES_COLORS[i % SERIES_COLORS.length], ...s })));
  return chart;
}

// Bars per camera (e.g. reprojection RMS); NaN bars are left out.
export function barPlot(container, { labels, values, yLabel }) {
  const width = Math.max(400, container.clientWidth || 900), height = 220;
  const svg = el('svg', { width, height, viewBox: `0 0 ${width} ${height}`, class: 'chart' }, container);
  const plotW = width - MARGIN.left - MARGIN.right, plotH = height - MARGIN.top - MARGIN.bottom;
  const finite = values.filter(Number.isFinite);
  const hi = Math.max(1e-9, ...finite) * 1.1;
  const y = (v) => MARGIN.top + (1 - v / hi) * plotH;
  el('rect', { x: MARGIN.left, y: MARGIN.top, width: plotW, height: plotH, class: 'frame' }, svg);
  for (const v of ticks(0, hi, 5)) {
    el('line', { x1: MARGIN.left, x2: MARGIN.left + plotW, y1: y(v), y2: y(v), class: 'grid' }, svg);
    el('text', { x: MARGIN.left - 6, y: y(v) + 4, 'text-anchor': 'end' }, svg).textContent = label(v);
  }
  const slot = plotW / labels.length;
  labels.forEach((name, i) => {
    const x = MARGIN.left + i * slot;
    if (Number.isFinite(values[i])) {
      el('rect', { x: x + slot * 0.15, y: y(values[i]), width: slot * 0.7, height: MARGIN.top + plotH - y(values[i]),
        fill: SERIES_COLORS[0], class: 'data bar' }, svg).appendChild(el('title')).textContent = `${name}: ${values[i].toFixed(3)}`;
    }
    el('text', { x: x + slot / 2, y: MARGIN.top + plotH + 15, 'text-anchor': 'middle' }, svg).textContent = name;
  });
  el('text', { x: MARGIN.left + plotW / 2, y: height - 6, 'text-anchor': 'middle', class: 'axis-label' }, svg).textContent = 'camera';
  el('text', { x: 14, y: MARGIN.top + plotH / 2, 'text-anchor': 'middle', class: 'axis-label',
    transform: `rotate(-90 14 ${MARGIN.top + plotH / 2})` }, svg).textContent = yLabel;
  return { setCursor() {} };
}

export { SERIES_COLORS };
