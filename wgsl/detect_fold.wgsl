// Detect pass 1, per vertex: the local fold test (eq 31-32). A vertex at posed offset o from its
// curve point folds where κ·(o·N) ≥ 1 (principal normal) or κ·|o| ≥ 1 (conservative). Twin of
// `fold_measure` in `src/detect/local.rs`. Writes the vertex's flags: bit 0 = fold. The overlap
// pass runs after it in its own, larger shader, so this one stays as lean as deform.

const WG_SIZE: u32 = 64u;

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
    var bits = 0u;
    if params.local_enabled == 1u {
        let b = bindings[i];
        let l = lcf_at(b.curve, b.t);
        let o = (l.frame.x * b.u + l.frame.y * b.v) * l.scale + l.frame.z * b.w;
        var measure = l.curvature * dot(o, l.normal);
        if params.criterion == CRITERION_CONSERVATIVE {
            measure = l.curvature * length(o);
        }
        bits = select(0u, FLAG_FOLD, measure >= 1.0);
    }
    flags[i] = bits;
}
