// Deform pass, per vertex: p = c(t) + s(t)·(u·lx + v·ly) + w·lz (thesis eq 4, 13), blended with
// the rest position by the influence weight. Twin of `src/deform/cpu.rs`.
// Positions are tightly packed f32 triples (no vec3 padding: 12 bytes per vertex, not 16).

@group(0) @binding(0) var<uniform> params: DeformParams;
@group(0) @binding(1) var<storage, read> curves: array<Curve>;
@group(0) @binding(2) var<storage, read> samples: array<Sample>;
@group(0) @binding(3) var<storage, read> keys: array<Key>;
@group(0) @binding(4) var<storage, read> states: array<CurveState>;
@group(0) @binding(5) var<storage, read> bindings: array<Binding>;
@group(0) @binding(6) var<storage, read> rest: array<f32>;
@group(0) @binding(7) var<storage, read_write> deformed: array<f32>;
// The detect flags: deform has the vertex's LCF at hand, so it writes the fold bit too (the
// local test of eq 31-32, twin of `fold_measure` in `src/detect/local.rs`), and the overlap pass
// ORs its bit in afterwards.
@group(0) @binding(8) var<storage, read_write> flags: array<u32>;

const WG_SIZE: u32 = 64u;
// `flags_mode`: leave the flags alone (no detection), write the fold bit, or clear them (the
// global test alone).
const FLAGS_NONE: u32 = 0u;
const FLAGS_FOLD: u32 = 1u;
const FLAGS_CLEAR: u32 = 2u;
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
    var p = l.origin + (l.frame.x * b.u + l.frame.y * b.v) * l.scale + l.frame.z * b.w;
    if b.weight < 1.0 {
        let r = vec3<f32>(rest[3u * i], rest[3u * i + 1u], rest[3u * i + 2u]);
        p = r + (p - r) * b.weight;
    }
    if params.flags_mode == FLAGS_FOLD {
        flags[i] = select(0u, FLAG_FOLD, fold_measure(b, l, params.criterion) >= 1.0);
    } else if params.flags_mode == FLAGS_CLEAR {
        flags[i] = 0u;
    }
    deformed[3u * i] = p.x;
    deformed[3u * i + 1u] = p.y;
    deformed[3u * i + 2u] = p.z;
}
