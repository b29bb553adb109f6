//! Integration tests, one binary (docs/design.md §7).

mod common;

mod along;
mod blend;
mod built_in_code;
mod caches;
mod cli;
mod core_analytic;
mod degenerate;
mod demo;
mod detect_global;
mod detect_local;
mod detect_sweep;
mod docs_commands;
mod engine;
mod fuzz_parsers;
mod gltf;
mod gpu;
mod gpu_availability;
mod gpu_layout;
mod handles;
mod house;
mod mesh_io;
mod prevent;
mod reach;
mod reliability;
mod rig_errors;
mod rig_values;
mod view;
mod web;
