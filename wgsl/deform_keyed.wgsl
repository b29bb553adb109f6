// Keyed deform pass, after the deform pass, over the vertices of intervals that hold a twist or
// scale key: there θ and scale may kink at the key, so they come from the keys at the arc
// length (`lcf_at`, the sample-based twin of `FrameTable::lcf_at`) instead of the Hermite
// interpolants the deform pass used. A separate pass because on lavapipe the key search behind
// a branch in the deform pass, taken by a few vertices, doubled its time (BENCHMARKS.md).

@group(0) @binding(0) var<uniform> params: DeformParams;
@group(0) @binding(1) var<storage, read> curves: array<Curve>;
@group(0) @binding(2) var<storage, read> samples: array<Sample>;
@group(0) @binding(3) var<storage, read> keys: array<Key>;
@group(0) @binding(4) var<storage, read> states: array<CurveState>;
@group(0) @binding(5) var<storage, read> keyed: array<KeyedVertex>;
@group(0) @binding(6) var<storage, read> rest: array<f32>;
@group(0) @binding(7) var<storage, read_write> deformed: array<f32>;
@group(0) @binding(8) var<storage, read_write> flags: array<u32>;

@compute @workgroup_size(WG_SIZE)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    // `vertex_count` here is the length of the keyed list.
    let n = invocation_index(wid, nwg, lid);
    if n >= params.vertex_count {
        return;
    }
    let i = keyed[n].index;
    let b = keyed[n].binding;
    let l = lcf_at(b.curve, b.t);
    if params.flags_mode == FLAGS_FOLD {
        flags[i] = select(0u, FLAG_FOLD, fold_measure(b, l, fold_terms(b.curve, b.t), params.criterion) >= 1.0);
    }
    var p = at_lcf(b, l);
    if b.weight < 1.0 {
        p = blend(vec3<f32>(rest[3u * i], rest[3u * i + 1u], rest[3u * i + 2u]), p, b.weight);
    }
    deformed[3u * i] = p.x;
    deformed[3u * i + 1u] = p.y;
    deformed[3u * i + 2u] = p.z;
}
