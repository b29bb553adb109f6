// B-spline evaluation with first and second derivatives, twin of `src/curve/bspline.rs`
// (Piegl & Tiller A2.1 and A2.3). Expects the including stage to bind `ctrl` and `knots`.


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

fn evaluate_curve(c: Curve, t_in: f32) -> CurvePoint {
    let t = normalize_t(c, t_in);
    let p = c.degree;
    let span = find_span(c, t);
    let ko = c.knot_offset;
    var ndu: array<array<f32, 6>, 6>;
    var left: array<f32, 6>;
    var right: array<f32, 6>;
    ndu[0][0] = 1.0;
    for (var j = 1u; j <= p; j++) {
        left[j] = t - knots[ko + span + 1u - j];
        right[j] = knots[ko + span + j] - t;
        var saved = 0.0;
        for (var r = 0u; r < j; r++) {
            ndu[j][r] = right[r + 1u] + left[j - r];
            let temp = ndu[r][j - 1u] / ndu[j][r];
            ndu[r][j] = saved + right[r + 1u] * temp;
            saved = left[j - r] * temp;
        }
        ndu[j][j] = saved;
    }
    var ders: array<array<f32, 6>, 3>;
    for (var j = 0u; j <= p; j++) {
        ders[0][j] = ndu[j][p];
    }
    let order = min(2u, p);
    var a: array<array<f32, 6>, 2>;
    for (var r = 0u; r <= p; r++) {
        var s1 = 0u;
        var s2 = 1u;
        a[0][0] = 1.0;
        for (var k = 1u; k <= order; k++) {
            var d = 0.0;
            let rk = i32(r) - i32(k);
            let pk = p - k;
            if r >= k {
                a[s2][0] = a[s1][0] / ndu[pk + 1u][u32(rk)];
                d = a[s2][0] * ndu[u32(rk)][pk];
            }
            let j1 = select(u32(-rk), 1u, rk >= -1);
            let j2 = select(p - r, k - 1u, i32(r) - 1 <= i32(pk));
            for (var j = j1; j <= j2; j++) {
                let idx = u32(rk + i32(j));
                a[s2][j] = (a[s1][j] - a[s1][j - 1u]) / ndu[pk + 1u][idx];
                d += a[s2][j] * ndu[idx][pk];
            }
            if r <= pk {
                a[s2][k] = -a[s1][k - 1u] / ndu[pk + 1u][r];
                d += a[s2][k] * ndu[r][pk];
            }
            ders[k][r] = d;
            let tmp = s1;
            s1 = s2;
            s2 = tmp;
        }
    }
    var factor = f32(p);
    for (var k = 1u; k <= order; k++) {
        for (var j = 0u; j <= p; j++) {
            ders[k][j] *= factor;
        }
        factor *= f32(p - k);
    }
    var out = CurvePoint(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0));
    for (var j = 0u; j <= p; j++) {
        let q = ctrl[c.ctrl_offset + span - p + j].xyz;
        out.position += q * ders[0][j];
        out.d1 += q * ders[1][j];
        out.d2 += q * ders[2][j];
    }
    return out;
}
