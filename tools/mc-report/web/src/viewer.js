// The 3D view: labeled markers coloured by link (measured solid, gap-filled
// as wireframe), the pose's skeleton, unlabeled points, the cameras' frusta
// and the capture volume. Rendered on demand (a frame change, the orbit
// controls, a resize), never in an idle loop.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { MISSING_MM, linkColor } from './data.js';

const MARKER_RADIUS_M = 0.012;  // a 24 mm sphere: a little larger than real markers
const MIN_MARKER_PX = 9;

function upVector(axis) {
  const sign = axis.startsWith('-') ? -1 : 1;
  const name = axis.replace('-', '');
  return new THREE.Vector3(name === 'x' ? sign : 0, name === 'y' ? sign : 0, name === 'z' ? sign : 0);
}

// The vertices of a box's 12 edges.
function boxEdges(min, max) {
  const c = [];
  for (let i = 0; i < 8; ++i) c.push([i & 1 ? max[0] : min[0], i & 2 ? max[1] : min[1], i & 4 ? max[2] : min[2]]);
  const edges = [[0, 1], [2, 3], [4, 5], [6, 7], [0, 2], [1, 3], [4, 6], [5, 7], [0, 4], [1, 5], [2, 6], [3, 7]];
  return edges.flatMap(([a, b]) => [...c[a], ...c[b]]);
}

// A white disc (or ring) on transparent: the marker sprite's alpha.
function discTexture(ring) {
  const n = 64, data = new Uint8Array(n * n * 4);
  for (let y = 0; y < n; ++y) for (let x = 0; x < n; ++x) {
    const r = Math.hypot(x + 0.5 - n / 2, y + 0.5 - n / 2) / (n / 2);
    const inside = ring ? r <= 1 && r >= 0.62 : r <= 1;
    data.set([255, 255, 255, inside ? 255 : 0], 4 * (y * n + x));
  }
  const texture = new THREE.DataTexture(data, n, n);
  texture.needsUpdate = true;
  return texture;
}

function markerPoints(count, material) {
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(3 * count), 3));
  geometry.setAttribute('color', new THREE.BufferAttribute(new Float32Array(3 * count), 3));
  geometry.setDrawRange(0, 0);
  const points = new THREE.Points(geometry, material);
  points.frustumCulled = false;
  return points;
}

export class Viewer {
  constructor(container, data) {
    this.data = data;
    this.frame = 0;
    this.listeners = [];
    this.selected = -1;
    this.container = container;
    const width = container.clientWidth || 800;
    const height = Math.round(Math.min(560, Math.max(360, width * 0.55)));

    this.renderer = new THREE.WebGLRenderer({ antialias: false });
    this.resolution = 1;
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    this.renderer.setSize(width, height);
    container.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color('#1b1e24');

    const up = upVector(data.up || 'z');
    this.camera = new THREE.PerspectiveCamera(45, width / height, 0.01, 500);
    this.camera.up.copy(up);

    const volume = data.volume;
    const min = volume ? volume.min : [-1.5, -1.5, 0];
    const max = volume ? volume.max : [1.5, 1.5, 2];
    const centre = new THREE.Vector3((min[0] + max[0]) / 2, (min[1] + max[1]) / 2, (min[2] + max[2]) / 2);
    const size = Math.max(1, Math.hypot(max[0] - min[0], max[1] - min[1], max[2] - min[2]));
    // Look from a raised corner of the volume, towards its centre.
    const side = new THREE.Vector3(1, -1.4, 0.8);
    if (up.y !== 0) side.set(1, 0.8 * up.y, 1.4);
    if (up.x !== 0) side.set(0.8 * up.x, 1, 1.4);
    this.camera.position.copy(centre).addScaledVector(side.normalize(), 1.25 * size);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.target.copy(centre);
    this.controls.update();
    this.controls.addEventListener('change', () => this.render());

    if (volume) {
      const geometry = new THREE.BufferGeometry();
      geometry.setAttribute('position', new THREE.Float32BufferAttribute(boxEdges(min, max), 3));
      this.scene.add(new THREE.LineSegments(geometry, new THREE.LineBasicMaterial({ color: '#6b6440' })));
    }
    this.addGrid(up, min, max);
    if (data.cameras) this.addCameras(data.cameras);
    if (data.markers) this.addMarkers(data.markers);
    if (data.skeleton && data.links) this.addSkeleton();
    if (data.points) this.addPoints(data.points);
    this.addSelection();

    this.renderer.domElement.addEventListener('pointerdown', (e) => { this.downAt = [e.clientX, e.clientY]; });
    this.renderer.domElement.addEventListener('pointerup', (e) => {
      if (!this.downAt || Math.hypot(e.clientX - this.downAt[0], e.clientY - this.downAt[1]) > 4) return;
      const rect = this.renderer.domElement.getBoundingClientRect();
      this.select(this.pick(e.clientX - rect.left, e.clientY - rect.top));
    });
    window.addEventListener('resize', () => this.resize());
    this.setFrame(0);
  }

  addGrid(up, min, max) {
    const extent = Math.max(max[0] - min[0], max[1] - min[1], max[2] - min[2], 2);
    const grid = new THREE.GridHelper(Math.ceil(extent + 1), Math.ceil(extent + 1), '#3a3f4a', '#2a2e36');
    // GridHelper lies in three's x-z plane (y up): turn it to the world's floor.
    grid.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), up);
    const floor = up.clone().multiplyScalar(Math.min(0, up.x * min[0] + up.y * min[1] + up.z * min[2]));
    grid.position.set((min[0] + max[0]) / 2, (min[1] + max[1]) / 2, (min[2] + max[2]) / 2);
    grid.position.projectOnPlane(up).add(floor);
    this.scene.add(grid);
  }

  addCameras(cameras) {
    const v = [];
    for (const cam of cameras) {
      const [a, b, c, d] = cam.corners;
      for (const corner of cam.corners) v.push(...cam.center, ...corner);
      v.push(...a, ...b, ...b, ...c, ...c, ...d, ...d, ...a);
      // A tick on the top edge (image row 0) shows which way is up in the image.
      const mid = [(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2];
      const inward = [(c[0] - b[0]) * -0.25, (c[1] - b[1]) * -0.25, (c[2] - b[2]) * -0.25];
      v.push(...mid, mid[0] + inward[0], mid[1] + inward[1], mid[2] + inward[2]);
    }
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.Float32BufferAttribute(v, 3));
    this.scene.add(new THREE.LineSegments(geometry, new THREE.LineBasicMaterial({ color: '#5fa8d3' })));
  }

  // Markers are point sprites (one draw call for all, a disc or a ring cut
  // out by the texture's alpha): with software WebGL, 40 instanced spheres
  // cost ~15x more per frame than the rest of the scene together.
  addMarkers(markers) {
    const count = markers.names.length;
    this.markerCount = count;
    this.markerColors = markers.link.map((l) => linkColor(l));
    this.markerRgb = this.markerColors.map((c) => new THREE.Color(c));
    // Point size in three's units (pixels = size * height / 2 / depth): the
    // marker's true size, but at least MIN_MARKER_PX across from the start view.
    const height = this.renderer.domElement.clientHeight || 500;
    const depth = this.camera.position.distanceTo(this.controls.target);
    this.markerSize = Math.max(2 * MARKER_RADIUS_M / Math.tan(THREE.MathUtils.degToRad(this.camera.fov / 2)),
      MIN_MARKER_PX * depth / (height / 2));
    const sprite = (ring) => new THREE.PointsMaterial({ size: this.markerSize, sizeAttenuation: true,
      map: discTexture(ring), alphaTest: 0.5, transparent: false, vertexColors: true });
    this.measured = markerPoints(count, sprite(false));
    this.predicted = markerPoints(count, sprite(true));
    this.scene.add(this.measured, this.predicted);
  }

  addSkeleton() {
    const parents = this.data.links.parent;
    this.bones = [];
    parents.forEach((p, l) => { if (p >= 0) this.bones.push([p, l]); });
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(this.bones.length * 6), 3));
    this.skeleton = new THREE.LineSegments(geometry, new THREE.LineBasicMaterial({ color: '#d0d4dc' }));
    this.skeleton.frustumCulled = false;
    this.scene.add(this.skeleton);
  }

  addPoints(points) {
    let most = 0;
    for (let t = 0; t + 1 < points.offsets.length; ++t) most = Math.max(most, points.offsets[t + 1] - points.offsets[t]);
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(Math.max(1, most) * 3), 3));
    this.points = new THREE.Points(geometry, new THREE.PointsMaterial({ color: '#f2f2f2', size: 4, sizeAttenuation: false }));
    this.points.frustumCulled = false;
    this.scene.add(this.points);
  }

  addSelection() {
    this.ring = markerPoints(1, new THREE.PointsMaterial({ size: 2 * (this.markerSize || 0.1), sizeAttenuation: true,
      map: discTexture(true), alphaTest: 0.5, color: '#ffffff' }));
    this.ring.visible = false;
    this.trajectory = new THREE.LineSegments(new THREE.BufferGeometry(), new THREE.LineBasicMaterial({ color: '#ffffff' }));
    this.trajectory.visible = false;
    this.trajectory.frustumCulled = false;
    this.scene.add(this.ring, this.trajectory);
  }

  // Marker m's position at frame t in metres, or null.
  markerPosition(t, m) {
    const p = this.data.markers.position;
    const i = 3 * (t * this.markerCount + m);
    if (p[i] === MISSING_MM) return null;
    return new THREE.Vector3(p[i] / 1000, p[i + 1] / 1000, p[i + 2] / 1000);
  }

  markerState(t, m) { return this.data.markers.state[t * this.markerCount + m]; }

  setFrame(frame) {
    const t = Math.max(0, Math.min(this.data.frames - 1, frame | 0));
    this.frame = t;
    if (this.measured) {
      const fill = (points, wanted) => {
        const pos = points.geometry.attributes.position.array, col = points.geometry.attributes.color.array;
        let n = 0;
        for (let m = 0; m < this.markerCount; ++m) {
          if (this.markerState(t, m) !== wanted) continue;
          const p = this.markerPosition(t, m);
          if (!p) continue;
          pos[3 * n] = p.x; pos[3 * n + 1] = p.y; pos[3 * n + 2] = p.z;
          const c = this.markerRgb[m];
          col[3 * n] = c.r; col[3 * n + 1] = c.g; col[3 * n + 2] = c.b;
          ++n;
        }
        points.geometry.setDrawRange(0, n);
        points.geometry.attributes.position.needsUpdate = true;
        points.geometry.attributes.color.needsUpdate = true;
      };
      fill(this.measured, 1);
      fill(this.predicted, 2);
    }
    if (this.skeleton) {
      const src = this.data.skeleton.position;
      const links = this.data.links.parent.length;
      const dst = this.skeleton.geometry.attributes.position.array;
      let n = 0;
      for (const [a, b] of this.bones) {
        const ia = 3 * (t * links + a), ib = 3 * (t * links + b);
        if (src[ia] === MISSING_MM || src[ib] === MISSING_MM) continue;
        for (const i of [ia, ib]) {
          dst[n++] = src[i] / 1000; dst[n++] = src[i + 1] / 1000; dst[n++] = src[i + 2] / 1000;
        }
      }
      this.skeleton.geometry.setDrawRange(0, n / 3);
      this.skeleton.geometry.attributes.position.needsUpdate = true;
    }
    if (this.points) {
      const { offsets, position } = this.data.points;
      const dst = this.points.geometry.attributes.position.array;
      let n = 0;
      for (let i = offsets[t]; i < offsets[t + 1]; ++i) {
        if (position[3 * i] === MISSING_MM) continue;
        dst[n++] = position[3 * i] / 1000; dst[n++] = position[3 * i + 1] / 1000; dst[n++] = position[3 * i + 2] / 1000;
      }
      this.points.geometry.setDrawRange(0, n / 3);
      this.points.geometry.attributes.position.needsUpdate = true;
    }
    this.updateSelection();
    this.render();
    for (const listener of this.listeners) listener(t);
  }

  onFrame(listener) { this.listeners.push(listener); }

  select(m) {
    this.selected = m;
    const v = [];
    if (m >= 0) {
      let previous = null;
      for (let t = 0; t < this.data.frames; ++t) {
        const p = this.markerState(t, m) ? this.markerPosition(t, m) : null;
        if (p && previous) v.push(previous.x, previous.y, previous.z, p.x, p.y, p.z);
        previous = p;
      }
    }
    this.trajectory.geometry.dispose();
    this.trajectory.geometry = new THREE.BufferGeometry();
    this.trajectory.geometry.setAttribute('position', new THREE.Float32BufferAttribute(v, 3));
    this.trajectory.visible = m >= 0;
    this.updateSelection();
    this.render();
    if (this.onSelect) this.onSelect(m);
  }

  updateSelection() {
    if (this.selected < 0 || !this.markerCount) { this.ring.visible = false; return; }
    const p = this.markerState(this.frame, this.selected) ? this.markerPosition(this.frame, this.selected) : null;
    this.ring.visible = !!p;
    if (p) {
      this.ring.geometry.attributes.position.array.set([p.x, p.y, p.z]);
      this.ring.geometry.attributes.position.needsUpdate = true;
      this.ring.geometry.setDrawRange(0, 1);
    }
  }

  // Where each marker of the current frame lands in the canvas (CSS px).
  projectMarkers() {
    const out = [];
    if (!this.markerCount) return out;
    const w = this.renderer.domElement.clientWidth, h = this.renderer.domElement.clientHeight;
    for (let m = 0; m < this.markerCount; ++m) {
      const state = this.markerState(this.frame, m);
      const p = state ? this.markerPosition(this.frame, m) : null;
      if (!p) continue;
      const distance = p.distanceTo(this.camera.position);
      const q = p.clone().project(this.camera);
      if (q.z < -1 || q.z > 1) continue;
      out.push({ marker: m, name: this.data.markers.names[m], state, color: this.markerColors[m], distance,
        x: (q.x + 1) / 2 * w, y: (1 - q.y) / 2 * h });
    }
    return out;
  }

  pick(x, y) {
    let best = -1, bestDistance = 14;
    for (const p of this.projectMarkers()) {
      const d = Math.hypot(p.x - x, p.y - y);
      if (d < bestDistance) { best = p.marker; bestDistance = d; }
    }
    return best;
  }

  // The drawing buffer's pixels per CSS pixel (x devicePixelRatio): 1, or
  // less while playback cannot keep up.
  setResolution(scale) {
    this.resolution = scale;
    this.renderer.setPixelRatio((window.devicePixelRatio || 1) * scale);
    this.resize();
  }

  resize() {
    const width = this.container.clientWidth || 800;
    const height = this.renderer.domElement.clientHeight;
    this.camera.aspect = width / height;
    this.camera.updateProjectionMatrix();
    this.renderer.setSize(width, height);
    this.render();
  }

  render() { this.renderer.render(this.scene, this.camera); }
}
