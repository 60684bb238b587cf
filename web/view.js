// mmsgen's 3D run viewer: plays one run (a CSV written by `mmsgen simulate` or `mmsgen run`) in the
// browser, from the JSON that `mmsgen view` embeds in the page (mmsgen/view.py writes it):
//
//   data.scene  : the model at the run's parameter values -- its tree of bodies (joint origins,
//                 fixed rotations and axes, mass centres) and its contacts (wheel radii and axles);
//   data.frames : t, the base pose (quaternion, position of O0 in the ground frame), every joint
//                 coordinate and the contact points on the ground, at most a few thousand rows.
//
// The bodies are a three.js scene graph that follows the model's tree, so the drawing is eq. (1)'s
// forward kinematics: a body's frame is its parent's, moved by the joint's fixed pose (iP_j, R0)
// and then turned about (revolute) or slid along (prismatic) the joint axis by its coordinate.
//
// World axes: three.js's y is the ground's up, x its forward axis and z = x cross y (the ground's
// right); the group `ground` maps the model's ground frame onto them.
//
// The page's hash sets it up for a script: #t=2.5 shows that time, paused; &probe=1 then logs one
// line "mmsgen-view {...}" with the matrix from ground coordinates to clip space (the tests check
// pixels with it). Nothing else is ever logged.
import {
  AmbientLight, BoxGeometry, BufferAttribute, BufferGeometry, Color, CylinderGeometry, DirectionalLight,
  DoubleSide, Group, Line, LineBasicMaterial, LineSegments, Matrix4, Mesh, MeshLambertMaterial, PerspectiveCamera,
  PlaneGeometry, Quaternion, Scene, SphereGeometry, TorusGeometry, Vector3, WebGLRenderer,
} from "three";

const data = JSON.parse(document.getElementById("mmsgen-data").textContent);
const S = data.scene, F = data.frames;
const N = F.t.length;
const size = S.size;                       // a length of the model (m): sticks, balls, the camera's distance

// -- the ground frame in three.js's world -----------------------------------------------------------
const v3 = (a) => new Vector3(a[0], a[1], a[2]);
const up = v3(S.ground.up), fwd = v3(S.ground.forward), right = new Vector3().crossVectors(fwd, up);
const scene = new Scene();
scene.background = new Color(0xeef1f4);
const ground = new Group();                // ground coordinates -> world: rows forward, up, right
ground.matrixAutoUpdate = false;
ground.matrix.set(fwd.x, fwd.y, fwd.z, 0, up.x, up.y, up.z, 0, right.x, right.y, right.z, 0, 0, 0, 0, 1);
scene.add(ground);
scene.add(new AmbientLight(0xffffff, 1.6));
const sun = new DirectionalLight(0xffffff, 1.6);
sun.position.set(-3, 8, 5);
scene.add(sun);

// -- materials ---------------------------------------------------------------------------------------
const lambert = (hex, extra = {}) => new MeshLambertMaterial({ color: new Color(hex), ...extra });
const stickMat = lambert("#4a4f57"), massMat = lambert("#2b2f36"), spokeMat = lambert("#1d1f24");

// a cylinder of radius rad from a to b (body coordinates)
function stick(a, b, rad, mat) {
  const d = new Vector3().subVectors(b, a), len = d.length();
  const m = new Mesh(new CylinderGeometry(rad, rad, Math.max(len, 1e-9), 12), mat);
  m.position.copy(a).addScaledVector(d, 0.5);
  if (len > 0) m.quaternion.setFromUnitVectors(new Vector3(0, 1, 0), d.clone().divideScalar(len));
  return m;
}

// -- the bodies, as the model's tree ------------------------------------------------------------------
const frames = [];                          // frames[i]: the Group in which body i's own coordinates hold
const joints = [];                          // joints[i]: {group, type, axis, coordinate} or null for B0
S.bodies.forEach((b, i) => {
  const body = new Group();
  body.name = b.name;
  if (b.joint === null) {
    ground.add(body);
    joints.push(null);
  } else {
    const fixed = new Group();              // (iP_j, R0): the joint's pose at r_j = 0 in the parent
    const R = b.joint.rotation;             // rows of R0; its columns are the child's axes
    fixed.position.copy(v3(b.joint.origin));
    fixed.quaternion.setFromRotationMatrix(new Matrix4().set(
      R[0][0], R[0][1], R[0][2], 0, R[1][0], R[1][1], R[1][2], 0, R[2][0], R[2][1], R[2][2], 0, 0, 0, 0, 1));
    frames[b.parent].add(fixed);
    fixed.add(body);
    joints.push({ group: body, type: b.joint.type, axis: v3(b.joint.axis), coordinate: b.joint.coordinate });
  }
  frames.push(body);
});

// sticks from each body's origin to its mass centre, its children's joints and its contacts
const heaviest = Math.max(1e-12, ...S.bodies.map((b) => b.mass));
S.bodies.forEach((b, i) => {
  const o = new Vector3(), targets = [];
  if (b.mass > 0) targets.push(v3(b.com));
  S.bodies.forEach((c) => { if (c.parent === i) targets.push(v3(c.joint.origin)); });
  S.contacts.forEach((c) => { if (c.body === i) targets.push(v3(c.center || c.point)); });
  for (const p of targets) if (p.length() > 1e-9) frames[i].add(stick(o, p, 0.012 * size, stickMat));
  if (b.mass > 0) {
    const ball = new Mesh(new SphereGeometry(0.05 * size * Math.cbrt(b.mass / heaviest), 20, 14), massMat);
    ball.position.copy(v3(b.com));
    frames[i].add(ball);
  }
});

// the contacts: wheels as discs with a tyre and two spokes, spheres, skates' blades, support points
function alongAxis(mesh, from, axis) {     // turn `mesh`, built about `from`, to the unit vector `axis`
  mesh.quaternion.setFromUnitVectors(from, axis.clone().normalize());
  return mesh;
}
S.contacts.forEach((c) => {
  const body = frames[c.body], colour = new Color(c.colour);
  const face = lambert(colour, { side: DoubleSide }), tyre = lambert(colour.clone().multiplyScalar(0.55));
  if (c.type === "disc_wheel" || c.type === "toroidal_wheel") {
    const axis = v3(c.axis), centre = v3(c.center);
    const tube = c.crown > 0 ? c.crown : 0.045 * c.radius, rim = c.radius - tube;
    const wheel = new Group();
    wheel.position.copy(centre);
    alongAxis(wheel, new Vector3(0, 0, 1), axis);        // the wheel's z is its axle
    const disc = new Mesh(new CylinderGeometry(rim, rim, 0.25 * tube + 0.004 * c.radius, 48), face);
    disc.rotation.x = Math.PI / 2;                       // the cylinder's y onto the axle
    wheel.add(disc);
    wheel.add(new Mesh(new TorusGeometry(rim, tube, 14, 64), tyre));
    for (const angle of [0, Math.PI / 2]) {              // two spokes: the wheel's spin shows
      const spoke = new Mesh(new BoxGeometry(2 * rim, 0.035 * c.radius, 0.5 * tube + 0.01 * c.radius), spokeMat);
      spoke.rotation.z = angle;
      wheel.add(spoke);
    }
    body.add(wheel);
  } else if (c.type === "sphere") {
    const ball = new Mesh(new SphereGeometry(c.radius, 32, 20), face);
    ball.position.copy(v3(c.center));
    body.add(ball);
  } else if (c.type === "skate") {
    const blade = alongAxis(new Mesh(new BoxGeometry(0.012 * size, 0.35 * size, 0.06 * size), face),
                            new Vector3(0, 1, 0), v3(c.direction));
    blade.position.copy(v3(c.point));
    body.add(blade);
  } else {                                               // point_support
    const foot = new Mesh(new SphereGeometry(0.03 * size, 16, 12), face);
    foot.position.copy(v3(c.point));
    body.add(foot);
  }
});

// -- the ground: a plane, a grid and the contact paths -------------------------------------------------
const ext = F.extent;                                    // [xmin, xmax, ymin, ymax] of the paths (forward, left)
const span = Math.max(ext[1] - ext[0], ext[3] - ext[2]) + 6 * size;
const cx = 0.5 * (ext[0] + ext[1]), cy = 0.5 * (ext[2] + ext[3]);
// The plane is drawn first and writes no depth, so the grid and the paths lying on it always show:
// a depth offset alone is below what a 16-bit depth buffer (software WebGL) resolves.
const plane = new Mesh(new PlaneGeometry(span, span), lambert("#d9dcd3", { depthWrite: false }));
plane.rotation.x = -Math.PI / 2;                        // into the world's x-z plane
plane.position.set(cx, 0, -cy);
plane.renderOrder = -2;
scene.add(plane);
// The grid is short segments, one per cell side: a line as long as the grid that passes behind the
// camera is dropped whole by some WebGL implementations (software rendering among them).
let cell = Math.pow(10, Math.round(Math.log10(size)));
while (span / cell > 160) cell *= span / cell > 800 ? 10 : 2;           // at most a few hundred cells a side
const n = Math.ceil(span / cell), g0x = cx - (cx % cell) - 0.5 * n * cell, g0z = -(cy - (cy % cell)) - 0.5 * n * cell;
const gridPts = new Float32Array(12 * n * (n + 1));
let k = 0;
for (let a = 0; a <= n; a++) {
  for (let b = 0; b < n; b++) {                          // the side along x, then the side along z
    gridPts.set([g0x + b * cell, 0, g0z + a * cell, g0x + (b + 1) * cell, 0, g0z + a * cell], k); k += 6;
    gridPts.set([g0x + a * cell, 0, g0z + b * cell, g0x + a * cell, 0, g0z + (b + 1) * cell], k); k += 6;
  }
}
const gridGeom = new BufferGeometry();
gridGeom.setAttribute("position", new BufferAttribute(gridPts, 3));
const grid = new LineSegments(gridGeom, new LineBasicMaterial({ color: 0xaeb3a7, depthWrite: false }));
grid.renderOrder = -1;
scene.add(grid);
const paths = Object.entries(F.paths).map(([name, xy]) => {
  const pts = new Float32Array(3 * N);
  for (let i = 0; i < N; i++) {                          // ground (forward, left) -> world (x, 0, -left)
    pts[3 * i] = xy[0][i]; pts[3 * i + 1] = 0.002 * size; pts[3 * i + 2] = -xy[1][i];
  }
  const geom = new BufferGeometry();
  geom.setAttribute("position", new BufferAttribute(pts, 3));
  const line = new Line(geom, new LineBasicMaterial({ color: 0x30343a, depthWrite: false }));
  line.renderOrder = -1;
  line.name = name;
  scene.add(line);
  return geom;
});

// -- the pose at time t: frames interpolated, quaternion by slerp ----------------------------------------
function frameAt(t) {                                   // i, w with t = (1 - w) t_i + w t_{i+1}
  if (t <= F.t[0]) return [0, 0];
  if (t >= F.t[N - 1]) return [N - 1, 0];
  let lo = 0, hi = N - 1;
  while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (F.t[mid] <= t) lo = mid; else hi = mid; }
  return [lo, (t - F.t[lo]) / (F.t[hi] - F.t[lo])];
}
const lerp = (a, i, w) => (w === 0 ? a[i] : (1 - w) * a[i] + w * a[i + 1]);
const qa = new Quaternion(), qb = new Quaternion();

function pose(t) {
  const [i, w] = frameAt(t);
  const q = F.quat, p = F.pos;                          // quaternions (w, x, y, z); three.js takes (x, y, z, w)
  qa.set(q[1][i], q[2][i], q[3][i], q[0][i]).normalize();
  if (w > 0) { qb.set(q[1][i + 1], q[2][i + 1], q[3][i + 1], q[0][i + 1]).normalize(); qa.slerp(qb, w); }
  frames[0].quaternion.copy(qa);
  frames[0].position.set(lerp(p[0], i, w), lerp(p[1], i, w), lerp(p[2], i, w));
  joints.forEach((j) => {
    if (j === null) return;
    const r = lerp(F.coordinates[j.coordinate], i, w);
    if (j.type === "prismatic") j.group.position.copy(j.axis).multiplyScalar(r);
    else j.group.quaternion.setFromAxisAngle(j.axis, r);
  });
  for (const g of paths) g.setDrawRange(0, i + 1);
  return i;
}

// -- camera: follows O0 at an angle the user can drag and a distance the wheel changes ----------------------
const canvas = document.getElementById("view");
const renderer = new WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
const camera = new PerspectiveCamera(40, 1, 0.05 * size, 400 * size + span);
const heading = Math.atan2(F.heading[1], F.heading[0]);   // B0's initial heading (forward, left)
const view = { azimuth: heading + Math.PI + 0.95, elevation: 0.42, distance: 4.2 * size };
const target = new Vector3();

function place() {
  ground.updateMatrixWorld(true);
  frames[0].getWorldPosition(target);
  target.y = Math.max(target.y, 0.4 * size);
  const ce = Math.cos(view.elevation);
  camera.position.set(target.x + view.distance * ce * Math.cos(view.azimuth),
                      target.y + view.distance * Math.sin(view.elevation),
                      target.z - view.distance * ce * Math.sin(view.azimuth));
  camera.lookAt(target);
  camera.updateMatrixWorld(true);
}

function resize() {
  const w = canvas.clientWidth, h = canvas.clientHeight;
  renderer.setSize(w, h, false);
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
}

const hash = new URLSearchParams(window.location.hash.slice(1));

// -- controls: slider, play and pause, speed ------------------------------------------------------------
const slider = document.getElementById("time"), button = document.getElementById("play");
const speedSel = document.getElementById("speed"), label = document.getElementById("clock");
const invalid = document.getElementById("invalid"), hud = document.getElementById("hud");
const t0 = F.t[0], t1 = F.t[N - 1];
slider.min = t0; slider.max = t1; slider.step = (t1 - t0) / 2000 || 1;
let now = t0, playing = true, last = null;

const probe = hash.get("probe") === "1";

function show(t) {
  now = Math.min(Math.max(t, t0), t1);
  const i = pose(now);
  place();
  renderer.render(scene, camera);
  if (probe) {                     // for a test: where the ground's points land, in CSS pixels of the page
    const clip = new Matrix4().multiplyMatrices(camera.projectionMatrix, camera.matrixWorldInverse)
      .multiply(ground.matrixWorld);
    const r = canvas.getBoundingClientRect();
    console.log("mmsgen-view " + JSON.stringify({
      t: now, rect: [r.left, r.top, r.width, r.height], clip_from_ground: clip.elements,
    }));
  }
  slider.value = now;
  label.textContent = `t = ${now.toFixed(3)} s of ${t1.toFixed(3)} s`;
  const [k, w] = frameAt(now);                           // the run's readouts at this time (roll, speed, outputs)
  hud.textContent = F.readouts.map((r) => {
    const v = lerp(r.values, k, w);
    return `${r.name} ${(Math.abs(v) < 5e-4 ? 0 : v).toFixed(3)}${r.unit ? " " + r.unit : ""}`;
  }).join(" \u00b7 ");
  invalid.hidden = !(F.valid && F.valid[i] === 0);
}

function tick(stamp) {
  if (playing && last !== null) {
    const next = now + (stamp - last) / 1000 * Number(speedSel.value);
    if (next >= t1) { playing = false; button.textContent = "play"; }
    show(next >= t1 ? t1 : next);
  }
  last = stamp;
  requestAnimationFrame(tick);
}

button.addEventListener("click", () => {
  if (!playing && now >= t1) now = t0;
  playing = !playing;
  button.textContent = playing ? "pause" : "play";
});
slider.addEventListener("input", () => { playing = false; button.textContent = "play"; show(Number(slider.value)); });
window.addEventListener("keydown", (e) => { if (e.key === " ") { e.preventDefault(); button.click(); } });
let drag = null;
canvas.addEventListener("pointerdown", (e) => { drag = [e.clientX, e.clientY]; canvas.setPointerCapture(e.pointerId); });
canvas.addEventListener("pointerup", () => { drag = null; });
canvas.addEventListener("pointermove", (e) => {
  if (drag === null) return;
  view.azimuth -= 0.008 * (e.clientX - drag[0]);
  view.elevation = Math.min(1.5, Math.max(0.02, view.elevation + 0.008 * (e.clientY - drag[1])));
  drag = [e.clientX, e.clientY];
  show(now);
});
canvas.addEventListener("wheel", (e) => {
  e.preventDefault();
  view.distance = Math.min(100 * size, Math.max(0.5 * size, view.distance * Math.exp(0.001 * e.deltaY)));
  show(now);
}, { passive: false });
window.addEventListener("resize", () => { resize(); show(now); });

// -- start: #t=... shows that time, paused; &probe=1 logs the projection for a test ---------------------------
for (const key of ["azimuth", "elevation", "distance"]) {   // a shared view: #azimuth=..&elevation=..&distance=..
  const value = Number(hash.get(key));
  if (hash.has(key) && Number.isFinite(value)) view[key] = key === "distance" ? value * size : value;
}
resize();
if (hash.has("t")) {
  playing = false;
  button.textContent = "play";
  show(Number(hash.get("t")));
} else {
  button.textContent = "pause";
  show(t0);
}
requestAnimationFrame(tick);
