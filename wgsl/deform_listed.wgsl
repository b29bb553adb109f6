// Listed deform pass, after the deform pass, one vertex an invocation over a list of the
// vertices the quad pass cannot place:
// - those of intervals that hold a twist or scale key: there θ and scale may kink at the key,
//   so they come from the keys at the arc length (`lcf_at`, the sample-based twin of
//   `FrameTable::lcf_at`) instead of the Hermite interpolants the deform pass used;
// - in chunks built with one span per quad (`ONE_SPAN_QUADS` in `deform.wgsl`), the vertices of
//   quads whose vertices do not all lie in the span of the quad's first;
// - the vertices of curves that slide or keep their length this pose (`along.wgsl`): they take
//   their frames elsewhere than at their bound t, in spans the quad pass does not know;
// - the vertices bound to several curves (`bind.blend`): a part per curve, the vertex the sum
//   of each part's place times its weight (twin of `BoundScene::deform_cpu`).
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
    // `vertex_count` here is the length of the list (parts included).
    let n = invocation_index(wid, nwg, lid);
    if n >= params.vertex_count {
        return;
    }
    // A blended vertex's later parts are summed by the invocation of its first.
    let parts = listed[n].parts;
    if parts == 0u {
        return;
    }
    let i = listed[n].index;
    var p = vec3<f32>(0.0);
    for (var k = 0u; k < parts; k++) {
        let part = listed[n + k];
        let b = along(part.binding, part.rest_arc);
        let l = lcf_at(b.curve, b.t);
        // The fold bit is the nearest curve's (the first part), as the CPU measures it.
        if k == 0u && params.flags_mode == FLAGS_FOLD {
            flags[i] = fold_bits(fold_measure(b, l, fold_terms(b.curve, b.t), params.criterion));
        }
        var q = at_lcf(b, l);
        if b.weight < 1.0 {
            q = blend(vec3<f32>(rest[3u * i], rest[3u * i + 1u], rest[3u * i + 2u]), q, b.weight);
        }
        if parts == 1u {
            p = q;
        } else {
            p += part.blend * q;
        }
    }
    deformed[3u * i] = p.x;
    deformed[3u * i + 1u] = p.y;
    deformed[3u * i + 2u] = p.z;
}
