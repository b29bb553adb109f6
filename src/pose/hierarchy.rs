//! Posing a rig: LCF handles (thesis §3.6.1), curve hierarchies (thesis eq 19, docs/design.md §2
//! "Hierarchy") and the posed LCF tables of every curve.
//!
//! A child's pose is given in its parent's rest configuration. The rigid motion of the parent's
//! LCF at the attachment point, rest → pose, `x ↦ c_pose(t_a) + R·(x − c_rest(t_a))` with
//! `R = F_pose·F_restᵀ`, carries the child's pose control points and its `up`/`fallback`; the
//! child's own twist and scale then apply on top. The parent's LCF includes its twist, not its
//! scale. B-splines are affine invariant, so mapping control points maps the whole curve, and all
//! three frame methods commute with rotations: a child with no pose of its own moves rigidly.
//!
//! Handles are solved per curve in the walk's order, in world space: a parent's handles first
//! (they move its LCFs, and so its children), a child's after its parent carried it
//! ([`super::handles`]). What comes out, [`PosedCurve`], is the effective pose both backends
//! consume: the solved spline and the key sets with the handles' keys merged in.

use super::handles::{self, HandleError};
use super::local;
use crate::curve::BSpline;
use crate::error::Error;
use crate::frames::{Along, FrameMethod, FrameSettings, FrameTable, Keys, LocalKeys};
use crate::rig::{LengthMode, Rig};

/// One curve as posed, before its frames are computed: what the GPU frames pass is given.
#[derive(Clone, Debug)]
pub struct PosedCurve {
    /// The posed spline, handles solved.
    pub spline: BSpline,
    /// Its frame method, up and fallback.
    pub settings: FrameSettings,
    /// Twist keys in radians: the curve's own and its handles'.
    pub twist: Keys,
    /// Scale keys: the curve's own and its handles'.
    pub scale: Keys,
    /// The LCF samples the curve is tabled with (the rig's `samples_per_curve`).
    pub samples: usize,
    /// Where every handle has a reach: the key measure and the twist and scale corrections that
    /// keep the frames outside the reaches as they were (`crate::frames::local`); then `twist`
    /// and `scale` are the curve's own keys alone.
    pub local: Option<LocalKeys>,
    /// Where its vertices take their frames: the curve's slide at this pose and its length mode.
    pub along: Along,
}

impl PosedCurve {
    /// The curve's LCF table (the CPU frames stage for this curve).
    #[must_use]
    pub fn table(&self) -> FrameTable {
        let mut table = FrameTable::build_local(
            &self.spline,
            self.samples,
            self.settings,
            &self.twist,
            &self.scale,
            self.local.as_ref(),
        );
        table.along = self.along;
        table
    }
}

/// A curve whose handles cannot be met in this pose.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseError {
    /// Index into `Rig::curves`.
    pub curve: usize,
    /// Which handle and why.
    pub error: HandleError,
}

impl PoseError {
    /// The JSON path of the culprit: `curves[0].handles[1].x`.
    #[must_use]
    pub fn place(&self) -> String {
        format!("curves[{}].{}", self.curve, self.error.place())
    }

    /// As the crate's error, naming the curve (a rig value has no file to name).
    #[must_use]
    pub fn into_error(self, rig: &Rig) -> Error {
        Error::Pose {
            place: self.place(),
            message: format!("curve `{}`: {}", rig.curves[self.curve].name, self.error.message),
        }
    }
}

/// Rest tables of every curve (untwisted, unscaled).
#[must_use]
pub fn rest_tables(rig: &Rig) -> Vec<FrameTable> {
    rig.curves.iter().map(|c| FrameTable::rest(&c.rest, rig.samples_per_curve, c.frames)).collect()
}

/// Resolves handles and the hierarchy: each curve's effective posed spline, frame settings and
/// keys, plus the posed tables (parents' tables are needed to place children, so both come out
/// together).
pub fn pose(rig: &Rig, rest: &[FrameTable]) -> Result<(Vec<PosedCurve>, Vec<FrameTable>), Error> {
    check_inputs(rig, rest)?;
    let (posed, tables) = walk(rig, rest, true).map_err(|e| e.into_error(rig))?;
    Ok((posed, tables.into_iter().map(|t| t.expect("every curve tabled")).collect()))
}

/// The effective posed curves only: what the GPU frames pass is given. Tables are built on the
/// CPU just for curves that have children (O(K) each), to place those children, and for curves
/// with `x` handles (their keys are angles measured on the solved curve's frames).
pub fn resolve(rig: &Rig, rest: &[FrameTable]) -> Result<Vec<PosedCurve>, Error> {
    check_inputs(rig, rest)?;
    Ok(walk(rig, rest, false).map_err(|e| e.into_error(rig))?.0)
}

/// The rig is valid ([`Rig::validate`]) and `rest` has a table for each of its curves.
fn check_inputs(rig: &Rig, rest: &[FrameTable]) -> Result<(), Error> {
    rig.validate()?;
    if rest.len() != rig.curves.len() {
        return Err(Error::Invalid {
            place: "pose::hierarchy".into(),
            message: format!(
                "{} rest tables for a rig of {} curves (pass the scene's rest_tables)",
                rest.len(),
                rig.curves.len()
            ),
        });
    }
    Ok(())
}

/// [`resolve`] with the failing curve and handle as data (the rig parser names the JSON path);
/// for rigs the parser has validated.
pub(crate) fn resolve_handles(rig: &Rig, rest: &[FrameTable]) -> Result<Vec<PosedCurve>, PoseError> {
    Ok(walk(rig, rest, false)?.0)
}

fn walk(
    rig: &Rig,
    rest: &[FrameTable],
    all_tables: bool,
) -> Result<(Vec<PosedCurve>, Vec<Option<FrameTable>>), PoseError> {
    let n = rig.curves.len();
    let is_parent: Vec<bool> =
        (0..n).map(|i| rig.curves.iter().any(|c| c.parent.is_some_and(|p| p.curve == i))).collect();
    let mut posed: Vec<Option<PosedCurve>> = vec![None; n];
    let mut tables: Vec<Option<FrameTable>> = vec![None; n];
    for i in rig.topological_order() {
        let c = &rig.curves[i];
        let (carried, settings) = match c.parent {
            None => (c.pose.clone(), c.frames),
            Some(link) => {
                let parent_pose = tables[link.curve].as_ref().expect("parents come first and are tabled");
                let lp = parent_pose.lcf_at(link.t);
                let lr = rest[link.curve].lcf_at(link.t);
                let r = lp.frame.matrix() * lr.frame.matrix().transpose();
                let spline = c.pose.map_points(|x| lp.origin + r * (x - lr.origin));
                let settings = FrameSettings { up: r * c.frames.up, fallback: r * c.frames.fallback, ..c.frames };
                (spline, settings)
            }
        };
        let fail = |error| PoseError { curve: i, error };
        let spline = handles::solve_curve(&carried, &c.handles, &c.edit, rig.samples_per_curve).map_err(fail)?;
        let local =
            local::local_keys(&carried, &spline, settings, rig.samples_per_curve, &c.twist, &c.scale, &c.handles)
                .map_err(fail)?;
        let (twist, scale) = if local.is_some() {
            (c.twist.clone(), c.scale.clone())
        } else if c.handles.iter().any(|h| h.turn.is_some() || h.scale.is_some()) {
            let keyless = || FrameTable::rest(&spline, rig.samples_per_curve, settings);
            handles::merge_keys(keyless, &c.twist, &c.scale, &c.handles).map_err(fail)?
        } else {
            (c.twist.clone(), c.scale.clone())
        };
        let along = Along { slide: c.slide, keep: c.length == LengthMode::Keep };
        let pc = PosedCurve { spline, settings, twist, scale, samples: rig.samples_per_curve, local, along };
        if all_tables || is_parent[i] {
            tables[i] = Some(pc.table());
        }
        posed[i] = Some(pc);
    }
    Ok((posed.into_iter().map(|p| p.expect("every curve posed")).collect(), tables))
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
        if pc.settings.method != FrameMethod::NormalProjection {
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
