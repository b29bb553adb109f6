// The LCF at any t from a curve's table samples: twin of `FrameTable::lcf_at` in
// `src/frames/table.rs` (the scan and overlap passes; the deform pass reads the per-interval
// spans instead, `span_lcf.wgsl`). Expects the including stage to bind `curves`, `samples` and
// `states`, and to include `keys.wgsl`.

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
        // Over the key measure μ (the arc length unless handles have reaches); `st.length` is
        // μ at the curve's end.
        let mu = key_measure(c, hermite_arc(a, b, h, w)).x;
        let st = states[ci];
        var closing = 0.0;
        if st.length > 0.0 {
            closing = -st.closing * mu / st.length;
        }
        let closed = c.closed == 1u;
        theta = key_value(c.twist_offset, c.twist_count, c.twist_interp, closed, st.length, 0.0, mu)
            + key_value(c.dtwist_offset, c.dtwist_count, c.dtwist_interp, false, st.length, 0.0, mu) + closing;
        scale = key_value(c.scale_offset, c.scale_count, c.scale_interp, closed, st.length, 1.0, mu)
            + key_value(c.dscale_offset, c.dscale_count, c.dscale_interp, false, st.length, 0.0, mu);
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
