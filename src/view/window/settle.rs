//! Detection of a still pose, off the interactive path: its reads start once the pose stands
//! still and are polled between frames; where the CPU finishes it (a mesh too large for the
//! GPU's face passes) that runs on a thread, and the rest's contacts — built once, the first time
//! a pose has something to judge — are built on a thread when detection is turned on. No frame
//! waits for either: the live colours stay until the finished ones replace them.

use std::sync::{Arc, mpsc};

use glam::DVec3;
use serde_json::json;

use super::session_log::log;
use super::{Graphics, Model, Reads, Settled, Settling};
use crate::detect::Detector;
use crate::error::Error;
use crate::gpu::GpuEngine;
use crate::scene::BoundScene;

/// Prepares the engine's detection: true when it runs whole on the GPU.
pub(super) fn prepare_detection(engine: &mut GpuEngine, detector: &Detector) -> Result<bool, Error> {
    Ok(crate::posing::prepare_detection(engine, detector)?.is_none())
}

/// The scene's detector, its rest's contacts already being built on a thread of their own.
pub(super) fn new_detector(scene: &BoundScene, triangles: &[[u32; 3]]) -> Result<Arc<Detector>, Error> {
    let detector = Arc::new(Detector::of_scene(scene, triangles)?);
    let building = Arc::clone(&detector);
    std::thread::spawn(move || {
        building.rest_contacts();
    });
    Ok(detector)
}

/// Moves a still pose's detection on: starts its reads once, polls them, finishes when they
/// arrived (only if the pose is still the one read). Never blocks.
pub(super) fn settle(gfx: &mut Graphics, model: &mut Model) -> Result<(), Error> {
    let generation = model.session.edit.generation;
    let Some(d) = model.detector.clone().filter(|_| model.detect_on) else { return Ok(()) };
    let still = !model.pointer.busy();
    let done = model.settled.as_ref().is_some_and(|s| s.generation == generation);
    if gfx.settling.as_ref().is_some_and(|s| s.generation != generation) {
        gfx.settling = None;
    }
    if still && !done && gfx.settling.is_none() && gfx.uploaded == Some(generation) {
        let reads = if gfx.whole_detection {
            Reads::Whole(gfx.engine.read_detection_async()?)
        } else {
            Reads::Flags { flags: gfx.engine.read_flags_async(), positions: gfx.engine.read_positions_async() }
        };
        gfx.settling = Some(Settling { generation, reads });
        return Ok(());
    }
    let Some(s) = gfx.settling.take() else { return Ok(()) };
    let detection = match s.reads {
        Reads::Whole(pending) => {
            let Some(found) = pending.poll(&gfx.engine) else {
                gfx.settling = Some(Settling { generation, reads: Reads::Whole(pending) });
                return Ok(());
            };
            let found = found?;
            if found.rest_crossing_faces.is_some() && !gfx.engine.rest_zone_ready() {
                // The first pose with something to judge needs the rest's contacts left out.
                match d.rest_contacts_built() {
                    Some(rest) => {
                        // Built: hand them over and judge the pose again (the next frame
                        // records it anew; its reads start after).
                        gfx.engine.set_rest_contacts(rest)?;
                        gfx.uploaded = None;
                    }
                    None => gfx.settling = Some(Settling { generation, reads: Reads::Rest }),
                }
                return Ok(());
            }
            found
        }
        Reads::Rest => {
            if d.rest_contacts_built().is_some() {
                // Read again: the `Whole` arm hands them over.
                gfx.settling = None;
                gfx.uploaded = None;
            } else {
                gfx.settling = Some(Settling { generation, reads: Reads::Rest });
            }
            return Ok(());
        }
        Reads::Flags { flags, positions } => {
            let (Some(f), Some(p)) = (flags.poll(), positions.poll()) else {
                gfx.settling = Some(Settling { generation, reads: Reads::Flags { flags, positions } });
                return Ok(());
            };
            let (flags, positions) = (f?, p?);
            let positions: Vec<DVec3> =
                positions.iter().map(|p| DVec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))).collect();
            let (send, receive) = mpsc::channel();
            let finishing = Arc::clone(&d);
            std::thread::spawn(move || {
                let _ = send.send(finishing.finish(&flags, &positions));
            });
            gfx.settling = Some(Settling { generation, reads: Reads::Finishing(receive) });
            return Ok(());
        }
        Reads::Finishing(receive) => match receive.try_recv() {
            Ok(detection) => detection,
            Err(mpsc::TryRecvError::Empty) => {
                gfx.settling = Some(Settling { generation, reads: Reads::Finishing(receive) });
                return Ok(());
            }
            Err(mpsc::TryRecvError::Disconnected) => {
                return Err(Error::Gpu("the detection's finish stopped before its answer".into()));
            }
        },
    };
    gfx.renderer.set_settled(model.session.scene.rest_positions.len(), &detection.flagged, &detection.folds);
    if model.session.script.is_some() {
        log(
            json!({"detection": {"generation": generation, "flagged": detection.flagged.len(), "folds": detection.folds.len()}}),
        );
    }
    model.settled = Some(Settled { generation, detection });
    Ok(())
}
