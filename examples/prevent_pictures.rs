//! The pictures of README's *Prevention: stop at the contact*: the demo's tight U as asked (its
//! legs pass through each other, red) beside the same pose stopped at the contact; and the rod of
//! `examples/rod/tighten.json` tightening into a U, frames 2, 4, 6 and 8 without prevention (top)
//! and with it (bottom). Prints each stopped pose's fraction.
//!
//! Run: `cargo run --release --example prevent_pictures -- OUT_DIR` (needs a GPU adapter;
//! lavapipe works).

use std::error::Error;
use std::path::{Path, PathBuf};

use axdeform::BoundScene;
use axdeform::commands::report::detection_colors;
use axdeform::detect::Detector;
use axdeform::gpu::GpuContext;
use axdeform::mesh::{self, Mesh};
use axdeform::prevent::{Preventer, rest_pose};
use axdeform::render::{self, Shot};
use axdeform::rig::Rig;

/// A posed scene with its detection colours and lines.
fn shot(scene: &BoundScene, triangles: &[[u32; 3]], pose: &Rig) -> Result<Shot, Box<dyn Error>> {
    let (_, tables) = scene.pose(pose)?;
    let positions = scene.deform_cpu(&tables);
    let found = scene.detect_cpu(&Detector::of_scene(scene, triangles).unwrap(), &tables, &positions, None);
    let colors = detection_colors(positions.len(), &found);
    Ok(Shot::of_scene(scene, pose, Mesh { positions, triangles: triangles.to_vec() }, Some(colors))?)
}

/// Rows of shots as tiles of `w`×`h` into one PNG.
fn tiles(ctx: &GpuContext, rows: &[Vec<&Shot>], w: u32, h: u32, path: &Path) -> Result<(), Box<dyn Error>> {
    render::tiles_png(ctx, rows, w, h, path)?;
    println!("{}", path.display());
    Ok(())
}

fn main() -> Result<(), Box<dyn Error>> {
    let out = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "docs".into()));
    std::fs::create_dir_all(&out)?;
    let ctx = GpuContext::new()?;

    // The demo's tight U: as asked, and stopped at the contact (from the rest).
    let u =
        axdeform::scenes::detection_scenes().into_iter().find(|s| s.name == "u_rod_tight").expect("the demo has it");
    let rig = axdeform::pose::parse_rig(Path::new("u_rod_tight"), &u.rig_json)?;
    let scene = BoundScene::bind(rig, u.mesh.positions.clone())?;
    let from = rest_pose(&scene.rig, &scene.rest_tables);
    let (stopped, done) =
        Preventer::gpu(&ctx, &scene, &u.mesh.triangles)?.stop_at_contact(&scene, &from, &scene.rig)?;
    println!("u_rod_tight: stopped at fraction {} ({} steps)", done.fraction, done.steps);
    let (asked, held) = (shot(&scene, &u.mesh.triangles, &scene.rig)?, shot(&scene, &u.mesh.triangles, &stopped)?);
    tiles(&ctx, &[vec![&asked, &held]], 800, 600, &out.join("prevent_u.png"))?;

    // The rod tightening into a U, frame by frame: each frame from the previous output frame.
    let rod = mesh::read_mesh(Path::new("examples/rod/rod.obj"))?;
    let rig = axdeform::pose::load_rig(Path::new("examples/rod/tighten.json"))?;
    let scene = BoundScene::bind(rig.clone(), rod.positions.clone())?;
    let mut preventer = Preventer::gpu(&ctx, &scene, &rod.triangles)?;
    let (mut plain, mut prevented) = (Vec::new(), Vec::new());
    let mut last = rest_pose(&rig, &scene.rest_tables);
    for frame in 0..=8 {
        let asked = rig.at_time(f64::from(frame) / 8.0)?;
        let (pose, done) = preventer.stop_at_contact(&scene, &last, &asked)?;
        if !done.requested_clean {
            println!("tighten frame {frame}: held at fraction {}", done.fraction);
        }
        if frame % 2 == 0 && frame > 0 {
            plain.push(shot(&scene, &rod.triangles, &asked)?);
            prevented.push(shot(&scene, &rod.triangles, &pose)?);
        }
        last = pose;
    }
    tiles(&ctx, &[plain.iter().collect(), prevented.iter().collect()], 400, 300, &out.join("prevent_animation.png"))?;
    Ok(())
}
