// The report's data: one JSON object (#mc-data) whose large arrays are
// descriptors {o: byte offset, n: count, t: type} into one binary blob
// (#mc-blob: base64 of a zlib stream, see tools/mc-report/blob_writer.h).
// Positions are int16 millimetres, -32768 where missing.

const TYPES = { u8: Uint8Array, u16: Uint16Array, i16: Int16Array, i32: Int32Array, f32: Float32Array };
export const MISSING_MM = -32768;

function base64Bytes(text) {
  const binary = atob(text.trim());
  const bytes = new Uint8Array(binary.length);
  for (let i = 0; i < binary.length; ++i) bytes[i] = binary.charCodeAt(i);
  return bytes;
}

async function inflate(bytes) {
  const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream('deflate'));
  return new Response(stream).arrayBuffer();
}

function resolve(value, buffer) {
  if (Array.isArray(value)) return value.map((v) => resolve(v, buffer));
  if (value === null || typeof value !== 'object') return value;
  if (typeof value.o === 'number' && typeof value.n === 'number' && TYPES[value.t]) {
    return new TYPES[value.t](buffer, value.o, value.n);
  }
  const out = {};
  for (const [key, v] of Object.entries(value)) out[key] = resolve(v, buffer);
  return out;
}

export async function loadReportData() {
  const meta = JSON.parse(document.getElementById('mc-data').textContent);
  const buffer = await inflate(base64Bytes(document.getElementById('mc-blob').textContent));
  return resolve(meta, buffer);
}

// Distinct colours for links (by index), readable on the dark viewer.
const PALETTE = [
  '#e6194b', '#3cb44b', '#ffe119', '#4363d8', '#f58231', '#911eb4',
  '#46f0f0', '#f032e6', '#bcf60c', '#fabebe', '#008080', '#e6beff',
  '#9a6324', '#fffac8', '#aaffc3', '#808000', '#ffd8b1', '#0082c8',
];
export const UNKNOWN_LINK_COLOR = '#9a9a9a';
export function linkColor(link) {
  return link >= 0 ? PALETTE[link % PALETTE.length] : UNKNOWN_LINK_COLOR;
}
