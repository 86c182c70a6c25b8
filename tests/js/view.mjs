// See view.html.
import * as THREE from "three";
import { GLTFLoader } from "three/addons/loaders/GLTFLoader.js";

const params = new URLSearchParams(location.search);
const width = Number(params.get("width")), height = Number(params.get("height"));

function rgb(c) {
  return [c.r, c.g, c.b];  // linear: THREE.ColorManagement keeps colours linear internally
}

function describe(material) {
  return {
    type: material.type,
    color: rgb(material.color),
    textured: Boolean(material.map),
    metalness: material.metalness,
    roughness: material.roughness,
    specularIntensity: material.specularIntensity ?? null,
    specularColor: material.specularColor ? rgb(material.specularColor) : null,
    ior: material.ior ?? null,
    anisotropy: material.anisotropy ?? null,
    emissive: rgb(material.emissive),
    emissiveIntensity: material.emissiveIntensity,
  };
}

async function main() {
  const gltf = await new GLTFLoader().loadAsync(params.get("model"));
  const scene = gltf.scene;
  scene.updateMatrixWorld(true);
  const meshes = [];
  scene.traverse((o) => { if (o.isMesh) meshes.push(o); });
  const materials = {};
  for (const mesh of meshes) materials[mesh.material.name] = describe(mesh.material);
  // Each mesh's area-weighted world normal (its triangles', through the node's transform).
  const normals = {};
  for (const mesh of meshes) {
    const p = mesh.geometry.attributes.position, sum = new THREE.Vector3();
    const a = new THREE.Vector3(), b = new THREE.Vector3(), c = new THREE.Vector3();
    for (let i = 0; i + 2 < p.count; i += 3) {
      a.fromBufferAttribute(p, i).applyMatrix4(mesh.matrixWorld);
      b.fromBufferAttribute(p, i + 1).applyMatrix4(mesh.matrixWorld);
      c.fromBufferAttribute(p, i + 2).applyMatrix4(mesh.matrixWorld);
      sum.add(new THREE.Vector3().crossVectors(b.sub(a), c.sub(a)));
    }
    normals[mesh.name] = sum.normalize().toArray();
  }
  const camera = gltf.cameras[0];
  if (!camera) throw new Error("the glTF has no camera");
  const fov = camera.fov, aspect = camera.aspect;  // as three.js read them
  camera.updateMatrixWorld(true);
  const position = new THREE.Vector3().setFromMatrixPosition(camera.matrixWorld);
  const forward = new THREE.Vector3(0, 0, -1).transformDirection(camera.matrixWorld);

  // The id pass: unlit, no colour management, no antialiasing, read back as bytes.
  const renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
  renderer.outputColorSpace = THREE.LinearSRGBColorSpace;
  renderer.toneMapping = THREE.NoToneMapping;
  renderer.setPixelRatio(1);
  renderer.setSize(width, height);
  const names = [];
  meshes.forEach((mesh, i) => {
    names.push(mesh.name);
    mesh.material = new THREE.MeshBasicMaterial({ side: THREE.FrontSide });
    mesh.material.color.setRGB(((i + 1) & 255) / 255, ((i + 1) >> 8) / 255, 0, THREE.LinearSRGBColorSpace);
  });
  THREE.ColorManagement.enabled = false;
  scene.background = new THREE.Color(0, 0, 0);
  const target = new THREE.WebGLRenderTarget(width, height, { type: THREE.UnsignedByteType });
  camera.aspect = width / height;
  camera.updateProjectionMatrix();
  renderer.setRenderTarget(target);
  renderer.render(scene, camera);
  const bytes = new Uint8Array(width * height * 4);
  renderer.readRenderTargetPixels(target, 0, 0, width, height, bytes);
  // Rows top first, one id per pixel (0: nothing).
  const ids = new Uint16Array(width * height);
  for (let y = 0; y < height; ++y)
    for (let x = 0; x < width; ++x) {
      const i = ((height - 1 - y) * width + x) * 4;
      ids[y * width + x] = bytes[i] + 256 * bytes[i + 1];
    }
  let binary = "";
  const raw = new Uint8Array(ids.buffer);
  for (let i = 0; i < raw.length; i += 8192) binary += String.fromCharCode(...raw.subarray(i, i + 8192));
  window.lumiereResult = {
    three: THREE.REVISION,
    materials,
    meshes: names,
    normals,
    camera: { fov, aspect, position: position.toArray(), forward: forward.toArray() },
    ids: btoa(binary),
  };
}

main().catch((e) => { window.lumiereError = String(e && e.stack || e); });
