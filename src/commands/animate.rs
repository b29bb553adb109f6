//! `axdeform animate`: the rig's animation keyframes (docs/design.md §3) played at its fps, one posed
//! mesh per frame (and optionally a PNG), binding once and posing every frame.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::Backend;
use glam::DVec3;

use super::require_file;
use crate::error::Error;
use crate::gpu::GpuEngine;
use crate::mesh::{self, Mesh};
use crate::output::Outputs;
use crate::pose::hierarchy;
use crate::pose::load_rig;
use crate::posing::{fault_point, open_backend, picture_context, run_with_fallback};
use crate::rig::Rig;
use crate::scene::BoundScene;

/// Arguments of `animate`.
#[derive(Clone, Debug)]
pub struct AnimateArgs {
    /// The rest mesh.
    pub mesh: PathBuf,
    /// The rig with an `animation`.
    pub rig: PathBuf,
    /// Where the frames are written (`frame_0000.ply`, …).
    pub out_dir: PathBuf,
    /// Which path poses.
    pub backend: Backend,
    /// Also render each frame to a PNG beside it.
    pub png: bool,
    /// Also write `DIR/animation.glb`: the rest mesh with a morph target per kept frame.
    pub glb: bool,
    /// Keep every Nth frame in `animation.glb` (1: every frame).
    pub glb_every: usize,
    /// Draw a progress bar on stderr.
    pub progress: bool,
    /// Stop each frame at the contact ([`crate::prevent`]; also on with `detect.prevent`) and
    /// write `DIR/animation.json` with each frame's fraction.
    pub prevent: bool,
}

/// One frame's prevention, as `animation.json` lists it.
#[derive(Clone, Debug, serde::Serialize)]
pub struct FramePrevention {
    /// The frame's index.
    pub frame: usize,
    /// Its time (seconds).
    pub time: f64,
    /// What prevention did to its requested pose.
    #[serde(flatten)]
    pub prevented: crate::prevent::Prevented,
}

/// Number of frames an animation of `duration` seconds at `fps` plays: both ends included.
#[must_use]
pub fn frame_count(duration: f64, fps: f64) -> usize {
    (duration * fps + 1e-9).floor() as usize + 1
}

/// Plays the animation; returns the paths of the meshes written, in order.
pub fn run(args: &AnimateArgs) -> Result<Vec<PathBuf>, Error> {
    require_file(&args.mesh)?;
    require_file(&args.rig)?;
    let (rest, source) = mesh::read_mesh_with_source(&args.mesh)?;
    let rig = load_rig(&args.rig)?;
    let Some(animation) = rig.animation.clone() else {
        return Err(Error::Rig {
            file: args.rig.clone(),
            place: "animation".into(),
            message: "the rig has no animation to play (add animation.keyframes)".into(),
        });
    };
    if animation.keyframes.is_empty() {
        return Err(Error::Rig {
            file: args.rig.clone(),
            place: "animation.keyframes".into(),
            message: "no keyframes to play".into(),
        });
    }
    let frames = frame_count(rig.duration(), animation.fps);
    let mut notes = Vec::new();
    let ctx = open_backend(args.backend, &mut notes)?;
    // Pictures need wgpu's render pipeline whatever the backend (as in `deform`).
    let picture = if args.png { Some(picture_context(ctx.as_ref())?) } else { None };
    let base = BoundScene::bind(rig.clone(), rest.positions.clone())?;
    // Every frame's pose is resolved (handles solved) before any frame is written: per curve, no
    // vertex, cheap. A blend between keyframes that cannot be built or met is an error naming
    // the place and the time, with nothing on disk.
    let mut poses = Vec::with_capacity(frames);
    let mut resolved = Vec::with_capacity(frames);
    for i in 0..frames {
        let time = i as f64 / animation.fps;
        let at = rig.at_time(time).map_err(|e| at_frame(args, e, i, time))?;
        resolved.push(hierarchy::resolve(&at, &base.rest_tables).map_err(|e| at_frame(args, e, i, time))?);
        poses.push(at);
    }
    // Prevention: frame by frame, from the previous output frame (the rest before the first)
    // towards the frame's own pose, on the backend that poses.
    let prevention = if args.prevent || rig.detect.prevent {
        crate::prevent::check_flag(&rig, &args.rig)?;
        let first = crate::prevent::rest_pose(&rig, &base.rest_tables);
        let bar = progress_bar(args.progress, frames, 1);
        if args.progress {
            // The bar says how many frames were held back as it goes.
            let template = "prevent {bar:40} {pos}/{len} frames, {elapsed} elapsed {msg}";
            bar.set_style(indicatif::ProgressStyle::with_template(template).expect("progress template"));
        }
        let hold_back = |p: &mut crate::prevent::Preventer| -> Result<(Vec<Rig>, Vec<FramePrevention>), Error> {
            let (mut stopped, mut list) = (Vec::with_capacity(frames), Vec::with_capacity(frames));
            let mut held = 0;
            for (i, pose) in poses.iter().enumerate() {
                let time = i as f64 / animation.fps;
                let last = stopped.last().unwrap_or(&first);
                let (out, prevented) = p.stop_at_contact(&base, last, pose).map_err(|e| at_frame(args, e, i, time))?;
                if !prevented.requested_clean {
                    held += 1;
                    bar.set_message(format!(
                        "{held} held back at the contact (frame {i}: {:.3} of the way)",
                        prevented.fraction
                    ));
                }
                stopped.push(out);
                list.push(FramePrevention { frame: i, time, prevented });
                bar.inc(1);
            }
            bar.finish_and_clear();
            Ok((stopped, list))
        };
        let (stopped, list) = run_with_fallback(
            args.backend,
            ctx.as_ref(),
            &mut notes,
            |ctx| hold_back(&mut crate::prevent::Preventer::gpu(ctx, &base, &rest.triangles)?),
            || hold_back(&mut crate::prevent::Preventer::cpu(&base, &rest.triangles)),
        )?;
        // Frames held back pose their blend, not their keyframes: resolved again (the others are
        // the requested poses, resolved above).
        let mut held = 0;
        for f in list.iter().filter(|f| !f.prevented.requested_clean) {
            resolved[f.frame] = hierarchy::resolve(&stopped[f.frame], &base.rest_tables)
                .map_err(|e| at_frame(args, e, f.frame, f.time))?;
            held += 1;
        }
        if held > 0 {
            notes.push(format!("prevent: {held} of {frames} frames held back at the contact (animation.json)"));
        }
        poses = stopped;
        Some(list)
    } else {
        None
    };
    let run = |engine: Option<&GpuEngine>| -> Result<(Outputs, Vec<PathBuf>), Error> {
        let mut outputs = Outputs::new();
        outputs.make_folder(&args.out_dir)?;
        let bar = progress_bar(args.progress, frames, if picture.is_some() { 2 } else { 1 });
        // Every frame poses the one bound scene with that frame's rig.
        let place = |i: usize| -> Result<Mesh, Error> {
            let positions: Vec<DVec3> = match engine {
                Some(engine) => {
                    engine.pose(&resolved[i])?;
                    if let Some(ctx) = &ctx {
                        fault_point(ctx);
                    }
                    engine.read_positions()?.iter().map(|p| DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)).collect()
                }
                None => {
                    let (_, tables) = base.pose(&poses[i])?;
                    base.deform_cpu(&tables)
                }
            };
            if let Some(vertex) = positions.iter().position(|v| !v.is_finite()) {
                let backend = if engine.is_some() { "gpu" } else { "cpu" };
                return Err(Error::NonFinite { backend: backend.into(), vertex });
            }
            Ok(Mesh { positions, triangles: rest.triangles.clone() })
        };
        let mut written = Vec::with_capacity(frames);
        let mut baked = Vec::new();
        // One camera for the whole sequence: the union of every frame's picture bounds, so the
        // frames can be compared (a picture framed on itself zooms and drifts with the motion).
        let mut framing = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for i in 0..frames {
            let posed = place(i)?;
            let path = frame_path(&args.out_dir, i);
            mesh::stage_mesh(&mut outputs, &path, &posed, None)?;
            if args.glb && i % args.glb_every.max(1) == 0 {
                let normals = posed.vertex_normals();
                let time = i as f64 / animation.fps;
                baked.push(mesh::gltf::BakedFrame { time, positions: posed.positions.clone(), normals });
            }
            if picture.is_some() {
                let (lo, hi) = crate::render::bounds(&posed, &crate::render::scene_lines(&base, &poses[i], &posed)?);
                framing = (framing.0.min(lo), framing.1.max(hi));
            }
            written.push(path);
            bar.inc(1);
        }
        if let Some(ctx) = &picture {
            for (i, path) in written.iter().enumerate() {
                let posed = place(i)?;
                let png = path.with_extension("png");
                crate::render::stage_scene_png(&mut outputs, ctx, &base, &poses[i], &posed, None, Some(framing), &png)?;
                bar.inc(1);
            }
        }
        if args.glb {
            let rest_normals = rest.vertex_normals();
            // A mesh read from glTF keeps its document (materials, UVs, nodes); others get one.
            outputs.stage(&args.out_dir.join("animation.glb"), |w| match &source {
                Some(s) => mesh::gltf::write_animation_glb_like(w, s, &rest, &rest_normals, &baked),
                None => mesh::gltf::write_animation_glb(w, &rest, &rest_normals, &baked),
            })?;
        }
        if let Some(list) = &prevention {
            let json = serde_json::json!({
                "fps": animation.fps,
                "frames_held_back": list.iter().filter(|f| !f.prevented.requested_clean).count(),
                "frames": list,
            });
            outputs.stage(&args.out_dir.join("animation.json"), |w| {
                serde_json::to_writer_pretty(&mut *w, &json).map_err(std::io::Error::other)?;
                w.write_all(b"\n")
            })?;
        }
        bar.finish_and_clear();
        Ok((outputs, written))
    };
    let (outputs, written) = run_with_fallback(
        args.backend,
        ctx.as_ref(),
        &mut notes,
        |ctx| {
            // Bindings are uploaded once; each frame uploads only its posed curves.
            let engine = GpuEngine::from_parts(ctx, &rig, &base.bindings, &base.rest_positions)?;
            run(Some(&engine))
        },
        || run(None),
    )?;
    for n in &notes {
        eprintln!("axdeform: {n}");
    }
    outputs.commit()?;
    Ok(written)
}

/// A pose error at one frame, named with the rig file, the place and the time.
fn at_frame(args: &AnimateArgs, e: Error, i: usize, time: f64) -> Error {
    match e {
        Error::Pose { place, message } | Error::Invalid { place, message } => Error::Rig {
            file: args.rig.clone(),
            place: format!("{place} (animation frame {i}, time {time:.3} s)"),
            message,
        },
        other => other,
    }
}

fn progress_bar(show: bool, frames: usize, passes: usize) -> indicatif::ProgressBar {
    if !show {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::new((frames * passes) as u64);
    let template = if passes == 1 {
        "{bar:40} {pos}/{len} frames, {elapsed} elapsed, {eta} left"
    } else {
        "{bar:40} {pos}/{len} (meshes, then pictures), {elapsed} elapsed, {eta} left"
    };
    b.set_style(indicatif::ProgressStyle::with_template(template).expect("progress template"));
    b
}

/// Where the frames of `dir` are.
#[must_use]
pub fn frame_path(dir: &Path, i: usize) -> PathBuf {
    dir.join(format!("frame_{i:04}.ply"))
}
