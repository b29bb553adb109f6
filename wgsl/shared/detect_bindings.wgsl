// Bindings of the overlap pass (`wgsl/detect_overlap.wgsl`), `DETECT_SLOTS` in
// `src/gpu/pipelines.rs`. Flag bits: `FLAG_*` in
// `src/detect/mod.rs`.

@group(0) @binding(0) var<uniform> params: DetectParams;
@group(0) @binding(1) var<storage, read> curves: array<Curve>;
@group(0) @binding(2) var<storage, read> samples: array<Sample>;
@group(0) @binding(3) var<storage, read> keys: array<Key>;
@group(0) @binding(4) var<storage, read> states: array<CurveState>;
@group(0) @binding(5) var<storage, read> bindings: array<Binding>;
@group(0) @binding(6) var<storage, read> deformed: array<f32>;
// Sections (KNOTS radii per sample, f32 bits), caps, and the pose's broad phase (see params).
@group(0) @binding(7) var<storage, read> detect_data: array<u32>;
@group(0) @binding(8) var<storage, read_write> flags: array<u32>;

