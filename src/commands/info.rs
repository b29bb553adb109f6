//! `axdeform info`: the adapters wgpu sees, their limits, and which one axdeform would pick.

use crate::gpu::context::{describe, list_adapters};
use crate::gpu::engine::max_chunk_vertices;

/// The text `info` prints.
#[must_use]
pub fn report() -> String {
    let mut out = String::new();
    let adapters = list_adapters();
    if adapters.is_empty() {
        out.push_str("no GPU adapters (on Linux, lavapipe: apt-get install mesa-vulkan-drivers); --backend auto uses the CPU path\n");
    }
    for (info, limits) in &adapters {
        out += &format!("adapter: {}\n", describe(info));
        out += &format!("  driver: {} {}\n", info.driver, info.driver_info);
        out += &format!("  max_storage_buffer_binding_size: {} bytes\n", limits.max_storage_buffer_binding_size);
        out += &format!("  max_buffer_size: {} bytes\n", limits.max_buffer_size);
        out += &format!("  max_compute_workgroups_per_dimension: {}\n", limits.max_compute_workgroups_per_dimension);
        out += &format!("  max_compute_invocations_per_workgroup: {}\n", limits.max_compute_invocations_per_workgroup);
        out += &format!("  vertices per deform chunk: {}\n", max_chunk_vertices(limits));
    }
    match crate::gpu::GpuContext::new() {
        Ok(ctx) => out += &format!("selected: {}\n", ctx.adapter_name()),
        Err(e) => out += &format!("selected: none ({e})\n"),
    }
    // What `--backend auto` poses on here, and why (`posing::open_backend`'s own note).
    let mut notes = Vec::new();
    match crate::posing::open_backend(crate::posing::Backend::Auto, &mut notes) {
        Ok(Some(_)) => out += "auto poses on: gpu\n",
        Ok(None) => out += &format!("auto poses on: cpu-fast ({})\n", notes.join("; ")),
        Err(e) => out += &format!("auto poses on: none ({e})\n"),
    }
    out
}
