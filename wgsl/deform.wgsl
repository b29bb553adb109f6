// Deform pass, per vertex: p = c(t) + s(t)·(u·lx + v·ly) + w·lz (thesis eq 4, 13), blended with
// the rest position by the influence weight. Twin of `src/deform/cpu.rs`. The LCF comes from the
// vertex's span (`span_lcf`): one interval record per vertex, no curve header. Twist and scale
// are the Hermite interpolants everywhere here; `deform_listed.wgsl` then redoes the vertices of
// intervals that hold a key, and in the one-span build the vertices outside their quad's span.

@group(0) @binding(0) var<uniform> params: DeformParams;
@group(0) @binding(1) var<storage, read> curves: array<Curve>;
@group(0) @binding(2) var<storage, read> spans: array<Span>;
// Four vertices per invocation (`quads.wgsl`): bindings, rest positions, positions and flags
// are read and written as whole `vec4`s.
@group(0) @binding(3) var<storage, read> bindings: array<vec4<u32>>;
@group(0) @binding(4) var<storage, read> rest: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read_write> deformed: array<vec4<f32>>;
// The detect flags: deform has the vertex's LCF at hand, so it writes the fold bit too (the
// local test of eq 31-32, twin of `fold_measure` in `src/detect/local.rs`), and the overlap pass
// ORs its bit in afterwards.
@group(0) @binding(6) var<storage, read_write> flags: array<vec4<u32>>;

// True in the build for chunks whose quads each lie in one span (but for a few, whose other
// vertices `deform_listed.wgsl` redoes): a quad then loads the span of its first vertex only. On
// lavapipe an `if` masks lanes instead of jumping, and a load loops over its lanes even where the
// mask skips them all: the three loads of `load_span_or`, skipped wherever a quad shares a span,
// still cost about a quarter of the pass (BENCHMARKS.md). Compiled out, they cost nothing.
override ONE_SPAN_QUADS: bool = false;

// True in the build for chunks of one curve whose vertices (but for a few, which
// `deform_listed.wgsl` redoes) lie within the curve's ends and outside any influence zone: their
// bindings are compact, t, u, v only (12 bytes a vertex instead of 24, `load_quad_compact`), and
// the rest-blend code is compiled out. Always with `ONE_SPAN_QUADS`.
override COMPACT_BINDINGS: bool = false;

// A vertex at its LCF, and its fold bits where the flags take them.
struct Placed {
    p: vec3<f32>,
    fold: u32,
}

fn place(b: Binding, at: SpanAt, h: HotSpan, f: FoldEnds) -> Placed {
    let l = span_lcf(at.j, h, at.s);
    var fold = 0u;
    if params.flags_mode == FLAGS_FOLD {
        fold = fold_bits(fold_measure(b, l, span_fold_terms(f, at.s), params.criterion));
    }
    return Placed(at_lcf(b, l), fold);
}

@compute @workgroup_size(WG_SIZE)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let q = invocation_index(wid, nwg, lid);
    if 4u * q >= params.vertex_count {
        return;
    }
    var v: Quad;
    if COMPACT_BINDINGS {
        v = load_quad_compact(q, params.curve);
    } else {
        v = load_quad(q);
    }
    let k = params.samples_per_curve;
    let s0 = span_of(v.b0.curve, v.b0.t, k);
    let s1 = span_of(v.b1.curve, v.b1.t, k);
    let s2 = span_of(v.b2.curve, v.b2.t, k);
    let s3 = span_of(v.b3.curve, v.b3.t, k);
    let h0 = load_span(s0.j);
    var h1 = h0;
    var h2 = h0;
    var h3 = h0;
    if !ONE_SPAN_QUADS {
        // A quad's vertices mostly share their span: each loads only where it differs from the last.
        h1 = load_span_or(s1.j, s0.j, h0);
        h2 = load_span_or(s2.j, s1.j, h1);
        h3 = load_span_or(s3.j, s2.j, h2);
    }
    // The fold terms likewise, where the fold test runs.
    var f0: FoldEnds;
    var f1: FoldEnds;
    var f2: FoldEnds;
    var f3: FoldEnds;
    if params.flags_mode == FLAGS_FOLD {
        f0 = load_fold_ends(s0.j);
        f1 = f0;
        f2 = f0;
        f3 = f0;
        if !ONE_SPAN_QUADS {
            f1 = load_fold_ends_or(s1.j, s0.j, f0);
            f2 = load_fold_ends_or(s2.j, s1.j, f1);
            f3 = load_fold_ends_or(s3.j, s2.j, f2);
        }
    }
    let a = place(v.b0, s0, h0, f0);
    let b = place(v.b1, s1, h1, f1);
    let c = place(v.b2, s2, h2, f2);
    let d = place(v.b3, s3, h3, f3);
    var p0 = a.p;
    var p1 = b.p;
    var p2 = c.p;
    var p3 = d.p;
    if !COMPACT_BINDINGS && min(min(v.b0.weight, v.b1.weight), min(v.b2.weight, v.b3.weight)) < 1.0 {
        let r0 = rest[3u * q];
        let r1 = rest[3u * q + 1u];
        let r2 = rest[3u * q + 2u];
        p0 = blend(r0.xyz, p0, v.b0.weight);
        p1 = blend(vec3<f32>(r0.w, r1.xy), p1, v.b1.weight);
        p2 = blend(vec3<f32>(r1.zw, r2.x), p2, v.b2.weight);
        p3 = blend(r2.yzw, p3, v.b3.weight);
    }
    if params.flags_mode != FLAGS_NONE {
        // The fold bits, or zeros (`FLAGS_CLEAR`: `place` left them 0).
        flags[q] = vec4<u32>(a.fold, b.fold, c.fold, d.fold);
    }
    store_quad(q, p0, p1, p2, p3);
}
