// Frame constructions, twin of `src/frames/methods.rs`. Pure functions of their arguments.

struct Frame {
    x: vec3<f32>,
    y: vec3<f32>,
    z: vec3<f32>,
}

fn any_orthonormal(v: vec3<f32>) -> vec3<f32> {
    // glam's any_orthonormal_vector: a branch-free choice from the sign of z.
    let s = select(-1.0, 1.0, v.z >= 0.0);
    let a = -1.0 / (s + v.z);
    let b = v.x * v.y * a;
    return vec3<f32>(1.0 + s * v.x * v.x * a, s * b, -s * v.x);
}

fn normalize_or(v: vec3<f32>, fallback: vec3<f32>) -> vec3<f32> {
    let l = length(v);
    if l > 0.0 {
        return v / l;
    }
    return fallback;
}

// Eq 9 with the fallback where the projection vanishes.
fn normal_projection(z: vec3<f32>, up: vec3<f32>, fallback: vec3<f32>) -> Frame {
    var dir = up - z * dot(up, z);
    if length(dir) <= VANISH * length(up) {
        dir = fallback - z * dot(fallback, z);
    }
    let y = normalize_or(dir, any_orthonormal(z));
    return Frame(cross(y, z), y, z);
}

// Frame from z and an approximate x (re-orthogonalized).
fn frame_from_zx(z: vec3<f32>, x: vec3<f32>) -> Frame {
    let xo = normalize_or(x - z * dot(x, z), any_orthonormal(z));
    return Frame(xo, cross(z, xo), z);
}

// One double-reflection step (Wang et al. 2008): frame f0 carried along the chord v1 to a point
// with tangent t1. The chord comes in formed without cancellation (see `src/frames/methods.rs`).
fn double_reflection(v1: vec3<f32>, f0: Frame, t1: vec3<f32>) -> Frame {
    let c1 = dot(v1, v1);
    if c1 == 0.0 {
        // No step: project instead (see `double_reflection` in `src/frames/methods.rs`).
        return frame_from_zx(t1, f0.x);
    }
    let r_l = f0.x - v1 * (2.0 / c1 * dot(v1, f0.x));
    let t_l = f0.z - v1 * (2.0 / c1 * dot(v1, f0.z));
    let v2 = t1 - t_l;
    let c2 = dot(v2, v2);
    var r1 = r_l;
    if c2 > 0.0 {
        r1 = r_l - v2 * (2.0 / c2 * dot(v2, r_l));
    }
    return frame_from_zx(t1, r1);
}

// `f` turned about its z by the angle whose cosine and sine are c and s:
// x' = c·x + s·y, y' = −s·x + c·y.
fn twisted_cs(f: Frame, c: f32, s: f32) -> Frame {
    return Frame(f.x * c + f.y * s, f.y * c - f.x * s, f.z);
}

// cos x and sin x within a few f32 ulps (tested to |x| = 2000 against f64). WGSL lets an implementation's own
// sin and cos be off by 2^-11 absolute on [−π, π], and some are (Chromium's SwiftShader moved the
// twisted scenes' vertices ~1e-5 of the diagonal off the CPU reference; lavapipe ~1e-7), so every
// stage turns frames with this: x less the nearest multiple q of π/2, the multiple taken off in
// three parts whose products with q are exact (Cody–Waite), then the minimax polynomials of
// Cephes's sinf and cosf on [−π/4, π/4], swapped and signed by q's quadrant.
fn cos_sin(x: f32) -> vec2<f32> {
    let q = round(x * 0.6366197723675814);
    let r = ((x - q * 1.5703125) - q * 4.837512969970703e-4) - q * 7.549789954891882e-8;
    let r2 = r * r;
    let s = r + r * r2 * (-1.6666654611e-1 + r2 * (8.3321608736e-3 + r2 * -1.9515295891e-4));
    let c = 1.0 - 0.5 * r2 + r2 * r2 * (4.166664568298827e-2 + r2 * (-1.388731625493765e-3 + r2 * 2.443315711809948e-5));
    switch i32(q) & 3 {
        case 0: { return vec2<f32>(c, s); }
        case 1: { return vec2<f32>(-s, c); }
        case 2: { return vec2<f32>(-c, -s); }
        default: { return vec2<f32>(s, -c); }
    }
}

// cos and sin of θ = θ₀ + δ from cos θ₀ and sin θ₀: for |δ| ≤ 1/4 by the angle-sum identity with
// Taylor series of δ (truncation below 1.3e-8, under f32 rounding), else by cos and sin of θ.
fn cos_sin_near(theta: f32, theta0: f32, c0: f32, s0: f32) -> vec2<f32> {
    return cos_sin_turned(theta, theta - theta0, c0, s0);
}

// The same with δ given (the spans form it without the cancellation of θ − θ₀).
fn cos_sin_turned(theta: f32, d: f32, c0: f32, s0: f32) -> vec2<f32> {
    if abs(d) > 0.25 {
        return cos_sin(theta);
    }
    let d2 = d * d;
    let cd = 1.0 - d2 * (0.5 - d2 * (1.0 / 24.0 - d2 / 720.0));
    let sd = d * (1.0 - d2 * (1.0 / 6.0 - d2 / 120.0));
    return vec2<f32>(c0 * cd - s0 * sd, s0 * cd + c0 * sd);
}

// Cubic Hermite basis (h00, h10, h01, h11) at s.
fn hermite(s: f32) -> vec4<f32> {
    let s2 = s * s;
    let s3 = s2 * s;
    return vec4<f32>(2.0 * s3 - 3.0 * s2 + 1.0, s3 - 2.0 * s2 + s, -2.0 * s3 + 3.0 * s2, s3 - s2);
}

// Its derivative with respect to s.
fn hermite_ds(s: f32) -> vec4<f32> {
    let s2 = s * s;
    return vec4<f32>(6.0 * s2 - 6.0 * s, 3.0 * s2 - 4.0 * s + 1.0, -6.0 * s2 + 6.0 * s, 3.0 * s2 - 2.0 * s);
}

// The LCF at t: what the deform pass needs. Curvature and principal normal, for the fold test
// only, come from `fold_terms` (not computed here: most poses never ask).
struct Lcf {
    origin: vec3<f32>,
    frame: Frame,
    theta: f32,
    scale: f32,
}

// The fold measure of a vertex at offset o from its LCF's origin (eq 31-32), given the fold
// terms there (principal normal in xyz, curvature in w): κ·(o·N), or κ·|o| under the
// conservative criterion. Twin of `measure_at` in `src/detect/local.rs`.
// The flag bits of a fold measure: FLAG_FOLD at 1, FLAG_NEAR from NEAR_FOLD (`Detector::per_vertex`).
fn fold_bits(measure: f32) -> u32 {
    return select(0u, FLAG_FOLD, measure >= 1.0) | select(0u, FLAG_NEAR, measure >= NEAR_FOLD);
}

fn fold_measure(b: Binding, l: Lcf, terms: vec4<f32>, criterion: u32) -> f32 {
    let o = (l.frame.x * b.u + l.frame.y * b.v) * l.scale + l.frame.z * b.w;
    if criterion == CRITERION_CONSERVATIVE {
        return terms.w * length(o);
    }
    return terms.w * dot(o, terms.xyz);
}
