//! WGSL sources, assembled and validated by `build.rs` (one constant per compute stage).

include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
