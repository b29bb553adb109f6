//! Limits that the rig parser, the handle solve and the GPU engine all enforce: defined here, low
//! in the house, so that none of them imports another to learn them.

/// Most keys in one twist or scale set, handle keys included (`MAX_KEYS` in
/// `wgsl/frames_scan.wgsl`: the GPU scan solves a cubic key spline in workgroup arrays this long).
pub const MAX_KEYS: usize = 64;
