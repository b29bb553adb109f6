// B-spline evaluation with first and second derivatives, twin of `src/curve/bspline.rs`
// (the span search of Piegl & Tiller A2.1, then the span's Taylor polynomial). Expects the
// including stage to bind `taylor` and `knots`.


struct CurvePoint {
    position: vec3<f32>,
    d1: vec3<f32>,
    d2: vec3<f32>,
}

fn find_span(c: Curve, t: f32) -> u32 {
    let p = c.degree;
    let n = c.n_ctrl;
    let ko = c.knot_offset;
    if t >= knots[ko + n] {
        return n - 1u;
    }
    if t <= knots[ko + p] {
        return p;
    }
    var lo = p;
    var hi = n;
    loop {
        if hi - lo <= 1u {
            break;
        }
        let mid = (lo + hi) / 2u;
        if t < knots[ko + mid] {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    return lo;
}

// Maps t into the domain: clamped when open, wrapped when closed.
fn normalize_t(c: Curve, t: f32) -> f32 {
    if c.closed == 1u {
        let w = t - floor(t);
        return select(w, 0.0, w >= 1.0);
    }
    return clamp(t, 0.0, 1.0);
}

// Position and first two derivatives at t: the span's Taylor polynomial in (t − its left knot)
// by Horner's rule, the coefficients c⁽ᵏ⁾/k! computed per pose on the CPU in f64
// (`BSpline::taylor_coefficients`). The CPU's `BSpline::evaluate` is the same loop. (Until session
// 15 this ran the de Boor recursion A2.3 over local arrays indexed by the degree: on llvmpipe such
// arrays live in memory, and the frames pass took 1.7 ms at the fish's 512 samples.)
fn evaluate_curve(c: Curve, t_in: f32) -> CurvePoint {
    let t = normalize_t(c, t_in);
    let p = c.degree;
    let span = find_span(c, t);
    let x = t - knots[c.knot_offset + span];
    let base = c.taylor_offset + (span - p) * (p + 1u);
    var out = CurvePoint(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0));
    for (var i = 0u; i <= p; i++) {
        let k = p - i;
        let a = taylor[base + k].xyz;
        out.position = out.position * x + a;
        if k >= 1u {
            out.d1 = out.d1 * x + a * f32(k);
        }
        if k >= 2u {
            out.d2 = out.d2 * x + a * f32(k * (k - 1u));
        }
    }
    return out;
}
