//! Plain mirrors of the WGSL structs in `wgsl/shared/types.wgsl` (kept in sync with it; the test
//! `gpu_layouts_match_wgsl` compares sizes and member offsets through naga). No glam types inside:
//! conversion happens at one boundary, [`CurveUpload::new`] and [`GpuBinding::new`].

use bytemuck::{Pod, Zeroable};

use crate::bind::Binding;
use crate::frames::{Interpolation, Keys};
use crate::pose::hierarchy::PosedCurve;

/// Mirrors `Curve`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuCurve {
    /// B-spline degree p.
    pub degree: u32,
    /// Control points of the posed spline (a closed curve's repeated ones included); its knot
    /// spans in the domain are `n_ctrl − degree`.
    pub n_ctrl: u32,
    /// First Taylor coefficient in the shared coefficient array: `degree + 1` a knot span, span
    /// `degree + i` at `taylor_offset + i·(degree + 1)` ([`crate::curve::BSpline::taylor_coefficients`]).
    pub taylor_offset: u32,
    /// First knot in the shared knot array.
    pub knot_offset: u32,
    /// First LCF table sample in the samples buffer.
    pub sample_offset: u32,
    /// LCF table samples of this curve.
    pub sample_count: u32,
    /// Frame method (`METHOD_*`).
    pub method: u32,
    /// 1 on a closed curve.
    pub closed: u32,
    /// First twist key (radians) in the keys buffer.
    pub twist_offset: u32,
    /// Twist keys, handles' included.
    pub twist_count: u32,
    /// How twist keys blend (`INTERP_*`).
    pub twist_interp: u32,
    /// First scale key in the keys buffer.
    pub scale_offset: u32,
    /// Scale keys, handles' included.
    pub scale_count: u32,
    /// How scale keys blend (`INTERP_*`).
    pub scale_interp: u32,
    /// First record of the key measure μ where every handle has a reach (`crate::frames::local`).
    pub measure_offset: u32,
    /// Records of the key measure (two a piece; 0: keys blend over the posed arc length).
    pub measure_count: u32,
    /// Normal projection's up vector (xyz).
    pub up: [f32; 4],
    /// Normal projection's fallback where up runs along the tangent (xyz).
    pub fallback: [f32; 4],
    /// First twist-correction key (over μ) in the keys buffer.
    pub dtwist_offset: u32,
    /// Twist-correction keys.
    pub dtwist_count: u32,
    /// First scale-correction key (over μ) in the keys buffer.
    pub dscale_offset: u32,
    /// Scale-correction keys.
    pub dscale_count: u32,
    /// How twist corrections blend (`INTERP_*`).
    pub dtwist_interp: u32,
    /// How scale corrections blend (`INTERP_*`).
    pub dscale_interp: u32,
    /// 1: the closing angle is `local_closing`, not the scan's own.
    pub local: u32,
    /// The pre-handle curve's closing angle (radians), used where `local` is 1.
    pub local_closing: f32,
    /// Where its vertices take their frames (`ALONG_*` in `src/constants.rs`).
    pub along: u32,
    /// The slide: a fraction of the posed arc length.
    pub slide: f32,
    /// Padding to 16 bytes.
    pub _pad0: u32,
    /// Padding to 16 bytes.
    pub _pad1: u32,
}

/// Mirrors `Sample`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuSample {
    /// c(t_k).
    pub position: [f32; 3],
    /// Arc length from t = 0 to t_k.
    pub arc_length: f32,
    /// c′(t_k).
    pub d1: [f32; 3],
    /// κ(t_k).
    pub curvature: f32,
    /// lx before twist (the frames pass's start value, the scan's final one).
    pub frame_x: [f32; 3],
    /// Arc length of [t_k, t_k+1].
    pub segment: f32,
    /// lz, the unit tangent.
    pub frame_z: [f32; 3],
    /// Twist θ(t_k), radians.
    pub theta: f32,
    /// Principal normal N(t_k) (zero where undefined).
    pub normal: [f32; 3],
    /// Scale s(t_k).
    pub scale: f32,
    /// c(t_k+1) − c(t_k), integrated from c′ (zero on the last sample).
    pub chord: [f32; 3],
    /// dθ/dt at t_k.
    pub dtheta: f32,
    /// ds/dt at t_k.
    pub dscale: f32,
    /// 1 where the interval to the next sample holds a key (its vertices are placed exactly).
    pub exact: u32,
    /// cos θ(t_k).
    pub cos_theta: f32,
    /// sin θ(t_k).
    pub sin_theta: f32,
}

/// Mirrors `Span`: one sample interval as power-basis polynomials (`crate::frames::spans`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuSpan {
    /// xyz: c(s) = c0 + s(c1 + s(c2 + s·c3)) on s ∈ [0, 1]; w: θ(s) likewise.
    pub c0: [f32; 4],
    /// Linear coefficients of c(s) and θ(s).
    pub c1: [f32; 4],
    /// Quadratic coefficients of c(s) and θ(s).
    pub c2: [f32; 4],
    /// Cubic coefficients of c(s) and θ(s).
    pub c3: [f32; 4],
    /// xyz: dc/ds = c1 + s(d1 + s·d2); w: scale(s)'s constant term.
    pub d1: [f32; 4],
    /// xyz: see `d1`; w: scale(s)'s linear term.
    pub d2: [f32; 4],
    /// scale(s)'s quadratic and cubic terms, then cos θ and sin θ at t_k.
    pub more: [f32; 4],
    /// Normal projection: the up vector; carried frames: lx at t_k before twist.
    pub axis: [f32; 4],
    /// lz at t_k (the carried frames' start, the tangent where dc/ds vanishes).
    pub frame_z: [f32; 4],
    /// Principal normal (xyz) and curvature (w) at t_k, for the fold test.
    pub normal_a: [f32; 4],
    /// Principal normal (xyz) and curvature (w) at t_k+1.
    pub normal_b: [f32; 4],
    /// Frame method, the curve's index, two unused words.
    pub kind: [u32; 4],
}

/// Mirrors `Key`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuKey {
    /// Curve parameter of the key (μ for corrections and measure records).
    pub t: f32,
    /// Twist (radians) or scale at the key.
    pub value: f32,
    /// Arc length at t (written by the scan pass).
    pub s: f32,
    /// The cubic spline's second derivative at the key (written by the scan pass).
    pub m: f32,
}

/// Mirrors `CurveState`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuCurveState {
    /// Posed arc length of the curve.
    pub length: f32,
    /// Closing angle of carried frames on a closed curve (radians).
    pub closing: f32,
    /// Padding to 16 bytes.
    pub _pad0: f32,
    /// Padding to 16 bytes.
    pub _pad1: f32,
}

/// Mirrors `Binding`: 24 bytes per vertex.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuBinding {
    /// Index of the curve the vertex is bound to.
    pub curve: u32,
    /// Parameter of its closest point (wrapped into [0, 1) on a closed curve).
    pub t: f32,
    /// Offset along the rest lx.
    pub u: f32,
    /// Offset along the rest ly.
    pub v: f32,
    /// Offset along the rest lz (non-zero past an open end).
    pub w: f32,
    /// Influence weight in [0, 1].
    pub weight: f32,
}

/// Mirrors `ListedVertex`: one part of a vertex the quad deform pass cannot place (in an
/// interval holding a key, in a quad whose vertices lie in more than one span, on a curve that
/// slides or keeps its length, or bound to several curves), for the listed deform pass.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuListedVertex {
    /// Index in its chunk.
    pub index: u32,
    /// The part's binding.
    pub binding: GpuBinding,
    /// The part's weight in the vertex's place (1 unless the vertex blends several curves).
    pub blend: f32,
    /// The binding's rest arc length (where `ALONG_KEEP` puts the vertex).
    pub rest_arc: f32,
    /// On a vertex's first part, its parts (this one and those after it); 0 on the others.
    pub parts: u32,
}

/// Mirrors `FramesParams`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuFramesParams {
    /// Posed curves.
    pub curve_count: u32,
    /// LCF table samples per curve (K).
    pub samples_per_curve: u32,
    /// Padding to 16 bytes.
    pub _pad0: u32,
    /// Padding to 16 bytes.
    pub _pad1: u32,
}

/// Mirrors `DeformParams`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuDeformParams {
    /// Vertices of the chunk.
    pub vertex_count: u32,
    /// What deform writes to the detect flags: `FLAGS_*` in `wgsl/deform.wgsl`.
    pub flags_mode: u32,
    /// 0 principal normal, 1 conservative (`CRITERION_*` in the WGSL).
    pub criterion: u32,
    /// K: a vertex's span is curve·K + k.
    pub samples_per_curve: u32,
    /// The one curve of a chunk whose bindings are compact (the deform pass's
    /// `COMPACT_BINDINGS` build).
    pub curve: u32,
    /// Padding to 32 bytes.
    pub _pad0: u32,
    /// Padding to 32 bytes.
    pub _pad1: u32,
    /// Padding to 32 bytes.
    pub _pad2: u32,
}

/// Mirrors `DetectParams`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuDetectParams {
    /// Vertices of the chunk.
    pub vertex_count: u32,
    /// 0 principal normal, 1 conservative (`CRITERION_*` in the WGSL).
    pub criterion: u32,
    /// 1 where the fold test runs.
    pub local_enabled: u32,
    /// 1 where the overlap test runs.
    pub global_enabled: u32,
    /// Segments per curve (K − 1): segment g = curve·(K − 1) + k.
    pub segments_per_curve: u32,
    /// Where the end caps start in `detect_data` (two f32 a curve).
    pub caps_offset: u32,
    /// Where the broad phase's segment spheres start (centre and radius, four f32 a segment).
    pub spheres_offset: u32,
    /// Where the broad phase's CSR offsets start (one a segment, plus one).
    pub offsets_offset: u32,
    /// Where the broad phase's candidate segments start.
    pub candidates_offset: u32,
    /// Where the list of segments the overlap pass visits starts.
    pub work_offset: u32,
    /// Segments the overlap pass visits (one workgroup each).
    pub work_count: u32,
    /// `GLOBAL_*` (winding count or the thesis's test).
    pub global_criterion: u32,
    /// The chunk's vertices by segment (CSR in `detect_data`): offsets, then vertices.
    pub segment_offsets: u32,
    /// Where the chunk's vertices by segment start (the CSR's values).
    pub segment_vertices: u32,
    /// Where the sections' radii start in `detect_data`.
    pub radii_offset: u32,
    /// The near band past the sections (`Sections::near`, rest units).
    pub near: f32,
}

/// Mirrors `FaceParams` (the region and face passes of detection).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuFaceParams {
    /// Vertices of the mesh.
    pub vertex_count: u32,
    /// Faces of the mesh.
    pub face_count: u32,
    /// Hash table size − 1 (a power of two).
    pub heads_mask: u32,
    /// `EXACT_*`.
    pub exact_mode: u32,
    /// 1: the winding criterion (overlaps seed the exact passes, which flag); 0: the flagged set
    /// is the overlaps themselves (thesis criterion).
    pub winding: u32,
    /// 1 on a closed mesh: the pose's overlaps and the ring around crossing faces get the
    /// inside test.
    pub closed: u32,
    /// Crossing pairs the pairs buffer holds (the count goes on past it).
    pub pairs_capacity: u32,
    /// Workgroups per dimension of a dispatch.
    pub max_groups: u32,
    /// Side of a level-0 grid cell.
    pub cell: f32,
    /// Where the rest's contact zone's face bits start in the mesh buffer (u32 index).
    pub face_zone: u32,
    /// Where its vertex bits start.
    pub vertex_zone: u32,
    /// Where the bits of the vertices near a contact at rest start in the mesh buffer.
    pub near_zone: u32,
    /// A box holding every posed vertex (written per pose): the inside test's rays end at its
    /// sides. Low corner, x.
    pub reach_lo_x: f32,
    /// Low corner, y.
    pub reach_lo_y: f32,
    /// Low corner, z.
    pub reach_lo_z: f32,
    /// High corner, x.
    pub reach_hi_x: f32,
    /// High corner, y.
    pub reach_hi_y: f32,
    /// High corner, z.
    pub reach_hi_z: f32,
    /// 1: only whether the pose is clean is asked (prevention's step): the passes stop at the
    /// first new crossing pair or inside vertex, so the counters are lower bounds and the
    /// flagged set partial, but their being zero is exact. 0: the whole detection.
    pub verdict_only: u32,
    /// Padding to 16-byte multiples.
    pub _pad0: u32,
}

impl GpuFaceParams {
    /// Sets the rays' reach to the box (lo, hi).
    pub fn set_reach(&mut self, lo: glam::DVec3, hi: glam::DVec3) {
        (self.reach_lo_x, self.reach_lo_y, self.reach_lo_z) = (lo.x as f32, lo.y as f32, lo.z as f32);
        (self.reach_hi_x, self.reach_hi_y, self.reach_hi_z) = (hi.x as f32, hi.y as f32, hi.z as f32);
    }
}

const _: () = assert!(size_of::<GpuDetectParams>() == 64);
const _: () = assert!(size_of::<GpuFaceParams>() == 80);
const _: () = assert!(size_of::<GpuCurve>() == 144);
const _: () = assert!(size_of::<GpuSample>() == 112);
const _: () = assert!(size_of::<GpuSpan>() == 192);
const _: () = assert!(size_of::<GpuListedVertex>() == 40);
const _: () = assert!(size_of::<GpuKey>() == 16);
const _: () = assert!(size_of::<GpuCurveState>() == 16);
const _: () = assert!(size_of::<GpuBinding>() == 24);
const _: () = assert!(size_of::<GpuFramesParams>() == 16);
const _: () = assert!(size_of::<GpuDeformParams>() == 32);

/// Mirrors `NormalsParams`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuNormalsParams {
    /// Vertices of the mesh.
    pub vertex_count: u32,
    /// Padding to 16 bytes.
    pub _pad0: u32,
    /// Padding to 16 bytes.
    pub _pad1: u32,
    /// Padding to 16 bytes.
    pub _pad2: u32,
}

impl GpuBinding {
    /// The binding as the GPU reads it, t wrapped into [0, 1) on a closed curve (the deform pass
    /// finds the vertex's span from t by clamping).
    #[must_use]
    pub fn new(b: &Binding, closed: bool) -> Self {
        let t = if closed { b.t - b.t.floor() } else { b.t };
        Self { curve: b.curve, t: t as f32, u: b.u as f32, v: b.v as f32, w: b.w as f32, weight: b.weight as f32 }
    }
}

fn v4(v: glam::DVec3) -> [f32; 4] {
    [v.x as f32, v.y as f32, v.z as f32, 0.0]
}

/// Everything the frames passes need about the posed curves, flattened into GPU arrays.
#[derive(Clone, Debug, Default)]
pub struct CurveUpload {
    /// One header a curve.
    pub headers: Vec<GpuCurve>,
    /// Every curve's Taylor coefficients per knot span (xyz, w unused), one curve after the
    /// other ([`GpuCurve::taylor_offset`]).
    pub taylor: Vec<[f32; 4]>,
    /// Every curve's knots.
    pub knots: Vec<f32>,
    /// Every curve's twist, scale and correction keys and measure records.
    pub keys: Vec<GpuKey>,
}

impl CurveUpload {
    /// Flattens posed curves with their twist (radians) and scale keys (handles' keys included).
    #[must_use]
    pub fn new(posed: &[PosedCurve], samples_per_curve: usize) -> Self {
        let mut up = Self::default();
        for (i, pc) in posed.iter().enumerate() {
            let s = &pc.spline;
            let push_keys = |keys: &mut Vec<GpuKey>, k: &Keys| -> (u32, u32, u32) {
                let off = keys.len() as u32;
                keys.extend(k.keys.iter().map(|&(t, v)| GpuKey { t: t as f32, value: v as f32, s: 0.0, m: 0.0 }));
                (off, k.keys.len() as u32, interp_id(k.interpolation))
            };
            let (twist_offset, twist_count, twist_interp) = push_keys(&mut up.keys, &pc.twist);
            let (scale_offset, scale_count, scale_interp) = push_keys(&mut up.keys, &pc.scale);
            let none = Keys::none();
            let local = pc.local.as_ref();
            let (dtwist_offset, dtwist_count, dtwist_interp) =
                push_keys(&mut up.keys, local.map_or(&none, |l| &l.twist));
            let (dscale_offset, dscale_count, dscale_interp) =
                push_keys(&mut up.keys, local.map_or(&none, |l| &l.scale));
            let measure_offset = up.keys.len() as u32;
            let records = local.map_or(&[][..], |l| &l.measure[..]);
            up.keys.extend(records.iter().map(|&(t, mu)| GpuKey { t: t as f32, value: mu as f32, s: 0.0, m: 0.0 }));
            up.headers.push(GpuCurve {
                degree: s.degree() as u32,
                n_ctrl: s.len() as u32,
                taylor_offset: up.taylor.len() as u32,
                knot_offset: up.knots.len() as u32,
                sample_offset: (i * samples_per_curve) as u32,
                sample_count: samples_per_curve as u32,
                method: pc.settings.method.gpu_id(),
                closed: u32::from(s.closed()),
                twist_offset,
                twist_count,
                twist_interp,
                scale_offset,
                scale_count,
                scale_interp,
                measure_offset,
                measure_count: records.len() as u32,
                up: v4(pc.settings.up),
                fallback: v4(pc.settings.fallback),
                dtwist_offset,
                dtwist_count,
                dscale_offset,
                dscale_count,
                dtwist_interp,
                dscale_interp,
                local: u32::from(local.is_some()),
                local_closing: local.map_or(0.0, |l| l.closing as f32),
                along: match (pc.along.moves(), pc.along.keep) {
                    (false, _) => crate::constants::ALONG_NONE,
                    (true, false) => crate::constants::ALONG_STRETCH,
                    (true, true) => crate::constants::ALONG_KEEP,
                },
                slide: pc.along.slide as f32,
                _pad0: 0,
                _pad1: 0,
            });
            up.taylor
                .extend(s.taylor_coefficients().iter().flat_map(|span| span[..=s.degree()].iter().map(|&a| v4(a))));
            up.knots.extend(s.knots().iter().map(|&k| k as f32));
        }
        // Storage bindings may not be empty.
        if up.keys.is_empty() {
            up.keys.push(GpuKey::zeroed());
        }
        up
    }
}

fn interp_id(i: Interpolation) -> u32 {
    i.gpu_id()
}
