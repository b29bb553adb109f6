// Flat invocation index of a two-dimensional dispatch (per-vertex stages go past 65,535
// workgroups). `WG_SIZE` comes from the prelude (src/constants.rs) every compute stage starts with.

fn invocation_index(wid: vec3<u32>, nwg: vec3<u32>, lid: u32) -> u32 {
    return (wid.y * nwg.x + wid.x) * WG_SIZE + lid;
}
