//! Loading a session before any window opens: the mesh, the rig (parsed and as JSON, for the
//! save that keeps what the file had), the script, the binding and the box to frame. Every
//! error here exits 2 with one line.

use std::path::Path;

use super::Session;
use crate::error::Error;
use crate::scene::BoundScene;
use crate::view::camera::framing_box;
use crate::view::edit::Edit;
use crate::view::{Options, save, script};

impl Session {
    /// Reads the mesh, the rig and the script and binds (all errors exit 2, before a window).
    pub fn load(options: &Options) -> Result<Self, Error> {
        crate::commands::require_file(&options.mesh)?;
        crate::commands::require_file(&options.rig)?;
        let mesh = crate::mesh::read_mesh(&options.mesh)?;
        let text = std::fs::read_to_string(&options.rig).map_err(|e| Error::io(&options.rig, e))?;
        let (rig, original) = save::parse_rig_document(&options.rig, &text)?;
        let script = match &options.script {
            Some(p) => Some(script::load(p)?.into()),
            None => None,
        };
        if let Some(p) = &options.save_rig {
            let parent = p.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
            if !parent.is_dir() {
                return Err(Error::Usage {
                    place: format!("--save-rig {}", p.display()),
                    message: format!("folder {} does not exist", parent.display()),
                });
            }
        }
        let scene = BoundScene::bind(rig.clone(), mesh.positions.clone())?;
        let edit = Edit::new(&scene)?;
        let (lo, hi) = framing_box(&mesh.positions, &edit.tables);
        Ok(Self {
            options: options.clone(),
            original,
            opened: rig,
            scene: std::sync::Arc::new(scene),
            triangles: std::sync::Arc::new(mesh.triangles),
            edit,
            script,
            bounds: (lo, hi),
        })
    }
}
