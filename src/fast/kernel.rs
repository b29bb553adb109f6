//! The fast backend's deform kernel: eight vertices at a time from the power-basis span records
//! the GPU's deform pass reads (`GpuSpan`, `wgsl/frames_spans.wgsl`), in f32 lanes — the same
//! steps as `span_lcf` in `wgsl/shared/span_lcf.wgsl` and `at_lcf` in `place.wgsl`, in the same
//! order: position and tangent by Horner's rule, the frame (normal projection, or one double
//! reflection from the sample below for carried frames), θ and scale by Horner, cos and sin of θ
//! turned from the interval's start by the small angle, the vertex placed; and, where asked,
//! the fold measure (`fold_measure` in `frame_math.wgsl`).

use glam::Vec3;

use super::lanes::{F8, LANES, V8};
use crate::gpu::types::GpuSpan;
use crate::rig::LocalCriterion;

/// Where projection counts as vanished (`VANISH`, docs/design.md §2).
const VANISH: f32 = crate::constants::VANISH;

/// A group's span coefficients, one lane a vertex.
pub struct Coefficients {
    c: [V8; 4],
    theta: [F8; 4],
    d1: V8,
    d2: V8,
    scale: [F8; 4],
    cos0: F8,
    sin0: F8,
    axis: V8,
    frame_z: V8,
    /// The principal normals and curvatures at the interval's ends (the fold measure's).
    normal_a: V8,
    normal_b: V8,
    kappa_a: F8,
    kappa_b: F8,
}

#[inline(always)]
fn xyz(v: [f32; 4]) -> [f32; 3] {
    [v[0], v[1], v[2]]
}

impl Coefficients {
    /// One span's coefficients in every lane (a group inside one span).
    #[inline(always)]
    #[must_use]
    pub fn broadcast(s: &GpuSpan) -> Self {
        let v = |a: [f32; 4]| V8::splat(xyz(a));
        let w = |a: [f32; 4]| F8::splat(a[3]);
        Self {
            c: [v(s.c0), v(s.c1), v(s.c2), v(s.c3)],
            theta: [w(s.c0), w(s.c1), w(s.c2), w(s.c3)],
            d1: v(s.d1),
            d2: v(s.d2),
            scale: [w(s.d1), w(s.d2), F8::splat(s.more[0]), F8::splat(s.more[1])],
            cos0: F8::splat(s.more[2]),
            sin0: F8::splat(s.more[3]),
            axis: v(s.axis),
            frame_z: v(s.frame_z),
            normal_a: v(s.normal_a),
            normal_b: v(s.normal_b),
            kappa_a: w(s.normal_a),
            kappa_b: w(s.normal_b),
        }
    }

    /// Each lane's own span's coefficients (a group across spans).
    #[inline(always)]
    #[must_use]
    pub fn gather(spans: &[GpuSpan], lanes: &[u32; LANES]) -> Self {
        let records: [&GpuSpan; LANES] = std::array::from_fn(|i| &spans[lanes[i] as usize]);
        #[inline(always)]
        fn gather(records: &[&GpuSpan; LANES], f: impl Fn(&GpuSpan) -> f32) -> F8 {
            F8(std::array::from_fn(|i| f(records[i])))
        }
        #[inline(always)]
        fn vector(records: &[&GpuSpan; LANES], f: impl Fn(&GpuSpan) -> [f32; 4]) -> V8 {
            V8 { x: gather(records, |s| f(s)[0]), y: gather(records, |s| f(s)[1]), z: gather(records, |s| f(s)[2]) }
        }
        let r = &records;
        Self {
            c: [vector(r, |s| s.c0), vector(r, |s| s.c1), vector(r, |s| s.c2), vector(r, |s| s.c3)],
            theta: [gather(r, |s| s.c0[3]), gather(r, |s| s.c1[3]), gather(r, |s| s.c2[3]), gather(r, |s| s.c3[3])],
            d1: vector(r, |s| s.d1),
            d2: vector(r, |s| s.d2),
            scale: [gather(r, |s| s.d1[3]), gather(r, |s| s.d2[3]), gather(r, |s| s.more[0]), gather(r, |s| s.more[1])],
            cos0: gather(r, |s| s.more[2]),
            sin0: gather(r, |s| s.more[3]),
            axis: vector(r, |s| s.axis),
            frame_z: vector(r, |s| s.frame_z),
            normal_a: vector(r, |s| s.normal_a),
            normal_b: vector(r, |s| s.normal_b),
            kappa_a: gather(r, |s| s.normal_a[3]),
            kappa_b: gather(r, |s| s.normal_b[3]),
        }
    }
}

/// glam's `any_orthonormal_vector` of z (twin of `any_orthonormal` in `frame_math.wgsl`).
#[inline(always)]
fn any_orthonormal(z: Vec3) -> Vec3 {
    let s = if z.z >= 0.0 { 1.0 } else { -1.0 };
    let a = -1.0 / (s + z.z);
    let b = z.x * z.y * a;
    Vec3::new(1.0 + s * z.x * z.x * a, s * b, -s * z.x)
}

#[inline(always)]
fn normalize_or(v: Vec3, fallback: Vec3) -> Vec3 {
    let l = v.length();
    if l > 0.0 { v / l } else { fallback }
}

/// x (lx before twist), y, z of eight vertices' frames.
struct Frames {
    x: V8,
    y: V8,
    z: V8,
}

/// Normal projection (eq 9) of the up vector `axis` onto each lane's normal plane; the fallback
/// vector where it vanishes, and any normal to z where that vanishes too (lane by lane: rare).
#[inline(always)]
fn normal_projection(z: V8, axis: V8, fallback: Vec3) -> Frames {
    let mut dir = axis - z.scale(axis.dot(z));
    // |dir| ≤ VANISH·|axis|, compared squared (no square root of the up vector a group).
    let mut dd = dir.dot(dir);
    let limit = axis.dot(axis) * F8::splat(VANISH * VANISH);
    if dd.any_le(limit) {
        for i in 0..LANES {
            if dd.0[i] <= limit.0[i] {
                let zi = z.lane(i);
                let d = fallback - zi * fallback.dot(zi);
                dir.set_lane(i, normalize_or(d, any_orthonormal(zi)));
            }
        }
        dd = dir.dot(dir);
    }
    let l = dd.sqrt();
    let mut y = dir.scale(F8::splat(1.0) / l);
    if !l.all_positive() {
        for i in 0..LANES {
            // Zero or NaN: no direction to normalise.
            if l.0[i].partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                y.set_lane(i, any_orthonormal(z.lane(i)));
            }
        }
    }
    Frames { x: y.cross(z), y, z }
}

/// One double reflection from the interval's start frame (x = `axis`, z = `frame_z`) along the
/// chord `v1` to tangent z (twin of `double_reflection` in `frame_math.wgsl`).
#[inline(always)]
fn carried(v1: V8, axis: V8, frame_z: V8, z: V8) -> Frames {
    let one = F8::splat(1.0);
    let two = F8::splat(2.0);
    let c1 = v1.dot(v1);
    let r_l = axis - v1.scale(two / c1 * v1.dot(axis));
    let t_l = frame_z - v1.scale(two / c1 * v1.dot(frame_z));
    let v2 = z - t_l;
    let c2 = v2.dot(v2);
    let reflected = r_l - v2.scale(two / c2 * v2.dot(r_l));
    let mut r1 = V8::positive_or(c2, reflected, r_l);
    // No step (s = 0): project the start's x instead, the limit.
    r1 = V8::positive_or(c1, r1, axis);
    // frame_from_zx(z, r1)
    let mut xo = r1 - z.scale(r1.dot(z));
    let l = xo.length();
    xo = xo.scale(one / l);
    if !l.all_positive() {
        for i in 0..LANES {
            // Zero or NaN: no direction to normalise.
            if l.0[i].partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                xo.set_lane(i, any_orthonormal(z.lane(i)));
            }
        }
    }
    Frames { x: xo, y: z.cross(xo), z }
}

/// Cos and sin of θ = θ₀ + d from cos θ₀, sin θ₀ and a short Taylor series of the turn d (twin
/// of `cos_sin_turned`); lanes turned further than 0.25 rad take the full functions.
#[inline(always)]
fn cos_sin_turned(theta: F8, d: F8, c0: F8, s0: F8) -> (F8, F8) {
    let d2 = d * d;
    let cd = F8::splat(1.0) - d2 * (F8::splat(0.5) - d2 * (F8::splat(1.0 / 24.0) - d2 / F8::splat(720.0)));
    let sd = d * (F8::splat(1.0) - d2 * (F8::splat(1.0 / 6.0) - d2 / F8::splat(120.0)));
    let (mut c, mut s) = (c0 * cd - s0 * sd, s0 * cd + c0 * sd);
    if d.any_abs_above(0.25) {
        for i in 0..LANES {
            if d.0[i].abs() > 0.25 {
                (s.0[i], c.0[i]) = theta.0[i].sin_cos();
            }
        }
    }
    (c, s)
}

/// What the kernel places: eight vertices' local parameters in their spans and offsets.
pub struct Group {
    /// Local parameter in the span.
    pub s: F8,
    /// Offsets along lx, ly, lz.
    pub u: F8,
    /// See `u`.
    pub v: F8,
    /// See `u`.
    pub w: F8,
}

/// Eight vertices placed: their positions and, with `criterion`, their fold measures.
#[inline(always)]
pub fn place(
    k: &Coefficients,
    carried_frames: bool,
    fallback: Vec3,
    g: &Group,
    criterion: Option<LocalCriterion>,
) -> (V8, Option<F8>) {
    let s = g.s;
    let [c0, c1, c2, c3] = k.c;
    let origin = c0 + (c1 + (c2 + c3.scale(s)).scale(s)).scale(s);
    let dcds = c1 + (k.d1 + k.d2.scale(s)).scale(s);
    let l = dcds.length();
    let z = V8::positive_or(l, dcds.scale(F8::splat(1.0) / l), k.frame_z);
    let base = if carried_frames {
        // c(s) − c(0) from the chord's coefficients, without cancellation.
        let half = F8::splat(0.5);
        let third = F8::splat(1.0 / 3.0);
        let v1 = (c1 + (k.d1.scale(half) + k.d2.scale(s * third)).scale(s)).scale(s);
        carried(v1, k.axis, k.frame_z, z)
    } else {
        normal_projection(z, k.axis, fallback)
    };
    let [t0, t1, t2, t3] = k.theta;
    let turn = s * (t1 + s * (t2 + s * t3));
    let theta = t0 + turn;
    let [s0, s1, s2, s3] = k.scale;
    let scale = s0 + s * (s1 + s * (s2 + s * s3));
    let (cos, sin) = cos_sin_turned(theta, turn, k.cos0, k.sin0);
    // u·lx + v·ly with lx = x cos θ + y sin θ, ly = y cos θ − x sin θ, gathered on x and y
    // first: two lane products instead of two turned vectors.
    let along_x = (g.u * cos - g.v * sin) * scale;
    let along_y = (g.u * sin + g.v * cos) * scale;
    let offset = base.x.scale(along_x) + base.y.scale(along_y) + base.z.scale(g.w);
    let measure = criterion.map(|criterion| fold_measure(k, s, offset, criterion));
    (origin + offset, measure)
}

/// κ·(o·N) (or κ·|o|) with N and κ interpolated along the span (twin of `span_fold_terms`).
#[inline(always)]
fn fold_measure(k: &Coefficients, s: F8, offset: V8, criterion: LocalCriterion) -> F8 {
    let r = F8::splat(1.0) - s;
    let n = k.normal_a.scale(r) + k.normal_b.scale(s);
    let kappa = k.kappa_a * r + k.kappa_b * s;
    match criterion {
        LocalCriterion::PrincipalNormal => {
            // o·(n/|n|), zero where n vanishes (normalize_or_zero).
            let l = n.length();
            kappa * l.positive_or(offset.dot(n) / l, F8::splat(0.0))
        }
        LocalCriterion::Conservative => kappa * offset.length(),
    }
}
