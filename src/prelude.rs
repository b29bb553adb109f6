//! What an application needs to bind, pose and read a mesh, in one `use`:
//! `use axdeform::prelude::*;`.
//!
//! The pose functions, by the step each is (every later one runs the earlier ones it needs):
//!
//! | function | step | gives |
//! |---|---|---|
//! | [`pose::hierarchy::resolve`] | 2: handles solved, hierarchy carried (per curve) | posed curves |
//! | [`BoundScene::pose`] | 2 + 3: …and each posed curve's LCF table | posed curves, tables |
//! | [`BoundScene::deform`] | 2 + 3 + 4 on the CPU reference, one call | positions (f64) |
//! | [`GpuEngine::pose`] | 3 + 4 on the GPU, from resolved curves | positions in its buffers |
//! | [`Deformer::pose`] | 2 + 3 + 4 on the chosen [`Backend`], with the fallback rule | read by `positions()` |
//!
//! [`pose::hierarchy::resolve`]: crate::pose::hierarchy::resolve

pub use crate::detect::{Detection, Detector};
pub use crate::error::Error;
pub use crate::frames::FrameMethod;
pub use crate::gpu::{GpuContext, GpuEngine};
pub use crate::mesh::Mesh;
pub use crate::pose;
pub use crate::posing::{Backend, Deformer};
pub use crate::rig::{CurveBuilder, Handle, Rig, RigBuilder, parse_rig};
pub use crate::scene::BoundScene;
pub use glam::DVec3;
