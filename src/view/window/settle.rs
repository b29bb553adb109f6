//! Detection of a still pose: its reads start once the pose stands still and finish
//! asynchronously; the finished colours replace the live ones.

use glam::DVec3;
use serde_json::json;

use super::session_log::log;
use super::{Graphics, Model, Reads, Settled, Settling};
use crate::detect::Detector;
use crate::error::Error;
use crate::gpu::GpuEngine;

/// Prepares the engine's detection: true when it runs whole on the GPU.
pub(super) fn prepare_detection(engine: &mut GpuEngine, detector: &Detector) -> Result<bool, Error> {
    Ok(crate::posing::prepare_detection(engine, detector)?.is_none())
}

/// Detection of a still pose: start the reads once, finish when both arrived (only if the pose
/// is still the one read).
pub(super) fn settle(gfx: &mut Graphics, model: &mut Model) -> Result<(), Error> {
    let generation = model.session.edit.generation;
    let Some(d) = model.detector.as_ref().filter(|_| model.detect_on) else { return Ok(()) };
    let still = model.gesture.is_none();
    let done = model.settled.as_ref().is_some_and(|s| s.generation == generation);
    if gfx.settling.as_ref().is_some_and(|s| s.generation != generation) {
        gfx.settling = None;
    }
    if still && !done && gfx.settling.is_none() {
        let reads = if gfx.whole_detection {
            Reads::Whole(gfx.engine.read_detection_async()?)
        } else {
            Reads::Flags { flags: gfx.engine.read_flags_async(), positions: gfx.engine.read_positions_async() }
        };
        gfx.settling = Some(Settling { generation, reads });
        return Ok(());
    }
    let Some(s) = &gfx.settling else { return Ok(()) };
    let detection = match &s.reads {
        Reads::Whole(pending) => {
            let Some(found) = pending.poll(&gfx.engine) else { return Ok(()) };
            let found = found?;
            if found.rest_crossing_faces.is_some() && !gfx.engine.rest_zone_ready() {
                // The first pose with something to judge: the rest's contacts, once (blocking).
                gfx.engine.read_detection_of(d)?
            } else {
                found
            }
        }
        Reads::Flags { flags, positions } => {
            let (Some(flags), Some(positions)) = (flags.poll(), positions.poll()) else { return Ok(()) };
            let positions: Vec<DVec3> =
                positions?.iter().map(|p| DVec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))).collect();
            d.finish(&flags?, &positions)
        }
    };
    gfx.settling = None;
    gfx.renderer.set_settled(model.session.scene.rest_positions.len(), &detection.flagged, &detection.folds);
    if model.session.script.is_some() {
        log(
            json!({"detection": {"generation": generation, "flagged": detection.flagged.len(), "folds": detection.folds.len()}}),
        );
    }
    model.settled = Some(Settled { generation, detection });
    Ok(())
}
