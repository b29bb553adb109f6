//! Loading a session before any window opens: the mesh, the rig (parsed and as JSON, for the
//! save that keeps what the file had), the script, the binding and the box to frame. Every
//! error here exits 2 with one line.

use std::path::Path;

use glam::DVec3;

use super::Session;
use crate::error::Error;
use crate::scene::BoundScene;
use crate::view::edit::Edit;
use crate::view::{Options, script};

impl Session {
    /// Reads the mesh, the rig and the script and binds (all errors exit 2, before a window).
    pub fn load(options: &Options) -> Result<Self, Error> {
        crate::commands::require_file(&options.mesh)?;
        crate::commands::require_file(&options.rig)?;
        let mesh = crate::mesh::read_mesh(&options.mesh)?;
        let text = std::fs::read_to_string(&options.rig).map_err(|e| Error::io(&options.rig, e))?;
        let rig = crate::pose::parse_rig(&options.rig, &text)?;
        let original: serde_json::Value = serde_json::from_str(&text).map_err(|e| Error::Rig {
            file: options.rig.clone(),
            place: format!("line {} column {}", e.line(), e.column()),
            message: e.to_string(),
        })?;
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
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for p in mesh.positions.iter().chain(edit.tables.iter().flat_map(|t| t.samples.iter().map(|s| &s.position))) {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        if !lo.is_finite() {
            (lo, hi) = (DVec3::splat(-1.0), DVec3::splat(1.0));
        }
        Ok(Self {
            options: options.clone(),
            original,
            opened: rig,
            scene,
            triangles: mesh.triangles,
            edit,
            script,
            bounds: (lo, hi),
        })
    }
}
