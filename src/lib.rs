//! # axdeform
//!
//! Axial deformation of triangle meshes along B-spline curves whose local coordinate frames (LCFs)
//! the user controls directly, after the MPhil thesis *Axial Deformation with Controllable Local Coordinate Frames*
//! (Chow Yuk Pui, CUHK 2010; equation numbers in
//! the docs are the thesis's). The pipeline, one module per stage:
//!
//! 1. [`bind`] — once per rest state, on the CPU: every vertex to axial coordinates (curve, t, u, v, w).
//! 2. [`pose`] — per pose, per curve: a rig's LCF handles solved into control points and keys,
//!    its hierarchy carried.
//! 3. [`frames`] — per pose: each posed curve's LCF table (position, frame, arc length, curvature),
//!    twist and scale keys.
//! 4. [`deform`] — per pose: every vertex rebuilt from its axial coordinates; then the normals
//!    and [`detect`].
//!
//! Each stage has a CPU reference in f64 (the modules above) and a WGSL twin under `wgsl/` run by
//! [`gpu`]; the CPU path is the judge of the GPU path. Below them: [`curve`] and [`mesh`]
//! (geometry and files), [`constants`] and [`limits`] (the numbers Rust and WGSL share), [`rig`]
//! (the rig value and its parser). Above them: [`scene`] (a rig bound to a mesh), [`posing`]
//! (a scene posed on the chosen backend, with the one fallback rule), [`prevent`] (a pose
//! that would run into itself stopped at the contact), [`render`] (pictures, and
//! draws straight from GPU buffers) and [`output`] (all-or-nothing files).
//!
//! An application embeds [`gpu::GpuEngine`] on its own device ([`gpu::GpuContext::from_device`];
//! `examples/embed.rs`). `commands` is the `axdeform` command line's (each command a function
//! the tests drive); `scenes` and `shapes` are the demo's and the tests' embedded scenes and
//! generated meshes, behind the `scenes` feature (on with `cli`): shared by the CLI, the page,
//! the benches and the tests, not a stable API, and out of an engine-only build.

// Every public item is documented: an undocumented one fails the build (CI's included).
#![deny(missing_docs)]

pub mod bind;
pub mod cache;
#[cfg(feature = "cli")]
pub mod commands;
pub mod constants;
pub mod curve;
pub mod deform;
pub mod detect;
pub mod error;
pub mod fast;
pub mod frames;
pub mod gpu;
pub mod limits;
pub mod mesh;
pub mod output;
pub mod pose;
pub mod posing;
pub mod prelude;
pub mod prevent;
pub mod render;
pub mod rig;
pub mod scene;
#[cfg(any(test, feature = "scenes"))]
pub mod scenes;
#[cfg(any(test, feature = "scenes"))]
pub mod shapes;
pub mod view;

pub use error::{Error, Result};
/// The vector types the API speaks (positions are `glam::DVec3`).
pub use glam;
pub use posing::{Backend, Deformer};
pub use scene::BoundScene;
/// The wgpu this crate is built on (its buffers, devices and encoders are this version's).
pub use wgpu;
