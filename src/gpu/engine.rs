//! [`GpuEngine`]: buffers resident across frames. Binding is uploaded once per rest state; a new
//! pose costs one small upload (control points, knots, headers, keys: bytes per curve, none per
//! vertex; the listed pass's vertex list only when the keys' t change) and five dispatches —
//! frames, frames scan, spans, deform (four vertices an invocation), listed deform over the
//! vertices of intervals that hold a key and of quads that straddle spans — then an optional
//! readback.
//!
//! Meshes larger than the adapter's storage-binding limit (lavapipe: 128 MiB, 5.5 M vertices at
//! 24 bytes each) are split into chunks with their own buffers and bind groups; each chunk is
//! dispatched in two dimensions past 65,535 workgroups.

use std::cell::{Cell, RefCell};
use std::sync::OnceLock;

use glam::DVec3;

use super::context::GpuContext;
use super::pipelines::{Part, Stage};
use super::types::*;
use crate::bind::Binding;
use crate::detect::broad::BroadPhase;
use crate::detect::sections::{KNOTS, Sections};
use crate::error::Error;
use crate::frames::FrameMethod;
use crate::frames::hierarchy::PosedCurve;
use crate::rig::{GlobalCriterion, Rig};

/// Workgroup size of every stage (`WG_SIZE` in the WGSL files).
pub const WG_SIZE: u32 = 64;
/// `flags_mode` of the deform pass (`FLAGS_*` in `wgsl/deform.wgsl`; `tests/gpu_layout.rs`
/// checks every constant the WGSL shares with Rust).
pub const FLAGS_NONE: u32 = 0;
pub const FLAGS_FOLD: u32 = 1;
pub const FLAGS_CLEAR: u32 = 2;
/// Vertices per invocation of the deform pass and its memory floor (`wgsl/shared/quads.wgsl`).
const QUAD: usize = 4;

/// Curves per workgroup of the frames scan (`SCAN_WG` in `wgsl/frames_scan.wgsl`: its spline
/// solve keeps a row of workgroup memory per curve).
pub const SCAN_WG: u32 = 4;

pub use crate::limits::MAX_KEYS;

struct Chunk {
    start: usize,
    len: usize,
    /// The chunk's whole quads (`len` rounded up to [`QUAD`]): what its passes may write.
    padded: usize,
    /// The deform pass's bind group, built for each `CARRIED_FRAMES` build (index: carried), so a
    /// pose that switches a curve's frame method switches the build without rebinding.
    bind_groups: [wgpu::BindGroup; 2],
    detect_params: wgpu::Buffer,
    /// The detect parameters as uploaded (the work list part changes per pose).
    detect_values: GpuDetectParams,
    detect_group: wgpu::BindGroup,
    bindings: wgpu::Buffer,
    deform_params: wgpu::Buffer,
    deform_values: GpuDeformParams,
    /// The chunk's bindings as uploaded, to pick the listed pass's vertices from.
    gpu_bindings: Vec<GpuBinding>,
    rest: wgpu::Buffer,
    /// Where the chunk's quads each lie in one span but for these vertices (chunk indices,
    /// ascending), the one-span build of the deform pass runs over it (None: the span-sharing
    /// build; [`quad_stragglers`]).
    stragglers: Option<Vec<u32>>,
    /// The listed deform pass over this chunk's vertices in intervals holding a key, and its
    /// stragglers (None: none).
    listed: RefCell<Option<ListedPass>>,
}

/// One chunk's listed deform pass (`wgsl/deform_listed.wgsl`): its vertex list and parameters.
struct ListedPass {
    count: u32,
    params: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    _vertices: wgpu::Buffer,
}

/// A read-back in flight ([`GpuEngine::read_positions_async`]): nothing blocks; poll it.
pub struct PendingRead<T> {
    ctx: GpuContext,
    staging: wgpu::Buffer,
    count: usize,
    state: std::sync::Arc<std::sync::Mutex<Option<Result<(), wgpu::BufferAsyncError>>>>,
    _t: std::marker::PhantomData<T>,
}

impl<T: bytemuck::Pod> PendingRead<T> {
    /// Polls the device once without blocking: `None` while the copy is in flight, then the
    /// values (mesh order), or the error that ended the read (a lost device, say).
    pub fn poll(&self) -> Option<Result<Vec<T>, Error>> {
        if self.ctx.is_lost() {
            return Some(Err(Error::Gpu(format!("device lost on {}", self.ctx.adapter_name()))));
        }
        let _ = self.ctx.device.poll(wgpu::PollType::Poll);
        let state = self.state.lock().expect("read-back state").clone()?;
        Some(match state {
            Err(e) => Err(Error::Gpu(format!("mapping the read-back buffer: {e}"))),
            Ok(()) => {
                let bytes = match self.staging.get_mapped_range(..) {
                    Ok(view) => view.to_vec(),
                    Err(e) => return Some(Err(Error::Gpu(format!("mapping: {e}")))),
                };
                self.staging.unmap();
                Ok(bytemuck::pod_collect_to_vec::<u8, T>(&bytes)[..self.count].to_vec())
            }
        })
    }
}

/// The normals pass (`wgsl/normals.wgsl`) and what it reads: the faces around each vertex.
struct NormalsPass {
    /// 3 × f32 a vertex, mesh order (the positions' layout).
    normals: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    _params: wgpu::Buffer,
    _offsets: wgpu::Buffer,
    _ring: wgpu::Buffer,
}

/// The faces around each vertex, CSR: `offsets[v]..offsets[v + 1]` index `ring`, which holds the
/// other two corners of each face on v in the face's winding order (so every corner's cross
/// product points the face's way).
#[must_use]
pub fn vertex_rings(vertex_count: usize, triangles: &[[u32; 3]]) -> (Vec<u32>, Vec<[u32; 2]>) {
    let mut offsets = vec![0u32; vertex_count + 1];
    for t in triangles {
        for &v in t {
            offsets[v as usize + 1] += 1;
        }
    }
    for v in 0..vertex_count {
        offsets[v + 1] += offsets[v];
    }
    let mut fill = offsets.clone();
    let mut ring = vec![[0u32; 2]; triangles.len() * 3];
    for t in triangles {
        for c in 0..3 {
            let v = t[c] as usize;
            ring[fill[v] as usize] = [t[(c + 1) % 3], t[(c + 2) % 3]];
            fill[v] += 1;
        }
    }
    (offsets, ring)
}

/// The span (curve·K + k) the deform pass reads for a vertex: `span_of` in
/// `wgsl/shared/span_lcf.wgsl`, in the same f32 arithmetic.
fn span_index(b: &GpuBinding, k: u32) -> u32 {
    let x = b.t.clamp(0.0, 1.0) * (k - 1) as f32;
    b.curve * k + (x.floor() as u32).min(k - 2)
}

/// A chunk uses the one-span build of the deform pass when at most one in this many of its
/// vertices lie outside their quad's span: on lavapipe each of those costs the listed pass three
/// to five quad-pass vertices, and the build saves about a quarter of the pass (BENCHMARKS.md),
/// so it pays up to about one in 16.
const STRAGGLER_SHARE: usize = 64;

/// The vertices (indices in `bindings`, ascending) that the one-span build of the deform pass
/// would place from another vertex's span: those of each quad (`wgsl/shared/quads.wgsl`) whose
/// span differs from the span of the quad's first vertex. None where they are more than one in
/// [`STRAGGLER_SHARE`] of the vertices (the span-sharing build is then cheaper).
fn quad_stragglers(bindings: &[GpuBinding], k: u32) -> Option<Vec<u32>> {
    let mut stragglers = Vec::new();
    for (q, quad) in bindings.chunks(QUAD).enumerate() {
        let first = span_index(&quad[0], k);
        for (i, b) in quad.iter().enumerate().skip(1) {
            if span_index(b, k) != first {
                stragglers.push((q * QUAD + i) as u32);
            }
        }
        if stragglers.len() * STRAGGLER_SHARE > bindings.len() {
            return None;
        }
    }
    Some(stragglers)
}

/// The spans whose interval holds a twist or scale key of the pose (sorted; handles' keys
/// included), and their neighbours, so rounding at an interval's end cannot leave one out: those
/// vertices take θ and scale from the keys (`wgsl/deform_listed.wgsl`). A set of fewer than two
/// keys is constant: no kink.
fn keyed_spans(posed: &[PosedCurve], k: usize) -> Vec<u32> {
    let intervals = (k - 1) as i64;
    let mut spans = Vec::new();
    for (ci, c) in posed.iter().enumerate() {
        for keys in [&c.twist, &c.scale].into_iter().filter(|keys| keys.keys.len() >= 2) {
            for &(t, _) in &keys.keys {
                let at = (t * intervals as f64).floor() as i64;
                for j in at - 1..=at + 1 {
                    let j = if c.spline.closed { j.rem_euclid(intervals) } else { j.clamp(0, intervals - 1) };
                    spans.push((ci * k) as u32 + j as u32);
                }
            }
        }
    }
    spans.sort_unstable();
    spans.dedup();
    spans
}

/// Where the parts of the detect pass's data buffer start (u32 index), and its capacity.
#[derive(Clone, Copy, Debug)]
struct DetectLayout {
    caps: usize,
    spheres: usize,
    offsets: usize,
    candidates: usize,
    capacity: usize,
}

/// The resident GPU state of one bound scene.
pub struct GpuEngine {
    /// A clone of the context the engine was built on (a shared handle, not a borrow).
    ctx: GpuContext,
    curve_count: usize,
    samples_per_curve: usize,
    vertex_count: usize,
    headers: wgpu::Buffer,
    /// Control points and knots of the pose: grown when a pose has more than the last.
    ctrl: RefCell<wgpu::Buffer>,
    knots: RefCell<wgpu::Buffer>,
    samples: wgpu::Buffer,
    /// One `GpuSpan` per sample (the last of each curve unused): what the deform pass reads.
    spans: wgpu::Buffer,
    keys: wgpu::Buffer,
    states: wgpu::Buffer,
    /// The frames pass's bind group (rebuilt when a pose outgrows `ctrl` or `knots`).
    frames_bg: RefCell<wgpu::BindGroup>,
    frames_params: wgpu::Buffer,
    scan_bg: wgpu::BindGroup,
    spans_bg: wgpu::BindGroup,
    chunks: Vec<Chunk>,
    /// The posed positions of every vertex, mesh order, 3 × f32 each, tightly packed (12 bytes a
    /// vertex; [`GpuEngine::positions`]).
    positions: wgpu::Buffer,
    /// The detect flags of every vertex, mesh order, one u32 each ([`GpuEngine::flags`]).
    flags: wgpu::Buffer,
    /// The normals pass, once the engine has the mesh's faces ([`GpuEngine::set_faces`]).
    normals: Option<NormalsPass>,
    /// Sections, caps and the pose's broad phase (`detect_data` in `wgsl/shared/detect_bindings.wgsl`).
    detect_data: wgpu::Buffer,
    detect_layout: DetectLayout,
    /// The spans (curve·K + k) whose interval holds a key in the pose last uploaded, which the
    /// chunks' listed passes were built for (None: not built yet).
    keyed_spans: RefCell<Option<Vec<u32>>>,
    /// Whether a curve of the pose last uploaded carries its frames (Frenet,
    /// rotation-minimizing): picks the deform build.
    carried: Cell<bool>,
    /// The memory-floor pass and its bind group per chunk, built on first use (benchmarks).
    floor: OnceLock<(Stage, Vec<wgpu::BindGroup>)>,
    /// Whether the overlap pass runs (the rig's global test, winding criterion).
    overlap_enabled: bool,
}

fn storage(ctx: &GpuContext, label: &str, contents: &[u8], extra: wgpu::BufferUsages) -> wgpu::Buffer {
    ctx.buffer_with(label, contents, wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | extra)
}

fn zeroed(ctx: &GpuContext, label: &str, size: u64) -> wgpu::Buffer {
    ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.max(16),
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    })
}

/// The largest chunk (in vertices) the adapter's limits allow: the biggest per-vertex buffer is
/// the 24-byte binding array.
#[must_use]
pub fn max_chunk_vertices(limits: &wgpu::Limits) -> usize {
    let binding = limits.max_storage_buffer_binding_size.min(limits.max_buffer_size);
    let by_size = (binding / size_of::<GpuBinding>() as u64) as usize;
    let by_dispatch = limits.max_compute_workgroups_per_dimension as usize
        * limits.max_compute_workgroups_per_dimension as usize
        * WG_SIZE as usize;
    (by_size.min(by_dispatch) / WG_SIZE as usize) * WG_SIZE as usize
}

impl GpuEngine {
    /// Uploads a bound scene: the bindings, and the rest positions (one a vertex; they may be left
    /// out, `&[]`, when no binding has an influence weight below 1, since only those read them).
    pub fn new(ctx: &GpuContext, rig: &Rig, bindings: &[Binding], rest: &[DVec3]) -> Result<Self, Error> {
        Self::with_chunk_limit(ctx, rig, bindings, rest, max_chunk_vertices(&ctx.limits))
    }

    /// As [`GpuEngine::new`], with chunks of at most `max_chunk` vertices.
    pub fn with_chunk_limit(
        ctx: &GpuContext,
        rig: &Rig,
        bindings: &[Binding],
        rest: &[DVec3],
        max_chunk: usize,
    ) -> Result<Self, Error> {
        if bindings.len() > u32::MAX as usize {
            return Err(Error::Gpu(format!("{} vertices exceed the u32 index range", bindings.len())));
        }
        let mismatch = |message: String| Error::Usage { place: "GpuEngine::new".into(), message };
        // Rest positions are read only where an influence weight blends towards them.
        if rest.len() < bindings.len() && bindings.iter().any(|b| b.weight < 1.0) {
            return Err(mismatch(format!(
                "{} rest positions for {} bindings (influence zones blend towards the rest: one a vertex)",
                rest.len(),
                bindings.len()
            )));
        }
        if let Some(b) = bindings.iter().find(|b| b.curve as usize >= rig.curves.len()) {
            return Err(mismatch(format!(
                "a binding names curve {} of a rig with {} curves",
                b.curve,
                rig.curves.len()
            )));
        }
        // Whole workgroups a chunk: so every chunk's part of the output buffers starts on a
        // 256-byte boundary (64 vertices × 4 or 12 bytes), and dispatches cover it exactly.
        let max_chunk = (max_chunk / WG_SIZE as usize * WG_SIZE as usize).max(WG_SIZE as usize);
        ctx.alive()?;
        ctx.checked("uploading the scene", || {
            let p = ctx.pipelines();
            let carried = rig.curves.iter().any(|c| c.frames.method != FrameMethod::NormalProjection);
            let curve_count = rig.curves.len();
            let k = rig.samples_per_curve;
            let n_ctrl: usize = rig.curves.iter().map(|c| c.rest.len()).sum();
            let n_knots: usize = rig.curves.iter().map(|c| c.rest.knots.len()).sum();
            let frames_params = ctx.buffer_with(
                "axdeform.frames_params",
                bytemuck::bytes_of(&GpuFramesParams {
                    curve_count: curve_count as u32,
                    samples_per_curve: k as u32,
                    _pad0: 0,
                    _pad1: 0,
                }),
                wgpu::BufferUsages::UNIFORM,
            );
            let headers = zeroed(ctx, "axdeform.curves", (curve_count * size_of::<GpuCurve>()) as u64);
            let ctrl = zeroed(ctx, "axdeform.ctrl", (n_ctrl * 16) as u64);
            let knots = zeroed(ctx, "axdeform.knots", (n_knots * 4) as u64);
            let samples = zeroed(ctx, "axdeform.samples", (curve_count * k * size_of::<GpuSample>()) as u64);
            let keys = zeroed(ctx, "axdeform.keys", (curve_count * 2 * MAX_KEYS * size_of::<GpuKey>()) as u64);
            let states = zeroed(ctx, "axdeform.states", (curve_count * size_of::<GpuCurveState>()) as u64);
            let frames_bg = p.frames.bind(&ctx.device, &[&frames_params, &headers, &ctrl, &knots, &samples]);
            let scan_bg = p.frames_scan.bind(&ctx.device, &[&frames_params, &headers, &samples, &keys, &states]);
            let spans = zeroed(ctx, "axdeform.spans", (curve_count * k * size_of::<GpuSpan>()) as u64);
            let spans_bg = p.frames_spans.bind(&ctx.device, &[&frames_params, &headers, &samples, &spans]);
            // Detect data: radii, caps, offsets, then room for ~64 candidates a segment (grown
            // by `upload_detection` when a pose needs more).
            let segments = curve_count * (k - 1);
            let caps = curve_count * k * KNOTS;
            let spheres = caps + 2 * curve_count;
            let offsets = spheres + 4 * segments;
            let candidates = offsets + segments + 1;
            let layout = DetectLayout { caps, spheres, offsets, candidates, capacity: candidates + 64 * segments };
            let detect_data = zeroed(ctx, "axdeform.detect_data", (layout.capacity * 4) as u64);
            // One output buffer of each kind for the whole mesh, chunk after chunk: every chunk
            // but the last holds a multiple of 64 vertices, so each starts on a 256-byte boundary
            // (a storage binding's offset alignment) and the buffers hold the mesh in order,
            // ready to draw from with the mesh's own index buffer.
            let n = bindings.len();
            let last_start = n.saturating_sub(1) / max_chunk * max_chunk;
            let total = last_start + (n - last_start).next_multiple_of(QUAD);
            let outputs = wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::VERTEX
                | wgpu::BufferUsages::COPY_SRC
                | wgpu::BufferUsages::COPY_DST;
            let output = |label: &str, bytes: usize| {
                ctx.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(label),
                    size: ((total * bytes) as u64).max(16),
                    usage: outputs,
                    mapped_at_creation: false,
                })
            };
            let positions = output("axdeform.positions", 12);
            let flags = output("axdeform.flags", 4);
            let mut chunks = Vec::new();
            let mut start = 0;
            while start < bindings.len() {
                let len = max_chunk.min(bindings.len() - start);
                let part = &bindings[start..start + len];
                let gpu: Vec<GpuBinding> =
                    part.iter().map(|b| GpuBinding::new(b, rig.curves[b.curve as usize].rest.closed)).collect();
                let deform_values = GpuDeformParams {
                    vertex_count: len as u32,
                    flags_mode: FLAGS_NONE,
                    criterion: rig.detect.local_criterion.gpu_id(),
                    samples_per_curve: k as u32,
                };
                let params = ctx.buffer_with(
                    "axdeform.deform_params",
                    bytemuck::bytes_of(&deform_values),
                    wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                );
                // Per-vertex buffers hold whole quads (`wgsl/shared/quads.wgsl`): the padding
                // vertices have weight 1 (no rest read) and nothing reads their results back.
                let padded = len.next_multiple_of(QUAD);
                let bind_buf = zeroed(ctx, "axdeform.bindings", (padded * size_of::<GpuBinding>()) as u64);
                ctx.queue.write_buffer(&bind_buf, 0, bytemuck::cast_slice(&gpu));
                let pad = vec![GpuBinding { weight: 1.0, ..bytemuck::Zeroable::zeroed() }; padded - len];
                if !pad.is_empty() {
                    ctx.queue.write_buffer(
                        &bind_buf,
                        (len * size_of::<GpuBinding>()) as u64,
                        bytemuck::cast_slice(&pad),
                    );
                }
                // Rest positions are read only where an influence weight is below 1.
                let rest_buf = if part.iter().any(|b| b.weight < 1.0) {
                    let mut flat: Vec<f32> =
                        rest[start..start + len].iter().flat_map(|p| [p.x as f32, p.y as f32, p.z as f32]).collect();
                    flat.resize(3 * padded, 0.0);
                    storage(ctx, "axdeform.rest", bytemuck::cast_slice(&flat), wgpu::BufferUsages::empty())
                } else {
                    zeroed(ctx, "axdeform.rest (unused)", 16)
                };
                let deformed = Part::Range(&positions, (start * 12) as u64, (padded * 12) as u64);
                let chunk_flags = Part::Range(&flags, (start * 4) as u64, (padded * 4) as u64);
                let stragglers = quad_stragglers(&gpu, k as u32);
                let bind_groups = [false, true].map(|carried| {
                    p.deform(carried, stragglers.is_some()).bind_parts(
                        &ctx.device,
                        &[
                            Part::Whole(&params),
                            Part::Whole(&headers),
                            Part::Whole(&spans),
                            Part::Whole(&bind_buf),
                            Part::Whole(&rest_buf),
                            deformed,
                            chunk_flags,
                        ],
                    )
                });
                let detect = rig.detect;
                let detect_values = GpuDetectParams {
                    vertex_count: len as u32,
                    criterion: detect.local_criterion.gpu_id(),
                    local_enabled: u32::from(detect.local),
                    // The thesis's test runs on the CPU (src/detect/thesis.rs).
                    global_enabled: u32::from(detect.global && detect.global_criterion == GlobalCriterion::Winding),
                    segments_per_curve: (k - 1) as u32,
                    caps_offset: layout.caps as u32,
                    spheres_offset: layout.spheres as u32,
                    offsets_offset: layout.offsets as u32,
                    candidates_offset: layout.candidates as u32,
                    work_offset: 0,
                    work_count: 0,
                    _pad0: 0,
                };
                let detect_params = ctx.buffer_with(
                    "axdeform.detect_params",
                    bytemuck::bytes_of(&detect_values),
                    wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                );
                let detect_group = p.detect_overlap.bind_parts(
                    &ctx.device,
                    &[
                        Part::Whole(&detect_params),
                        Part::Whole(&headers),
                        Part::Whole(&samples),
                        Part::Whole(&keys),
                        Part::Whole(&states),
                        Part::Whole(&bind_buf),
                        deformed,
                        Part::Whole(&detect_data),
                        chunk_flags,
                    ],
                );
                chunks.push(Chunk {
                    start,
                    len,
                    padded,
                    bind_groups,
                    detect_params,
                    detect_values,
                    detect_group,
                    bindings: bind_buf,
                    deform_params: params,
                    deform_values,
                    gpu_bindings: gpu,
                    rest: rest_buf,
                    stragglers,
                    listed: RefCell::new(None),
                });
                start += len;
            }
            Ok(Self {
                ctx: ctx.clone(),
                curve_count,
                samples_per_curve: k,
                vertex_count: bindings.len(),
                headers,
                ctrl: RefCell::new(ctrl),
                knots: RefCell::new(knots),
                samples,
                spans,
                keys,
                states,
                frames_bg: RefCell::new(frames_bg),
                frames_params,
                scan_bg,
                spans_bg,
                chunks,
                positions,
                flags,
                normals: None,
                detect_data,
                detect_layout: layout,
                keyed_spans: RefCell::new(None),
                carried: Cell::new(carried),
                floor: OnceLock::new(),
                overlap_enabled: rig.detect.global && rig.detect.global_criterion == GlobalCriterion::Winding,
            })
        })
    }

    /// Number of vertex chunks.
    #[must_use]
    pub fn chunk_count(&self) -> usize {
        self.chunks.len()
    }

    /// Writes a pose: the posed curves (after handles and hierarchy, `frames::hierarchy::resolve`)
    /// with their key sets.
    pub fn upload_pose(&self, posed: &[PosedCurve]) -> Result<(), Error> {
        let mismatch = |message: String| Error::Usage { place: "GpuEngine::upload_pose".into(), message };
        if posed.len() != self.curve_count {
            return Err(mismatch(format!("a pose of {} curves for an engine of {}", posed.len(), self.curve_count)));
        }
        if let Some(c) = posed.iter().find(|c| c.samples != self.samples_per_curve) {
            return Err(mismatch(format!(
                "the pose has {} samples a curve; the engine was built for {} (samples_per_curve is fixed per engine)",
                c.samples, self.samples_per_curve
            )));
        }
        // More control points or knots than any pose before (a curve given more points, a higher
        // degree): the buffers grow and the frames pass is rebound.
        let ctrl: usize = posed.iter().map(|c| c.spline.len()).sum();
        let knots: usize = posed.iter().map(|c| c.spline.knots.len()).sum();
        if (ctrl * 16) as u64 > self.ctrl.borrow().size() || (knots * 4) as u64 > self.knots.borrow().size() {
            let grow = |label: &str, bytes: u64, old: &RefCell<wgpu::Buffer>| {
                if bytes > old.borrow().size() {
                    *old.borrow_mut() = zeroed(&self.ctx, label, bytes.next_multiple_of(256));
                }
            };
            grow("axdeform.ctrl", (ctrl * 16) as u64, &self.ctrl);
            grow("axdeform.knots", (knots * 4) as u64, &self.knots);
            *self.frames_bg.borrow_mut() = self.ctx.pipelines().frames.bind(
                &self.ctx.device,
                &[&self.frames_params, &self.headers, &self.ctrl.borrow(), &self.knots.borrow(), &self.samples],
            );
        }
        // Another frame method: the deform build follows the pose.
        self.carried.set(posed.iter().any(|c| c.settings.method != FrameMethod::NormalProjection));
        for (i, c) in posed.iter().enumerate() {
            if c.twist.keys.len() > MAX_KEYS || c.scale.keys.len() > MAX_KEYS {
                return Err(Error::Gpu(format!("curve {i} has more than {MAX_KEYS} keys")));
            }
        }
        let up = CurveUpload::new(posed, self.samples_per_curve);
        let q = &self.ctx.queue;
        q.write_buffer(&self.headers, 0, bytemuck::cast_slice(&up.headers));
        q.write_buffer(&self.ctrl.borrow(), 0, bytemuck::cast_slice(&up.ctrl));
        q.write_buffer(&self.knots.borrow(), 0, bytemuck::cast_slice(&up.knots));
        q.write_buffer(&self.keys, 0, bytemuck::cast_slice(&up.keys));
        let spans = keyed_spans(posed, self.samples_per_curve);
        if self.keyed_spans.borrow().as_ref() != Some(&spans) {
            self.build_listed(&spans);
            *self.keyed_spans.borrow_mut() = Some(spans);
        }
        Ok(())
    }

    /// Gives the engine the mesh's triangles (once per rest state, like the bindings): uploads the
    /// faces around each vertex, so [`GpuEngine::encode_normals`] can compute the posed
    /// surface's normals on the GPU. The normals pass reads the positions buffer whole, so the
    /// mesh must fit one storage binding (lavapipe: 128 MiB, 11 M vertices); larger meshes are
    /// an error here, and their normals come from the CPU.
    pub fn set_faces(&mut self, triangles: &[[u32; 3]]) -> Result<(), Error> {
        let n = self.vertex_count;
        if let Some(t) = triangles.iter().find(|t| t.iter().any(|&v| v as usize >= n)) {
            return Err(Error::Usage {
                place: "GpuEngine::set_faces".into(),
                message: format!("triangle {t:?} names a vertex past the engine's {n}"),
            });
        }
        let limit = self.ctx.limits.max_storage_buffer_binding_size;
        if self.positions.size() > limit {
            return Err(Error::Usage {
                place: "GpuEngine::set_faces".into(),
                message: format!(
                    "{n} vertices' positions ({} bytes) exceed one storage binding ({limit} bytes): normals of this mesh come from the CPU",
                    self.positions.size()
                ),
            });
        }
        let (offsets, ring) = vertex_rings(n, triangles);
        let ctx = self.ctx.clone();
        let pass = ctx.checked("uploading the faces", || {
            let usage = wgpu::BufferUsages::STORAGE;
            let params = ctx.buffer_with(
                "axdeform.normals_params",
                bytemuck::bytes_of(&GpuNormalsParams { vertex_count: n as u32, _pad0: 0, _pad1: 0, _pad2: 0 }),
                wgpu::BufferUsages::UNIFORM,
            );
            let offsets = ctx.buffer_with("axdeform.ring_offsets", bytemuck::cast_slice(&offsets), usage);
            let ring_buf = if ring.is_empty() {
                zeroed(&ctx, "axdeform.ring", 16)
            } else {
                ctx.buffer_with("axdeform.ring", bytemuck::cast_slice(&ring), usage)
            };
            let normals = ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("axdeform.normals"),
                size: self.positions.size(),
                usage: self.positions.usage(),
                mapped_at_creation: false,
            });
            let bind_group =
                ctx.pipelines().normals.bind(&ctx.device, &[&params, &self.positions, &offsets, &ring_buf, &normals]);
            Ok(NormalsPass { normals, bind_group, _params: params, _offsets: offsets, _ring: ring_buf })
        })?;
        self.normals = Some(pass);
        Ok(())
    }

    /// Records the normals pass (after a deform pass): the posed surface's area-weighted vertex
    /// normals into [`GpuEngine::normals`]. Nothing before [`GpuEngine::set_faces`].
    pub fn encode_normals(&self, encoder: &mut wgpu::CommandEncoder) {
        let Some(pass_data) = &self.normals else { return };
        if self.vertex_count == 0 {
            return;
        }
        let p = self.ctx.pipelines();
        let mut pass = encoder
            .begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(p.normals.label), timestamp_writes: None });
        pass.set_pipeline(&p.normals.pipeline);
        pass.set_bind_group(0, &pass_data.bind_group, &[]);
        self.dispatch(&mut pass, self.vertex_count as u32);
    }

    /// The posed normals: vertex i's unit normal at bytes 12·i as three f32, mesh order (the
    /// positions' layout and usage; zero where no face around the vertex has area). None before
    /// [`GpuEngine::set_faces`].
    #[must_use]
    pub fn normals(&self) -> Option<&wgpu::Buffer> {
        self.normals.as_ref().map(|n| &n.normals)
    }

    /// The posed normals of every vertex, in mesh order (blocking).
    pub fn read_normals(&self) -> Result<Vec<[f32; 3]>, Error> {
        let buffer = self.normals().ok_or_else(|| Error::Usage {
            place: "GpuEngine::read_normals".into(),
            message: "no faces given: call set_faces first".into(),
        })?;
        self.read_per_vertex(buffer)
    }

    /// Uploads a pose and records its passes into the caller's encoder — frames, deform, and the
    /// normals once the engine has faces — without waiting: the pose's positions (and normals)
    /// are in [`GpuEngine::positions`] when the caller's command buffer has run. Per pose the CPU
    /// writes only per-curve data (control points, knots, keys: [`GpuEngine::upload_pose`]) and,
    /// when a key's interval changes, the listed pass's vertex list. Detection needs more CPU per
    /// pose (the broad phase over curve samples, then [`GpuEngine::upload_detection`] and
    /// [`GpuEngine::encode_detect`]), none of it per vertex unless something is flagged.
    pub fn encode_pose(&self, encoder: &mut wgpu::CommandEncoder, posed: &[PosedCurve]) -> Result<(), Error> {
        self.upload_pose(posed)?;
        self.encode_frames(encoder);
        self.encode_deform(encoder);
        self.encode_normals(encoder);
        Ok(())
    }

    /// Lists each chunk's vertices in the keyed intervals `spans` and its stragglers, and builds
    /// its listed pass.
    fn build_listed(&self, spans: &[u32]) {
        let p = self.ctx.pipelines();
        let k = self.samples_per_curve as u32;
        for chunk in &self.chunks {
            let mut stragglers = chunk.stragglers.iter().flatten().copied().peekable();
            let vertices: Vec<GpuListedVertex> = chunk
                .gpu_bindings
                .iter()
                .enumerate()
                .filter(|&(i, b)| {
                    let straggler = stragglers.next_if_eq(&(i as u32)).is_some();
                    straggler || spans.binary_search(&span_index(b, k)).is_ok()
                })
                .map(|(i, b)| GpuListedVertex { index: i as u32, binding: *b })
                .collect();
            *chunk.listed.borrow_mut() = (!vertices.is_empty()).then(|| {
                let values = GpuDeformParams { vertex_count: vertices.len() as u32, ..chunk.deform_values };
                // Written through the queue, not mapped at creation: this runs per pose, where a
                // lost device must surface as an error from the next submission, not a panic.
                let params = self.ctx.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("axdeform.listed_params"),
                    size: size_of::<GpuDeformParams>() as u64,
                    usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                self.ctx.queue.write_buffer(&params, 0, bytemuck::bytes_of(&values));
                let list = zeroed(&self.ctx, "axdeform.listed", (vertices.len() * size_of::<GpuListedVertex>()) as u64);
                self.ctx.queue.write_buffer(&list, 0, bytemuck::cast_slice(&vertices));
                let bind_group = p.deform_listed.bind_parts(
                    &self.ctx.device,
                    &[
                        Part::Whole(&params),
                        Part::Whole(&self.headers),
                        Part::Whole(&self.samples),
                        Part::Whole(&self.keys),
                        Part::Whole(&self.states),
                        Part::Whole(&list),
                        Part::Whole(&chunk.rest),
                        self.chunk_positions(chunk),
                        self.chunk_flags(chunk),
                    ],
                );
                ListedPass { count: vertices.len() as u32, params, bind_group, _vertices: list }
            });
        }
    }

    /// Writes the detect pass's data: the sections (fixed per scene, cheap enough to rewrite) and
    /// this pose's broad phase. Grows the buffer, and rebuilds the detect bind groups, when the
    /// candidate lists outgrow it.
    pub fn upload_detection(&mut self, sections: &Sections, broad: &BroadPhase, work: &[u32]) -> Result<(), Error> {
        let layout = self.detect_layout;
        let work_offset = layout.candidates + broad.candidates.len();
        let needed = work_offset + work.len();
        let ctx = self.ctx.clone();
        ctx.checked("uploading detection data", || {
            if needed > layout.capacity {
                let capacity = needed + needed / 2;
                self.detect_data = zeroed(&self.ctx, "axdeform.detect_data", (capacity * 4) as u64);
                self.detect_layout.capacity = capacity;
                let p = self.ctx.pipelines();
                let groups: Vec<wgpu::BindGroup> = self
                    .chunks
                    .iter()
                    .map(|chunk| {
                        p.detect_overlap.bind_parts(
                            &self.ctx.device,
                            &[
                                Part::Whole(&chunk.detect_params),
                                Part::Whole(&self.headers),
                                Part::Whole(&self.samples),
                                Part::Whole(&self.keys),
                                Part::Whole(&self.states),
                                Part::Whole(&chunk.bindings),
                                self.chunk_positions(chunk),
                                Part::Whole(&self.detect_data),
                                self.chunk_flags(chunk),
                            ],
                        )
                    })
                    .collect();
                for (chunk, group) in self.chunks.iter_mut().zip(groups) {
                    chunk.detect_group = group;
                }
            }
            let mut head: Vec<f32> = sections.radii.iter().map(|&r| r as f32).collect();
            head.extend(sections.caps.iter().flat_map(|c| [c[0] as f32, c[1] as f32]));
            // Radii rounded up so f32 never shrinks a sphere below the CPU's.
            head.extend(
                broad
                    .spheres
                    .iter()
                    .flat_map(|(c, r)| [c.x as f32, c.y as f32, c.z as f32, (*r * (1.0 + 1e-6)) as f32]),
            );
            let q = &self.ctx.queue;
            q.write_buffer(&self.detect_data, 0, bytemuck::cast_slice(&head));
            q.write_buffer(&self.detect_data, (layout.offsets * 4) as u64, bytemuck::cast_slice(&broad.offsets));
            if !broad.candidates.is_empty() {
                q.write_buffer(
                    &self.detect_data,
                    (layout.candidates * 4) as u64,
                    bytemuck::cast_slice(&broad.candidates),
                );
            }
            // Each chunk's part of the (sorted, global) work list, made chunk-local.
            let mut at = work_offset;
            for chunk in &mut self.chunks {
                let lo = work.partition_point(|&v| (v as usize) < chunk.start);
                let hi = work.partition_point(|&v| (v as usize) < chunk.start + chunk.len);
                let local: Vec<u32> = work[lo..hi].iter().map(|&v| v - chunk.start as u32).collect();
                if !local.is_empty() {
                    q.write_buffer(&self.detect_data, (at * 4) as u64, bytemuck::cast_slice(&local));
                }
                chunk.detect_values.work_offset = at as u32;
                chunk.detect_values.work_count = local.len() as u32;
                q.write_buffer(&chunk.detect_params, 0, bytemuck::bytes_of(&chunk.detect_values));
                at += local.len();
            }
            Ok(())
        })
    }

    /// Turns detection on or off for the following poses: on, the deform pass also writes each
    /// vertex's detect flags (the fold bit where the rig's local test is on, else zero) for the
    /// overlap pass and [`GpuEngine::read_flags`]. Off (the default), it writes only positions.
    pub fn set_detection(&mut self, on: bool, rig: &Rig) {
        let mode = match (on, rig.detect.local) {
            (false, _) => FLAGS_NONE,
            (true, true) => FLAGS_FOLD,
            (true, false) => FLAGS_CLEAR,
        };
        for chunk in &mut self.chunks {
            chunk.deform_values.flags_mode = mode;
            chunk.deform_values.criterion = rig.detect.local_criterion.gpu_id();
            self.ctx.queue.write_buffer(&chunk.deform_params, 0, bytemuck::bytes_of(&chunk.deform_values));
            if let Some(listed) = &*chunk.listed.borrow() {
                let values = GpuDeformParams { vertex_count: listed.count, ..chunk.deform_values };
                self.ctx.queue.write_buffer(&listed.params, 0, bytemuck::bytes_of(&values));
            }
        }
    }

    /// Records the frames pass, the scan and the spans pass.
    pub fn encode_frames(&self, encoder: &mut wgpu::CommandEncoder) {
        let p = self.ctx.pipelines();
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("axdeform.frames"),
            timestamp_writes: None,
        });
        pass.set_pipeline(&p.frames.pipeline);
        pass.set_bind_group(0, &*self.frames_bg.borrow(), &[]);
        pass.dispatch_workgroups(((self.curve_count * self.samples_per_curve) as u32).div_ceil(WG_SIZE), 1, 1);
        pass.set_pipeline(&p.frames_scan.pipeline);
        pass.set_bind_group(0, &self.scan_bg, &[]);
        pass.dispatch_workgroups((self.curve_count as u32).div_ceil(SCAN_WG), 1, 1);
        pass.set_pipeline(&p.frames_spans.pipeline);
        pass.set_bind_group(0, &self.spans_bg, &[]);
        pass.dispatch_workgroups(((self.curve_count * self.samples_per_curve) as u32).div_ceil(WG_SIZE), 1, 1);
    }

    /// Records one full-mesh stage over every chunk, a quad of vertices per invocation, chunk i
    /// with the build of the stage and the bind group `pick(i)` gives.
    fn encode_per_quad<'a>(
        &'a self,
        encoder: &mut wgpu::CommandEncoder,
        pick: impl Fn(usize) -> (&'a Stage, &'a wgpu::BindGroup),
    ) {
        if self.chunks.is_empty() {
            return;
        }
        let mut pass = encoder
            .begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(pick(0).0.label), timestamp_writes: None });
        for (i, chunk) in self.chunks.iter().enumerate() {
            let (stage, group) = pick(i);
            pass.set_pipeline(&stage.pipeline);
            pass.set_bind_group(0, group, &[]);
            self.dispatch(&mut pass, chunk.len.div_ceil(QUAD) as u32);
        }
    }

    /// Dispatches `invocations` invocations of the bound stage, in two dimensions past the
    /// per-dimension workgroup limit (`invocation_index` in `wgsl/shared/dispatch.wgsl`).
    fn dispatch(&self, pass: &mut wgpu::ComputePass<'_>, invocations: u32) {
        let groups = invocations.div_ceil(WG_SIZE);
        let x = groups.min(self.ctx.limits.max_compute_workgroups_per_dimension);
        pass.dispatch_workgroups(x, groups.div_ceil(x), 1);
    }

    /// Records the deform pass over every chunk (each in its build: one span per quad or
    /// shared), then the listed pass over the chunks' vertices in intervals that hold a key and
    /// their stragglers (none: no listed pass).
    pub fn encode_deform(&self, encoder: &mut wgpu::CommandEncoder) {
        let p = self.ctx.pipelines();
        self.encode_per_quad(encoder, |i| {
            let chunk = &self.chunks[i];
            let carried = self.carried.get();
            (p.deform(carried, chunk.stragglers.is_some()), &chunk.bind_groups[usize::from(carried)])
        });
        if self.chunks.iter().all(|c| c.listed.borrow().is_none()) {
            return;
        }
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some(p.deform_listed.label),
            timestamp_writes: None,
        });
        pass.set_pipeline(&p.deform_listed.pipeline);
        for chunk in &self.chunks {
            if let Some(listed) = &*chunk.listed.borrow() {
                pass.set_bind_group(0, &listed.bind_group, &[]);
                self.dispatch(&mut pass, listed.count);
            }
        }
    }

    /// For each chunk, whether it uses the one-span build of the deform pass, and its
    /// stragglers (the vertices the listed pass places instead).
    #[must_use]
    pub fn quad_layout(&self) -> Vec<(bool, usize)> {
        self.chunks.iter().map(|c| (c.stragglers.is_some(), c.stragglers.as_ref().map_or(0, Vec::len))).collect()
    }

    /// Records the memory-floor pass over every chunk (`wgsl/memory_floor.wgsl`): the deform
    /// pass's reads and writes without its math, for benchmarks. Overwrites the positions.
    pub fn encode_memory_floor(&self, encoder: &mut wgpu::CommandEncoder) {
        let (stage, groups) = self.floor.get_or_init(|| {
            let stage = Stage::new(
                &self.ctx.device,
                "axdeform.memory_floor",
                super::shaders::MEMORY_FLOOR,
                super::pipelines::FLOOR_SLOTS,
            );
            let groups = self
                .chunks
                .iter()
                .map(|c| {
                    stage.bind_parts(
                        &self.ctx.device,
                        &[Part::Whole(&c.deform_params), Part::Whole(&c.bindings), self.chunk_positions(c)],
                    )
                })
                .collect();
            (stage, groups)
        });
        self.encode_per_quad(encoder, |i| (stage, &groups[i]));
    }

    /// Records the overlap pass over each chunk's work list (after a deform pass with detection
    /// on, which wrote the fold bits: it reads the deformed positions and the flags, and the broad
    /// phase from [`GpuEngine::upload_detection`]). Nothing when no segment is busy.
    pub fn encode_detect(&self, encoder: &mut wgpu::CommandEncoder) {
        let p = self.ctx.pipelines();
        if !self.overlap_enabled || self.chunks.iter().all(|c| c.detect_values.work_count == 0) {
            return;
        }
        // Its own compute pass, over each chunk's work list only: it reads and updates the flags
        // the deform pass wrote.
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some(p.detect_overlap.label),
            timestamp_writes: None,
        });
        pass.set_pipeline(&p.detect_overlap.pipeline);
        for chunk in self.chunks.iter().filter(|c| c.detect_values.work_count > 0) {
            pass.set_bind_group(0, &chunk.detect_group, &[]);
            self.dispatch(&mut pass, chunk.detect_values.work_count);
        }
    }

    /// Reads the first `vertex_count` elements of an output buffer (mesh order).
    fn read_per_vertex<T: bytemuck::Pod>(&self, buffer: &wgpu::Buffer) -> Result<Vec<T>, Error> {
        if self.vertex_count == 0 {
            return Ok(Vec::new());
        }
        let bytes = self.read_buffer(buffer, (self.vertex_count * size_of::<T>()) as u64)?;
        Ok(bytemuck::pod_collect_to_vec(&bytes))
    }

    /// A chunk's part of the positions buffer.
    fn chunk_positions(&self, c: &Chunk) -> Part<'_> {
        Part::Range(&self.positions, (c.start * 12) as u64, (c.padded * 12) as u64)
    }

    /// A chunk's part of the flags buffer.
    fn chunk_flags(&self, c: &Chunk) -> Part<'_> {
        Part::Range(&self.flags, (c.start * 4) as u64, (c.padded * 4) as u64)
    }

    /// The posed positions: vertex i at bytes 12·i..12·i+12 as three f32 (x, y, z), in mesh order,
    /// whatever the chunking (chunks write consecutive ranges of this one buffer). Usage:
    /// `VERTEX | STORAGE | COPY_SRC | COPY_DST`; bind it as a vertex buffer (stride 12,
    /// `Float32x3`) with the mesh's own index buffer, or read it as storage. It holds the last
    /// pose whose commands have completed; a few padding vertices may follow the mesh.
    #[must_use]
    pub fn positions(&self) -> &wgpu::Buffer {
        &self.positions
    }

    /// The detect flags: vertex i's u32 at bytes 4·i (bit 0 fold, bit 1 overlap,
    /// `FLAG_*` in `src/detect/mod.rs`), mesh order, written when detection is on. Usage as
    /// [`GpuEngine::positions`] (`Uint32` vertex attribute).
    #[must_use]
    pub fn flags(&self) -> &wgpu::Buffer {
        &self.flags
    }

    /// The detect pass's flags of every vertex, in mesh order (`FLAG_*` in `src/detect/mod.rs`).
    pub fn read_flags(&self) -> Result<Vec<u32>, Error> {
        self.read_per_vertex(&self.flags)
    }

    /// Uploads a pose and runs its passes ([`GpuEngine::encode_pose`]), waiting for the GPU: the
    /// CLI's and the tests' way; an app records [`GpuEngine::encode_pose`] into its own frame.
    pub fn pose(&self, posed: &[PosedCurve]) -> Result<(), Error> {
        self.ctx.checked("posing", || {
            let mut encoder = self
                .ctx
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("axdeform.pose") });
            self.encode_pose(&mut encoder, posed)?;
            self.ctx.queue.submit([encoder.finish()]);
            self.ctx.wait()
        })
    }

    /// Starts reading the posed positions back without waiting: records a copy into a staging
    /// buffer, submits it, and asks for the mapping. Poll the returned [`PendingRead`] (it polls
    /// the device without blocking) once a frame; it yields the positions, in mesh order, when the
    /// GPU has got there.
    pub fn read_positions_async(&self) -> PendingRead<[f32; 3]> {
        self.read_async(&self.positions)
    }

    /// [`GpuEngine::read_positions_async`] for the detect flags.
    pub fn read_flags_async(&self) -> PendingRead<u32> {
        self.read_async(&self.flags)
    }

    fn read_async<T: bytemuck::Pod>(&self, buffer: &wgpu::Buffer) -> PendingRead<T> {
        let size = ((self.vertex_count * size_of::<T>()) as u64).max(4);
        let staging = self.ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("axdeform.readback_async"),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut encoder = self.ctx.device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(buffer, 0, &staging, 0, size);
        self.ctx.queue.submit([encoder.finish()]);
        let state = std::sync::Arc::new(std::sync::Mutex::new(None));
        let done = state.clone();
        staging.map_async(wgpu::MapMode::Read, .., move |r| {
            *done.lock().expect("read-back state") = Some(r);
        });
        PendingRead { ctx: self.ctx.clone(), staging, count: self.vertex_count, state, _t: std::marker::PhantomData }
    }

    /// Records with `f`, submits, and waits.
    pub fn run(&self, f: impl FnOnce(&mut wgpu::CommandEncoder)) -> Result<(), Error> {
        let mut encoder =
            self.ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("axdeform") });
        f(&mut encoder);
        self.ctx.queue.submit([encoder.finish()]);
        self.ctx.wait()
    }

    fn read_buffer(&self, buffer: &wgpu::Buffer, size: u64) -> Result<Vec<u8>, Error> {
        self.ctx.checked("reading back", || {
            let staging = self.ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("axdeform.readback"),
                size,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            self.run(|e| e.copy_buffer_to_buffer(buffer, 0, &staging, 0, size))?;
            let (tx, rx) = std::sync::mpsc::channel();
            staging.map_async(wgpu::MapMode::Read, .., move |r| {
                let _ = tx.send(r);
            });
            self.ctx.wait()?;
            rx.recv()
                .map_err(|_| Error::Gpu("readback never completed".into()))?
                .map_err(|e| Error::Gpu(format!("mapping the readback buffer: {e}")))?;
            let bytes = staging.get_mapped_range(..).map_err(|e| Error::Gpu(format!("mapping: {e}")))?.to_vec();
            staging.unmap();
            Ok(bytes)
        })
    }

    /// The deformed positions of every vertex, in mesh order.
    pub fn read_positions(&self) -> Result<Vec<[f32; 3]>, Error> {
        self.read_per_vertex(&self.positions)
    }

    /// The posed tables' spans, `samples_per_curve` per curve (the last of each unused).
    pub fn read_spans(&self) -> Result<Vec<GpuSpan>, Error> {
        let bytes =
            self.read_buffer(&self.spans, (self.curve_count * self.samples_per_curve * size_of::<GpuSpan>()) as u64)?;
        Ok(bytemuck::pod_collect_to_vec(&bytes))
    }

    /// The posed LCF tables, `samples_per_curve` samples per curve.
    pub fn read_samples(&self) -> Result<Vec<GpuSample>, Error> {
        let bytes = self
            .read_buffer(&self.samples, (self.curve_count * self.samples_per_curve * size_of::<GpuSample>()) as u64)?;
        Ok(bytemuck::pod_collect_to_vec(&bytes))
    }

    /// Per-curve arc length and RMF closing angle.
    pub fn read_states(&self) -> Result<Vec<GpuCurveState>, Error> {
        let bytes = self.read_buffer(&self.states, (self.curve_count * size_of::<GpuCurveState>()) as u64)?;
        Ok(bytemuck::pod_collect_to_vec(&bytes))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bindings on curve `curve` at t, K = 5 samples (spans a quarter of t long).
    fn at(curve: u32, t: f32) -> GpuBinding {
        GpuBinding { curve, t, u: 0.0, v: 0.0, w: 0.0, weight: 1.0 }
    }

    #[test]
    fn stragglers_are_the_vertices_outside_their_quads_first_span() {
        let k = 5;
        // 512 vertices: up to 8 stragglers take the one-span build.
        let mut b = vec![at(0, 0.1); 512];
        assert_eq!(quad_stragglers(&b, k), Some(vec![]));
        // Same span, other s: no straggler; the next span, or another curve: stragglers.
        b[1] = at(0, 0.2);
        b[6] = at(0, 0.3);
        b[3] = at(1, 0.1);
        assert_eq!(quad_stragglers(&b, k), Some(vec![3, 6]));
        // A quad's first vertex sets its span, whatever the others share.
        b[4] = at(0, 0.9);
        assert_eq!(quad_stragglers(&b, k), Some(vec![3, 5, 6, 7]));
        // The last, partial quad counts too.
        b.extend([at(0, 0.1), at(0, 0.6)]);
        assert_eq!(quad_stragglers(&b, k), Some(vec![3, 5, 6, 7, 513]));
    }

    #[test]
    fn more_than_one_straggler_in_64_takes_the_span_sharing_build() {
        let k = 5;
        let mut b = vec![at(0, 0.1); 256];
        for q in 0..4 {
            b[4 * q + 1] = at(0, 0.6);
        }
        assert_eq!(quad_stragglers(&b, k).map(|s| s.len()), Some(4), "4 in 256: one in 64");
        b[4 * 60 + 2] = at(0, 0.6);
        assert_eq!(quad_stragglers(&b, k), None, "5 in 256");
    }
}
