// Frames pass, per sample: position, derivatives, segment arc length, curvature, principal normal
// and each frame method's starting frame. Twin of `sample_curve` in `src/frames/table.rs`.
// The serial walk along each curve follows in `frames_scan.wgsl`.

@group(0) @binding(0) var<uniform> params: FramesParams;
@group(0) @binding(1) var<storage, read> curves: array<Curve>;
@group(0) @binding(2) var<storage, read> taylor: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> knots: array<f32>;
@group(0) @binding(4) var<storage, read_write> samples: array<Sample>;


// 5-point Gauss–Legendre nodes and weights on [−1, 1].
const GAUSS_X = array<f32, 5>(0.0, -0.5384693101056831, 0.5384693101056831, -0.906179845938664, 0.906179845938664);
const GAUSS_W = array<f32, 5>(0.5688888888888889, 0.47862867049936647, 0.47862867049936647, 0.23692688505618908, 0.23692688505618908);

@compute @workgroup_size(WG_SIZE)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let count = params.samples_per_curve;
    if gid.x >= params.curve_count * count {
        return;
    }
    let ci = gid.x / count;
    let k = gid.x % count;
    let c = curves[ci];
    let step = 1.0 / f32(count - 1u);
    let t = f32(k) * step;
    // On closed curves the last sample is t = 1 ≡ 0: evaluate at 0 so it repeats exactly.
    var eval_t = t;
    if c.closed == 1u && k == count - 1u {
        eval_t = 0.0;
    }
    let cp = evaluate_curve(c, eval_t);
    var segment = 0.0;
    var chord = vec3<f32>(0.0);
    if k + 1u < count {
        let mid = t + 0.5 * step;
        let half = 0.5 * step;
        for (var i = 0u; i < 5u; i++) {
            let d = evaluate_curve(c, mid + GAUSS_X[i] * half).d1;
            segment += GAUSS_W[i] * half * length(d);
            chord += d * (GAUSS_W[i] * half);
        }
    }
    let speed = length(cp.d1);
    let b = cross(cp.d1, cp.d2);
    var normal = vec3<f32>(0.0);
    var curvature = 0.0;
    if speed > 0.0 {
        curvature = length(b) / (speed * speed * speed);
        if length(b) > STRAIGHT * speed * max(speed, length(cp.d2)) {
            normal = cross(normalize(b), cp.d1 / speed);
        }
    }
    var tangent = vec3<f32>(0.0);
    if speed > 0.0 {
        tangent = cp.d1 / speed;
    } else {
        // No derivative (coincident control points): the chord to the neighbouring sample.
        let other = select(t - step, t + step, k + 1u < count);
        let q = evaluate_curve(c, other).position;
        tangent = normalize_or(select(cp.position - q, q - cp.position, k + 1u < count), vec3<f32>(0.0, 0.0, 1.0));
    }
    // The frame each method starts from; a zero x marks an undefined Frenet frame.
    var frame_x = normal_projection(tangent, c.up.xyz, c.fallback.xyz).x;
    if c.method == METHOD_FRENET {
        frame_x = vec3<f32>(0.0);
        if speed > 0.0 && length(b) > STRAIGHT * speed * max(speed, length(cp.d2)) {
            let y = normalize(b);
            frame_x = cross(y, tangent);
        }
    }
    samples[c.sample_offset + k] =
        Sample(cp.position, 0.0, cp.d1, curvature, frame_x, segment, tangent, 0.0, normal, 1.0, chord, 0.0, 0.0, 0u, 0.0, 0.0);
}
