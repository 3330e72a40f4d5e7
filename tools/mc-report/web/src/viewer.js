// The 3D view: labeled markers coloured by link (measured solid, gap-filled
// as wireframe), the pose's skeleton, unlabeled points, the cameras' frusta
// and the capture volume. Rendered on demand (a frame change, the orbit
// controls, a resize), never in an idle loop.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { MISSING_MM, linkColor } from './data.js';

const MARKER_RADIUS_M = 0.02;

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

  addMarkers(markers) {
    const count = markers.names.length;
    this.markerCount = count;
    this.markerColors = markers.link.map((l) => linkColor(l));
    const sphere = new THREE.SphereGeometry(MARKER_RADIUS_M, 16, 12);
    this.measuredMesh = new THREE.InstancedMesh(sphere, new THREE.MeshBasicMaterial(), count);
    this.predictedMesh = new THREE.InstancedMesh(sphere, new THREE.MeshBasicMaterial({ wireframe: true }), count);
    for (let m = 0; m < count; ++m) {
      const color = new THREE.Color(this.markerColors[m]);
      this.measuredMesh.setColorAt(m, color);
      this.predictedMesh.setColorAt(m, color);
    }
    this.scene.add(this.measuredMesh, this.predictedMesh);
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
    this.ring = new THREE.Mesh(new THREE.SphereGeometry(MARKER_RADIUS_M * 1.9, 16, 12),
      new THREE.MeshBasicMaterial({ color: '#ffffff', wireframe: true }));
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
    const matrix = new THREE.Matrix4();
    const hidden = new THREE.Matrix4().makeScale(0, 0, 0);
    if (this.measuredMesh) {
      for (let m = 0; m < this.markerCount; ++m) {
        const p = this.markerPosition(t, m);
        const state = this.markerState(t, m);
        matrix.makeTranslation(p ? p.x : 0, p ? p.y : 0, p ? p.z : 0);
        this.measuredMesh.setMatrixAt(m, state === 1 ? matrix : hidden);
        this.predictedMesh.setMatrixAt(m, state === 2 ? matrix : hidden);
      }
      this.measuredMesh.instanceMatrix.needsUpdate = true;
      this.predictedMesh.instanceMatrix.needsUpdate = true;
      this.measuredMesh.computeBoundingSphere();
      this.predictedMesh.computeBoundingSphere();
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
    if (p) this.ring.position.copy(p);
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
