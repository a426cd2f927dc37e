// three-vrm in node (no browser: the bytes are parsed directly), three ways:
//   node three_vrm.mjs avatar FILE.vrm
//     -> {"metaVersion", "bones": {bone: raw node name}, "expressions": [names],
//         "rest": {bone: [x, y, z] normalized rest world position}, "warnings": [...]}
//   node three_vrm.mjs play FILE.vrm FILE.vrma T1 T2 ...
//     loads the avatar (VRMLoaderPlugin) and the animation (VRMAnimationLoaderPlugin),
//     createVRMAnimationClip, plays it with an AnimationMixer on vrm.scene; at each time
//     mixer.setTime(t), vrm.update(0), and prints
//     -> {"duration", "tracks", "times", "normalized": {bone: [[x, y, z] per time]},
//         "raw": {bone: [[x, y, z] per time]}, "expressions": {name: [weight per time]},
//         "humanBones": {bone: node index in the .vrma}, "warnings": [...]}
//   node three_vrm.mjs glb FILE.glb T1 T2 ...
//     plays a plain glTF's first animation (GLTFLoader only) and prints the world
//     position of every node: {"nodes": {"<index>": {"name", "parent", "p": [[x,y,z]...]}}}
// Positions are world space after scene.updateMatrixWorld(true).
import fs from 'node:fs';
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { VRMLoaderPlugin } from '@pixiv/three-vrm';
import {
  VRMAnimationLoaderPlugin, VRMLookAtQuaternionProxy, createVRMAnimationClip,
} from '@pixiv/three-vrm-animation';

if (globalThis.ProgressEvent === undefined) {
  globalThis.ProgressEvent = class ProgressEvent extends Event {
    constructor(type, init = {}) { super(type); Object.assign(this, init); }
  };
}

// what the loaders warn about goes into the JSON (a test asserts there is nothing)
const warnings = [];
console.warn = (...args) => warnings.push(args.map(String).join(' '));

async function load(file, plugin) {
  const data = fs.readFileSync(file);
  const buffer = data.buffer.slice(data.byteOffset, data.byteOffset + data.byteLength);
  const loader = new GLTFLoader();
  if (plugin) loader.register((parser) => new plugin(parser));
  return new Promise((resolve, reject) => loader.parse(buffer, '', resolve, reject));
}

const xyz = (v) => [v.x, v.y, v.z];
const [mode, ...args] = process.argv.slice(2);
const out = { warnings };

if (mode === 'avatar' || mode === 'play') {
  const gltf = await load(args[0], VRMLoaderPlugin);
  const vrm = gltf.userData.vrm;
  if (!vrm) throw new Error('VRMLoaderPlugin found no VRM');
  vrm.scene.updateMatrixWorld(true);
  const names = Object.keys(vrm.humanoid.humanBones);
  out.metaVersion = vrm.meta.metaVersion;
  out.bones = Object.fromEntries(names.map((b) => [b, vrm.humanoid.getRawBoneNode(b)?.name]));
  out.expressions = vrm.expressionManager ? vrm.expressionManager.expressions.map(
    (e) => e.expressionName) : [];
  out.rest = {};
  for (const b of names) {
    const node = vrm.humanoid.getNormalizedBoneNode(b);
    if (node) out.rest[b] = xyz(node.getWorldPosition(new THREE.Vector3()));
  }
  if (mode === 'play') {
    const anim = await load(args[1], VRMAnimationLoaderPlugin);
    const vrma = anim.userData.vrmAnimations?.[0];
    if (!vrma) throw new Error('VRMAnimationLoaderPlugin found no VRM Animation');
    const times = args.slice(2).map(Number);
    if (vrm.lookAt) { // as three-vrm-animation's README does: the proxy the clip drives
      const proxy = new VRMLookAtQuaternionProxy(vrm.lookAt);
      proxy.name = 'VRMLookAtQuaternionProxy';
      vrm.scene.add(proxy);
    }
    const clip = createVRMAnimationClip(vrma, vrm);
    const mixer = new THREE.AnimationMixer(vrm.scene);
    const action = mixer.clipAction(clip);
    action.setLoop(THREE.LoopOnce, 1);
    action.clampWhenFinished = true;
    action.play();
    const ext = anim.parser.json.extensions.VRMC_vrm_animation;
    Object.assign(out, { duration: clip.duration, tracks: clip.tracks.length, times,
                         normalized: {}, raw: {}, expressions: {},
                         humanBones: Object.fromEntries(Object.entries(ext.humanoid.humanBones)
                           .map(([b, v]) => [b, v.node])) });
    const expressionNames = vrm.expressionManager.expressions.map((e) => e.expressionName);
    for (const b of names) { out.normalized[b] = []; out.raw[b] = []; }
    for (const e of expressionNames) out.expressions[e] = [];
    for (const t of times) {
      mixer.setTime(t);
      vrm.update(0);
      vrm.scene.updateMatrixWorld(true);
      for (const b of names) {
        const n = vrm.humanoid.getNormalizedBoneNode(b);
        const r = vrm.humanoid.getRawBoneNode(b);
        out.normalized[b].push(xyz(n.getWorldPosition(new THREE.Vector3())));
        out.raw[b].push(xyz(r.getWorldPosition(new THREE.Vector3())));
      }
      for (const e of expressionNames) out.expressions[e].push(vrm.expressionManager.getValue(e));
    }
  }
} else if (mode === 'glb') {
  const gltf = await load(args[0], null);
  const times = args.slice(1).map(Number);
  const mixer = new THREE.AnimationMixer(gltf.scene);
  const action = mixer.clipAction(gltf.animations[0]);
  action.setLoop(THREE.LoopOnce, 1);
  action.clampWhenFinished = true;
  action.play();
  const json = gltf.parser.json;
  const byIndex = new Map();
  for (const [object, assoc] of gltf.parser.associations) {
    if (assoc && assoc.nodes !== undefined && object.isObject3D) byIndex.set(assoc.nodes, object);
  }
  const parent = {};
  json.nodes.forEach((n, i) => (n.children || []).forEach((c) => { parent[c] = i; }));
  out.times = times;
  out.nodes = {};
  json.nodes.forEach((n, i) => { out.nodes[i] = { name: n.name, parent: parent[i] ?? null, p: [] }; });
  for (const t of times) {
    mixer.setTime(t);
    gltf.scene.updateMatrixWorld(true);
    for (const [i, o] of byIndex) out.nodes[i].p.push(xyz(o.getWorldPosition(new THREE.Vector3())));
  }
} else {
  throw new Error(`unknown mode ${mode}: avatar, play or glb`);
}
process.stdout.write(JSON.stringify(out) + '\n');
