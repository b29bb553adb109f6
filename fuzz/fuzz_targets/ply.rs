//! Fuzz the PLY reader (ascii, binary little- and big-endian): every input gives a mesh with
//! in-range indices or a clean error, and never reserves more than the input can hold.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(mesh) = axdeform::mesh::ply::parse_ply(std::path::Path::new("fuzz.ply"), data) {
        assert!(mesh.triangles.iter().flatten().all(|&i| (i as usize) < mesh.positions.len()));
        assert!(mesh.positions.iter().all(|p| p.is_finite()));
    }
});
