//! A rig bound to a rest mesh: what stays fixed while poses change.

use std::borrow::Cow;

use glam::DVec3;

use crate::bind::{BindStats, Binder, Binding, Blend};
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
    /// The vertices bound to several curves (`bind.blend`), by vertex (empty without a blend).
    pub blends: Vec<Blend>,
}

impl BoundScene {
    /// Binds `rest_positions` to the rig's rest curves (stage 1), after checking the rig
    /// ([`Rig::validate`]) and the positions (finite).
    pub fn bind(rig: Rig, rest_positions: Vec<DVec3>) -> Result<Self, crate::Error> {
        rig.validate()?;
        if let Some(i) = rest_positions.iter().position(|p| !p.is_finite()) {
            return Err(crate::Error::Invalid {
                place: format!("rest_positions[{i}]"),
                message: format!("{} is not finite", rest_positions[i]),
            });
        }
        let rest_tables = hierarchy::rest_tables(&rig);
        let splines: Vec<BSpline> = rig.curves.iter().map(|c| c.rest.clone()).collect();
        let influence = rig.curves.iter().map(|c| c.influence).collect();
        let binder = Binder::new(&splines, &rest_tables, influence);
        let (bindings, blends, bind_stats) = if rig.bind.blend > 0.0 {
            binder.bind_all_blended(&rest_positions, rig.bind.blend)
        } else {
            let (b, stats) = binder.bind_all(&rest_positions);
            (b, Vec::new(), stats)
        };
        Ok(Self { rig, rest_tables, bindings, rest_positions, bind_stats, blends })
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
            blends: self.blends.clone(),
        }
    }

    /// Resolves a pose of this rig (the rig itself, or one at an animation time): handles
    /// solved, effective posed curves and their LCF tables (stage 2, CPU). Fails only where a
    /// handle cannot be met (`Error::Pose`, naming it).
    pub fn pose(&self, posed_rig: &Rig) -> Result<(Vec<PosedCurve>, Vec<FrameTable>), crate::Error> {
        hierarchy::pose(posed_rig, &self.rest_tables)
    }

    /// The whole CPU reference pose in one call: [`BoundScene::pose`] (handles, hierarchy, LCF
    /// tables), then [`BoundScene::deform_cpu`] — the deformed positions of `posed_rig`, in
    /// mesh order, in f64 (what [`crate::gpu::GpuEngine::read_positions_f64`] compares with).
    pub fn deform(&self, posed_rig: &Rig) -> Result<Vec<DVec3>, crate::Error> {
        let (_, tables) = self.pose(posed_rig)?;
        Ok(self.deform_cpu(&tables))
    }

    /// Deformed positions on posed tables (stage 3, CPU): each vertex at its frame where its
    /// curve's slide and length put it, blended over its curves where it is bound to several.
    #[must_use]
    pub fn deform_cpu(&self, tables: &[FrameTable]) -> Vec<DVec3> {
        let mut out = crate::deform::deform(&self.posed_bindings(tables), &self.rest_positions, tables);
        self.blend_into(&mut out, tables);
        out
    }

    /// [`BoundScene::deform_cpu`] with every vertex's fold measure (of its binding to its nearest
    /// curve) from the same LCF evaluation: the CPU twin of the deform pass with detection on.
    #[must_use]
    pub fn deform_cpu_measuring(
        &self,
        tables: &[FrameTable],
        criterion: crate::rig::LocalCriterion,
    ) -> (Vec<DVec3>, Vec<f64>) {
        let bindings = self.posed_bindings(tables);
        let (mut out, measures) =
            crate::deform::cpu::deform_measuring(&bindings, &self.rest_positions, tables, criterion);
        self.blend_into(&mut out, tables);
        (out, measures)
    }

    /// Each vertex's turn from its rest LCF to its posed LCF on `tables` (R = posed · restᵀ, as a
    /// unit quaternion): what carries a direction attached to the surface — a glTF `TANGENT` —
    /// along with the mesh (exact for the axial map's rotation; it leaves out the bend's and the
    /// scale's shear). A vertex in an influence zone turns by its weight's share (slerp from
    /// none); a blended vertex by its first curve's.
    #[must_use]
    pub fn vertex_rotations(&self, tables: &[FrameTable]) -> Vec<glam::DQuat> {
        use rayon::prelude::*;
        let posed = self.posed_bindings(tables);
        let frame = |f: &crate::frames::Frame| glam::DMat3::from_cols(f.x, f.y, f.z);
        self.bindings
            .par_iter()
            .zip(posed.par_iter())
            .map(|(rest, now)| {
                let c = rest.curve as usize;
                let (a, b) = (self.rest_tables[c].lcf_at(rest.t), tables[c].lcf_at(now.t));
                let turn = glam::DQuat::from_mat3(&(frame(&b.frame) * frame(&a.frame).transpose())).normalize();
                if rest.weight >= 1.0 { turn } else { glam::DQuat::IDENTITY.slerp(turn, rest.weight.max(0.0)) }
            })
            .collect()
    }

    /// Whether a pose on `tables` takes some vertex's frame elsewhere than at its bound t
    /// (a curve's slide or keep length, [`crate::deform::along`]).
    #[must_use]
    pub fn moves_along(tables: &[FrameTable]) -> bool {
        tables.iter().any(|t| t.along.moves())
    }

    /// The bindings a pose on `tables` places vertices by: the bound ones, or each moved along
    /// its curve where the curve slides or keeps its length ([`crate::deform::along`]).
    #[must_use]
    pub fn posed_bindings(&self, tables: &[FrameTable]) -> Cow<'_, [Binding]> {
        if Self::moves_along(tables) {
            Cow::Owned(crate::deform::along::along_all(&self.bindings, &self.rest_tables, tables))
        } else {
            Cow::Borrowed(&self.bindings)
        }
    }

    /// Blended vertices placed: Σ wᵢ·pᵢ over their curves (each part moved along its own curve).
    fn blend_into(&self, out: &mut [DVec3], tables: &[FrameTable]) {
        for blend in &self.blends {
            let rest = self.rest_positions[blend.vertex as usize];
            out[blend.vertex as usize] = blend
                .each()
                .map(|(b, w)| {
                    let c = b.curve as usize;
                    let b = crate::deform::along::along(b, &self.rest_tables[c], &tables[c]);
                    crate::deform::deform_vertex(&b, rest, tables) * w
                })
                .sum();
        }
    }

    /// The bindings detection judges a pose on `tables` by: the pose's ([`BoundScene::posed_bindings`]),
    /// with every blended vertex left out of the per-vertex overlap test as the thesis leaves
    /// influence-zone vertices out (its weight below 1: it is on no one curve's axial map). The
    /// fold test still measures it on its nearest curve, and the exact face passes and the
    /// inside test see it where it is, as every vertex.
    #[must_use]
    pub fn detection_bindings(&self, tables: Option<&[FrameTable]>) -> Cow<'_, [Binding]> {
        let posed = match tables {
            Some(t) => self.posed_bindings(t),
            None => Cow::Borrowed(&self.bindings[..]),
        };
        if self.blends.is_empty() {
            return posed;
        }
        let mut out = posed.into_owned();
        for blend in &self.blends {
            let b = &mut out[blend.vertex as usize];
            b.weight = b.weight.min(blend.weights[0]);
        }
        Cow::Owned(out)
    }

    /// Detection on the CPU for a pose on `tables` with `positions` (and the fold measures of
    /// [`BoundScene::deform_cpu_measuring`] where taken): with [`BoundScene::detection_bindings`],
    /// and the sections measured again where the pose moves vertices along their curves.
    #[must_use]
    pub fn detect_cpu(
        &self,
        detector: &crate::detect::Detector,
        tables: &[FrameTable],
        positions: &[DVec3],
        measures: Option<&[f64]>,
    ) -> crate::detect::Detection {
        let bindings = self.detection_bindings(Some(tables));
        if Self::moves_along(tables) {
            detector.detect_cpu_along(&bindings, &self.rest_tables, tables, positions, measures)
        } else {
            detector.detect_cpu_measured(&bindings, tables, positions, measures)
        }
    }
}

impl crate::detect::Detector {
    /// [`crate::detect::Detector::new`] for a bound scene with its rig's detection settings
    /// (defined here, beside the scene, so that `detect` needs nothing above it).
    pub fn of_scene(scene: &BoundScene, triangles: &[[u32; 3]]) -> Result<Self, crate::Error> {
        Self::new(
            scene.rig.detect,
            &scene.detection_bindings(None),
            &scene.rest_positions,
            &scene.rest_tables,
            triangles,
        )
    }
}
