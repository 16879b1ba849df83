// The run report's 3D view: the scene's supports and obstacles, the arm where it took the chosen
// scan, the sensor's path and its views by phase, the model as it stood after that scan (each
// point coloured by the view that first held it), the unknown space left near the object and, in
// simulation, the ground truth the model missed. Reads the page's JSON (vantage_report writes it);
// bundled with three.js by esbuild at build time, so the page needs no network.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

const PHASE_COLOUR = { start: '#2ca02c', modelling: '#1f77b4', exploration: '#ff7f0e' };

function bytes(text) {
  const bin = atob(text);
  const out = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; ++i) out[i] = bin.charCodeAt(i);
  return out.buffer;
}

// Viridis at t in [0, 1] (five stops, linear between).
const VIRIDIS = [[0x44, 0x01, 0x54], [0x3b, 0x52, 0x8b], [0x21, 0x91, 0x8c], [0x5e, 0xc9, 0x62], [0xfd, 0xe7, 0x25]];
function viridis(t) {
  const x = Math.min(Math.max(t, 0), 1) * (VIRIDIS.length - 1);
  const i = Math.min(Math.floor(x), VIRIDIS.length - 2);
  const f = x - i;
  return VIRIDIS[i].map((c, k) => (c + f * (VIRIDIS[i + 1][k] - c)) / 255);
}

function element(tag, attrs = {}, text = '') {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text) e.textContent = text;
  return e;
}

function main() {
  const started = performance.now();
  const host = document.getElementById('view3d');
  const viewData = document.getElementById('vantage-view');
  if (!host || !viewData) return;
  const data = JSON.parse(viewData.textContent);
  const iterations = JSON.parse(document.getElementById('vantage-iterations').textContent);
  const n = iterations.length;
  const center = new THREE.Vector3(...data.center);
  const q = data.quantum_m;
  const points = (text) => {
    const a = new Int16Array(bytes(text));
    const out = new Float32Array(a.length);
    for (let i = 0; i < a.length; ++i) out[i] = a[i] * q + data.center[i % 3];
    return out;
  };

  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  host.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xf7f8fa);
  const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 100);
  camera.up.set(0, 0, 1);
  // Far enough back to see the views about the object (and the arm near them), not the whole floor.
  const scans = new Float32Array(bytes(data.scan_poses));
  const distances = [];
  for (let k = 0; 7 * k + 2 < scans.length; ++k) {
    distances.push(center.distanceTo(new THREE.Vector3(scans[7 * k], scans[7 * k + 1], scans[7 * k + 2])));
  }
  distances.sort((a, b) => a - b);
  const typical = distances.length ? distances[distances.length >> 1] : 3 * data.radius;
  const reach = 3.6 * Math.max(typical, 2 * data.radius);
  camera.position.copy(center).add(new THREE.Vector3(0.62 * reach, -0.7 * reach, 0.36 * reach));
  const controls = new OrbitControls(camera, renderer.domElement);
  controls.target.copy(center);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8a8a, 2.2));
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  sun.position.set(2, -3, 4);
  scene.add(sun);

  const mesh = (m, material) => {
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(bytes(m.v)), 3));
    g.setIndex(new THREE.BufferAttribute(new Uint32Array(bytes(m.i)), 1));
    g.computeVertexNormals();
    return new THREE.Mesh(g, material);
  };
  const layers = {};
  const layer = (name) => {
    const g = new THREE.Group();
    scene.add(g);
    layers[name] = g;
    return g;
  };

  // The scene: supports opaque, obstacles see-through (they often stand between camera and object).
  const bodies = layer('scene');
  for (const b of data.bodies) {
    const support = b.kind === 'support';
    const material = new THREE.MeshLambertMaterial({
      color: support ? 0xc9b48f : 0x8d96a3, transparent: !support, opacity: support ? 1 : 0.55,
      side: THREE.DoubleSide,
    });
    bodies.add(mesh(b, material));
  }

  // The arm: one mesh per frame, placed per scan from link_poses.
  const arm = layer('arm');
  const linkMaterial = new THREE.MeshLambertMaterial({ color: 0xf29d38 });
  const sensorMaterial = new THREE.MeshLambertMaterial({ color: 0x333333 });
  const links = data.links.map((l, i) => {
    const m = mesh(l, i === data.links.length - 1 ? sensorMaterial : linkMaterial);
    arm.add(m);
    return m;
  });
  const linkPoses = new Float32Array(bytes(data.link_poses));
  const scanPoses = scans;

  // The sensor's path (coloured by the phase of the view each motion went to) and a marker per view.
  const paths = layer('path');
  const offsets = new Uint32Array(bytes(data.path_offsets));
  const pathPoints = points(data.path);
  const pathColours = new Float32Array(pathPoints.length);
  for (let i = 0; i + 1 < offsets.length; ++i) {
    const to = i + 1 < n ? iterations[i + 1].view_from : 'modelling';
    const c = new THREE.Color(PHASE_COLOUR[to] || PHASE_COLOUR.modelling);
    for (let p = offsets[i]; p < offsets[i + 1]; ++p) pathColours.set([c.r, c.g, c.b], 3 * p);
  }
  const pathGeometry = new THREE.BufferGeometry();
  pathGeometry.setAttribute('position', new THREE.BufferAttribute(pathPoints, 3));
  pathGeometry.setAttribute('color', new THREE.BufferAttribute(pathColours, 3));
  const path = new THREE.Line(pathGeometry, new THREE.LineBasicMaterial({ vertexColors: true, transparent: true, opacity: 0.45 }));
  paths.add(path);
  // The motion into the chosen view, drawn solid over the rest (same points, its own range).
  const lastGeometry = new THREE.BufferGeometry();
  lastGeometry.setAttribute('position', pathGeometry.getAttribute('position'));
  lastGeometry.setAttribute('color', pathGeometry.getAttribute('color'));
  paths.add(new THREE.Line(lastGeometry, new THREE.LineBasicMaterial({ vertexColors: true })));
  const markerLength = Math.max(0.25 * data.radius, 0.03);
  const markerPositions = new Float32Array(n * 6);
  const markerColours = new Float32Array(n * 6);
  const scanPose = (k) => {  // k: 0-based scan
    const s = scanPoses.subarray(7 * k, 7 * k + 7);
    return { p: new THREE.Vector3(s[0], s[1], s[2]), r: new THREE.Quaternion(s[3], s[4], s[5], s[6]) };
  };
  for (let k = 0; k < n; ++k) {
    const { p, r } = scanPose(k);
    const tip = new THREE.Vector3(0, 0, markerLength).applyQuaternion(r).add(p);  // the viewing axis
    markerPositions.set([p.x, p.y, p.z, tip.x, tip.y, tip.z], 6 * k);
    const c = new THREE.Color(PHASE_COLOUR[iterations[k].view_from] || PHASE_COLOUR.modelling);
    markerColours.set([c.r, c.g, c.b, c.r, c.g, c.b], 6 * k);
  }
  const markerGeometry = new THREE.BufferGeometry();
  markerGeometry.setAttribute('position', new THREE.BufferAttribute(markerPositions, 3));
  markerGeometry.setAttribute('color', new THREE.BufferAttribute(markerColours, 3));
  const markers = new THREE.LineSegments(markerGeometry, new THREE.LineBasicMaterial({ vertexColors: true }));
  paths.add(markers);
  // The chosen view: its ray to the object's distance.
  const rayGeometry = new THREE.BufferGeometry();
  rayGeometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(6), 3));
  const ray = new THREE.Line(rayGeometry, new THREE.LineDashedMaterial({ color: 0xd62728, dashSize: 0.02, gapSize: 0.012 }));
  paths.add(ray);

  // The model, sorted by first view: the model after scan k is a prefix.
  const model = layer('model');
  const modelPoints = points(data.points);
  const perView = new Uint32Array(bytes(data.first_view_counts));  // [v - 1]: the points view v held first
  const modelTotal = modelPoints.length / 3;
  const heldBy = [0];  // heldBy[k]: the points views 1..k held first
  for (let v = 1; v <= Math.max(n, perView.length); ++v) heldBy.push(heldBy[v - 1] + (v <= perView.length ? perView[v - 1] : 0));
  const modelColours = new Float32Array(modelPoints.length);
  for (let v = 1, i = 0; i < modelTotal; ++i) {
    while (v < heldBy.length - 1 && i >= heldBy[v]) ++v;
    const seen = i < heldBy[heldBy.length - 1] ? v : n;  // never held by a scan's model: as of the last
    modelColours.set(viridis(n > 1 ? (seen - 1) / (n - 1) : 0), 3 * i);
  }
  const modelGeometry = new THREE.BufferGeometry();
  modelGeometry.setAttribute('position', new THREE.BufferAttribute(modelPoints, 3));
  modelGeometry.setAttribute('color', new THREE.BufferAttribute(modelColours, 3));
  model.add(new THREE.Points(modelGeometry, new THREE.PointsMaterial({ size: 0.0045, vertexColors: true })));
  // The points first held by scans 1..k (those no scan's model held come with the last).
  const modelCount = (k) => (k >= n ? modelTotal : heldBy[Math.min(Math.max(k, 0), heldBy.length - 1)]);

  // The map's unknown space near the object (as the run ended).
  const unknown = layer('unknown');
  const unknownPoints = points(data.unknown);
  const unknownCount = unknownPoints.length / 3;
  if (unknownCount > 0) {
    const s = data.unknown_voxel_m;
    const boxes = new THREE.InstancedMesh(new THREE.BoxGeometry(s, s, s),
      new THREE.MeshLambertMaterial({ color: 0x8e44ad, transparent: true, opacity: 0.22, depthWrite: false }), unknownCount);
    const m = new THREE.Matrix4();
    for (let i = 0; i < unknownCount; ++i) {
      m.makeTranslation(unknownPoints[3 * i], unknownPoints[3 * i + 1], unknownPoints[3 * i + 2]);
      boxes.setMatrixAt(i, m);
    }
    unknown.add(boxes);
  }
  unknown.visible = false;

  // Ground truth (simulation): the scannable surface the final model misses.
  const missed = layer('missed');
  const missedPoints = points(data.missed);
  if (missedPoints.length > 0) {
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(missedPoints, 3));
    missed.add(new THREE.Points(g, new THREE.PointsMaterial({ size: 0.005, color: 0xe4002b })));
  }

  // Controls: layers, legend, the view slider.
  const panel = element('div', { class: 'panel' });
  const toggles = [
    ['scene', 'scene: supports, obstacles'],
    ['arm', 'arm at the chosen view'],
    ['path', 'sensor path and views'],
    ['model', 'model, coloured by first view'],
    ['unknown', `unknown space near the object (${unknownCount} voxels, run's end)`],
    ['missed', `ground truth missed (simulation, ${missedPoints.length / 3} points)`],
  ];
  for (const [name, label] of toggles) {
    const box = element('input', { type: 'checkbox', 'data-layer': name });
    box.checked = layers[name].visible;
    box.addEventListener('change', () => { layers[name].visible = box.checked; render(); });
    const l = element('label');
    l.append(box, ' ' + label);
    panel.append(l);
  }
  const swatch = (colour, label) => {
    const s = element('span', { class: 'swatch', style: `background:${colour}` });
    const d = element('div');
    d.append(s, label);
    return d;
  };
  panel.append(swatch(PHASE_COLOUR.modelling, 'modelling view'), swatch(PHASE_COLOUR.exploration, 'exploration view'),
    swatch(PHASE_COLOUR.start, 'start'), element('div', {}, `model: first seen in view 1 \u2192 ${n}`),
    element('div', { class: 'ramp' }));
  const bar = element('div', { class: 'bar' });
  const caption = element('div', { id: 'view3d-caption' });
  const slider = element('input', { type: 'range', min: '1', max: String(Math.max(n, 1)), step: '1', value: String(n),
    'aria-label': 'view' });
  bar.append(caption, slider);
  host.append(panel, bar);

  let chosen = n;
  function choose(k) {
    chosen = Math.min(Math.max(1, k), Math.max(n, 1));
    const i = chosen - 1;
    if (i >= 0 && linkPoses.length >= 7 * links.length * chosen) {
      links.forEach((m, j) => {
        const s = linkPoses.subarray(7 * (i * links.length + j), 7 * (i * links.length + j) + 7);
        m.position.set(s[0], s[1], s[2]);
        m.quaternion.set(s[3], s[4], s[5], s[6]);
      });
    }
    path.geometry.setDrawRange(0, i >= 0 && i < offsets.length ? offsets[i] : 0);
    markers.geometry.setDrawRange(0, 2 * chosen);
    const lastStart = i >= 1 && i - 1 < offsets.length ? offsets[i - 1] : 0;
    lastGeometry.setDrawRange(lastStart, (i >= 0 && i < offsets.length ? offsets[i] : 0) - lastStart);
    modelGeometry.setDrawRange(0, modelCount(chosen));
    if (i >= 0 && i < n) {
      const { p, r } = scanPose(i);
      const tip = new THREE.Vector3(0, 0, p.distanceTo(center)).applyQuaternion(r).add(p);
      rayGeometry.attributes.position.array.set([p.x, p.y, p.z, tip.x, tip.y, tip.z]);
      rayGeometry.attributes.position.needsUpdate = true;
      ray.computeLineDistances();
      const it = iterations[i];
      const gt = it.ground_truth === undefined ? '' : `, ground truth ${(100 * it.ground_truth).toFixed(1)} % of the scannable surface`;
      caption.textContent = `view ${chosen} of ${n} (${it.view_from}): estimate ${(100 * it.estimate).toFixed(1)} %${gt}, ` +
        `${it.targets} targets; ${it.status}${it.reason ? ': ' + it.reason : ''}`;
    }
    slider.value = String(chosen);
    render();
  }
  slider.addEventListener('input', () => choose(Number(slider.value)));

  function resize() {
    const w = Math.max(host.clientWidth, 1);
    const h = Math.max(host.clientHeight, 1);
    renderer.setSize(w, h, false);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
    render();
  }
  function render() {
    renderer.render(scene, camera);
  }
  controls.addEventListener('change', render);
  new ResizeObserver(resize).observe(host);
  resize();
  choose(n);
  // For the browser test and for scripting screenshots: pick a view, toggle a layer.
  window.vantageView = {
    views: n,
    choose,
    show: (name, on) => {
      layers[name].visible = on;
      const box = panel.querySelector(`input[data-layer="${name}"]`);
      if (box) box.checked = on;
      render();
    },
    frames: () => renderer.info.render.frame,
    build_ms: performance.now() - started,  // parse the data, build the scene, draw the first frame
  };
  host.dataset.drawn = 'true';
}

// After the page's first paint: its text and plots show while the 3D view is built.
requestAnimationFrame(() => setTimeout(main, 0));
