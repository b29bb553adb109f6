// The LCF at any t from a curve's table, and twist/scale keys over arc length: twin of
// `FrameTable::lcf_at` in `src/frames/table.rs` and `KeyCurve::value` in `src/frames/keys.rs`.
// Expects the including stage to bind `curves`, `samples`, `keys` and `states`.

// The LCF at t: what the deform pass needs. Curvature and principal normal, for the fold test
// only, come from `fold_terms` (not computed here: most poses never ask).
struct Lcf {
    origin: vec3<f32>,
    frame: Frame,
    theta: f32,
    scale: f32,
}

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
        let s2 = (1.0 - cos(sigma * PI)) * 0.5;
        return vec2<f32>((1.0 - s2) * va + s2 * vb, (vb - va) * 0.5 * PI * sin(sigma * PI) / h);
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


// Sample interval k and local s ∈ [0, 1] of t on a table of `count` samples.
fn table_interval(c: Curve, t_in: f32) -> vec2<f32> {
    var t = clamp(t_in, 0.0, 1.0);
    if c.closed == 1u {
        t = t_in - floor(t_in);
    }
    let x = t * f32(c.sample_count - 1u);
    let k = min(u32(floor(x)), c.sample_count - 2u);
    return vec2<f32>(f32(k), x - f32(k));
}

// Arc length between samples a and b at Hermite weights w (their speeds are L').
fn hermite_arc(a: Sample, b: Sample, h: f32, w: vec4<f32>) -> f32 {
    return w.x * a.arc_length + w.y * h * length(a.d1) + w.z * b.arc_length + w.w * h * length(b.d1);
}

// Arc length at t: cubic Hermite from the samples' arc lengths and speeds.
fn arc_length_at(c: Curve, t: f32) -> f32 {
    let ks = table_interval(c, t);
    let a = samples[c.sample_offset + u32(ks.x)];
    let b = samples[c.sample_offset + u32(ks.x) + 1u];
    return hermite_arc(a, b, 1.0 / f32(c.sample_count - 1u), hermite(ks.y));
}

fn lcf_at(ci: u32, t: f32) -> Lcf {
    let c = curves[ci];
    let ks = table_interval(c, t);
    let a = samples[c.sample_offset + u32(ks.x)];
    let b = samples[c.sample_offset + u32(ks.x) + 1u];
    let h = 1.0 / f32(c.sample_count - 1u);
    let s = ks.y;
    let w = hermite(s);
    let dw = hermite_ds(s);
    let origin = a.position * w.x + a.d1 * (h * w.y) + b.position * w.z + b.d1 * (h * w.w);
    // With the integrated chord, not b − a: no cancellation (see `FrameTable::lcf_at`).
    let dcds = a.chord * dw.z + (a.d1 * dw.y + b.d1 * dw.w) * h;
    let z = normalize_or(dcds, a.frame_z);
    var base: Frame;
    if c.method == METHOD_NORMAL_PROJECTION {
        base = normal_projection(z, c.up.xyz, c.fallback.xyz);
    } else {
        let fa = Frame(a.frame_x, cross(a.frame_z, a.frame_x), a.frame_z);
        // origin − a.position without cancellation: the Hermite weights sum to one.
        let v1 = a.chord * w.z + (a.d1 * w.y + b.d1 * w.w) * h;
        base = double_reflection(v1, fa, z);
    }
    var theta: f32;
    var scale: f32;
    if a.exact == 1u {
        // A key inside the interval: from the keys at the arc length (see `FrameTable::lcf_at`).
        let arc = hermite_arc(a, b, h, w);
        let st = states[ci];
        var closing = 0.0;
        if st.length > 0.0 {
            closing = -st.closing * arc / st.length;
        }
        let closed = c.closed == 1u;
        theta = key_value(c.twist_offset, c.twist_count, c.twist_interp, closed, st.length, 0.0, arc) + closing;
        scale = key_value(c.scale_offset, c.scale_count, c.scale_interp, closed, st.length, 1.0, arc);
    } else {
        // Smooth across the interval: cubic Hermite in t from the samples.
        theta = w.x * a.theta + w.y * h * a.dtheta + w.z * b.theta + w.w * h * b.dtheta;
        scale = w.x * a.scale + w.y * h * a.dscale + w.z * b.scale + w.w * h * b.dscale;
    }
    let cs = cos_sin_near(theta, a.theta, a.cos_theta, a.sin_theta);
    return Lcf(origin, twisted_cs(base, cs.x, cs.y), theta, scale);
}

// Curvature (w) and principal normal (xyz) at t, interpolated between samples as
// `FrameTable::lcf_at` does.
fn fold_terms(ci: u32, t: f32) -> vec4<f32> {
    let ks = table_interval(curves[ci], t);
    let ia = curves[ci].sample_offset + u32(ks.x);
    let s = ks.y;
    let normal = normalize_or(samples[ia].normal * (1.0 - s) + samples[ia + 1u].normal * s, vec3<f32>(0.0));
    return vec4<f32>(normal, samples[ia].curvature * (1.0 - s) + samples[ia + 1u].curvature * s);
}

// The fold measure of a vertex bound by b at its LCF l (eq 31-32): κ·(o·N), or κ·|o| under the
// conservative criterion. Twin of `measure_at` in `src/detect/local.rs`.
fn fold_measure(b: Binding, l: Lcf, criterion: u32) -> f32 {
    let o = (l.frame.x * b.u + l.frame.y * b.v) * l.scale + l.frame.z * b.w;
    let k = fold_terms(b.curve, b.t);
    if criterion == CRITERION_CONSERVATIVE {
        return k.w * length(o);
    }
    return k.w * dot(o, k.xyz);
}
