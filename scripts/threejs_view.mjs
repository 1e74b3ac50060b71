// Renders a faplay glTF export in three.js (headless Chromium, as a web page would) at one time
// of one of its animations, and saves a PNG: the README's "in three.js" picture.
//
//   node scripts/threejs_view.mjs HEAD.glb ANIMATION SECONDS OUT.png
//
// Needs npm packages three and playwright-core in a node_modules of the working folder (or
// above it) and Debian's chromium. The model is framed on its bounding box, lit by one ambient and
// one directional light, MSAA on, 512×512.
import http from 'node:http';
import fs from 'node:fs';
import path from 'node:path';
import { createRequire } from 'node:module';

const [glb, animation, seconds, out] = process.argv.slice(2);
// The packages are looked up from the working folder, not beside this script.
const require = createRequire(path.join(process.cwd(), 'x.js'));
const { chromium } = require('playwright-core');
// three's main entry is build/three.cjs: its folder's parent is the package.
const threeDir = path.dirname(path.dirname(require.resolve('three')));
const page = `<!doctype html><html><head><meta charset="utf-8">
<style>html,body{margin:0;background:#30343b}</style>
<script type="importmap">{"imports":{"three":"/three/build/three.module.js","three/addons/":"/three/examples/jsm/"}}</script>
</head><body><canvas id="c" width="512" height="512"></canvas><script type="module">
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
const renderer = new THREE.WebGLRenderer({ canvas: document.getElementById('c'), antialias: true });
renderer.setClearColor(0x30343b);
const scene = new THREE.Scene();
scene.add(new THREE.AmbientLight(0xffffff, 0.8));
const key = new THREE.DirectionalLight(0xffffff, 2.2); key.position.set(-1, 1.5, 2); scene.add(key);
const gltf = await new GLTFLoader().loadAsync('/head.glb');
scene.add(gltf.scene);
const mixer = new THREE.AnimationMixer(gltf.scene);
const clip = gltf.animations.find(a => a.name === ${JSON.stringify(animation)});
if (clip) { mixer.clipAction(clip).play(); mixer.setTime(${Number(seconds)}); }
gltf.scene.updateMatrixWorld(true);
const box = new THREE.Box3().setFromObject(gltf.scene);
const size = box.getSize(new THREE.Vector3()), centre = box.getCenter(new THREE.Vector3());
const camera = new THREE.PerspectiveCamera(25, 1, size.y / 100, size.y * 100);
camera.position.set(centre.x, centre.y + size.y * 0.12, centre.z + size.y * 2.6);
camera.lookAt(centre.x, centre.y + size.y * 0.12, centre.z);
renderer.render(scene, camera);
document.title = clip ? 'ready' : 'no animation';
</script></body></html>`;
const server = http.createServer((req, res) => {
  if (req.url === '/') return res.end(page);
  if (req.url === '/head.glb') return res.end(fs.readFileSync(glb));
  if (req.url.startsWith('/three/')) {
    const f = path.join(threeDir, req.url.slice('/three/'.length));
    res.setHeader('Content-Type', 'text/javascript');
    return res.end(fs.readFileSync(f));
  }
  res.statusCode = 404; res.end();
}).listen(0, '127.0.0.1');
await new Promise(r => server.on('listening', r));
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium', headless: true,
  args: ['--no-sandbox', '--no-first-run', '--disable-background-networking', '--disable-component-update',
         '--disable-sync', '--disable-quic', '--use-gl=angle', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
         '--ignore-gpu-blocklist'] });
const tab = await browser.newPage({ viewport: { width: 512, height: 512 } });
await tab.goto(`http://127.0.0.1:${server.address().port}/`);
await tab.waitForFunction(() => document.title !== '' && document.title !== undefined && document.title.length > 0, null, { timeout: 60000 });
const title = await tab.title();
await tab.screenshot({ path: out });
await browser.close(); server.close();
if (title !== 'ready') { console.error(title); process.exit(1); }
console.log(`wrote ${out}`);
