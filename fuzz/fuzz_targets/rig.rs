//! Fuzz the rig parser, and pose whatever parses: no input may panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(rig) = axdeform::pose::parse_rig(std::path::Path::new("fuzz.json"), &text) {
        let scene = axdeform::BoundScene::bind(rig.clone(), vec![axdeform::glam::DVec3::new(0.5, 0.1, 0.0)]);
        let (_, tables) = scene.pose(&rig).expect("a rig that parses poses");
        assert!(scene.deform_cpu(&tables).iter().all(|p| p.is_finite()));
    }
});
