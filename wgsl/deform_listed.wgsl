// Listed deform pass, after the deform pass, one vertex an invocation over a list of the
// vertices the quad pass cannot place:
// - those of intervals that hold a twist or scale key: there θ and scale may kink at the key,
//   so they come from the keys at the arc length (`lcf_at`, the sample-based twin of
//   `FrameTable::lcf_at`) instead of the Hermite interpolants the deform pass used;
// - in chunks built with one span per quad (`ONE_SPAN_QUADS` in `deform.wgsl`), the vertices of
//   quads whose vertices do not all lie in the span of the quad's first.
// A separate pass because on lavapipe any code in the deform pass costs every vertex, taken or
// not: the key search behind a branch, taken by a few vertices, doubled its time (BENCHMARKS.md).
// Elsewhere than at keys `lcf_at` and the deform pass's spans agree to f32 rounding (the keys'
// Hermite interpolants are O(h⁴) off them).

@group(0) @binding(0) var<uniform> params: DeformParams;
@group(0) @binding(1) var<storage, read> curves: array<Curve>;
@group(0) @binding(2) var<storage, read> samples: array<Sample>;
@group(0) @binding(3) var<storage, read> keys: array<Key>;
@group(0) @binding(4) var<storage, read> states: array<CurveState>;
@group(0) @binding(5) var<storage, read> listed: array<ListedVertex>;
@group(0) @binding(6) var<storage, read> rest: array<f32>;
@group(0) @binding(7) var<storage, read_write> deformed: array<f32>;
@group(0) @binding(8) var<storage, read_write> flags: array<u32>;

@compute @workgroup_size(WG_SIZE)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    // `vertex_count` here is the length of the list.
    let n = invocation_index(wid, nwg, lid);
    if n >= params.vertex_count {
        return;
    }
    let i = listed[n].index;
    let b = listed[n].binding;
    let l = lcf_at(b.curve, b.t);
    if params.flags_mode == FLAGS_FOLD {
        flags[i] = fold_bits(fold_measure(b, l, fold_terms(b.curve, b.t), params.criterion));
    }
    var p = at_lcf(b, l);
    if b.weight < 1.0 {
        p = blend(vec3<f32>(rest[3u * i], rest[3u * i + 1u], rest[3u * i + 2u]), p, b.weight);
    }
    deformed[3u * i] = p.x;
    deformed[3u * i + 1u] = p.y;
    deformed[3u * i + 2u] = p.z;
}
