//! The `--report` JSON (docs/design.md §4).

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;

use crate::detect::Detection;
use crate::error::Error;

/// What a run reports.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// `cpu` or `gpu`.
    pub backend: String,
    /// The GPU adapter's name (None on the CPU path).
    pub adapter: Option<String>,
    /// Vertices of the mesh.
    pub vertices: usize,
    /// Faces of the mesh.
    pub faces: usize,
    /// Curves of the rig.
    pub curves: usize,
    /// Largest and mean Newton steps of the binding.
    pub bind_newton_steps_max: u32,
    /// See `bind_newton_steps_max`.
    pub bind_newton_steps_mean: f64,
    /// Detection results; null when `--detect` was not asked for.
    pub detection: Option<serde_json::Value>,
    /// What prevention did (`--prevent` or `detect.prevent`); absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub prevent: Option<crate::prevent::Prevented>,
    /// Wall time per stage in milliseconds.
    pub timings_ms: BTreeMap<String, f64>,
    /// Anything the user should know (fallbacks taken, frame warnings).
    pub notes: Vec<String>,
}

/// Per-vertex colours: vertices in self-intersecting regions red, fold-only vertices orange
/// (docs/design.md §4), the rest the plain surface ([`Detection::colors`]).
#[must_use]
pub fn detection_colors(vertices: usize, found: &Detection) -> Vec<[f32; 3]> {
    found.colors(vertices)
}

/// The eq 34 mesh-density warning for a posed mesh of `scene`, as the report's one line.
#[must_use]
pub fn density_note(
    scene: &crate::scene::BoundScene,
    tables: &[crate::frames::FrameTable],
    posed: &crate::mesh::Mesh,
) -> Option<String> {
    let names: Vec<String> = scene.rig.curves.iter().map(|c| c.name.clone()).collect();
    crate::detect::surface::density_warning(&scene.bindings, tables, &posed.positions, &posed.triangles)
        .map(|w| w.message(&names))
}

/// The report's `detection` object (docs/design.md §4).
#[must_use]
pub fn detection_json(
    found: &Detection,
    settings: &crate::rig::DetectSettings,
    density_warning: Option<&str>,
) -> serde_json::Value {
    serde_json::json!({
        "local": found.folds.len(),
        "global": found.flagged.len(),
        "flagged_vertices": found.flagged,
        "fold_vertices": found.folds,
        "overlap_vertices": found.overlaps.len(),
        "unconfirmed_vertices": found.unconfirmed,
        "near_vertices": found.near,
        "crossing_face_pairs": found.crossing_faces,
        "rest_crossing_faces": found.rest_crossing_faces,
        "exact": found.exact.name(),
        "exact_faces_tested": found.exact_faces,
        "exact_note": match found.exact {
            crate::rig::ExactMode::Candidates => Some(format!(
                "the exact face pass tested only the {} faces within two rings of vertices the per-vertex tests flagged or found near a contact; crossings none of them hints at are not seen (detect.exact: \"all\" tests every face pair)",
                found.exact_faces
            )),
            crate::rig::ExactMode::All => None,
        },
        "local_enabled": settings.local,
        "global_enabled": settings.global,
        "local_criterion": settings.local_criterion.name(),
        "global_criterion": settings.global_criterion.name(),
        "density_warning": density_warning,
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
            prevent: None,
            timings_ms,
            notes,
        }
    }

    /// Writes the report atomically.
    pub fn write(&self, path: &Path) -> Result<(), Error> {
        let mut outputs = crate::output::Outputs::new();
        self.stage(&mut outputs, path)?;
        outputs.commit()
    }

    /// [`Report::write`] as one output of a run that writes several, all or none.
    pub fn stage(&self, outputs: &mut crate::output::Outputs, path: &Path) -> Result<(), Error> {
        let text = serde_json::to_string_pretty(self).expect("report serializes");
        outputs.stage(path, |w| {
            use std::io::Write;
            w.write_all(text.as_bytes())?;
            w.write_all(b"\n")
        })
    }
}
