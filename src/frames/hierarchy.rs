//! Posing a rig: curve hierarchies (thesis eq 19, DESIGN.md §2 "Hierarchy") and the posed LCF
//! tables of every curve.
//!
//! A child's pose is given in its parent's rest configuration. The rigid motion of the parent's
//! LCF at the attachment point, rest → pose, `x ↦ c_pose(t_a) + R·(x − c_rest(t_a))` with
//! `R = F_pose·F_restᵀ`, carries the child's pose control points and its `up`/`fallback`; the
//! child's own twist and scale then apply on top. The parent's LCF includes its twist, not its
//! scale. B-splines are affine invariant, so mapping control points maps the whole curve, and all
//! three frame methods commute with rotations: a child with no pose of its own moves rigidly.

use super::{FrameSettings, FrameTable};
use crate::curve::BSpline;
use crate::rig::Rig;

/// One curve as posed, before its frames are computed: what the GPU frames pass is given.
#[derive(Clone, Debug)]
pub struct PosedCurve {
    pub spline: BSpline,
    pub settings: FrameSettings,
}

/// Rest tables of every curve (untwisted, unscaled).
#[must_use]
pub fn rest_tables(rig: &Rig) -> Vec<FrameTable> {
    rig.curves.iter().map(|c| FrameTable::rest(&c.rest, rig.samples_per_curve, c.frames)).collect()
}

/// Resolves the hierarchy: each curve's effective posed spline and frame settings, plus the posed
/// tables (parents' tables are needed to place children, so both come out together).
#[must_use]
pub fn pose(rig: &Rig, rest: &[FrameTable]) -> (Vec<PosedCurve>, Vec<FrameTable>) {
    let (posed, tables) = walk(rig, rest, true);
    (posed, tables.into_iter().map(|t| t.expect("every curve tabled")).collect())
}

/// The effective posed curves only: what the GPU frames pass is given. Tables are built on the
/// CPU just for curves that have children (O(K) each), to place those children.
#[must_use]
pub fn resolve(rig: &Rig, rest: &[FrameTable]) -> Vec<PosedCurve> {
    walk(rig, rest, false).0
}

fn walk(rig: &Rig, rest: &[FrameTable], all_tables: bool) -> (Vec<PosedCurve>, Vec<Option<FrameTable>>) {
    let n = rig.curves.len();
    let is_parent: Vec<bool> =
        (0..n).map(|i| rig.curves.iter().any(|c| c.parent.is_some_and(|p| p.curve == i))).collect();
    let mut posed: Vec<Option<PosedCurve>> = vec![None; n];
    let mut tables: Vec<Option<FrameTable>> = vec![None; n];
    for i in rig.topological_order() {
        let c = &rig.curves[i];
        let pc = match c.parent {
            None => PosedCurve { spline: c.pose.clone(), settings: c.frames },
            Some(link) => {
                let parent_pose = tables[link.curve].as_ref().expect("parents come first and are tabled");
                let lp = parent_pose.lcf_at(link.t);
                let lr = rest[link.curve].lcf_at(link.t);
                let r = lp.frame.matrix() * lr.frame.matrix().transpose();
                let spline = c.pose.map_points(|x| lp.origin + r * (x - lr.origin));
                let settings = FrameSettings { up: r * c.frames.up, fallback: r * c.frames.fallback, ..c.frames };
                PosedCurve { spline, settings }
            }
        };
        if all_tables || is_parent[i] {
            tables[i] = Some(FrameTable::build(&pc.spline, rig.samples_per_curve, pc.settings, &c.twist, &c.scale));
        }
        posed[i] = Some(pc);
    }
    (posed.into_iter().map(|p| p.expect("every curve posed")).collect(), tables)
}
