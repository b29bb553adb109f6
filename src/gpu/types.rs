//! Plain mirrors of the WGSL structs in `wgsl/shared/types.wgsl` (kept in sync with it; the test
//! `gpu_layouts_match_wgsl` compares sizes and member offsets through naga). No glam types inside:
//! conversion happens at one boundary, [`GpuCurve::new`] and friends.

use bytemuck::{Pod, Zeroable};

use crate::bind::Binding;
use crate::frames::{Interpolation, Keys};
use crate::pose::hierarchy::PosedCurve;

/// Mirrors `Curve`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuCurve {
    pub degree: u32,
    pub n_ctrl: u32,
    pub ctrl_offset: u32,
    pub knot_offset: u32,
    pub sample_offset: u32,
    pub sample_count: u32,
    pub method: u32,
    pub closed: u32,
    pub twist_offset: u32,
    pub twist_count: u32,
    pub twist_interp: u32,
    pub scale_offset: u32,
    pub scale_count: u32,
    pub scale_interp: u32,
    pub measure_offset: u32,
    pub measure_count: u32,
    pub up: [f32; 4],
    pub fallback: [f32; 4],
    pub dtwist_offset: u32,
    pub dtwist_count: u32,
    pub dscale_offset: u32,
    pub dscale_count: u32,
    pub dtwist_interp: u32,
    pub dscale_interp: u32,
    pub local: u32,
    pub local_closing: f32,
}

/// Mirrors `Sample`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuSample {
    pub position: [f32; 3],
    pub arc_length: f32,
    pub d1: [f32; 3],
    pub curvature: f32,
    pub frame_x: [f32; 3],
    pub segment: f32,
    pub frame_z: [f32; 3],
    pub theta: f32,
    pub normal: [f32; 3],
    pub scale: f32,
    pub chord: [f32; 3],
    pub dtheta: f32,
    pub dscale: f32,
    pub exact: u32,
    pub cos_theta: f32,
    pub sin_theta: f32,
}

/// Mirrors `Span`: one sample interval as power-basis polynomials (`crate::frames::spans`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuSpan {
    pub c0: [f32; 4],
    pub c1: [f32; 4],
    pub c2: [f32; 4],
    pub c3: [f32; 4],
    pub d1: [f32; 4],
    pub d2: [f32; 4],
    pub more: [f32; 4],
    pub axis: [f32; 4],
    pub frame_z: [f32; 4],
    pub normal_a: [f32; 4],
    pub normal_b: [f32; 4],
    pub kind: [u32; 4],
}

/// Mirrors `Key`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuKey {
    pub t: f32,
    pub value: f32,
    pub s: f32,
    pub m: f32,
}

/// Mirrors `CurveState`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuCurveState {
    pub length: f32,
    pub closing: f32,
    pub _pad0: f32,
    pub _pad1: f32,
}

/// Mirrors `Binding`: 24 bytes per vertex.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuBinding {
    pub curve: u32,
    pub t: f32,
    pub u: f32,
    pub v: f32,
    pub w: f32,
    pub weight: f32,
}

/// Mirrors `ListedVertex`: a vertex the quad deform pass cannot place (in an interval holding a
/// key, or in a quad whose vertices lie in more than one span), for the listed deform pass.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuListedVertex {
    /// Index in its chunk.
    pub index: u32,
    pub binding: GpuBinding,
}

/// Mirrors `FramesParams`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuFramesParams {
    pub curve_count: u32,
    pub samples_per_curve: u32,
    pub _pad0: u32,
    pub _pad1: u32,
}

/// Mirrors `DeformParams`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuDeformParams {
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
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}

/// Mirrors `DetectParams`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuDetectParams {
    pub vertex_count: u32,
    /// 0 principal normal, 1 conservative (`CRITERION_*` in the WGSL).
    pub criterion: u32,
    pub local_enabled: u32,
    pub global_enabled: u32,
    pub segments_per_curve: u32,
    pub caps_offset: u32,
    pub spheres_offset: u32,
    pub offsets_offset: u32,
    pub candidates_offset: u32,
    pub work_offset: u32,
    pub work_count: u32,
    /// `GLOBAL_*` (winding count or the thesis's test).
    pub global_criterion: u32,
    /// The chunk's vertices by segment (CSR in `detect_data`): offsets, then vertices.
    pub segment_offsets: u32,
    pub segment_vertices: u32,
    /// Where the sections' radii start in `detect_data`.
    pub radii_offset: u32,
    pub _pad0: u32,
}

/// Mirrors `FaceParams` (the region and face passes of detection).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuFaceParams {
    pub vertex_count: u32,
    pub face_count: u32,
    pub heads_mask: u32,
    /// `EXACT_*`.
    pub exact_mode: u32,
    pub dilate: u32,
    pub closed: u32,
    pub pairs_capacity: u32,
    pub max_groups: u32,
    pub cell: f32,
    pub face_zone: u32,
    pub vertex_zone: u32,
    /// Beyond every posed vertex's |coordinate| (written per pose).
    pub far: f32,
}

const _: () = assert!(size_of::<GpuDetectParams>() == 64);
const _: () = assert!(size_of::<GpuFaceParams>() == 48);
const _: () = assert!(size_of::<GpuCurve>() == 128);
const _: () = assert!(size_of::<GpuSample>() == 112);
const _: () = assert!(size_of::<GpuSpan>() == 192);
const _: () = assert!(size_of::<GpuListedVertex>() == 28);
const _: () = assert!(size_of::<GpuKey>() == 16);
const _: () = assert!(size_of::<GpuCurveState>() == 16);
const _: () = assert!(size_of::<GpuBinding>() == 24);
const _: () = assert!(size_of::<GpuFramesParams>() == 16);
const _: () = assert!(size_of::<GpuDeformParams>() == 32);

/// Mirrors `NormalsParams`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuNormalsParams {
    pub vertex_count: u32,
    pub _pad0: u32,
    pub _pad1: u32,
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
    pub headers: Vec<GpuCurve>,
    pub ctrl: Vec<[f32; 4]>,
    pub knots: Vec<f32>,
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
                degree: s.degree as u32,
                n_ctrl: s.len() as u32,
                ctrl_offset: up.ctrl.len() as u32,
                knot_offset: up.knots.len() as u32,
                sample_offset: (i * samples_per_curve) as u32,
                sample_count: samples_per_curve as u32,
                method: pc.settings.method.gpu_id(),
                closed: u32::from(s.closed),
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
            });
            up.ctrl.extend(s.control_points.iter().map(|&q| v4(q)));
            up.knots.extend(s.knots.iter().map(|&k| k as f32));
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
