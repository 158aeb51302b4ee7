// The replay page: draws the frames toehold-bag view decoded (each body's
// pose from the project's forward kinematics, markers, contact forces) with
// three.js, z up. window.toehold.state() reports what is shown, read back
// from the scene (the pelvis body's and the CoM marker's world positions,
// the soles' through the drawn bodies); window.toehold.seek(t) goes to a
// time; the URL fragment #t=2.5&paused=1&speed=0.5 does the same without a
// script, and <pre id="toehold-state"> holds state() as JSON for a headless
// browser's --dump-dom.
import * as THREE from "three";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";

const data = JSON.parse(document.getElementById("toehold-data").textContent);
// Live (toehold-bag view --live): no frames in the page; they come one at a time over the WebSocket.
const live = !!data.live;
let frames = data.frames;
const tEnd = live ? 0 : frames[frames.length - 1].t;
const WALKING = ["HALT", "TRANSFER", "SINGLE_SUPPORT", "FALLEN"];
const SUPPORT = ["both", "left", "right"];
const NEWTONS_PER_METRE = 1000; // contact force arrows: 1 m per kN

THREE.Object3D.DEFAULT_UP.set(0, 0, 1);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xe9edf2);
const view = document.getElementById("view");
const camera = new THREE.PerspectiveCamera(35, window.innerWidth / window.innerHeight, 0.05, 200);

let renderer = null;
try {
  renderer = new THREE.WebGLRenderer({ antialias: true });
  renderer.setPixelRatio(window.devicePixelRatio);
  renderer.setSize(window.innerWidth, window.innerHeight);
  renderer.shadowMap.enabled = true;
  renderer.shadowMap.type = THREE.PCFShadowMap;
  view.appendChild(renderer.domElement);
} catch (e) {
  renderer = null;
  view.innerHTML = `<div class="error">No WebGL in this browser (${String(e.message || e)}): the replay cannot be drawn; the timeline and state still work.</div>`;
}
const controls = new OrbitControls(camera, renderer ? renderer.domElement : view);

// Light: sky and ground, and a sun that follows the robot so its shadow stays sharp.
scene.add(new THREE.HemisphereLight(0xffffff, 0x8d96a0, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 1.8);
sun.castShadow = true;
sun.shadow.mapSize.set(2048, 2048);
Object.assign(sun.shadow.camera, { left: -3, right: 3, top: 3, bottom: -3, near: 0.1, far: 20 });
sun.shadow.bias = -0.0005;
scene.add(sun, sun.target);

const pose = (obj, p) => {
  obj.position.set(p[0], p[1], p[2]);
  obj.quaternion.set(p[4], p[5], p[6], p[3]);
};
const vec = (a) => new THREE.Vector3(a[0], a[1], a[2]);
const escapeHtml = (text) => String(text).replace(/[&<>"]/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" })[c]);

// The world: ground and the scenario's stairs.
if (data.world.ground) {
  const ground = new THREE.Mesh(new THREE.PlaneGeometry(60, 60), new THREE.MeshStandardMaterial({ color: 0xd5dbe1 }));
  ground.receiveShadow = true;
  scene.add(ground);
  const grid = new THREE.GridHelper(60, 120, 0xaab3bd, 0xc3cad1);
  grid.rotation.x = Math.PI / 2;
  grid.position.z = 0.001;
  scene.add(grid);
}
// Height of the world under (x, y): planar points (ICP, CMP; z = 0 on the wire) are drawn on the step beneath them.
function groundHeight(x, y) {
  let z = 0;
  for (const s of data.world.stairs) {
    if (Math.abs(x - s.center[0]) <= s.size[0] / 2 && Math.abs(y - s.center[1]) <= s.size[1] / 2) z = Math.max(z, s.center[2] + s.size[2] / 2);
  }
  return z;
}
const stairMaterial = new THREE.MeshStandardMaterial({ color: 0xd9c9b0, roughness: 0.9 });
const edgeMaterial = new THREE.LineBasicMaterial({ color: 0x5c4d3c });
for (const s of data.world.stairs) {
  const geometry = new THREE.BoxGeometry(...s.size);
  const box = new THREE.Mesh(geometry, stairMaterial);
  box.position.copy(vec(s.center));
  box.castShadow = box.receiveShadow = true;
  box.add(new THREE.LineSegments(new THREE.EdgesGeometry(geometry), edgeMaterial));
  scene.add(box);
}

// The robot: one group per drawn body, its shapes in the body frame.
const colours = { left: 0x2f6db5, right: 0xe07b2e, center: 0x6b7683 };
const materials = Object.fromEntries(
  Object.entries(colours).map(([k, c]) => [k, new THREE.MeshStandardMaterial({ color: c, roughness: 0.55, metalness: 0.1 })]));
const bodies = data.robot.bodies.map((name) => {
  const g = new THREE.Group();
  g.name = name;
  scene.add(g);
  return g;
});
for (const s of data.robot.shapes) {
  let geometry;
  if (s.kind === "box") geometry = new THREE.BoxGeometry(s.size[0], s.size[1], s.size[2]);
  else if (s.kind === "sphere") geometry = new THREE.SphereGeometry(s.size[0], 16, 12);
  else if (s.kind === "capsule") geometry = new THREE.CapsuleGeometry(s.size[0], s.size[1], 6, 16).rotateX(Math.PI / 2); // axis y -> z
  else continue;
  const mesh = new THREE.Mesh(geometry, materials[s.part] || materials.center);
  pose(mesh, s.pose);
  mesh.castShadow = true;
  bodies[s.body].add(mesh);
}
const pelvisIndex = Math.max(0, data.robot.bodies.indexOf("pelvis"));
const pelvis = bodies[pelvisIndex];
const soles = data.robot.soles.map((s) => {
  const o = new THREE.Object3D();
  pose(o, s.pose);
  bodies[s.body].add(o);
  return o;
});

// Markers: CoM (ball), its height reference (ring around it), ICP (disc), its reference (ring), pseudo-CMP.
const markerLegend = [];
function marker(geometry, colour, label, key) {
  const m = new THREE.Mesh(geometry, new THREE.MeshBasicMaterial({ color: colour, depthTest: false, transparent: true }));
  m.renderOrder = 10; // drawn over the robot: the CoM is inside it
  m.visible = false;
  scene.add(m);
  markerLegend.push({ colour, label, ring: geometry.type === "TorusGeometry", recorded: key });
  return m;
}
const flat = (g) => g.rotateX(Math.PI / 2);
const comMarker = marker(new THREE.SphereGeometry(0.035, 20, 14), 0xd62728, "CoM", "com");
const comEstMarker = marker(new THREE.SphereGeometry(0.018, 12, 8), 0x7f1111, "CoM, estimated", "toehold/estimator_state");
const comRefMarker = marker(new THREE.TorusGeometry(0.07, 0.006, 8, 32), 0xd62728, "CoM height reference", "toehold/planner_reference");
const icpMarker = marker(flat(new THREE.CylinderGeometry(0.03, 0.03, 0.004, 24)), 0x1f9d3a, "ICP", "toehold/estimator_state");
const icpRefMarker = marker(new THREE.TorusGeometry(0.045, 0.006, 8, 32), 0x1f9d3a, "ICP reference", "toehold/planner_reference");
const cmpMarker = marker(flat(new THREE.CylinderGeometry(0.02, 0.02, 0.004, 4)), 0x8e44ad, "pseudo-CMP", "toehold/controller_diagnostics");
// Contact force arrows: a shaft and a head along +z, scaled and turned to the force.
const arrowMaterial = new THREE.MeshStandardMaterial({ color: 0x1b1b1b, roughness: 0.6 });
const shaftGeometry = new THREE.CylinderGeometry(0.006, 0.006, 1, 8).rotateX(Math.PI / 2).translate(0, 0, 0.5);
const headGeometry = new THREE.ConeGeometry(0.018, 0.05, 12).rotateX(Math.PI / 2).translate(0, 0, -0.025);
const zAxis = new THREE.Vector3(0, 0, 1);
const arrows = Array.from({ length: 8 }, () => {
  const a = new THREE.Group();
  a.add(new THREE.Mesh(shaftGeometry, arrowMaterial), new THREE.Mesh(headGeometry, arrowMaterial));
  a.visible = false;
  scene.add(a);
  return a;
});
function pointArrow(a, origin, force) {
  const n = force.length();
  const length = n / NEWTONS_PER_METRE;
  a.position.copy(origin);
  a.quaternion.setFromUnitVectors(zAxis, force.clone().divideScalar(n));
  a.children[0].scale.set(1, 1, Math.max(length - 0.05, 0.001));
  a.children[1].position.set(0, 0, length);
}

// Legend and HUD.
const recorded = (key) => key === "com" ? data.topics["toehold/ground_truth"] || data.topics["toehold/estimator_state"] : data.topics[key];
document.getElementById("legend").innerHTML = [
  ...markerLegend.map((m) => {
    const c = "#" + m.colour.toString(16).padStart(6, "0");
    const sw = `<span class="sw${m.ring ? " ring" : ""}" style="background:${c};border-color:${c}"></span>`;
    return recorded(m.recorded) ? `${sw}${m.label}` : `<span class="absent">${sw}${m.label} (not recorded)</span>`;
  }),
  data.topics["toehold/ground_truth"] ? `<span class="sw" style="background:#222"></span>contact force (1 m/kN)`
    : `<span class="absent">contact forces (not recorded)</span>`,
].join("\n");
const hud = document.getElementById("hud");
const stateBox = document.getElementById("toehold-state");
const timeline = document.getElementById("timeline");
const clock = document.getElementById("clock");
const playButton = document.getElementById("play");
const speedSelect = document.getElementById("speed");
timeline.max = String(tEnd);
timeline.step = String(1 / data.rate);

// Camera: from behind, to the right and above, following the pelvis (orbit with the mouse; the follow keeps the offset).
let follow = null;
function placeCamera(f) {
  const p0 = vec(f.bodies.slice(7 * pelvisIndex));
  follow = p0.clone();
  controls.target.set(p0.x + 0.25, p0.y, p0.z - 0.35);
  camera.position.set(p0.x - 2.2, p0.y - 3.5, p0.z + 1.4);
  controls.update();
}

let current = -1;
let t = 0;
let playing = true;
let speed = 1;

// The last frame at or before t.
function frameAt(time) {
  let lo = 0, hi = frames.length - 1;
  while (lo < hi) {
    const mid = (lo + hi + 1) >> 1;
    if (frames[mid].t <= time + 1e-9) lo = mid;
    else hi = mid - 1;
  }
  return lo;
}

function show(i) {
  current = i;
  const f = frames[i];
  if (!follow) placeCamera(f);
  bodies.forEach((g, b) => pose(g, f.bodies.slice(7 * b, 7 * b + 7)));
  const place = (m, p) => {
    m.visible = !!p;
    if (p) m.position.set(p[0], p[1], p[2]);
  };
  const onGround = (m, p, dz) => place(m, p && [p[0], p[1], groundHeight(p[0], p[1]) + dz]);
  place(comMarker, f.com);
  place(comEstMarker, f.com_est);
  onGround(icpMarker, f.icp, 0.003);
  onGround(icpRefMarker, f.icp_ref, 0.004);
  onGround(cmpMarker, f.cmp, 0.002);
  const c = f.com_est || f.com;
  place(comRefMarker, f.com_height_ref !== undefined && c ? [c[0], c[1], f.com_height_ref] : null);
  const contacts = f.contacts || [];
  arrows.forEach((a, k) => {
    const o = 6 * k;
    a.visible = o + 6 <= contacts.length;
    if (!a.visible) return;
    const force = new THREE.Vector3(contacts[o + 3], contacts[o + 4], contacts[o + 5]);
    a.visible = force.length() > 1;
    if (a.visible) pointArrow(a, new THREE.Vector3(contacts[o], contacts[o + 1], contacts[o + 2]), force);
  });
  // Follow the pelvis.
  const delta = pelvis.position.clone().sub(follow);
  follow.copy(pelvis.position);
  camera.position.add(delta);
  controls.target.add(delta);
  sun.position.copy(pelvis.position).add(new THREE.Vector3(-2, -2.5, 5));
  sun.target.position.copy(pelvis.position);

  const walking = f.walking === undefined ? "(no planner_reference)" : WALKING[f.walking] || String(f.walking);
  const steps = f.steps ? `${f.steps[0]} / ${f.steps[1]}` : "-";
  hud.innerHTML = `<span class="big">${walking}${f.support !== undefined ? ", support " + SUPPORT[f.support] : ""}</span>\n` +
    `steps ${steps}\nt ${f.t.toFixed(3)} s   tick ${f.tick}\n${escapeHtml(data.recording)}, ${escapeHtml(data.world.scenario || "flat ground")}`;
  stateBox.textContent = JSON.stringify(state());
}

function render() {
  if (!renderer) return;
  controls.update();
  renderer.render(scene, camera);
}

function seek(time) {
  t = Math.min(Math.max(Number(time) || 0, 0), tEnd);
  const i = frameAt(t);
  if (i !== current) show(i);
  timeline.value = String(t);
  clock.textContent = `${t.toFixed(2)} / ${tEnd.toFixed(2)} s`;
  render();
  return state();
}

function setPlaying(p) {
  playing = p;
  playButton.innerHTML = playing ? "&#10074;&#10074;" : "&#9654;";
}

function xyz(o) {
  const p = o.getWorldPosition(new THREE.Vector3());
  return { x: p.x, y: p.y, z: p.z };
}

// What the page shows, read back from the scene.
function state() {
  if (current < 0) return { live, frame: null, tick: null, webgl: !!renderer };
  scene.updateMatrixWorld(true);
  const f = frames[current];
  const q = pelvis.getWorldQuaternion(new THREE.Quaternion());
  return {
    t, tick: f.tick, frame: current, frame_t: f.t, playing, speed, live,
    walking: f.walking === undefined ? null : WALKING[f.walking],
    support: f.support === undefined ? null : SUPPORT[f.support],
    steps_completed: f.steps ? f.steps[0] : null, steps_planned: f.steps ? f.steps[1] : null,
    pelvis: { ...xyz(pelvis), qw: q.w, qx: q.x, qy: q.y, qz: q.z },
    com: comMarker.visible ? xyz(comMarker) : null,
    icp: f.icp ? { x: f.icp[0], y: f.icp[1], z: f.icp[2] } : null,
    feet: soles.map(xyz),
    contact_arrows: arrows.filter((a) => a.visible).length,
    webgl: !!renderer, recording: data.recording, scenario: data.world.scenario || null,
  };
}

// #t=2.5&paused=1&speed=0.5
function applyFragment() {
  if (live) return;
  const params = new URLSearchParams(location.hash.replace(/^#/, ""));
  if (params.has("speed")) {
    speed = Number(params.get("speed")) || 1;
    speedSelect.value = String(speed);
  }
  if (params.has("paused")) setPlaying(params.get("paused") !== "1");
  if (params.has("t")) seek(params.get("t"));
}

playButton.addEventListener("click", () => {
  if (!playing && t >= tEnd) seek(0);
  setPlaying(!playing);
});
timeline.addEventListener("input", () => seek(timeline.value));
speedSelect.addEventListener("change", () => (speed = Number(speedSelect.value)));
window.addEventListener("keydown", (e) => {
  if (live || e.target === speedSelect) return;
  if (e.code === "Space") {
    playButton.click();
    e.preventDefault();
  } else if (e.code === "ArrowRight" || e.code === "ArrowLeft") {
    setPlaying(false);
    seek(frames[Math.min(Math.max(current + (e.code === "ArrowRight" ? 1 : -1), 0), frames.length - 1)].t);
    e.preventDefault();
  }
});
window.addEventListener("hashchange", applyFragment);
window.addEventListener("resize", () => {
  camera.aspect = window.innerWidth / window.innerHeight;
  camera.updateProjectionMatrix();
  if (renderer) renderer.setSize(window.innerWidth, window.innerHeight);
  render();
});
controls.addEventListener("change", () => !playing && renderer && renderer.render(scene, camera));

window.toehold = { state, seek, play: () => setPlaying(true), pause: () => setPlaying(false), data };

// Live: subscribe to toehold/view (Foxglove WebSocket protocol) and show the newest frame.
let liveFrame = null;
function showLive() {
  const f = liveFrame;
  liveFrame = null;
  frames = [f];
  t = f.t;
  show(0);
  clock.textContent = `live, ${f.t.toFixed(2)} s`;
  render();
}
function connectLive() {
  const ws = new WebSocket(`ws://${location.host}/`, "foxglove.websocket.v1");
  ws.binaryType = "arraybuffer";
  const SUBSCRIPTION = 1;
  ws.onmessage = (e) => {
    if (typeof e.data === "string") {
      const m = JSON.parse(e.data);
      const c = m.op === "advertise" && m.channels.find((ch) => ch.topic === "toehold/view");
      if (c) ws.send(JSON.stringify({ op: "subscribe", subscriptions: [{ id: SUBSCRIPTION, channelId: c.id }] }));
      return;
    }
    const v = new DataView(e.data);
    if (v.getUint8(0) !== 1 || v.getUint32(1, true) !== SUBSCRIPTION) return;
    liveFrame = JSON.parse(new TextDecoder().decode(new Uint8Array(e.data, 13))); // drawn at the next animation frame
  };
  ws.onclose = () => {
    clock.textContent = "live: disconnected, retrying";
    setTimeout(connectLive, 1000);
  };
}

let last = null;
if (live) {
  setPlaying(false);
  for (const id of ["play", "timeline", "speed"]) document.getElementById(id).hidden = true;
  clock.textContent = "live: waiting for the stack";
  hud.textContent = "live: waiting for the stack";
  stateBox.textContent = JSON.stringify(state());
  connectLive();
} else {
  setPlaying(true);
  seek(0);
  applyFragment();
}
function tick(now) {
  if (liveFrame) {
    showLive();
  } else if (last !== null && playing) {
    seek(t + ((now - last) / 1000) * speed);
    if (t >= tEnd) setPlaying(false);
  } else if (playing === false) {
    controls.update();
  }
  last = now;
  requestAnimationFrame(tick);
}
requestAnimationFrame(tick);
