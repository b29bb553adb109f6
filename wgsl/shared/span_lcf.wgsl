// The LCF at s ∈ [0, 1] within one span (`frames_spans.wgsl`): twin of `FrameTable::lcf_at`
// in `src/frames/table.rs`, evaluated from the power basis of `Span` (`src/frames/spans.rs`).
// One record per vertex instead of two samples and the curve header (loaded once for the
// vertices of a quad that share it); fields that only rare vertices need (the fallbacks, the
// fold terms) are read inside the branch that needs them.
// Expects the including stage to bind `spans` and `curves`.

// Where a vertex sits in the spans: span index j = curve·K + k and local s ∈ [0, 1].
struct SpanAt {
    j: u32,
    s: f32,
}

// The span of a vertex at t on curve ci, K samples per curve (`span_index` in
// `src/gpu/engine/layout.rs`). t is bound in [0, 1] (wrapped on closed curves, where t = 1 and t = 0
// give the same LCF).
fn span_of(ci: u32, t: f32, count: u32) -> SpanAt {
    let x = clamp(t, 0.0, 1.0) * f32(count - 1u);
    let k = min(u32(floor(x)), count - 2u);
    return SpanAt(ci * count + k, x - f32(k));
}

// False in the pipeline built for rigs whose curves all use normal projection: the carried
// frames' branch is then compiled out (on lavapipe an untaken branch may still cost: this one
// measured between nothing and a sixth of the pass, BENCHMARKS.md).
override CARRIED_FRAMES: bool = true;

// The fields of a span every vertex reads.
struct HotSpan {
    c0: vec4<f32>,
    c1: vec4<f32>,
    c2: vec4<f32>,
    c3: vec4<f32>,
    d1: vec4<f32>,
    d2: vec4<f32>,
    more: vec4<f32>,
    axis: vec4<f32>,
    kind: vec4<u32>,
}

fn load_span(j: u32) -> HotSpan {
    return HotSpan(
        spans[j].c0,
        spans[j].c1,
        spans[j].c2,
        spans[j].c3,
        spans[j].d1,
        spans[j].d2,
        spans[j].more,
        spans[j].axis,
        spans[j].kind,
    );
}

// Span j, or `near` where j is its index `j_near`: neighbouring vertices mostly share a span,
// and on lavapipe a load skipped by every lane costs a fraction of one taken.
fn load_span_or(j: u32, j_near: u32, near: HotSpan) -> HotSpan {
    var h = near;
    if j != j_near {
        h = load_span(j);
    }
    return h;
}

fn span_lcf(j: u32, h: HotSpan, s: f32) -> Lcf {
    let c0 = h.c0;
    let c1 = h.c1;
    let c2 = h.c2;
    let c3 = h.c3;
    let d1 = h.d1;
    let d2 = h.d2;
    let more = h.more;
    let kind = h.kind;
    let origin = c0.xyz + s * (c1.xyz + s * (c2.xyz + s * c3.xyz));
    let dcds = c1.xyz + s * (d1.xyz + s * d2.xyz);
    let l = length(dcds);
    var z: vec3<f32>;
    if l > 0.0 {
        z = dcds / l;
    } else {
        z = spans[j].frame_z.xyz;
    }
    let axis = h.axis.xyz;
    var base: Frame;
    if kind.x == METHOD_NORMAL_PROJECTION || !CARRIED_FRAMES {
        // Eq 9 (`normal_projection`), the curve's fallback read only where up projects to nothing.
        var dir = axis - z * dot(axis, z);
        if length(dir) <= VANISH * length(axis) {
            let fallback = curves[kind.y].fallback.xyz;
            dir = fallback - z * dot(fallback, z);
        }
        let y = normalize_or(dir, any_orthonormal(z));
        base = Frame(cross(y, z), y, z);
    } else {
        let fz = spans[j].frame_z.xyz;
        let fa = Frame(axis, cross(fz, axis), fz);
        // c(s) − c(0) from the chord's coefficients, without cancellation.
        let v1 = s * (c1.xyz + s * (0.5 * d1.xyz + s * (d2.xyz / 3.0)));
        base = double_reflection(v1, fa, z);
    }
    // θ − θ(t_k) and the scale, by Horner. In intervals that hold a key they may kink there:
    // `deform_listed.wgsl` redoes those vertices from the keys afterwards.
    let turn = s * (c1.w + s * (c2.w + s * c3.w));
    let scale = d1.w + s * (d2.w + s * (more.x + s * more.y));
    let cs = cos_sin_turned(c0.w + turn, turn, more.z, more.w);
    return Lcf(origin, twisted_cs(base, cs.x, cs.y), c0.w + turn, scale);
}

// What the fold test reads of a span: principal normal (xyz) and curvature (w) at its ends.
struct FoldEnds {
    a: vec4<f32>,
    b: vec4<f32>,
}

fn load_fold_ends(j: u32) -> FoldEnds {
    return FoldEnds(spans[j].normal_a, spans[j].normal_b);
}

// Span j's, or `near` where j is its index `j_near` (as `load_span_or`).
fn load_fold_ends_or(j: u32, j_near: u32, near: FoldEnds) -> FoldEnds {
    var f = near;
    if j != j_near {
        f = load_fold_ends(j);
    }
    return f;
}

// Principal normal (xyz) and curvature (w) at s, interpolated as `FrameTable::lcf_at` does.
fn span_fold_terms(f: FoldEnds, s: f32) -> vec4<f32> {
    return vec4<f32>(normalize_or(f.a.xyz * (1.0 - s) + f.b.xyz * s, vec3<f32>(0.0)), f.a.w * (1.0 - s) + f.b.w * s);
}
