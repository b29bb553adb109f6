// Detect pass, per vertex: the local fold test (eq 31-32). A vertex at posed offset o from its
// curve point folds where κ·(o·N) ≥ 1 (principal normal) or κ·|o| ≥ 1 (conservative). Twin of
// `fold_measure` in `src/detect/mod.rs`. Writes one u32 a vertex: bit 0 = fold.

@group(0) @binding(0) var<uniform> params: DetectParams;
@group(0) @binding(1) var<storage, read> curves: array<Curve>;
@group(0) @binding(2) var<storage, read> samples: array<Sample>;
@group(0) @binding(3) var<storage, read> keys: array<Key>;
@group(0) @binding(4) var<storage, read> states: array<CurveState>;
@group(0) @binding(5) var<storage, read> bindings: array<Binding>;
@group(0) @binding(6) var<storage, read_write> flags: array<u32>;

const WG_SIZE: u32 = 64u;
const FLAG_FOLD: u32 = 1u;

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
    let b = bindings[i];
    let l = lcf_at(b.curve, b.t);
    let o = (l.frame.x * b.u + l.frame.y * b.v) * l.scale + l.frame.z * b.w;
    var measure = l.curvature * dot(o, l.normal);
    if params.criterion == CRITERION_CONSERVATIVE {
        measure = l.curvature * length(o);
    }
    flags[i] = select(0u, FLAG_FOLD, measure >= 1.0);
}
