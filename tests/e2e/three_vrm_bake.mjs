// A bake onto a VRM avatar in three.js + three-vrm, in node:
//   node three_vrm_bake.mjs FILE T1 T2 ...
// loads FILE (a .vrm or .glb bake) with VRMLoaderPlugin, plays its first glTF animation
// (the presentation) on the scene with an AnimationMixer, and prints
//   {"metaVersion", "bones": [humanoid bone names], "expressions": [names],
//    "raw": {bone: [[x, y, z] world position per time]}, "warnings": [...]}
// Textures are not decoded (node has no image decoder): a stub plugin gives every
// texture an empty THREE.Texture, which changes nothing of the nodes or the animation.
import fs from 'node:fs';
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { VRMLoaderPlugin } from '@pixiv/three-vrm';

const warnings = [];
console.warn = (...args) => warnings.push(args.map(String).join(' '));

class StubTextures {
  constructor(parser) { this.parser = parser; this.name = 'stub_textures'; }
  loadTexture() { return Promise.resolve(new THREE.Texture()); }
}

const [file, ...rest] = process.argv.slice(2);
const times = rest.map(Number);
const data = fs.readFileSync(file);
const loader = new GLTFLoader();
loader.register((parser) => new StubTextures(parser));
loader.register((parser) => new VRMLoaderPlugin(parser));
const gltf = await new Promise((resolve, reject) => loader.parse(
  data.buffer.slice(data.byteOffset, data.byteOffset + data.byteLength), '', resolve, reject));
const vrm = gltf.userData.vrm;
if (!vrm) throw new Error('VRMLoaderPlugin found no VRM');
const names = Object.keys(vrm.humanoid.humanBones);
const out = { warnings, metaVersion: vrm.meta.metaVersion, bones: names,
              expressions: vrm.expressionManager
                ? vrm.expressionManager.expressions.map((e) => e.expressionName) : [],
              raw: {} };
const mixer = new THREE.AnimationMixer(gltf.scene);
const action = mixer.clipAction(gltf.animations[0]);
action.setLoop(THREE.LoopOnce, 1);
action.clampWhenFinished = true;
action.play();
for (const b of names) out.raw[b] = [];
for (const t of times) {
  mixer.setTime(t);
  gltf.scene.updateMatrixWorld(true);
  for (const b of names) {
    const node = vrm.humanoid.getRawBoneNode(b);
    out.raw[b].push(node.getWorldPosition(new THREE.Vector3()).toArray());
  }
}
process.stdout.write(JSON.stringify(out) + '\n');
