//! [`GpuEngine`]: buffers resident across frames. Binding is uploaded once per rest state; a new
//! pose costs one small upload (control points, knots, headers, keys: bytes per curve, none per
//! vertex; the listed pass's vertex list only when the keys' t change) and five dispatches —
//! frames, frames scan, spans, deform (four vertices an invocation), listed deform over the
//! vertices of intervals that hold a key and of quads that straddle spans — then an optional
//! readback.
//!
//! The engine's parts: `layout` (which records a vertex reads), `upload` (what the CPU writes per
//! pose and once), `passes` (what is recorded into an encoder), `readback` (blocking and
//! asynchronous reads). Its output buffers — positions, normals, flags — hold the whole mesh in
//! order whatever the chunking ([`GpuEngine::positions`]).
//!
//! Meshes larger than the adapter's storage-binding limit (lavapipe: 128 MiB, 5.5 M vertices at
//! 24 bytes each) are split into chunks with their own buffers and bind groups; each chunk is
//! dispatched in two dimensions past 65,535 workgroups.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{OnceLock, RwLock, RwLockReadGuard, RwLockWriteGuard};

use glam::DVec3;

use super::context::GpuContext;
use super::pipelines::{DeformBuild, Part, Stage};
use super::types::*;
use crate::bind::Binding;
use crate::detect::broad::BroadPhase;
use crate::detect::sections::{KNOTS, Sections};
use crate::error::Error;
use crate::frames::FrameMethod;
use crate::pose::hierarchy::PosedCurve;
use crate::rig::Rig;

mod detect;
mod layout;
mod passes;
mod readback;
mod upload;

pub use detect::{ArrivedDetection, PendingDetection};
use layout::{SpanIndex, compact_specials, keyed_spans, quad_stragglers};
pub use layout::{vertex_fans, vertex_rings};

/// Key records a curve may upload: its own twist and scale keys, the two correction sets of
/// handles with reaches, and the key measure's records (`crate::frames::local`; the pose
/// refuses more, `crate::pose::local::MAX_RECORDS`).
pub(super) const KEY_SLOTS: usize = 4 * MAX_KEYS + crate::pose::local::MAX_RECORDS;
pub use readback::PendingRead;
use upload::NormalsPass;

/// Workgroup size of every stage (`src/constants.rs`, shared with the WGSL).
pub const WG_SIZE: u32 = crate::constants::WG_SIZE;
/// `flags_mode` of the deform pass (`FLAGS_*` in `wgsl/deform.wgsl`; `tests/gpu_layout.rs`
/// checks every constant the WGSL shares with Rust).
pub const FLAGS_NONE: u32 = crate::constants::FLAGS_NONE;
/// The deform pass writes the fold bit.
pub const FLAGS_FOLD: u32 = crate::constants::FLAGS_FOLD;
/// The deform pass clears the flags.
pub const FLAGS_CLEAR: u32 = crate::constants::FLAGS_CLEAR;
/// Vertices per invocation of the deform pass and its memory floor (`wgsl/shared/quads.wgsl`).
const QUAD: usize = 4;

/// Curves per workgroup of the frames scan (`SCAN_WG` in `wgsl/frames_scan.wgsl`: its spline
/// solve keeps a row of workgroup memory per curve).
pub const SCAN_WG: u32 = crate::constants::SCAN_WG;
/// The frames stage's dispatches, in order ([`GpuEngine::encode_frames_passes`]): per sample
/// (`wgsl/frames.wgsl`), the serial scan per curve (`frames_scan.wgsl`), θ and scale per sample
/// (its `main_theta`), the spans per interval (`frames_spans.wgsl`).
pub const FRAMES_PASSES: [&str; 4] = ["frames", "frames_scan", "frames_theta", "frames_spans"];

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
    /// The chunk's vertices by the span they read, so a pose whose keys move lists the vertices
    /// of the keyed spans without walking the chunk.
    by_span: SpanIndex,
    rest: wgpu::Buffer,
    /// Where the chunk's quads each lie in one span but for these vertices (chunk indices,
    /// ascending), the one-span build of the deform pass runs over it (None: the span-sharing
    /// build; [`quad_stragglers`]).
    stragglers: Option<Vec<u32>>,
    /// Which build of the deform pass the chunk runs.
    build: DeformBuild,
    /// With compact bindings: the vertices the compact pass cannot place (past an end of the
    /// curve, or in an influence zone), chunk indices ascending, for the listed pass.
    specials: Vec<u32>,
    /// With compact bindings: t, u, v of every vertex (12 bytes a vertex), what the deform pass
    /// reads instead of `bindings`.
    _compact: Option<wgpu::Buffer>,
    /// The listed deform pass over this chunk's vertices in intervals holding a key, and its
    /// stragglers (None: none).
    listed: Slot<Option<ListedPass>>,
    /// The chunk's blended vertices, by index (always listed).
    blends: Vec<ChunkBlend>,
}

/// What the listed pass's vertex lists were built for: the spans holding a key, and which
/// curves moved their vertices along (slide, keep length); a pose that changes either rebuilds
/// them.
type ListedKey = (Vec<u32>, Vec<bool>);

/// A blended vertex of a chunk (`bind.blend`): its index in the chunk and its parts as the
/// listed pass takes them (binding, weight, rest arc length).
struct ChunkBlend {
    index: u32,
    parts: Vec<(GpuBinding, f32, f32)>,
}

/// One chunk's listed deform pass (`wgsl/deform_listed.wgsl`): its vertex list and parameters.
struct ListedPass {
    count: u32,
    params: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    _vertices: wgpu::Buffer,
}

/// Where the parts of the detect pass's data buffer start (u32 index), and its capacity.
#[derive(Clone, Copy, Debug)]
struct DetectLayout {
    /// Before `radii`: the chunks' segment CSRs ([`GpuEngine::prepare_detection`]).
    radii: usize,
    caps: usize,
    spheres: usize,
    offsets: usize,
    candidates: usize,
    capacity: usize,
}

impl DetectLayout {
    /// The parts after a prefix of `prefix` u32 (the segment CSRs), with room for ~8 candidates
    /// and one busy entry a segment (grown by `upload_detection` when a pose needs more).
    fn new(prefix: usize, curve_count: usize, k: usize) -> Self {
        let segments = curve_count * (k - 1);
        let caps = prefix + curve_count * k * KNOTS;
        let spheres = caps + 2 * curve_count;
        let offsets = spheres + 4 * segments;
        let candidates = offsets + segments + 1;
        Self { radii: prefix, caps, spheres, offsets, candidates, capacity: candidates + 9 * segments }
    }
}

/// The resident GPU state of one bound scene.
pub struct GpuEngine {
    /// A clone of the context the engine was built on (a shared handle, not a borrow).
    ctx: GpuContext,
    curve_count: usize,
    samples_per_curve: usize,
    vertex_count: usize,
    headers: wgpu::Buffer,
    /// The pose's curves as Taylor coefficients per knot span, and its knots: grown when a pose
    /// has more than the last.
    taylor: Slot<wgpu::Buffer>,
    knots: Slot<wgpu::Buffer>,
    samples: wgpu::Buffer,
    /// One `GpuSpan` per sample (the last of each curve unused): what the deform pass reads.
    spans: wgpu::Buffer,
    keys: wgpu::Buffer,
    states: wgpu::Buffer,
    /// The frames pass's bind group (rebuilt when a pose outgrows `taylor` or `knots`).
    frames_bg: Slot<wgpu::BindGroup>,
    frames_params: wgpu::Buffer,
    scan_bg: wgpu::BindGroup,
    theta_bg: wgpu::BindGroup,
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
    keyed_spans: Slot<Option<ListedKey>>,
    /// The rest tables (the rest arc length a curve that keeps its length holds).
    rest_tables: Vec<crate::frames::FrameTable>,
    /// Whether a curve of the pose last uploaded carries its frames (Frenet,
    /// rotation-minimizing): picks the deform build.
    carried: Flag,
    /// The memory-floor pass and its bind group per chunk, built on first use (benchmarks).
    floor: OnceLock<(Stage, Vec<wgpu::BindGroup>)>,
    /// Whether the overlap pass runs (the rig's global test, either criterion).
    overlap_enabled: bool,
    /// Detection's region and face passes, once prepared ([`GpuEngine::prepare_detection`]).
    face_pass: Option<detect::FacePass>,
    /// Whether the chunks' segment CSRs are uploaded (the overlap pass can run).
    segments_ready: bool,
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

/// What a pose upload replaces behind `&self` (buffers that grow, the frames bind group, the
/// listed passes): a lock, so that the engine is `Send + Sync` and lives in an app's shared
/// state (an ECS resource) as it is. One pose at a time is uploaded; the lock is never
/// contended in the engine's own use.
#[derive(Debug)]
pub(super) struct Slot<T>(RwLock<T>);

impl<T> Slot<T> {
    pub(super) fn new(value: T) -> Self {
        Self(RwLock::new(value))
    }

    /// Reads the value (a poisoned lock, left by a panic elsewhere, still holds a whole value).
    pub(super) fn borrow(&self) -> RwLockReadGuard<'_, T> {
        self.0.read().unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    pub(super) fn borrow_mut(&self) -> RwLockWriteGuard<'_, T> {
        self.0.write().unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

/// A flag a pose upload sets behind `&self`.
#[derive(Debug)]
pub(super) struct Flag(AtomicBool);

impl Flag {
    fn new(value: bool) -> Self {
        Self(AtomicBool::new(value))
    }

    pub(super) fn get(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }

    pub(super) fn set(&self, value: bool) {
        self.0.store(value, Ordering::Relaxed);
    }
}

impl GpuEngine {
    /// Uploads a bound scene: its bindings (the blended vertices' parts too) and rest
    /// positions, sized for its rig.
    pub fn new(ctx: &GpuContext, scene: &crate::scene::BoundScene) -> Result<Self, Error> {
        Self::build(
            ctx,
            &scene.rig,
            &scene.bindings,
            &scene.blends,
            &scene.rest_positions,
            max_chunk_vertices(&ctx.limits),
        )
    }

    /// [`GpuEngine::new`] from a scene's parts: a rig (checked, [`Rig::validate`]), bindings made
    /// for it, and the rest positions (one a vertex; they may be left out, `&[]`, when no binding
    /// has an influence weight below 1, since only those read them).
    pub fn from_parts(ctx: &GpuContext, rig: &Rig, bindings: &[Binding], rest: &[DVec3]) -> Result<Self, Error> {
        Self::with_chunk_limit(ctx, rig, bindings, rest, max_chunk_vertices(&ctx.limits))
    }

    /// As [`GpuEngine::from_parts`], with chunks of at most `max_chunk` vertices (what the
    /// adapter's storage-binding limit sets otherwise; tests choose small chunks).
    pub fn with_chunk_limit(
        ctx: &GpuContext,
        rig: &Rig,
        bindings: &[Binding],
        rest: &[DVec3],
        max_chunk: usize,
    ) -> Result<Self, Error> {
        Self::build(ctx, rig, bindings, &[], rest, max_chunk)
    }

    /// [`GpuEngine::with_chunk_limit`] of a scene's parts with its blended vertices.
    pub fn with_blends(ctx: &GpuContext, scene: &crate::scene::BoundScene, max_chunk: usize) -> Result<Self, Error> {
        Self::build(ctx, &scene.rig, &scene.bindings, &scene.blends, &scene.rest_positions, max_chunk)
    }

    fn build(
        ctx: &GpuContext,
        rig: &Rig,
        bindings: &[Binding],
        blends: &[crate::bind::Blend],
        rest: &[DVec3],
        max_chunk: usize,
    ) -> Result<Self, Error> {
        if bindings.len() > u32::MAX as usize {
            return Err(Error::Unsupported {
                place: "GpuEngine::new".into(),
                message: format!("{} vertices exceed the u32 index range", bindings.len()),
            });
        }
        rig.validate()?;
        let mismatch = |message: String| Error::Invalid { place: "GpuEngine::new".into(), message };
        // Rest positions are read only where an influence weight blends towards them.
        let blended_part_zoned = blends.iter().any(|b| b.each().any(|(p, _)| p.weight < 1.0));
        if rest.len() < bindings.len() && (blended_part_zoned || bindings.iter().any(|b| b.weight < 1.0)) {
            return Err(mismatch(format!(
                "{} rest positions for {} bindings (influence zones blend towards the rest: one a vertex)",
                rest.len(),
                bindings.len()
            )));
        }
        if let Some(b) = blends.iter().find(|b| b.vertex as usize >= bindings.len()) {
            return Err(mismatch(format!("a blend names vertex {} of {} bindings", b.vertex, bindings.len())));
        }
        if let Some(b) = bindings
            .iter()
            .chain(blends.iter().flat_map(|b| b.each().map(|p| p.0)))
            .find(|b| b.curve as usize >= rig.curves.len())
        {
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
        ctx.check_limits()?;
        ctx.checked("uploading the scene", || {
            let p = ctx.pipelines();
            let carried = rig.curves.iter().any(|c| c.frames.method != FrameMethod::NormalProjection);
            let curve_count = rig.curves.len();
            let k = rig.samples_per_curve;
            let n_taylor: usize =
                rig.curves.iter().map(|c| c.rest.taylor_coefficients().len() * (c.rest.degree() + 1)).sum();
            let n_knots: usize = rig.curves.iter().map(|c| c.rest.knots().len()).sum();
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
            let taylor = zeroed(ctx, "axdeform.taylor", (n_taylor * 16) as u64);
            let knots = zeroed(ctx, "axdeform.knots", (n_knots * 4) as u64);
            let samples = zeroed(ctx, "axdeform.samples", (curve_count * k * size_of::<GpuSample>()) as u64);
            let keys = zeroed(ctx, "axdeform.keys", (curve_count * KEY_SLOTS * size_of::<GpuKey>()) as u64);
            let states = zeroed(ctx, "axdeform.states", (curve_count * size_of::<GpuCurveState>()) as u64);
            let frames_bg = p.frames.bind(&ctx.device, &[&frames_params, &headers, &taylor, &knots, &samples]);
            let scan_bg = p.frames_scan.bind(&ctx.device, &[&frames_params, &headers, &samples, &keys, &states]);
            let theta_bg = p.frames_theta.bind(&ctx.device, &[&frames_params, &headers, &samples, &keys, &states]);
            let spans = zeroed(ctx, "axdeform.spans", (curve_count * k * size_of::<GpuSpan>()) as u64);
            let spans_bg = p.frames_spans.bind(&ctx.device, &[&frames_params, &headers, &samples, &spans]);
            // Detect data: radii, caps, offsets, then room for ~64 candidates a segment (grown
            // by `upload_detection` when a pose needs more).
            let layout = DetectLayout::new(0, curve_count, k);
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
            // The rest tables: the rest arc lengths that curves keeping their length hold.
            let rest_tables = crate::pose::hierarchy::rest_tables(rig);
            let mut chunks = Vec::new();
            let mut start = 0;
            while start < bindings.len() {
                let len = max_chunk.min(bindings.len() - start);
                let part = &bindings[start..start + len];
                let gpu: Vec<GpuBinding> =
                    part.iter().map(|b| GpuBinding::new(b, rig.curves[b.curve as usize].rest.closed())).collect();
                let deform_values = GpuDeformParams {
                    vertex_count: len as u32,
                    flags_mode: FLAGS_NONE,
                    criterion: rig.detect.local_criterion.gpu_id(),
                    samples_per_curve: k as u32,
                    curve: gpu.first().map_or(0, |b| b.curve),
                    _pad0: 0,
                    _pad1: 0,
                    _pad2: 0,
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
                // The chunk's blended vertices, their parts as the listed pass reads them.
                let chunk_blends: Vec<ChunkBlend> = blends
                    .iter()
                    .filter(|b| (start..start + len).contains(&(b.vertex as usize)))
                    .map(|b| ChunkBlend {
                        index: b.vertex - start as u32,
                        parts: b
                            .each()
                            .map(|(p, w)| {
                                let curve = &rest_tables[p.curve as usize];
                                (GpuBinding::new(p, curve.closed), w as f32, curve.arc_length_at(p.t) as f32)
                            })
                            .collect(),
                    })
                    .collect();
                let zoned_part = chunk_blends.iter().any(|b| b.parts.iter().any(|p| p.0.weight < 1.0));
                // Rest positions are read only where an influence weight is below 1.
                let rest_buf = if zoned_part || part.iter().any(|b| b.weight < 1.0) {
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
                let (build, specials) = match (&stragglers, compact_specials(&gpu)) {
                    (Some(_), Some(specials)) => (DeformBuild::Compact, specials),
                    (Some(_), None) => (DeformBuild::OneSpan, Vec::new()),
                    (None, _) => (DeformBuild::SharedSpans, Vec::new()),
                };
                let compact = (build == DeformBuild::Compact).then(|| {
                    let mut tuv: Vec<f32> = gpu.iter().flat_map(|b| [b.t, b.u, b.v]).collect();
                    tuv.resize(3 * padded, 0.0);
                    storage(ctx, "axdeform.bindings_compact", bytemuck::cast_slice(&tuv), wgpu::BufferUsages::empty())
                });
                let deform_reads = compact.as_ref().unwrap_or(&bind_buf);
                let bind_groups = [false, true].map(|carried| {
                    p.deform(carried, build).bind_parts(
                        &ctx.device,
                        &[
                            Part::Whole(&params),
                            Part::Whole(&headers),
                            Part::Whole(&spans),
                            Part::Whole(deform_reads),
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
                    global_enabled: u32::from(detect.global),
                    segments_per_curve: (k - 1) as u32,
                    caps_offset: layout.caps as u32,
                    spheres_offset: layout.spheres as u32,
                    offsets_offset: layout.offsets as u32,
                    candidates_offset: layout.candidates as u32,
                    work_offset: 0,
                    work_count: 0,
                    global_criterion: detect.global_criterion.gpu_id(),
                    segment_offsets: 0,
                    segment_vertices: 0,
                    radii_offset: 0,
                    near: 0.0,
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
                    by_span: SpanIndex::new(&gpu, k as u32, curve_count),
                    gpu_bindings: gpu,
                    rest: rest_buf,
                    stragglers,
                    build,
                    specials,
                    _compact: compact,
                    listed: Slot::new(None),
                    blends: chunk_blends,
                });
                start += len;
            }
            Ok(Self {
                ctx: ctx.clone(),
                curve_count,
                samples_per_curve: k,
                vertex_count: bindings.len(),
                headers,
                taylor: Slot::new(taylor),
                knots: Slot::new(knots),
                samples,
                spans,
                keys,
                states,
                frames_bg: Slot::new(frames_bg),
                frames_params,
                scan_bg,
                theta_bg,
                spans_bg,
                chunks,
                positions,
                flags,
                normals: None,
                detect_data,
                detect_layout: layout,
                keyed_spans: Slot::new(None),
                rest_tables,
                carried: Flag::new(carried),
                floor: OnceLock::new(),
                overlap_enabled: rig.detect.global,
                face_pass: None,
                segments_ready: false,
            })
        })
    }

    /// Number of vertex chunks.
    #[must_use]
    pub fn chunk_count(&self) -> usize {
        self.chunks.len()
    }

    /// The posed normals: vertex i's unit normal at bytes 12·i as three f32, mesh order (the
    /// positions' layout and usage; zero where no face around the vertex has area). None before
    /// [`GpuEngine::set_faces`].
    #[must_use]
    pub fn normals(&self) -> Option<&wgpu::Buffer> {
        self.normals.as_ref().map(|n| &n.normals)
    }

    /// The pose's region, written by [`GpuEngine::encode_detect`] once detection is prepared:
    /// vertex i's u32 at bytes 4·i, `REGION_*` bits of `src/constants.rs` — bit 0 fold, bit 1
    /// flagged (what `Detection::flagged` lists: the overlaps the pose makes grown by one face
    /// ring, the vertices of crossing faces, and on closed meshes the ring around them that lies
    /// inside), bit 2 near a seed (the candidates' first ring), bit 3 a vertex of a crossing face.
    /// Layout and usage as [`GpuEngine::flags`]; `None` before [`GpuEngine::set_faces`].
    #[must_use]
    pub fn region(&self) -> Option<&wgpu::Buffer> {
        self.normals.as_ref().map(|n| &n.region)
    }

    /// Bytes a vertex moves in the deform pass with detection on, averaged over the chunks: its
    /// binding read (12 compact, 24 full), its position written (12) and its flags (4).
    #[must_use]
    pub fn deform_bytes_per_vertex(&self) -> f64 {
        let n = self.vertex_count.max(1) as f64;
        let binding: f64 =
            self.chunks.iter().map(|c| c.len as f64 * if c.build == DeformBuild::Compact { 12.0 } else { 24.0 }).sum();
        binding / n + 12.0 + 4.0
    }

    /// For each chunk, whether its bindings are compact (t, u, v only) and how many of its
    /// vertices the listed pass places because the compact pass cannot (past an end, or in an
    /// influence zone).
    #[must_use]
    pub fn compact_layout(&self) -> Vec<(bool, usize)> {
        self.chunks.iter().map(|c| (c.build == DeformBuild::Compact, c.specials.len())).collect()
    }

    /// For each chunk, whether it uses the one-span build of the deform pass, and its
    /// stragglers (the vertices the listed pass places instead). Not part of the API: a probe
    /// for the crate's tests.
    #[doc(hidden)]
    #[must_use]
    pub fn quad_layout(&self) -> Vec<(bool, usize)> {
        self.chunks.iter().map(|c| (c.stragglers.is_some(), c.stragglers.as_ref().map_or(0, Vec::len))).collect()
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
}
