//! A rig at an instant → posed curves, between the rig and the frames stage (thesis §3.6.1,
//! eq 19): its LCF handles solved into control points and keys ([`handles`]), its hierarchy
//! carried ([`hierarchy`]). Per curve and per curve sample; never per vertex. What comes out,
//! [`hierarchy::PosedCurve`], is what both backends' frames passes take.

pub mod handles;
pub mod hierarchy;
pub mod local;

use std::path::Path;

use crate::error::Error;
use crate::rig::Rig;

/// Reads a rig file ([`crate::rig::load_rig`]) and solves its handles at its own pose and at
/// every keyframe that gives handles, so a handle that cannot be met is a load error naming its
/// JSON path (`rig.json: curves[0].handles[1].x: x runs along the tangent …`), not a failure
/// mid-run. What the commands load rigs with.
pub fn load_rig(path: &Path) -> Result<Rig, Error> {
    let rig = crate::rig::load_rig(path)?;
    check_rig(path, &rig)?;
    Ok(rig)
}

/// [`load_rig`] on a document in memory ([`crate::rig::parse_rig`], then the handles solved).
pub fn parse_rig(file: &Path, text: &str) -> Result<Rig, Error> {
    let rig = crate::rig::parse_rig(file, text)?;
    check_rig(file, &rig)?;
    Ok(rig)
}

/// Solves the handles of the rig's own pose and of every keyframe that gives handles, so a
/// handle that cannot be met is a load error naming its JSON path, not a failure mid-run.
/// (Blends between keyframes are solved when they are posed; `animate` names the time.)
pub fn check_rig(file: &Path, rig: &Rig) -> Result<(), Error> {
    if rig.curves.iter().all(|c| c.handles.is_empty()) {
        return Ok(());
    }
    let rest = hierarchy::rest_tables(rig);
    let named = |place: String, message: String| Error::Rig { file: file.to_owned(), place, message };
    hierarchy::resolve_handles(rig, &rest).map_err(|e| named(e.place(), e.error.message.clone()))?;
    for (j, key) in rig.animation.iter().flat_map(|a| a.keyframes.iter().enumerate()) {
        if !key.curves.iter().any(|(_, k)| k.handles.is_some()) {
            continue;
        }
        let at = rig.at_time(key.time).map_err(|e| match e {
            Error::Pose { place, message } => named(format!("{place} (at keyframe {j}, time {})", key.time), message),
            other => other,
        })?;
        hierarchy::resolve_handles(&at, &rest).map_err(|e| {
            let gives = key.curves.iter().any(|(ci, k)| *ci == e.curve && k.handles.is_some());
            let place = if gives {
                format!("animation.keyframes[{j}].curves.{}.{}", rig.curves[e.curve].name, e.error.place())
            } else {
                format!("{} (at keyframe {j}, time {})", e.place(), key.time)
            };
            named(place, e.error.message.clone())
        })?;
    }
    Ok(())
}

/// The LCFs of curve `curve` of `rig` at each of `ts` (in [0, 1]): posed (handles and hierarchy
/// solved, twist and scale applied), or the rest LCFs (untwisted, unscaled: what binding
/// measures u, v, w in) with `rest`. The frames `deform` places vertices with: the same tables,
/// evaluated by the same [`crate::frames::FrameTable::lcf_at`].
pub fn lcfs(rig: &Rig, curve: usize, ts: &[f64], rest: bool) -> Result<Vec<crate::frames::table::Lcf>, Error> {
    if curve >= rig.curves.len() {
        return Err(Error::Invalid {
            place: "pose::lcfs".into(),
            message: format!("curve {curve} of a rig of {} curves", rig.curves.len()),
        });
    }
    if let Some(bad) = ts.iter().find(|t| !(t.is_finite() && (0.0..=1.0).contains(*t))) {
        return Err(Error::Invalid { place: "t".into(), message: format!("t = {bad} is outside [0, 1]") });
    }
    let rest_tables = hierarchy::rest_tables(rig);
    let table = if rest {
        rest_tables.into_iter().nth(curve)
    } else {
        hierarchy::pose(rig, &rest_tables)?.1.into_iter().nth(curve)
    };
    let table = table.expect("a table a curve");
    Ok(ts.iter().map(|&t| table.lcf_at(t)).collect())
}
