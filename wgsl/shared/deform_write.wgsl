// What both deform stages write per vertex. Expects the including stage to bind `params`,
// `rest` and `deformed`.

const WG_SIZE: u32 = 64u;
// `flags_mode`: leave the flags alone (no detection), write the fold bit, or clear them (the
// global test alone).
const FLAGS_NONE: u32 = 0u;
const FLAGS_FOLD: u32 = 1u;
const FLAGS_CLEAR: u32 = 2u;
const FLAG_FOLD: u32 = 1u;

// Vertex i at its LCF l (eq 4, 13), blended with its rest position by the influence weight.
// Positions are tightly packed f32 triples (no vec3 padding: 12 bytes per vertex, not 16).
fn write_vertex(i: u32, b: Binding, l: Lcf) {
    var p = l.origin + (l.frame.x * b.u + l.frame.y * b.v) * l.scale + l.frame.z * b.w;
    if b.weight < 1.0 {
        let r = vec3<f32>(rest[3u * i], rest[3u * i + 1u], rest[3u * i + 2u]);
        p = r + (p - r) * b.weight;
    }
    deformed[3u * i] = p.x;
    deformed[3u * i + 1u] = p.y;
    deformed[3u * i + 2u] = p.z;
}
