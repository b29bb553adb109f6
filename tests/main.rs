//! Integration tests, one binary (STYLE.md §10).

mod common;

mod cli;
mod core_analytic;
mod demo;
mod gpu;
mod gpu_layout;
mod mesh_io;
mod rig_errors;
