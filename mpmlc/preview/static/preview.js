// The preview page: plays the current bake with three.js, its captions and audio, the
// timeline strip; follows the server's state stream (server.py) and keeps the playhead
// time when a new bake arrives.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { parseVtt, activeCues } from './captions.js';
import { Strip } from './strip.js';

const BACKGROUND = 0x2b3040;
const $ = (id) => document.getElementById(id);
const status = $('status');
const audio = $('audio');

const renderer = new THREE.WebGLRenderer({ canvas: $('view'), antialias: true,
  preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
const scene = new THREE.Scene();
scene.background = new THREE.Color(BACKGROUND);
scene.add(new THREE.HemisphereLight(0xffffff, 0x444455, 2.0));
const sun = new THREE.DirectionalLight(0xffffff, 2.0);
sun.position.set(2, 4, 3);
scene.add(sun);
scene.add(new THREE.GridHelper(10, 20, 0x555c70, 0x3a4052));
const camera = new THREE.PerspectiveCamera(35, 1, 0.05, 100);
camera.position.set(0, 1.3, 4);
const controls = new OrbitControls(camera, renderer.domElement);
controls.target.set(0, 1, 0);
controls.update();
controls.addEventListener('change', () => { play.dirty = true; });

const play = {
  time: 0, playing: false, speed: 1, loop: true, duration: 0, framed: false,
  serial: 0, loading: 0, model: null, mixer: null, action: null, cues: [],
  pageEvents: [], perceptions: [], audioUrl: null, last: performance.now(),
  dirty: true, shownTime: -1, // render only when something changed: idle costs nothing
};
const strip = new Strip($('strip'), (t) => seek(t));

function seek(time) {
  play.time = Math.min(Math.max(time, 0), play.duration);
  if (audio.src) audio.currentTime = play.time;
}

function frameModel(root) {
  // once, on the first bake: later bakes keep the author's camera
  const box = new THREE.Box3().setFromObject(root, true);
  if (box.isEmpty()) return;
  const size = box.getSize(new THREE.Vector3());
  const center = box.getCenter(new THREE.Vector3());
  const distance = Math.max(size.y, size.x) / (2 * Math.tan(THREE.MathUtils.degToRad(17)));
  controls.target.copy(center);
  camera.position.set(center.x, center.y + size.y * 0.1, center.z + distance * 1.15 + size.z);
  controls.update();
  play.framed = true;
}

async function fetchOk(url) {
  const response = await fetch(url);
  if (!response.ok) throw new Error(`${url}: ${response.status}`);
  return response;
}

async function loadBake(state) {
  const serial = state.serial;
  play.loading = serial;
  const base = `/bake/${serial}`;
  const [glb, trace, vtt, wav] = await Promise.all([
    fetchOk(`${base}/scene.glb`).then((r) => r.arrayBuffer()),
    fetchOk(`${base}/trace.json`).then((r) => r.json()),
    fetchOk(`${base}/captions.vtt`).then((r) => r.text()),
    state.audio ? fetchOk(`${base}/audio.wav`).then((r) => r.blob()) : null,
  ]);
  const gltf = await new GLTFLoader().parseAsync(glb, '');
  if (serial < play.serial || play.loading !== serial) return; // a newer bake won
  if (play.model) {
    scene.remove(play.model);
    play.model.traverse((node) => { node.geometry?.dispose(); node.material?.dispose?.(); });
  }
  play.model = gltf.scene;
  scene.add(gltf.scene);
  const clip = gltf.animations.find((a) => a.name === 'presentation') ?? gltf.animations[0];
  play.mixer = new THREE.AnimationMixer(gltf.scene);
  play.action = clip ? play.mixer.clipAction(clip) : null;
  if (play.action) {
    play.action.setLoop(THREE.LoopOnce, 1);
    play.action.clampWhenFinished = true;
    play.action.play();
  }
  play.duration = trace.duration;
  play.time = Math.min(play.time, play.duration); // the playhead stays where it was
  play.cues = parseVtt(vtt);
  if (play.audioUrl) URL.revokeObjectURL(play.audioUrl);
  play.audioUrl = wav ? URL.createObjectURL(wav) : null;
  if (play.audioUrl) {
    audio.src = play.audioUrl;
    audio.currentTime = play.time;
  } else {
    audio.removeAttribute('src');
    audio.load();
  }
  strip.setTrace(trace, play.pageEvents);
  if (!play.framed) frameModel(gltf.scene);
  play.dirty = true;
  play.serial = serial;
  $('play').disabled = false;
  Object.assign(status.dataset, { serial, audio: Boolean(play.audioUrl),
    clipDuration: clip ? clip.duration : 0,
    traceDuration: trace.duration, entities: trace.entities.join(' ') });
  showStatus(state);
  // wall-clock ms once the new bake is drawn (tests/bench/bench_preview.py reads it):
  // this callback runs after the frame loop's, which was queued first
  requestAnimationFrame(() => { status.dataset.shownAt = Date.now(); });
}

function showStatus(state) {
  status.dataset.version = state.version;
  status.dataset.ok = state.ok;
  status.dataset.state = state.ok ? 'ok' : state.outcomes ? 'error' : 'loading';
  if (state.baking) status.textContent = 'baking…';
  else if (state.ok) status.textContent = `bake ${state.serial} in ${state.bakeSeconds} s`;
  else status.textContent = play.serial ? `errors: playing bake ${play.serial}` : 'errors';
}

function showDiagnostics(state) {
  const panel = $('diagnostics');
  panel.hidden = state.ok || !state.diagnostics.length;
  const list = $('diagnostic-list');
  list.replaceChildren();
  for (const d of state.diagnostics) {
    const item = document.createElement('li');
    const where = d.span ? `${d.span.file.split('/').pop()}:${d.span.line}:${d.span.column}: ` : '';
    item.textContent = `${where}${d.severity}[${d.code}]: ${d.message}`;
    Object.assign(item.dataset, { code: d.code, line: d.span?.line ?? '',
      column: d.span?.column ?? '' });
    if (d.hint) {
      const hint = document.createElement('div');
      hint.className = 'hint';
      hint.textContent = `hint: ${d.hint}`;
      item.append(hint);
    }
    list.append(item);
  }
  $('diagnostic-text').textContent = state.diagnosticsText;
}

function showPerceptions(state) {
  const names = state.perceptions;
  if (names.join('\n') === play.perceptions.join('\n')) return;
  play.perceptions = names;
  const box = $('perceptions');
  box.replaceChildren();
  for (const name of names) {
    const button = document.createElement('button');
    button.type = 'button';
    button.textContent = `fire ${name}`;
    button.dataset.perception = name;
    button.title = `re-bake with --event ${name}@<the playhead time>`;
    button.addEventListener('click', () => {
      postEvents([...play.pageEvents, [name, Math.round(play.time * 1000) / 1000]]);
    });
    box.append(button);
  }
}

async function postEvents(events) {
  play.pageEvents = events;
  $('clear-events').hidden = !events.length;
  status.textContent = 'baking…';
  await fetch('/api/events', { method: 'POST', headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify({ events }) });
}

function onState(state) {
  $('document').textContent = state.document;
  showDiagnostics(state);
  showPerceptions(state);
  play.pageEvents = state.pageEvents;
  $('clear-events').hidden = !state.pageEvents.length;
  showStatus(state);
  if (state.ok && state.serial !== play.serial && state.serial !== play.loading) {
    loadBake(state).catch((error) => { status.textContent = `cannot load: ${error}`; });
  }
}

function tick(now) {
  const dt = Math.min((now - play.last) / 1000, 0.25);
  play.last = now;
  if (play.playing && play.duration) {
    if (audioLeads()) {
      play.time = audio.currentTime; // what is heard leads: the animation follows it
    } else {
      play.time += dt * play.speed;
    }
    if (play.time >= play.duration) {
      if (play.loop) {
        seek(0);
      } else {
        play.time = play.duration;
        setPlaying(false);
      }
    }
  }
  syncAudio();
  const width = renderer.domElement.clientWidth;
  const height = renderer.domElement.clientHeight;
  if (renderer.domElement.width !== Math.floor(width * renderer.getPixelRatio())) {
    renderer.setSize(width, height, false);
    camera.aspect = width / Math.max(height, 1);
    camera.updateProjectionMatrix();
    play.dirty = true;
  }
  if (play.dirty || play.time !== play.shownTime) draw();
  requestAnimationFrame(tick);
}

function draw() {
  play.dirty = false;
  play.shownTime = play.time;
  if (play.action) {
    play.action.paused = false;
    play.action.enabled = true;
    play.action.time = Math.min(play.time, play.duration);
    play.mixer.update(0);
  }
  renderer.render(scene, camera);
  strip.setTime(play.time);
  $('clock').textContent = `${play.time.toFixed(2)} / ${play.duration.toFixed(2)} s`;
  $('caption').textContent = activeCues(play.cues, play.time)
    .map((cue) => (cue.voice ? `${cue.voice}: ${cue.text}` : cue.text)).join('\n');
  status.dataset.time = play.time.toFixed(4);
}

// While the speech track plays it is the clock (the animation follows what is heard);
// before it can play, after its end and while paused, the page's own clock leads and the
// audio is moved to it.
function audioLeads() {
  return Boolean(audio.src) && !audio.paused && !audio.seeking && !audio.ended
    && audio.readyState >= 3 && play.time < audio.duration;
}

function syncAudio() {
  if (!audio.src) return;
  audio.playbackRate = play.speed;
  const within = play.time < audio.duration;
  if (play.playing && within && audio.paused) audio.play().catch(() => {});
  if ((!play.playing || !within) && !audio.paused) audio.pause();
  if (!audioLeads() && within && !audio.seeking
      && Math.abs(audio.currentTime - play.time) > 0.05) audio.currentTime = play.time;
}

function setPlaying(on) {
  play.playing = on;
  $('play').textContent = on ? 'Pause' : 'Play';
}

$('play').addEventListener('click', () => {
  if (!play.playing && play.time >= play.duration) play.time = 0;
  setPlaying(!play.playing);
});
$('speed').addEventListener('change', (e) => { play.speed = Number(e.target.value); });
$('loop').addEventListener('change', (e) => { play.loop = e.target.checked; });
$('clear-events').addEventListener('click', () => postEvents([]));
window.addEventListener('resize', () => { play.dirty = true; });
document.addEventListener('keydown', (e) => {
  if (e.code === 'Space' && e.target === document.body) {
    e.preventDefault();
    $('play').click();
  }
});

const stream = new EventSource('/events');
stream.addEventListener('state', (e) => onState(JSON.parse(e.data)));
stream.addEventListener('error', () => { status.textContent = 'disconnected: retrying'; });
requestAnimationFrame(tick);
