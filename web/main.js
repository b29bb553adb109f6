// The page's script: the DOM and the events; everything else is the axdeform engine (pkg/,
// built from web/src by web/build.sh). `window.axdeform` is the page's API (docs/web.md).
import init, { openPage, scenes } from "./pkg/axdeform_web.js";

const canvas = document.getElementById("canvas");
const $ = (id) => document.getElementById(id);
let page = null;

function showError(message) {
  $("error").textContent = message ? String(message).replace(/^Error: /, "") : "";
}

function fitCanvas() {
  const scale = window.devicePixelRatio || 1;
  const width = Math.max(1, Math.round(canvas.clientWidth * scale));
  const height = Math.max(1, Math.round(canvas.clientHeight * scale));
  if (canvas.width !== width || canvas.height !== height) {
    canvas.width = width;
    canvas.height = height;
    if (page) page.resize(width, height, scale);
  }
  return scale;
}

function formatOf(name) {
  return (name.split(".").pop() || "").toLowerCase();
}

// Loads a mesh (bytes, named so its extension says the format) and a rig; rejects with the
// error line (the scene shown stays).
function loadFiles(meshName, meshBytes, rigName, rigText) {
  try {
    const summary = page.load(meshName, meshBytes, rigName, rigText);
    showError("");
    return summary;
  } catch (e) {
    showError(e.message || e);
    throw new Error(String(e.message || e));
  }
}

function download(name, bytes, type) {
  const url = URL.createObjectURL(new Blob([bytes], { type }));
  const a = document.createElement("a");
  a.href = url;
  a.download = name;
  a.click();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}

async function openDropped(files) {
  const mesh = files.find((f) => ["obj", "ply", "glb"].includes(formatOf(f.name)));
  const rig = files.find((f) => formatOf(f.name) === "json");
  if (!mesh || !rig) {
    showError(`drop a mesh (.obj, .ply, .glb) and a rig (.json) together: got ${files.map((f) => f.name).join(", ") || "nothing"}`);
    return;
  }
  try {
    loadFiles(mesh.name, new Uint8Array(await mesh.arrayBuffer()), rig.name, await rig.text());
  } catch (_) { /* shown */ }
}

function wire() {
  const pixel = (e) => {
    const scale = window.devicePixelRatio || 1;
    return [e.offsetX * scale, e.offsetY * scale];
  };
  canvas.addEventListener("contextmenu", (e) => e.preventDefault());
  canvas.addEventListener("pointerdown", (e) => {
    canvas.setPointerCapture(e.pointerId);
    const [x, y] = pixel(e);
    page.pointerMove(x, y);
    page.pointerDown(x, y, e.button, e.shiftKey);
  });
  canvas.addEventListener("pointermove", (e) => {
    const [x, y] = pixel(e);
    page.pointerMove(x, y);
  });
  canvas.addEventListener("pointerup", (e) => {
    const [x, y] = pixel(e);
    page.pointerUp(x, y, e.button);
  });
  canvas.addEventListener("wheel", (e) => {
    e.preventDefault();
    page.wheel(-e.deltaY / 100);
  }, { passive: false });
  window.addEventListener("keydown", (e) => {
    if (e.target instanceof HTMLInputElement || e.target instanceof HTMLSelectElement) return;
    const names = { Delete: "delete", Backspace: "backspace", Escape: "escape" };
    const key = names[e.key] || e.key.toLowerCase();
    if (page.key(key, e.ctrlKey || e.metaKey, e.shiftKey)) e.preventDefault();
  });
  $("scene").addEventListener("change", () => {
    try { page.showScene($("scene").value); showError(""); } catch (e) { showError(e.message || e); }
  });
  $("open").addEventListener("click", async () => {
    const mesh = $("mesh-file").files[0];
    const rig = $("rig-file").files[0];
    if (!mesh || !rig) { showError("choose a mesh file and a rig file first"); return; }
    await openDropped([mesh, rig]);
  });
  $("detect").addEventListener("change", () => {
    try { page.setDetect($("detect").checked); } catch (e) { showError(e.message || e); }
  });
  $("local").addEventListener("change", () => page.setLocal($("local").checked));
  $("undo").addEventListener("click", () => page.undo());
  $("redo").addEventListener("click", () => page.redo());
  $("frame-all").addEventListener("click", () => page.key("f", false, false));
  $("save-rig").addEventListener("click", () => download("rig.json", page.rig(), "application/json"));
  $("save-glb").addEventListener("click", async () => download("posed.glb", await page.posedGlb(), "model/gltf-binary"));
  document.body.addEventListener("dragover", (e) => { e.preventDefault(); document.body.classList.add("dragover"); });
  document.body.addEventListener("dragleave", () => document.body.classList.remove("dragover"));
  document.body.addEventListener("drop", (e) => {
    e.preventDefault();
    document.body.classList.remove("dragover");
    openDropped([...e.dataTransfer.files]);
  });
  new ResizeObserver(fitCanvas).observe(canvas);
}

function loop(now) {
  try {
    fitCanvas();
    page.frame(now);
    canvas.style.cursor = page.cursor();
    $("status").textContent = page.status();
  } catch (e) {
    showError(e.message || e);
  }
  requestAnimationFrame(loop);
}

async function start() {
  await init();
  const scale = fitCanvas();
  page = await openPage(canvas, scale);
  $("adapter").textContent = `WebGPU: ${page.adapter()}`;
  for (const name of scenes()) {
    const option = document.createElement("option");
    option.value = option.textContent = name;
    $("scene").append(option);
  }
  const first = new URLSearchParams(location.search).get("scene") || scenes()[0];
  $("scene").value = first;
  page.showScene(first);
  wire();
  requestAnimationFrame(loop);
  window.axdeform = {
    ready: Promise.resolve(true),
    load: async (meshBytes, format, rigJson) => loadFiles(`mesh.${format}`, meshBytes, "rig.json", rigJson),
    positions: () => page.positions(),
    flagged: () => page.flagged(),
    rig: () => page.rig(),
    frameMs: () => page.frameMs(),
    gpuMs: () => page.gpuMs(),
    adapter: () => page.adapter(),
    // Beyond DESIGN §10, for tests and embedders: the scene list, one scene, a handle's pixel,
    // the status line, the posed GLB, timing resets.
    scenes: () => scenes(),
    showScene: (name) => {
      const summary = page.showScene(name);
      $("scene").value = name;
      showError("");
      return summary;
    },
    showTube: (vertices) => page.showTube(vertices),
    profile: (rounds) => page.profile(rounds || 5),
    setDetect: (on) => { page.setDetect(on); $("detect").checked = on; },
    handlePixel: (c, h, part) => page.handlePixel(c, h, part),
    status: () => page.status(),
    posedGlb: () => page.posedGlb(),
    resetTimes: () => page.resetTimes(),
    openFiles: openDropped,
  };
}

// `ready` exists at once, so a test can await it before the module has run.
let readyResolve, readyReject;
window.axdeform = { ready: new Promise((res, rej) => { readyResolve = res; readyReject = rej; }) };
start().then(() => {
  const api = window.axdeform;
  window.axdeform = { ...api, ready: Promise.resolve(true) };
  readyResolve(true);
}, (e) => {
  showError(`axdeform could not start: ${e.message || e}`);
  readyReject(e);
});
