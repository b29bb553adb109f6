//! `axdeform render --mesh MESH --png PICTURE`: a headless picture of any OBJ or PLY.

use std::path::Path;

use super::require_file;
use crate::error::Error;
use crate::gpu::GpuContext;

/// Renders a mesh file to a PNG (needs a GPU adapter; lavapipe is one).
pub fn run(mesh_path: &Path, png: &Path) -> Result<(), Error> {
    if png.extension().and_then(|e| e.to_str()).is_none_or(|e| !e.eq_ignore_ascii_case("png")) {
        return Err(Error::Usage { place: png.display().to_string(), message: "the picture must be a .png".into() });
    }
    require_file(mesh_path)?;
    let mesh = crate::mesh::read_mesh(mesh_path)?;
    let ctx = GpuContext::new()?;
    crate::render::render_png(&ctx, &mesh, None, &[], png)
}
