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
    /// Also write a PC2 point cache of the frames written (`crate::cache::pc2`).
    pub pc2: Option<PathBuf>,
    /// Also write a USD text layer of the frames written (`crate::cache::usd`).
    pub usd: Option<PathBuf>,
    /// Only frames A..=B (numbered as in the whole run): each is what the whole run writes for
    /// it, so a farm splits a bake into ranges (`None`: every frame).
    pub frames: Option<(usize, usize)>,
}

/// `A..B` (both included) as `animate --frames` takes it.
pub fn parse_frame_range(text: &str) -> Result<(usize, usize), Error> {
    let bad = |message: String| Error::Usage { place: "--frames".into(), message };
    let (a, b) = text.split_once("..").ok_or_else(|| bad(format!("`{text}` is not a range A..B (both included)")))?;
    let number =
        |s: &str| s.trim().parse::<usize>().map_err(|_| bad(format!("`{s}` in `{text}` is not a frame number")));
    let (a, b) = (number(a)?, number(b)?);
    if a > b {
        return Err(bad(format!("the range {a}..{b} runs backwards")));
    }
    Ok((a, b))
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
    let (first_out, last_out) = args.frames.unwrap_or((0, frames - 1));
    if last_out >= frames {
        return Err(Error::Usage {
            place: "--frames".into(),
            message: format!(
                "frame {last_out} is past the animation's last, {} ({frames} frames at {} fps)",
                frames - 1,
                animation.fps
            ),
        });
    }
    let prevent = args.prevent || rig.detect.prevent;
    // Frames posed: those written, and with prevention every frame before them too (each frame
    // is held back from the one before, so a range starts where the whole run does).
    let first_posed = if prevent { 0 } else { first_out };
    let mut notes = Vec::new();
    let ctx = open_backend(args.backend, &mut notes)?;
    // Pictures need wgpu's render pipeline whatever the backend (as in `deform`).
    let picture = if args.png { Some(picture_context(ctx.as_ref())?) } else { None };
    let base = BoundScene::bind(rig.clone(), rest.positions.clone())?;
    // Every frame's pose is resolved (handles solved) before any frame is written: per curve, no
    // vertex, cheap. A blend between keyframes that cannot be built or met is an error naming
    // the place and the time, with nothing on disk.
    // Frame i is `poses[i - first_posed]`.
    let mut poses = Vec::with_capacity(last_out + 1 - first_posed);
    let mut resolved = Vec::with_capacity(last_out + 1 - first_posed);
    for i in first_posed..=last_out {
        let time = i as f64 / animation.fps;
        let at = rig.at_time(time).map_err(|e| at_frame(args, e, i, time))?;
        resolved.push(hierarchy::resolve(&at, &base.rest_tables).map_err(|e| at_frame(args, e, i, time))?);
        poses.push(at);
    }
    // Prevention: frame by frame, from the previous output frame (the rest before the first)
    // towards the frame's own pose, on the backend that poses.
    let prevention = if prevent {
        crate::prevent::check_flag(&rig, &args.rig)?;
        let first = crate::prevent::rest_pose(&rig, &base.rest_tables);
        let bar = progress_bar(args.progress, last_out + 1, 1);
        if args.progress {
            // The bar says how many frames were held back as it goes.
            let template = "prevent {bar:40} {pos}/{len} frames, {elapsed} elapsed {msg}";
            bar.set_style(indicatif::ProgressStyle::with_template(template).expect("progress template"));
        }
        let hold_back = |p: &mut crate::prevent::Preventer| -> Result<(Vec<Rig>, Vec<FramePrevention>), Error> {
            let (mut stopped, mut list) = (Vec::with_capacity(last_out + 1), Vec::with_capacity(last_out + 1));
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
            // Prevention's host path is the reference (its detection runs there whatever poses).
            Backend::Cpu,
            |ctx| hold_back(&mut crate::prevent::Preventer::gpu(ctx, &base, &rest.triangles)?),
            || hold_back(&mut crate::prevent::Preventer::cpu(&base, &rest.triangles)?),
        )?;
        // Frames held back pose their blend, not their keyframes: resolved again (the others are
        // the requested poses, resolved above).
        let mut held = 0;
        for f in list.iter().filter(|f| !f.prevented.requested_clean) {
            resolved[f.frame - first_posed] = hierarchy::resolve(&stopped[f.frame], &base.rest_tables)
                .map_err(|e| at_frame(args, e, f.frame, f.time))?;
            held += 1;
        }
        if held > 0 {
            notes.push(format!("prevent: {held} of {} frames held back at the contact (animation.json)", last_out + 1));
        }
        poses = stopped;
        // The list of the frames written.
        Some(list.into_iter().filter(|f| f.frame >= first_out).collect::<Vec<_>>())
    } else {
        None
    };
    let run = |poser: Poser| -> Result<(Outputs, Vec<PathBuf>), Error> {
        let mut outputs = Outputs::new();
        outputs.make_folder(&args.out_dir)?;
        let count = last_out - first_out + 1;
        let bar = progress_bar(args.progress, count, if picture.is_some() { 2 } else { 1 });
        // Every frame poses the one bound scene with that frame's rig.
        let place = |i: usize| -> Result<Mesh, Error> {
            let widen = |p: &[[f32; 3]]| p.iter().map(|p| glam::Vec3::from_array(*p).as_dvec3()).collect();
            let positions: Vec<DVec3> = match &poser {
                Poser::Gpu(engine) => {
                    let mut engine = engine.borrow_mut();
                    engine.pose(&resolved[i - first_posed])?;
                    if let Some(ctx) = &ctx {
                        fault_point(ctx);
                    }
                    widen(&engine.read_positions()?)
                }
                Poser::Fast(fast) => {
                    let (_, tables) = base.pose(&poses[i - first_posed])?;
                    widen(&fast.pose(&base, &tables, None).positions)
                }
                Poser::Reference => {
                    let (_, tables) = base.pose(&poses[i - first_posed])?;
                    base.deform_cpu(&tables)
                }
            };
            if let Some(vertex) = positions.iter().position(|v| !v.is_finite()) {
                return Err(Error::NonFinite { backend: poser.name().into(), vertex });
            }
            Ok(Mesh { positions, triangles: rest.triangles.clone() })
        };
        let mut written = Vec::with_capacity(count);
        let mut baked = Vec::new();
        // The point caches, written frame after frame as the meshes are.
        let mut pc2 = match &args.pc2 {
            Some(path) => {
                let staged = outputs.open(path)?;
                let vertices = rest.positions.len();
                let writer = crate::cache::pc2::Pc2Writer::new(staged, vertices, first_out as f64, count as u32)
                    .map_err(|e| Error::io(path, e))?;
                Some((writer, path))
            }
            None => None,
        };
        // One camera for the whole sequence: the union of every frame's picture bounds, so the
        // frames can be compared (a picture framed on itself zooms and drifts with the motion).
        let mut framing = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        let mut usd = match &args.usd {
            Some(path) => {
                let stage = crate::cache::usd::UsdStage {
                    start_frame: first_out,
                    end_frame: last_out,
                    fps: animation.fps,
                    meters_per_unit: 1.0,
                };
                let staged = outputs.open(path)?;
                let writer =
                    crate::cache::usd::UsdWriter::new(staged, path, stage, rest.positions.len(), &rest.triangles)
                        .map_err(|e| Error::io(path, e))?;
                Some((writer, path))
            }
            None => None,
        };
        for i in first_out..=last_out {
            let posed = place(i)?;
            let path = frame_path(&args.out_dir, i);
            mesh::stage_mesh(&mut outputs, &path, &posed, None)?;
            let normals = (args.glb || usd.is_some()).then(|| posed.vertex_normals());
            if args.glb && i % args.glb_every.max(1) == 0 {
                let time = i as f64 / animation.fps;
                let normals = normals.clone().expect("computed for the bake");
                baked.push(mesh::gltf::BakedFrame { time, positions: posed.positions.clone(), normals });
            }
            if let Some((w, path)) = &mut pc2 {
                w.sample(&posed.positions).map_err(|e| Error::io(*path, e))?;
            }
            if let (Some((w, path)), Some(normals)) = (&mut usd, &normals) {
                w.frame(i, &posed.positions, normals).map_err(|e| Error::io(*path, e))?;
            }
            if picture.is_some() {
                let pose = &poses[i - first_posed];
                let (lo, hi) = crate::render::bounds(&posed, &crate::render::scene_lines(&base, pose, &posed)?);
                framing = (framing.0.min(lo), framing.1.max(hi));
            }
            written.push(path);
            bar.inc(1);
        }
        if let Some((w, path)) = pc2 {
            w.finish().map_err(|e| Error::io(path, e))?.finish()?;
        }
        if let Some((w, path)) = usd {
            w.finish().map_err(|e| Error::io(path, e))?.finish()?;
        }
        if let Some(ctx) = &picture {
            for (i, path) in (first_out..).zip(&written) {
                let posed = place(i)?;
                let png = path.with_extension("png");
                let pose = &poses[i - first_posed];
                crate::render::stage_scene_png(&mut outputs, ctx, &base, pose, &posed, None, Some(framing), &png)?;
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
        args.backend.host(),
        |ctx| {
            // Bindings are uploaded once; each frame uploads only its posed curves.
            let engine = GpuEngine::new(ctx, &base)?;
            run(Poser::Gpu(Box::new(std::cell::RefCell::new(engine))))
        },
        || match args.backend.host() {
            Backend::CpuFast => run(Poser::Fast(&crate::fast::FastDeformer::new(&base, &rest.triangles)?)),
            _ => run(Poser::Reference),
        },
    )?;
    for n in &notes {
        eprintln!("axdeform: {n}");
    }
    outputs.commit()?;
    Ok(written)
}

/// What poses the frames: the GPU engine, the fast CPU backend, or the f64 reference.
enum Poser<'a> {
    Gpu(Box<std::cell::RefCell<GpuEngine>>),
    Fast(&'a crate::fast::FastDeformer),
    Reference,
}

impl Poser<'_> {
    fn name(&self) -> &'static str {
        match self {
            Self::Gpu(_) => "gpu",
            Self::Fast(_) => "cpu-fast",
            Self::Reference => "cpu",
        }
    }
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
