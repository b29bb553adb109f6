// Flat invocation index of a two-dimensional dispatch (per-vertex stages go past 65,535
// workgroups). Expects the including stage to declare its `WG_SIZE`.

fn invocation_index(wid: vec3<u32>, nwg: vec3<u32>, lid: u32) -> u32 {
    return (wid.y * nwg.x + wid.x) * WG_SIZE + lid;
}
