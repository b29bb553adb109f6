// Deform pass, per vertex: p = c(t) + s(t)·(u·lx + v·ly) + w·lz (thesis eq 4, 13), blended with
// the rest position by the influence weight. Twin of `src/deform/cpu.rs`. The LCF comes from the
// vertex's span (`span_lcf`): one interval record per vertex, no curve header. Twist and scale
// are the Hermite interpolants everywhere here; `deform_keyed.wgsl` then redoes the vertices of
// intervals that hold a key.

@group(0) @binding(0) var<uniform> params: DeformParams;
@group(0) @binding(1) var<storage, read> curves: array<Curve>;
@group(0) @binding(2) var<storage, read> spans: array<Span>;
// `Binding`s as 8-byte pairs (`load_binding`).
@group(0) @binding(3) var<storage, read> bindings: array<vec2<u32>>;
@group(0) @binding(4) var<storage, read> rest: array<f32>;
@group(0) @binding(5) var<storage, read_write> deformed: array<f32>;
// The detect flags: deform has the vertex's LCF at hand, so it writes the fold bit too (the
// local test of eq 31-32, twin of `fold_measure` in `src/detect/local.rs`), and the overlap pass
// ORs its bit in afterwards.
@group(0) @binding(6) var<storage, read_write> flags: array<u32>;

@compute @workgroup_size(WG_SIZE)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = per_vertex_index(wid, nwg, lid);
    if i >= params.vertex_count {
        return;
    }
    let b = load_binding(i);
    let js = span_of(b.curve, b.t, params.samples_per_curve);
    let j = bitcast<u32>(js.x);
    let l = span_lcf(j, js.y);
    if params.flags_mode == FLAGS_FOLD {
        flags[i] = select(0u, FLAG_FOLD, fold_measure(b, l, span_fold_terms(j, js.y), params.criterion) >= 1.0);
    } else if params.flags_mode == FLAGS_CLEAR {
        flags[i] = 0u;
    }
    write_vertex(i, b, l);
}
