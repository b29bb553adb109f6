// What a dispatch costs on the browser's WebGPU, apart from its work: a trivial compute shader
// (one store a lane) dispatched N times in one compute pass, in N passes, and N times indirectly,
// each batch submitted and awaited (onSubmittedWorkDone), median of 5. Run against any page of
// the served page's origin (WebGPU wants a secure context; 127.0.0.1 is one):
//   node benches/webgpu_dispatch.mjs http://127.0.0.1:8080/
import puppeteer from "../web/node_modules/puppeteer-core/lib/esm/puppeteer/puppeteer-core.js";

const url = process.argv[2] || "http://127.0.0.1:8080/";
const browser = await puppeteer.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  headless: true,
  args: ["--headless=new", "--no-sandbox", "--enable-unsafe-webgpu", "--enable-features=Vulkan",
    "--use-vulkan=swiftshader", "--use-angle=swiftshader"],
});
const page = await browser.newPage();
await page.goto(url);
const out = await page.evaluate(async () => {
  const adapter = await navigator.gpu.requestAdapter();
  const device = await adapter.requestDevice();
  const module = device.createShaderModule({ code: `
    @group(0) @binding(0) var<storage, read_write> out: array<u32>;
    @compute @workgroup_size(64) fn main(@builtin(global_invocation_id) id: vec3<u32>) {
      if id.x < arrayLength(&out) { out[id.x] = id.x; } }` });
  const pipeline = device.createComputePipeline({ layout: "auto", compute: { module, entryPoint: "main" } });
  const buffer = device.createBuffer({ size: 64 * 4 * 16, usage: GPUBufferUsage.STORAGE });
  const args = device.createBuffer({ size: 12, usage: GPUBufferUsage.INDIRECT | GPUBufferUsage.COPY_DST });
  device.queue.writeBuffer(args, 0, new Uint32Array([16, 1, 1]));
  const group = device.createBindGroup({ layout: pipeline.getBindGroupLayout(0), entries: [{ binding: 0, resource: { buffer } }] });
  const run = async (n, how) => {
    const times = [];
    for (let r = 0; r < 5; r++) {
      const encoder = device.createCommandEncoder();
      let pass = encoder.beginComputePass();
      for (let i = 0; i < n; i++) {
        if (how === "passes" && i > 0) { pass.end(); pass = encoder.beginComputePass(); }
        pass.setPipeline(pipeline);
        pass.setBindGroup(0, group);
        if (how === "indirect") pass.dispatchWorkgroupsIndirect(args, 0); else pass.dispatchWorkgroups(16);
      }
      pass.end();
      const t0 = performance.now();
      device.queue.submit([encoder.finish()]);
      await device.queue.onSubmittedWorkDone();
      times.push(performance.now() - t0);
    }
    times.sort((a, b) => a - b);
    return times[2];
  };
  await run(1, "one pass");
  const rows = {};
  for (const how of ["one pass", "passes", "indirect"]) {
    rows[how] = {};
    for (const n of [1, 10, 40]) rows[how][n] = await run(n, how);
  }
  return { adapter: (await adapter.requestAdapterInfo?.()) ?? adapter.info, rows };
});
console.log(JSON.stringify(out));
await browser.close();
