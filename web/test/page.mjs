// Drives the axdeform page in headless Chromium with real mouse events (puppeteer-core), as a
// plan says, and writes what the page gave: `node web/test/page.mjs PLAN.json RESULT.json`.
// tests/web.rs writes the plan and judges the result against the native engine.
//
// A plan: { "url", "width", "height", "steps": [...] }, each step one of
//   { "scene": NAME, "flagged": bool }                 -> positions (and flagged ids)
//   { "tube": VERTICES }                               -> the bench's rod shown
//   { "detect": bool }                                 -> detection colours on or off
//   { "profile": ROUNDS }                              -> the pose's stages timed one by one
//   { "load": { "mesh": PATH, "format": "obj"|"ply"|"glb", "rig": PATH } } -> summary and
//                                                         positions, or the error line
//   { "glb": true }                                    -> the posed GLB (base64)
//   { "drop": [{ "name", "text" }] }                   -> the page's line and status after
//                                                         those files are dropped
//   { "drag": { "curve": C, "handle": H, "part": P, "by": [DX, DY], "steps": N } } -> the pixel
//                                                         pressed, positions and the rig after
//   { "screenshot": PATH }
//   { "time": { "curve": C, "handle": H, "part": P, "by": [DX, DY], "frames": N } } -> frame times
import fs from "node:fs";
import puppeteer from "puppeteer-core";

const [planPath, resultPath] = process.argv.slice(2);
const plan = JSON.parse(fs.readFileSync(planPath, "utf8"));

async function launch() {
  const browser = await puppeteer.launch({
    executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
    headless: true,
    // WebGPU on SwiftShader; the last three let headless Chromium present a WebGPU canvas
    // (without them its compositor cannot share the canvas's texture and the device is lost).
    args: [
      "--headless=new",
      "--no-sandbox",
      "--enable-unsafe-webgpu",
      "--enable-features=Vulkan",
      "--use-vulkan=swiftshader",
      "--use-angle=swiftshader",
      `--window-size=${plan.width},${plan.height}`,
    ],
    protocolTimeout: 600000,
  });
  const page = await browser.newPage();
  const log = [];
  page.on("console", (m) => log.push(`console.${m.type()}: ${m.text()}`));
  page.on("pageerror", (e) => log.push(`pageerror: ${e.message}`));
  await page.setViewport({ width: plan.width, height: plan.height, deviceScaleFactor: 1 });
  await page.goto(plan.url, { waitUntil: "load" });
  await page.waitForFunction(() => window.axdeform && window.axdeform.ready, { timeout: 60000 });
  await page.evaluate(() => window.axdeform.ready);
  await page.waitForFunction(() => window.axdeform.positions, { timeout: 60000 });
  return { browser, page, log };
}

// Under heavy load a launch rarely gets no adapter: once more before giving up.
let session;
try {
  session = await launch();
} catch (e) {
  console.error(`first launch failed (${e.message}); retrying once`);
  session = await launch();
}
const { browser, page, log } = session;
const positions = () => page.evaluate(async () => Array.from(await window.axdeform.positions()));
const settle = (ms) => new Promise((r) => setTimeout(r, ms));
// Where handle `d.handle` of curve `d.curve`'s part `d.part` is on the canvas, or a failure.
async function handleAt(d) {
  const at = await page.evaluate((d) => {
    const p = window.axdeform.handlePixel(d.curve, d.handle, d.part);
    return p ? Array.from(p) : null;
  }, d);
  if (!at) throw new Error(`handle ${d.curve}/${d.handle} ${d.part} is not on screen`);
  return at;
}

const result = { adapter: await page.evaluate(() => window.axdeform.adapter()), steps: [] };
try {
for (const step of plan.steps) {
  const out = {};
  if (step.profile) {
    out.profile = await page.evaluate((n) => window.axdeform.profile(n), step.profile);
  } else if (step.detect !== undefined) {
    await page.evaluate((on) => window.axdeform.setDetect(on), step.detect);
  } else if (step.tube) {
    out.summary = await page.evaluate((n) => window.axdeform.showTube(n), step.tube);
  } else if (step.scene) {
    out.summary = await page.evaluate((n) => window.axdeform.showScene(n), step.scene);
    out.positions = await positions();
    if (step.flagged) out.flagged = await page.evaluate(async () => Array.from(await window.axdeform.flagged()));
  } else if (step.load) {
    const mesh = fs.readFileSync(step.load.mesh).toString("base64");
    const rig = fs.readFileSync(step.load.rig, "utf8");
    out.outcome = await page.evaluate(async (mesh, format, rig) => {
      const bytes = Uint8Array.from(atob(mesh), (c) => c.charCodeAt(0));
      try {
        return { ok: await window.axdeform.load(bytes, format, rig) };
      } catch (e) {
        return { error: String(e.message || e), shown: document.getElementById("error").textContent };
      }
    }, mesh, step.load.format, rig);
    out.status = await page.evaluate(() => window.axdeform.status());
    if (out.outcome.ok) out.positions = await positions();
  } else if (step.drop) {
    // Files as a drop or the file inputs hand them to the page (File objects, same path).
    out.outcome = await page.evaluate(async (files) => {
      await window.axdeform.openFiles(files.map((f) => new File([f.text], f.name)));
      return { shown: document.getElementById("error").textContent, status: window.axdeform.status() };
    }, step.drop);
  } else if (step.glb) {
    // The posed GLB's bytes, as the page's download gives them (base64).
    out.glb = await page.evaluate(async () => {
      const bytes = await window.axdeform.posedGlb();
      let text = "";
      for (let i = 0; i < bytes.length; i += 0x8000) text += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
      return btoa(text);
    });
  } else if (step.drag) {
    const d = step.drag;
    const at = await handleAt(d);
    out.pressed_at = at;
    await page.mouse.move(at[0], at[1]);
    await page.mouse.down();
    await page.mouse.move(at[0] + d.by[0], at[1] + d.by[1], { steps: d.steps || 10 });
    await page.mouse.up();
    await settle(200);
    out.positions = await positions();
    out.rig = await page.evaluate(() => window.axdeform.rig());
    out.status = await page.evaluate(() => window.axdeform.status());
  } else if (step.screenshot) {
    // Detection settled first, so the picture shows the finished colours.
    await page.evaluate(async () => window.axdeform.flagged());
    await settle(300);
    await page.screenshot({ path: step.screenshot });
    out.saved = step.screenshot;
  } else if (step.time) {
    const d = step.time;
    const at = await handleAt(d);
    await page.mouse.move(at[0], at[1]);
    await page.mouse.down();
    await page.evaluate(() => window.axdeform.resetTimes());
    // One move a frame, back and forth: every frame has a new pose to make.
    for (let i = 0; i < d.frames; i++) {
      const s = Math.sin((i / d.frames) * 2 * Math.PI);
      await page.mouse.move(at[0] + d.by[0] * s, at[1] + d.by[1] * s);
      await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => r())));
    }
    await page.mouse.up();
    out.frame_ms = await page.evaluate(() => window.axdeform.frameMs());
    out.gpu_ms = await page.evaluate(() => window.axdeform.gpuMs());
  }
  result.steps.push(out);
}
} catch (e) {
  // What went wrong is the result's `error`; the log says what the page said meanwhile.
  result.error = String(e.message || e);
}
result.log = log;
fs.writeFileSync(resultPath, JSON.stringify(result));
await browser.close();
