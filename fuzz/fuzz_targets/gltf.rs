//! Fuzz the glTF reader (`.gltf` JSON and `.glb`): every input gives a mesh with in-range
//! indices and finite positions, or a clean error — never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(mesh) = axdeform::mesh::gltf::parse_gltf(std::path::Path::new("fuzz.glb"), data) {
        assert!(mesh.triangles.iter().flatten().all(|&i| (i as usize) < mesh.positions.len()));
        assert!(mesh.positions.iter().all(|p| p.is_finite()));
    }
});
