// Twist and scale keys over arc length: twin of `KeyCurve::value` in `src/frames/keys.rs`.
// Expects the including stage to bind `keys`.

// First key index whose arc length exceeds x.
fn upper_key(off: u32, n: u32, x: f32) -> u32 {
    var lo = 0u;
    var hi = n;
    loop {
        if lo >= hi {
            break;
        }
        let mid = (lo + hi) / 2u;
        if keys[off + mid].s <= x {
            lo = mid + 1u;
        } else {
            hi = mid;
        }
    }
    return lo;
}

// Value and arc-length derivative at `arc` (`KeyCurve::value_and_slope`).
fn key_value_slope(off: u32, n: u32, interp: u32, closed: bool, length: f32, default_value: f32, arc: f32) -> vec2<f32> {
    if n == 0u {
        return vec2<f32>(default_value, 0.0);
    }
    if n == 1u {
        return vec2<f32>(keys[off].value, 0.0);
    }
    var x = arc;
    var a = 0u;
    var b = 0u;
    var s_b = 0.0;
    if closed {
        if x < keys[off].s {
            x += length;
        }
        a = max(upper_key(off, n, x), 1u) - 1u;
        b = (a + 1u) % n;
        s_b = select(keys[off + b].s, keys[off].s + length, b == 0u);
    } else {
        if arc <= keys[off].s {
            return vec2<f32>(keys[off].value, 0.0);
        }
        if arc >= keys[off + n - 1u].s {
            return vec2<f32>(keys[off + n - 1u].value, 0.0);
        }
        a = upper_key(off, n, arc) - 1u;
        b = a + 1u;
        s_b = keys[off + b].s;
    }
    let s_a = keys[off + a].s;
    let h = s_b - s_a;
    let va = keys[off + a].value;
    if h <= 0.0 {
        return vec2<f32>(va, 0.0);
    }
    let vb = keys[off + b].value;
    let sigma = clamp((x - s_a) / h, 0.0, 1.0);
    if interp == INTERP_LINEAR {
        return vec2<f32>((1.0 - sigma) * va + sigma * vb, (vb - va) / h);
    }
    if interp == INTERP_COSINE {
        let cs = cos_sin(sigma * PI);
        let s2 = (1.0 - cs.x) * 0.5;
        return vec2<f32>((1.0 - s2) * va + s2 * vb, (vb - va) * 0.5 * PI * cs.y / h);
    }
    let ca = 1.0 - sigma;
    let cb = sigma;
    let ma = keys[off + a].m;
    let mb = keys[off + b].m;
    let value = ca * va + cb * vb + ((ca * ca * ca - ca) * ma + (cb * cb * cb - cb) * mb) * h * h / 6.0;
    let slope = (vb - va) / h + (-(3.0 * ca * ca - 1.0) * ma + (3.0 * cb * cb - 1.0) * mb) * h / 6.0;
    return vec2<f32>(value, slope);
}

fn key_value(off: u32, n: u32, interp: u32, closed: bool, length: f32, default_value: f32, arc: f32) -> f32 {
    return key_value_slope(off, n, interp, closed, length, default_value, arc).x;
}

// Whether a key of the set sits in the arc-length interval [lo, hi] (or one period on, closed).
fn key_within(off: u32, n: u32, closed: bool, length: f32, lo: f32, hi: f32) -> bool {
    if n < 2u {
        return false;
    }
    for (var i = 0u; i < n; i++) {
        let s = keys[off + i].s;
        if (s >= lo && s <= hi) || (closed && s + length >= lo && s + length <= hi) {
            return true;
        }
    }
    return false;
}

// The key measure μ at posed arc length `arc` and dμ/dL there (`Measure::at` in
// `src/frames/local.rs`): records (s, value = μ) in pairs, one a piece; inside a piece the linear
// map between its ends, elsewhere the arc length shifted by the last piece end before it. No
// records: μ = arc.
fn key_measure(c: Curve, arc: f32) -> vec2<f32> {
    let n = c.measure_count;
    if n == 0u {
        return vec2<f32>(arc, 1.0);
    }
    let off = c.measure_offset;
    for (var i = 0u; i + 1u < n; i += 2u) {
        let r0 = keys[off + i];
        let r1 = keys[off + i + 1u];
        if arc < r0.s {
            var r = r0;
            if i > 0u {
                r = keys[off + i - 1u];
            }
            return vec2<f32>(arc - r.s + r.value, 1.0);
        }
        if arc <= r1.s {
            var slope = 1.0;
            if r1.s > r0.s {
                slope = (r1.value - r0.value) / (r1.s - r0.s);
            }
            return vec2<f32>(r0.value + (arc - r0.s) * slope, slope);
        }
    }
    let last = keys[off + n - 1u];
    return vec2<f32>(arc - last.s + last.value, 1.0);
}

// Whether a measure record sits in the arc-length interval [lo, hi] (μ kinks there).
fn record_within(c: Curve, lo: f32, hi: f32) -> bool {
    for (var i = 0u; i < c.measure_count; i++) {
        let s = keys[c.measure_offset + i].s;
        if s >= lo && s <= hi {
            return true;
        }
    }
    return false;
}
