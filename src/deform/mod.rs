//! Stage 3, deform: rebuild every vertex from its axial coordinates on the posed LCFs.

pub mod along;
pub mod cpu;

pub use cpu::{deform, deform_vertex};
