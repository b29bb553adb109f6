// Frames scan, one invocation per curve: the serial walk along the table — arc-length prefix
// sums, frames that depend on their predecessor (rotation-minimizing, Frenet across straight
// parts), the RMF closing angle, keys placed by arc length, and θ/scale at every sample.
// Twin of `scan_curve` in `src/frames/table.rs` and `spline_second_derivatives` in
// `src/frames/keys.rs`. Runs once per pose over K samples per curve: microseconds.

@group(0) @binding(0) var<uniform> params: FramesParams;
@group(0) @binding(1) var<storage, read> curves: array<Curve>;
@group(0) @binding(2) var<storage, read_write> samples: array<Sample>;
@group(0) @binding(3) var<storage, read_write> keys: array<Key>;
@group(0) @binding(4) var<storage, read_write> states: array<CurveState>;

const WG_SIZE: u32 = 64u;
// Most keys per twist or scale set (the rig parser refuses more).
const MAX_KEYS: u32 = 64u;

fn sample_frame(i: u32) -> Frame {
    let s = samples[i];
    return Frame(s.frame_x, cross(s.frame_z, s.frame_x), s.frame_z);
}

// Carries sample i's frame to i + 1 (forward) or i − 1 (backward) along the integrated chord.
fn carry_forward(i: u32) {
    let f = double_reflection(samples[i].chord, sample_frame(i), samples[i + 1u].frame_z);
    samples[i + 1u].frame_x = f.x;
}

fn carry_backward(i: u32) {
    let f = double_reflection(-samples[i - 1u].chord, sample_frame(i), samples[i - 1u].frame_z);
    samples[i - 1u].frame_x = f.x;
}

// Second derivatives of the C2 cubic through the keys (natural when open, periodic when closed).
fn solve_spline(off: u32, n: u32, closed: bool, length: f32) {
    for (var i = 0u; i < n; i++) {
        keys[off + i].m = 0.0;
    }
    if (n < 3u && !closed) || n < 2u {
        return;
    }
    var h: array<f32, MAX_KEYS>;
    var slope: array<f32, MAX_KEYS>;
    for (var i = 0u; i < n; i++) {
        if i + 1u < n {
            h[i] = keys[off + i + 1u].s - keys[off + i].s;
        } else {
            h[i] = keys[off].s + length - keys[off + n - 1u].s;
        }
        slope[i] = (keys[off + (i + 1u) % n].value - keys[off + i].value) / h[i];
    }
    if closed && n == 2u {
        let r0 = 6.0 * (slope[0] - slope[1]);
        let r1 = 6.0 * (slope[1] - slope[0]);
        let aa = 2.0 * (h[0] + h[1]);
        let bb = h[0] + h[1];
        let det = aa * aa - bb * bb;
        keys[off].m = (r0 * aa - bb * r1) / det;
        keys[off + 1u].m = (aa * r1 - bb * r0) / det;
        return;
    }
    // Rows of the (cyclic) tridiagonal system; open curves drop the first and last key.
    var lower: array<f32, MAX_KEYS>;
    var diag: array<f32, MAX_KEYS>;
    var upper: array<f32, MAX_KEYS>;
    var rhs: array<f32, MAX_KEYS>;
    var first = 0u;
    var rows = n;
    if !closed {
        first = 1u;
        rows = n - 2u;
    }
    for (var r = 0u; r < rows; r++) {
        let i = r + first;
        let prev = (i + n - 1u) % n;
        lower[r] = h[prev];
        diag[r] = 2.0 * (h[prev] + h[i]);
        upper[r] = h[i];
        rhs[r] = 6.0 * (slope[i] - slope[prev]);
    }
    var x: array<f32, MAX_KEYS>;
    if !closed {
        x = thomas(lower, diag, upper, rhs, rows);
    } else {
        // Sherman–Morrison for the corner terms.
        let alpha = upper[rows - 1u];
        let beta = lower[0];
        let gamma = -diag[0];
        var d2 = diag;
        d2[0] -= gamma;
        d2[rows - 1u] -= alpha * beta / gamma;
        let xa = thomas(lower, d2, upper, rhs, rows);
        var u: array<f32, MAX_KEYS>;
        u[0] = gamma;
        u[rows - 1u] = alpha;
        let z = thomas(lower, d2, upper, u, rows);
        let fact = (xa[0] + beta * xa[rows - 1u] / gamma) / (1.0 + z[0] + beta * z[rows - 1u] / gamma);
        for (var r = 0u; r < rows; r++) {
            x[r] = xa[r] - fact * z[r];
        }
    }
    for (var r = 0u; r < rows; r++) {
        keys[off + r + first].m = x[r];
    }
}

fn thomas(lower: array<f32, MAX_KEYS>, diag: array<f32, MAX_KEYS>, upper: array<f32, MAX_KEYS>, rhs: array<f32, MAX_KEYS>, n: u32) -> array<f32, MAX_KEYS> {
    var c: array<f32, MAX_KEYS>;
    var d: array<f32, MAX_KEYS>;
    c[0] = upper[0] / diag[0];
    d[0] = rhs[0] / diag[0];
    for (var i = 1u; i < n; i++) {
        let den = diag[i] - lower[i] * c[i - 1u];
        c[i] = upper[i] / den;
        d[i] = (rhs[i] - lower[i] * d[i - 1u]) / den;
    }
    var x: array<f32, MAX_KEYS>;
    x[n - 1u] = d[n - 1u];
    for (var i = i32(n) - 2; i >= 0; i--) {
        x[i] = d[i] - c[i] * x[i + 1];
    }
    return x;
}

@compute @workgroup_size(WG_SIZE)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let ci = gid.x;
    if ci >= params.curve_count {
        return;
    }
    let c = curves[ci];
    let base = c.sample_offset;
    let n = c.sample_count;
    // Arc-length prefix sums, compensated (Kahan) so f32 keeps ~1e-7 relative over 64k samples.
    var arc = 0.0;
    var lost = 0.0;
    for (var k = 0u; k < n; k++) {
        samples[base + k].arc_length = arc;
        let y = samples[base + k].segment - lost;
        let t = arc + y;
        lost = (t - arc) - y;
        arc = t;
    }
    let length = samples[base + n - 1u].arc_length;
    if c.method == METHOD_ROTATION_MINIMIZING {
        for (var k = 1u; k < n; k++) {
            carry_forward(base + k - 1u);
        }
    } else if c.method == METHOD_FRENET {
        var first = n;
        for (var k = 0u; k < n; k++) {
            if dot(samples[base + k].frame_x, samples[base + k].frame_x) > 0.0 {
                first = k;
                break;
            }
        }
        if first == n {
            // Straight everywhere: start from normal projection and carry.
            samples[base].frame_x = normal_projection(samples[base].frame_z, c.up.xyz, c.fallback.xyz).x;
            for (var k = 1u; k < n; k++) {
                carry_forward(base + k - 1u);
            }
        } else {
            for (var k = i32(first) - 1; k >= 0; k--) {
                carry_backward(base + u32(k) + 1u);
            }
            for (var k = first + 1u; k < n; k++) {
                if dot(samples[base + k].frame_x, samples[base + k].frame_x) == 0.0 {
                    carry_forward(base + k - 1u);
                }
            }
        }
    }
    var closing = 0.0;
    // Carried frames need not meet at the seam: spread the mismatch (`scan_curve` says why).
    if c.closed == 1u && c.method != METHOD_NORMAL_PROJECTION {
        let end = samples[base + n - 1u].frame_x;
        let f0 = sample_frame(base);
        closing = atan2(dot(end, f0.y), dot(end, f0.x));
    }
    states[ci] = CurveState(length, closing, 0.0, 0.0);
    let closed = c.closed == 1u;
    for (var i = 0u; i < c.twist_count; i++) {
        keys[c.twist_offset + i].s = arc_length_at(c, keys[c.twist_offset + i].t);
    }
    for (var i = 0u; i < c.scale_count; i++) {
        keys[c.scale_offset + i].s = arc_length_at(c, keys[c.scale_offset + i].t);
    }
    if c.twist_interp == INTERP_CUBIC {
        solve_spline(c.twist_offset, c.twist_count, closed, length);
    }
    if c.scale_interp == INTERP_CUBIC {
        solve_spline(c.scale_offset, c.scale_count, closed, length);
    }
    // θ (closing angle spread in) and scale at every sample with their t-derivatives, and which
    // intervals hold a key (`scan_curve`'s `keyed` in src/frames/table.rs).
    var spread = 0.0;
    if length > 0.0 {
        spread = -closing / length;
    }
    for (var k = 0u; k < n; k++) {
        let s = samples[base + k].arc_length;
        let d1 = samples[base + k].d1;
        // (`length` is the curve length here, so no `length()`.)
        let speed = sqrt(dot(d1, d1));
        let tw = key_value_slope(c.twist_offset, c.twist_count, c.twist_interp, closed, length, 0.0, s);
        let sc = key_value_slope(c.scale_offset, c.scale_count, c.scale_interp, closed, length, 1.0, s);
        let theta = tw.x + spread * s;
        samples[base + k].theta = theta;
        samples[base + k].cos_theta = cos(theta);
        samples[base + k].sin_theta = sin(theta);
        samples[base + k].dtheta = (tw.y + spread) * speed;
        samples[base + k].scale = sc.x;
        samples[base + k].dscale = sc.y * speed;
        var next = s;
        if k + 1u < n {
            next = samples[base + k + 1u].arc_length;
        }
        let keyed = key_within(c.twist_offset, c.twist_count, closed, length, s, next)
            || key_within(c.scale_offset, c.scale_count, closed, length, s, next);
        samples[base + k].exact = select(0u, 1u, keyed);
    }
}
