//! A rig bound to a rest mesh: what stays fixed while poses change.

use glam::DVec3;

use crate::bind::{BindStats, Binder, Binding};
use crate::curve::BSpline;
use crate::frames::FrameTable;
use crate::pose::hierarchy::{self, PosedCurve};
use crate::rig::Rig;

/// The rest state: rig, rest LCF tables and every vertex's axial coordinates.
pub struct BoundScene {
    /// The rig as bound.
    pub rig: Rig,
    /// The rest curves' LCF tables.
    pub rest_tables: Vec<FrameTable>,
    /// Every vertex's axial coordinates.
    pub bindings: Vec<Binding>,
    /// The rest mesh's positions.
    pub rest_positions: Vec<DVec3>,
    /// How the binding went.
    pub bind_stats: BindStats,
}

impl BoundScene {
    /// Binds `rest_positions` to the rig's rest curves (stage 1), after checking the rig
    /// ([`Rig::validate`]) and the positions (finite).
    pub fn bind(rig: Rig, rest_positions: Vec<DVec3>) -> Result<Self, crate::Error> {
        rig.validate()?;
        if let Some(i) = rest_positions.iter().position(|p| !p.is_finite()) {
            return Err(crate::Error::Usage {
                place: "BoundScene::bind".into(),
                message: format!("rest position {i} is not finite"),
            });
        }
        let rest_tables = hierarchy::rest_tables(&rig);
        let splines: Vec<BSpline> = rig.curves.iter().map(|c| c.rest.clone()).collect();
        let influence = rig.curves.iter().map(|c| c.influence).collect();
        let binder = Binder::new(&splines, &rest_tables, influence);
        let (bindings, bind_stats) = binder.bind_all(&rest_positions);
        Ok(Self { rig, rest_tables, bindings, rest_positions, bind_stats })
    }

    /// The same rest state (rest tables, bindings, rest positions) for another pose of the rig.
    #[must_use]
    pub fn clone_rest(&self) -> Self {
        Self {
            rig: self.rig.clone(),
            rest_tables: self.rest_tables.clone(),
            bindings: self.bindings.clone(),
            rest_positions: self.rest_positions.clone(),
            bind_stats: self.bind_stats,
        }
    }

    /// Resolves a pose of this rig (the rig itself, or one at an animation time): handles
    /// solved, effective posed curves and their LCF tables (stage 2, CPU). Fails only where a
    /// handle cannot be met (`Error::Pose`, naming it).
    pub fn pose(&self, posed_rig: &Rig) -> Result<(Vec<PosedCurve>, Vec<FrameTable>), crate::Error> {
        hierarchy::pose(posed_rig, &self.rest_tables)
    }

    /// Deformed positions on posed tables (stage 3, CPU).
    #[must_use]
    pub fn deform_cpu(&self, tables: &[FrameTable]) -> Vec<DVec3> {
        crate::deform::deform(&self.bindings, &self.rest_positions, tables)
    }
}

impl crate::detect::Detector {
    /// [`crate::detect::Detector::new`] for a bound scene with its rig's detection settings
    /// (defined here, beside the scene, so that `detect` needs nothing above it).
    #[must_use]
    pub fn of_scene(scene: &BoundScene, triangles: &[[u32; 3]]) -> Self {
        Self::new(scene.rig.detect, &scene.bindings, &scene.rest_positions, &scene.rest_tables, triangles)
    }
}
