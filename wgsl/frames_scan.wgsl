// Frames scan, one invocation per curve (`main`): the serial walk along the table — arc-length
// prefix sums, frames that depend on their predecessor (rotation-minimizing, Frenet across
// straight parts), the RMF closing angle, keys placed by arc length; then θ/scale at every
// sample, one invocation a sample (`main_theta`, its own dispatch). Twin of `scan_curve` in
// `src/frames/table.rs` and `spline_second_derivatives` in `src/frames/keys.rs`.

@group(0) @binding(0) var<uniform> params: FramesParams;
@group(0) @binding(1) var<storage, read> curves: array<Curve>;
@group(0) @binding(2) var<storage, read_write> samples: array<Sample>;
@group(0) @binding(3) var<storage, read_write> keys: array<Key>;
@group(0) @binding(4) var<storage, read_write> states: array<CurveState>;

// Most keys per twist or scale set (the rig parser refuses more).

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

// One curve per invocation, `SCAN_WG` to a workgroup. The spline solve's work arrays live in
// workgroup memory, a row per invocation (`row`), not in function-local arrays: lavapipe lowers
// a run-time index into a local array to code over all its elements, and with 64-key arrays the
// scan took 0.9 s to compile and about a third of the frames stage's time (BENCHMARKS.md).
// 10 arrays × 64 keys × 4 rows: 10 KiB.
var<private> row: u32;
// Key spacing and the chord slope after each key.
var<workgroup> spline_h: array<array<f32, MAX_KEYS>, SCAN_WG>;
var<workgroup> spline_slope: array<array<f32, MAX_KEYS>, SCAN_WG>;
// The tridiagonal system (`thomas` solves it into `tri_x`), its elimination terms, and the first
// of the two solutions of the cyclic case.
var<workgroup> tri_lower: array<array<f32, MAX_KEYS>, SCAN_WG>;
var<workgroup> tri_diag: array<array<f32, MAX_KEYS>, SCAN_WG>;
var<workgroup> tri_upper: array<array<f32, MAX_KEYS>, SCAN_WG>;
var<workgroup> tri_rhs: array<array<f32, MAX_KEYS>, SCAN_WG>;
var<workgroup> tri_c: array<array<f32, MAX_KEYS>, SCAN_WG>;
var<workgroup> tri_d: array<array<f32, MAX_KEYS>, SCAN_WG>;
var<workgroup> tri_x: array<array<f32, MAX_KEYS>, SCAN_WG>;
var<workgroup> tri_first: array<array<f32, MAX_KEYS>, SCAN_WG>;

// Second derivatives of the C2 cubic through the keys (natural when open, periodic when closed).
fn solve_spline(off: u32, n: u32, closed: bool, length: f32) {
    for (var i = 0u; i < n; i++) {
        keys[off + i].m = 0.0;
    }
    if (n < 3u && !closed) || n < 2u {
        return;
    }
    for (var i = 0u; i < n; i++) {
        if i + 1u < n {
            spline_h[row][i] = keys[off + i + 1u].s - keys[off + i].s;
        } else {
            spline_h[row][i] = keys[off].s + length - keys[off + n - 1u].s;
        }
        spline_slope[row][i] = (keys[off + (i + 1u) % n].value - keys[off + i].value) / spline_h[row][i];
    }
    if closed && n == 2u {
        let h0 = spline_h[row][0];
        let h1 = spline_h[row][1];
        let r0 = 6.0 * (spline_slope[row][0] - spline_slope[row][1]);
        let r1 = -r0;
        let aa = 2.0 * (h0 + h1);
        let bb = h0 + h1;
        let det = aa * aa - bb * bb;
        keys[off].m = (r0 * aa - bb * r1) / det;
        keys[off + 1u].m = (aa * r1 - bb * r0) / det;
        return;
    }
    // Rows of the (cyclic) tridiagonal system; open curves drop the first and last key.
    var first = 0u;
    var rows = n;
    if !closed {
        first = 1u;
        rows = n - 2u;
    }
    for (var r = 0u; r < rows; r++) {
        let i = r + first;
        let prev = (i + n - 1u) % n;
        tri_lower[row][r] = spline_h[row][prev];
        tri_diag[row][r] = 2.0 * (spline_h[row][prev] + spline_h[row][i]);
        tri_upper[row][r] = spline_h[row][i];
        tri_rhs[row][r] = 6.0 * (spline_slope[row][i] - spline_slope[row][prev]);
    }
    if closed {
        // Sherman–Morrison for the corner terms: solve with the corners folded into the diagonal,
        // then for the correction vector u = (γ, 0, …, 0, α), and combine.
        let alpha = tri_upper[row][rows - 1u];
        let beta = tri_lower[row][0];
        let gamma = -tri_diag[row][0];
        tri_diag[row][0] -= gamma;
        tri_diag[row][rows - 1u] -= alpha * beta / gamma;
        thomas(rows);
        for (var r = 0u; r < rows; r++) {
            tri_first[row][r] = tri_x[row][r];
            tri_rhs[row][r] = 0.0;
        }
        tri_rhs[row][0] = gamma;
        tri_rhs[row][rows - 1u] = alpha;
        thomas(rows);
        let xa0 = tri_first[row][0];
        let xan = tri_first[row][rows - 1u];
        let fact = (xa0 + beta * xan / gamma) / (1.0 + tri_x[row][0] + beta * tri_x[row][rows - 1u] / gamma);
        for (var r = 0u; r < rows; r++) {
            tri_x[row][r] = tri_first[row][r] - fact * tri_x[row][r];
        }
    } else {
        thomas(rows);
    }
    for (var r = 0u; r < rows; r++) {
        keys[off + r + first].m = tri_x[row][r];
    }
}

// Solves this row's tridiagonal system (`tri_lower`, `tri_diag`, `tri_upper`, `tri_rhs`, n rows)
// into `tri_x` (Thomas' algorithm).
fn thomas(n: u32) {
    tri_c[row][0] = tri_upper[row][0] / tri_diag[row][0];
    tri_d[row][0] = tri_rhs[row][0] / tri_diag[row][0];
    for (var i = 1u; i < n; i++) {
        let den = tri_diag[row][i] - tri_lower[row][i] * tri_c[row][i - 1u];
        tri_c[row][i] = tri_upper[row][i] / den;
        tri_d[row][i] = (tri_rhs[row][i] - tri_lower[row][i] * tri_d[row][i - 1u]) / den;
    }
    tri_x[row][n - 1u] = tri_d[row][n - 1u];
    for (var i = i32(n) - 2; i >= 0; i--) {
        tri_x[row][i] = tri_d[row][i] - tri_c[row][i] * tri_x[row][i + 1];
    }
}

@compute @workgroup_size(SCAN_WG)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    row = lid;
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
    if c.local == 1u {
        // Handles with reaches: the pre-handle closing angle (`src/frames/local.rs`).
        closing = c.local_closing;
    }
    // The key measure's records at this table's arc lengths (t = 1 is the end, also closed).
    for (var i = 0u; i < c.measure_count; i++) {
        keys[c.measure_offset + i].s = arc_to(c, keys[c.measure_offset + i].t, length);
    }
    // μ at the end: the period keys wrap with and the closing angle spreads over.
    let key_length = key_measure(c, length).x;
    states[ci] = CurveState(key_length, closing, 0.0, 0.0);
    let closed = c.closed == 1u;
    for (var i = 0u; i < c.twist_count; i++) {
        keys[c.twist_offset + i].s = key_measure(c, arc_length_at(c, keys[c.twist_offset + i].t)).x;
    }
    for (var i = 0u; i < c.scale_count; i++) {
        keys[c.scale_offset + i].s = key_measure(c, arc_length_at(c, keys[c.scale_offset + i].t)).x;
    }
    for (var i = 0u; i < c.dtwist_count; i++) {
        keys[c.dtwist_offset + i].s = key_measure(c, arc_to(c, keys[c.dtwist_offset + i].t, length)).x;
    }
    for (var i = 0u; i < c.dscale_count; i++) {
        keys[c.dscale_offset + i].s = key_measure(c, arc_to(c, keys[c.dscale_offset + i].t, length)).x;
    }
    if c.twist_interp == INTERP_CUBIC {
        solve_spline(c.twist_offset, c.twist_count, closed, key_length);
    }
    if c.scale_interp == INTERP_CUBIC {
        solve_spline(c.scale_offset, c.scale_count, closed, key_length);
    }
    // θ and scale at every sample: `main_theta`, a sample an invocation, after this.
}

// θ (closing angle spread in) and scale at each sample with their t-derivatives, and which
// intervals hold a key (`scan_curve`'s `keyed` in src/frames/table.rs): one sample an
// invocation, after the scan (which wrote the arc lengths, the keys' measure and the curve's
// state). Apart from the scan because no sample needs another's: in the serial walk the keys'
// searches for every sample of a curve ran on one lane (on SwiftShader 12 ms of 1,024 samples).
@compute @workgroup_size(WG_SIZE)
fn main_theta(@builtin(global_invocation_id) gid: vec3<u32>) {
    let count = params.samples_per_curve;
    if gid.x >= params.curve_count * count {
        return;
    }
    let ci = gid.x / count;
    let k = gid.x % count;
    let c = curves[ci];
    let n = c.sample_count;
    if k >= n {
        return;
    }
    let base = c.sample_offset;
    let key_length = states[ci].length;
    let closing = states[ci].closing;
    let closed = c.closed == 1u;
    var spread = 0.0;
    if key_length > 0.0 {
        spread = -closing / key_length;
    }
    let s = samples[base + k].arc_length;
    let d1 = samples[base + k].d1;
    // (`length` is the curve length in the scan, so no `length()`.)
    let speed = sqrt(dot(d1, d1));
    let ms = key_measure(c, s);
    let mu = ms.x;
    let tw = key_value_slope(c.twist_offset, c.twist_count, c.twist_interp, closed, key_length, 0.0, mu)
        + key_value_slope(c.dtwist_offset, c.dtwist_count, c.dtwist_interp, false, key_length, 0.0, mu);
    let sc = key_value_slope(c.scale_offset, c.scale_count, c.scale_interp, closed, key_length, 1.0, mu)
        + key_value_slope(c.dscale_offset, c.dscale_count, c.dscale_interp, false, key_length, 0.0, mu);
    let theta = tw.x + spread * mu;
    samples[base + k].theta = theta;
    let cs = cos_sin(theta);
    samples[base + k].cos_theta = cs.x;
    samples[base + k].sin_theta = cs.y;
    samples[base + k].dtheta = (tw.y + spread) * ms.y * speed;
    samples[base + k].scale = sc.x;
    samples[base + k].dscale = sc.y * ms.y * speed;
    var next = s;
    if k + 1u < n {
        next = samples[base + k + 1u].arc_length;
    }
    let mu_next = key_measure(c, next).x;
    let keyed = key_within(c.twist_offset, c.twist_count, closed, key_length, mu, mu_next)
        || key_within(c.scale_offset, c.scale_count, closed, key_length, mu, mu_next)
        || key_within(c.dtwist_offset, c.dtwist_count, false, key_length, mu, mu_next)
        || key_within(c.dscale_offset, c.dscale_count, false, key_length, mu, mu_next)
        || record_within(c, s, next);
    samples[base + k].exact = select(0u, 1u, keyed);
}

// Arc length at t where t = 1 is the curve's end (closed curves too): where the local records
// and corrections are placed.
fn arc_to(c: Curve, t: f32, length: f32) -> f32 {
    if t >= 1.0 {
        return length;
    }
    return arc_length_at(c, t);
}
