//! The `--report` JSON (DESIGN.md §4).

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;

use crate::error::Error;

/// What a run reports.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub backend: String,
    pub adapter: Option<String>,
    pub vertices: usize,
    pub faces: usize,
    pub curves: usize,
    /// Largest and mean Newton steps of the binding.
    pub bind_newton_steps_max: u32,
    pub bind_newton_steps_mean: f64,
    /// Detection results; null when `--detect` was not asked for.
    pub detection: Option<serde_json::Value>,
    /// Wall time per stage in milliseconds.
    pub timings_ms: BTreeMap<String, f64>,
    /// Anything the user should know (fallbacks taken, frame warnings).
    pub notes: Vec<String>,
}

/// Per-vertex colours with fold vertices orange (DESIGN.md §4), the rest the plain surface.
#[must_use]
pub fn fold_colors(vertices: usize, folds: &[u32]) -> Vec<[f32; 3]> {
    let mut c = vec![crate::render::SURFACE; vertices];
    for &i in folds {
        c[i as usize] = super::deform::FOLD;
    }
    c
}

/// The report's `detection` object. Only the local fold test exists: the overlap fields are
/// null, not empty, so nothing claims the surface is free of overlaps.
#[must_use]
pub fn detection_json(folds: &[u32], settings: &crate::rig::DetectSettings) -> serde_json::Value {
    serde_json::json!({
        "local": folds.len(),
        "fold_vertices": folds,
        "local_enabled": settings.local,
        "local_criterion": settings.local_criterion.name(),
        "global": null,
        "flagged_vertices": null,
        "density_warning": null,
    })
}

impl Report {
    /// A report of one posed scene (`detection` is filled in by callers that detect).
    #[must_use]
    pub fn of_scene(
        scene: &crate::scene::BoundScene,
        backend: String,
        adapter: Option<String>,
        faces: usize,
        timings_ms: BTreeMap<String, f64>,
        notes: Vec<String>,
    ) -> Self {
        Self {
            backend,
            adapter,
            vertices: scene.bindings.len(),
            faces,
            curves: scene.rig.curves.len(),
            bind_newton_steps_max: scene.bind_stats.max_iterations,
            bind_newton_steps_mean: scene.bind_stats.mean_iterations,
            detection: None,
            timings_ms,
            notes,
        }
    }

    /// Writes the report atomically.
    pub fn write(&self, path: &Path) -> Result<(), Error> {
        let text = serde_json::to_string_pretty(self).expect("report serializes");
        crate::mesh::write_atomically(path, |w| {
            use std::io::Write;
            w.write_all(text.as_bytes())?;
            w.write_all(b"\n")
        })
    }
}
