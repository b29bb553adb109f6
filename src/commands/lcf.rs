//! `axdeform lcf --rig RIG.json [--curve NAME] [--t 0,0.5,1] [--rest]`: the LCFs a rig poses, as
//! JSON, after its handles are solved — so a user can read the frame at a t before writing a
//! handle for it, and a script can check what a rig does. The frames are the ones `deform`
//! uses: the same posed tables, evaluated by the same `FrameTable::lcf_at`.

use std::path::PathBuf;

use serde::Serialize;

use super::require_file;
use crate::error::Error;
use crate::pose::hierarchy;
use crate::pose::load_rig;

/// Arguments of `lcf`.
#[derive(Clone, Debug, Default)]
pub struct LcfArgs {
    /// The rig file.
    pub rig: PathBuf,
    /// Only this curve (default: every curve).
    pub curve: Option<String>,
    /// Parameters to print (default: 0, 0.5, 1 and every handle's t).
    pub t: Option<Vec<f64>>,
    /// The rest LCFs instead (untwisted, unscaled: what binding measures u, v, w in).
    pub rest: bool,
}

/// The printed document.
#[derive(Clone, Debug, Serialize)]
pub struct LcfReport {
    /// `posed` or `rest`.
    pub pose: &'static str,
    /// One entry a curve.
    pub curves: Vec<CurveFrames>,
}

/// One curve's frames.
#[derive(Clone, Debug, Serialize)]
pub struct CurveFrames {
    /// The curve's name.
    pub name: String,
    /// Whether it is closed.
    pub closed: bool,
    /// The t of each of the curve's handles (their LCFs are among `frames` by default).
    pub handle_t: Vec<f64>,
    /// Each handle's reach `[a, b]` (null: the whole curve), in the order of `handle_t`.
    pub handle_reach: Vec<Option<[f64; 2]>>,
    /// The handle solve the curve uses (`least_change` or `smooth`) and its falloff.
    pub solve: &'static str,
    /// See `solve`.
    pub falloff: f64,
    /// Whether the frames outside the reaches are kept as before (every handle has a reach).
    pub local: bool,
    /// Distinct control points of the solved curve (more than the rig's where a reach needed
    /// the curve refined).
    pub control_points: usize,
    /// The LCFs asked for.
    pub frames: Vec<FrameJson>,
}

/// The LCF at one t.
#[derive(Clone, Debug, Serialize)]
pub struct FrameJson {
    /// The curve parameter.
    pub t: f64,
    /// c(t).
    pub origin: [f64; 3],
    /// The frame's x axis (twist applied).
    pub lx: [f64; 3],
    /// The frame's y axis (twist applied).
    pub ly: [f64; 3],
    /// The unit tangent.
    pub lz: [f64; 3],
    /// θ(t) in degrees: the twist keys' (handles' included) plus, on closed curves with carried
    /// frames, the closing spread.
    pub theta_degrees: f64,
    /// s(t), the scale of the radial offset.
    pub scale: f64,
    /// Arc length from t = 0.
    pub arc_length: f64,
}

/// Reads the rig, solves its pose and evaluates the asked LCFs.
pub fn run(args: &LcfArgs) -> Result<LcfReport, Error> {
    require_file(&args.rig)?;
    let rig = load_rig(&args.rig)?;
    if let Some(ts) = &args.t
        && let Some(bad) = ts.iter().find(|t| !(t.is_finite() && (0.0..=1.0).contains(*t)))
    {
        return Err(Error::Usage { place: "--t".into(), message: format!("t = {bad} is outside [0, 1]") });
    }
    let chosen: Vec<usize> = match &args.curve {
        Some(name) => vec![rig.curve_index(name).ok_or_else(|| Error::Usage {
            place: "--curve".into(),
            message: format!(
                "the rig has no curve `{name}` (it has {})",
                rig.curves.iter().map(|c| format!("`{}`", c.name)).collect::<Vec<_>>().join(", ")
            ),
        })?],
        None => (0..rig.curves.len()).collect(),
    };
    let rest = hierarchy::rest_tables(&rig);
    // `load_rig` has solved the rig's handles already, naming the file on failure.
    let (posed, posed_tables) = hierarchy::pose(&rig, &rest)?;
    let tables = if args.rest { rest } else { posed_tables };
    let curves = chosen
        .into_iter()
        .map(|i| {
            let c = &rig.curves[i];
            let handle_t: Vec<f64> = c.handles.iter().map(|h| h.t).collect();
            let ts = args.t.clone().unwrap_or_else(|| {
                let mut ts = vec![0.0, 0.5, 1.0];
                ts.extend(&handle_t);
                ts.sort_by(f64::total_cmp);
                ts.dedup();
                ts
            });
            let frames = ts
                .iter()
                .map(|&t| {
                    let l = tables[i].lcf_at(t);
                    FrameJson {
                        t,
                        origin: l.origin.to_array(),
                        lx: l.frame.x.to_array(),
                        ly: l.frame.y.to_array(),
                        lz: l.frame.z.to_array(),
                        theta_degrees: l.theta.to_degrees(),
                        scale: l.scale,
                        arc_length: l.arc_length,
                    }
                })
                .collect();
            CurveFrames {
                name: c.name.clone(),
                closed: c.closed,
                handle_reach: c.handles.iter().map(|h| h.reach.map(|(a, b)| [a, b])).collect(),
                solve: c.edit.solve.name(),
                falloff: c.edit.falloff,
                local: posed[i].local.is_some(),
                control_points: posed[i].spline.distinct_points().len(),
                handle_t,
                frames,
            }
        })
        .collect();
    Ok(LcfReport { pose: if args.rest { "rest" } else { "posed" }, curves })
}
