//! The GPU path: WGSL compute stages (`wgsl/`) run through wgpu, checked against the CPU
//! reference. [`context`] opens the device, [`pipelines`] builds the stages from their binding
//! lists, [`engine`] keeps a scene resident and poses it.

pub mod context;
pub mod engine;
pub mod pipelines;
pub mod shaders;
pub mod types;

pub use context::GpuContext;
pub use engine::GpuEngine;
