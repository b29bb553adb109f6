// Slide and length: where on the posed curve a vertex takes its frame. Twin of `along` in
// `src/deform/along.rs` (the reasons are there). Expects the including stage to bind `curves`
// and `samples`, and to include `lcf.wgsl` (`arc_length_at`, `hermite`, `hermite_ds`).

// The parameter where the posed arc length of curve c is `arc` (clamped to [0, L]): the
// interval by bisection over the samples' arc lengths, then Newton on its Hermite arc length
// from the chord's guess, `ARC_NEWTON_STEPS` steps as the CPU takes (`t_at_arc_length`).
fn t_at_arc(c: Curve, arc_in: f32) -> f32 {
    let first = c.sample_offset;
    let n = c.sample_count;
    let arc = clamp(arc_in, 0.0, samples[first + n - 1u].arc_length);
    // The last sample k < n − 1 with arc_length ≤ arc.
    var lo = 0u;
    var hi = n - 1u;
    while hi - lo > 1u {
        let mid = (lo + hi) / 2u;
        if samples[first + mid].arc_length <= arc {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let a = samples[first + lo];
    let b = samples[first + lo + 1u];
    let h = 1.0 / f32(n - 1u);
    let span = b.arc_length - a.arc_length;
    var s = 0.0;
    if span > 0.0 {
        s = clamp((arc - a.arc_length) / span, 0.0, 1.0);
    }
    for (var i = 0u; i < ARC_NEWTON_STEPS; i++) {
        let f = hermite_arc(a, b, h, hermite(s)) - arc;
        let df = hermite_arc(a, b, h, hermite_ds(s));
        if df <= 0.0 {
            break;
        }
        s = clamp(s - f / df, 0.0, 1.0);
    }
    return (f32(lo) + s) * h;
}

// The binding a pose places `b` by (`rest_arc`: its rest arc length): t moved to where the
// curve's slide and length put it, w grown past an open curve's ends; `b` itself where the curve
// moves nothing.
fn along(b: Binding, rest_arc: f32) -> Binding {
    let c = curves[b.curve];
    if c.along == ALONG_NONE {
        return b;
    }
    let total = samples[c.sample_offset + c.sample_count - 1u].arc_length;
    var start = rest_arc;
    if c.along != ALONG_KEEP {
        start = arc_length_at(c, b.t);
    }
    let arc = start + c.slide * total;
    var out = b;
    if c.closed == 1u {
        if total > 0.0 {
            out.t = t_at_arc(c, arc - total * floor(arc / total));
        }
    } else if arc < 0.0 {
        out.t = 0.0;
        out.w = b.w + arc;
    } else if arc > total {
        out.t = 1.0;
        out.w = b.w + (arc - total);
    } else {
        out.t = t_at_arc(c, arc);
    }
    return out;
}
