// Load a .glb with three.js GLTFLoader, play its first animation and print, at each
// requested time, the morphTargetInfluences of every mesh that has morph targets, by
// target name, and the names of the clip's morphTargetInfluences tracks.
// usage: node three_morph.mjs FILE T1 T2 ...
// output: {"tracks": [names], "meshes": {"<mesh name>": {"<target>": [w per time]}}}
import fs from 'node:fs';
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';

if (globalThis.ProgressEvent === undefined) {
  globalThis.ProgressEvent = class ProgressEvent extends Event {
    constructor(type, init = {}) { super(type); Object.assign(this, init); }
  };
}

const [file, ...timeArgs] = process.argv.slice(2);
const times = timeArgs.map(Number);
const data = fs.readFileSync(file);
const buffer = data.buffer.slice(data.byteOffset, data.byteOffset + data.byteLength);
const gltf = await new Promise((resolve, reject) =>
  new GLTFLoader().parse(buffer, '', resolve, reject));
const clip = gltf.animations[0];
const mixer = new THREE.AnimationMixer(gltf.scene);
const action = mixer.clipAction(clip);
action.setLoop(THREE.LoopOnce, 1);
action.clampWhenFinished = true;
action.play();

const meshes = [];
gltf.scene.traverse((o) => { if (o.isMesh && o.morphTargetDictionary) meshes.push(o); });
const out = { tracks: clip.tracks.filter((t) => t.name.endsWith('.morphTargetInfluences'))
  .map((t) => t.name), meshes: {} };
for (const m of meshes) {
  out.meshes[m.name] = {};
  for (const name of Object.keys(m.morphTargetDictionary)) out.meshes[m.name][name] = [];
}
for (const t of times) {
  mixer.setTime(t);
  for (const m of meshes) {
    for (const [name, k] of Object.entries(m.morphTargetDictionary)) {
      out.meshes[m.name][name].push(m.morphTargetInfluences[k]);
    }
  }
}
process.stdout.write(JSON.stringify(out) + '\n');
