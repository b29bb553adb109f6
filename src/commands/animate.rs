//! `axdeform animate`: the rig's animation keyframes (DESIGN.md §3) played at its fps, one posed
//! mesh per frame (and optionally a PNG), binding once and posing every frame.

use std::path::{Path, PathBuf};

use super::Backend;
use glam::DVec3;

use super::deform::open_backend;
use super::require_file;
use crate::error::Error;
use crate::frames::hierarchy;
use crate::gpu::GpuEngine;
use crate::mesh::{self, Mesh};
use crate::rig::load_rig;
use crate::scene::BoundScene;

/// Arguments of `animate`.
#[derive(Clone, Debug)]
pub struct AnimateArgs {
    pub mesh: PathBuf,
    pub rig: PathBuf,
    pub out_dir: PathBuf,
    pub backend: Backend,
    pub png: bool,
    /// Draw a progress bar on stderr.
    pub progress: bool,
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
    let rest = mesh::read_mesh(&args.mesh)?;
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
    std::fs::create_dir_all(&args.out_dir).map_err(|e| Error::io(&args.out_dir, e))?;
    let frames = frame_count(rig.duration(), animation.fps);
    let mut notes = Vec::new();
    let ctx = open_backend(args.backend, &mut notes)?;
    for n in &notes {
        eprintln!("axdeform: {n}");
    }
    if args.png && ctx.is_none() {
        return Err(Error::NoAdapter("--png needs a GPU adapter for the render pipeline".into()));
    }
    let base = BoundScene::bind(rig.clone(), rest.positions.clone());
    // Every frame's handles are solved before any frame is written (per curve, no vertex: cheap),
    // so a blend between keyframes that no curve can meet is an error naming the handle and the
    // time, with nothing on disk.
    let with_handles = rig.curves.iter().any(|c| !c.handles.is_empty());
    for i in (0..frames).filter(|_| with_handles) {
        let time = i as f64 / animation.fps;
        if let Err(Error::Pose { place, message }) = hierarchy::resolve(&rig.at_time(time), &base.rest_tables) {
            return Err(Error::Rig {
                file: args.rig.clone(),
                place: format!("{place} (animation frame {i}, time {time:.3} s)"),
                message,
            });
        }
    }
    let bar = if args.progress {
        let b = indicatif::ProgressBar::new(frames as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} frames, {elapsed} elapsed, {eta} left")
                .expect("progress template"),
        );
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    let mut written = Vec::with_capacity(frames);
    // Bindings are uploaded once; each frame uploads only its posed curves.
    let engine = match &ctx {
        Some(ctx) => Some(GpuEngine::new(ctx, &rig, &base.bindings, &base.rest_positions)?),
        None => None,
    };
    for i in 0..frames {
        let time = i as f64 / animation.fps;
        let scene = BoundScene { rig: rig.at_time(time), ..base.clone_rest() };
        let positions: Vec<DVec3> = match &engine {
            Some(engine) => {
                engine.pose(&hierarchy::resolve(&scene.rig, &scene.rest_tables)?)?;
                engine.read_positions()?.iter().map(|p| DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)).collect()
            }
            None => {
                let (_, tables) = scene.pose(&scene.rig)?;
                scene.deform_cpu(&tables)
            }
        };
        let posed = Mesh { positions, triangles: rest.triangles.clone() };
        let path = args.out_dir.join(format!("frame_{i:04}.ply"));
        mesh::write_mesh(&path, &posed, None)?;
        if args.png {
            let ctx = ctx.as_ref().expect("checked above");
            super::demo::render_scene(ctx, &scene, &posed, None, &path.with_extension("png"))?;
        }
        written.push(path);
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(written)
}

/// Where the frames of `dir` are.
#[must_use]
pub fn frame_path(dir: &Path, i: usize) -> PathBuf {
    dir.join(format!("frame_{i:04}.ply"))
}
