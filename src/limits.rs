//! Limits that the rig parser, the handle solve and the GPU engine all enforce: defined here, low
//! in the house, so that none of them imports another to learn them.

/// Most keys in one twist or scale set, handle keys included (the GPU scan solves a cubic key
/// spline in workgroup arrays this long; defined with the other WGSL-shared constants in
/// `src/constants.rs`).
pub const MAX_KEYS: usize = crate::constants::MAX_KEYS as usize;
