//! Baked animation out as the point caches pipelines read (`animate --pc2`, `--usd`): every
//! frame's posed positions, written frame after frame as the animation plays, so a long bake
//! never holds more than one frame.
//!
//! - [`pc2`]: the `POINTCACHE2` format of 3ds Max, read by Blender's Mesh Cache modifier,
//!   Houdini and Maya importers.
//! - [`usd`]: a USD text layer (`.usda`) with one `Mesh` whose `points` and `normals` carry one
//!   time sample a frame, read by every modern pipeline (`usd-core`'s `pxr.Usd` in the tests).
//!
//! Both number frames as the run does (`frame_NNNN`), so a range of frames (`animate --frames
//! A..B`) writes a cache starting at frame A with the same samples the whole run has there.

pub mod pc2;
pub mod usd;

/// Positions narrowed to f32 as every output writes them (the PLY frames too): the same numbers.
pub fn f32_triples(v: &[glam::DVec3]) -> impl Iterator<Item = [f32; 3]> + '_ {
    v.iter().map(|p| p.as_vec3().to_array())
}
