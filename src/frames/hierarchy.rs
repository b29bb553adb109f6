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

/// Below this sin(angle between tangent and `up`) a normal-projection frame is near eq 9's
/// singularity: it turns fast there, and f32 cannot follow it (~1e-4 errors at 1e-3).
pub const NEAR_UP: f64 = 0.02;

/// Warnings about frames the user may not want: normal-projection curves whose posed tangent
/// comes within ~1° of `up` (the frame spins or takes the fallback there). One line per curve.
#[must_use]
pub fn frame_warnings(rig: &Rig, posed: &[PosedCurve], tables: &[FrameTable]) -> Vec<String> {
    let mut out = Vec::new();
    for ((c, pc), table) in rig.curves.iter().zip(posed).zip(tables) {
        if pc.settings.method != super::FrameMethod::NormalProjection {
            continue;
        }
        let up = pc.settings.up.normalize();
        let worst = table
            .samples
            .iter()
            .map(|s| (s.t, (up - s.frame.z * up.dot(s.frame.z)).length()))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((t, sin)) = worst.filter(|w| w.1 < NEAR_UP) {
            out.push(format!(
                "curve `{}`: the tangent comes within {:.2}° of `up` near t = {t:.3}; normal-projection frames spin or take the fallback there (set frames.up, or use rotation_minimizing)",
                c.name,
                sin.asin().to_degrees()
            ));
        }
    }
    out
}
