//! The pictures of README's *Editing that stays where it is put*: the same handles solved by
//! `least_change` and by `smooth`, on the flat bar of §3.6.1 and on the fish whose tail a
//! viewer session dragged down and back (`examples/fish/tail_drag.json`), once over the whole
//! curve and once local (the viewer's default: the middle handle held, the tail's reach from it
//! to the end). Prints each picture's peak curvature and bending energy.
//!
//! Run: `cargo run --release --example edit_pictures -- OUT_DIR` (needs a GPU adapter for the
//! pictures; lavapipe works).

use std::error::Error;
use std::path::{Path, PathBuf};

use axdeform::BoundScene;
use axdeform::commands::demo;
use axdeform::glam::DVec3;
use axdeform::gpu::GpuContext;
use axdeform::mesh::{self, Mesh};
use axdeform::render;
use axdeform::rig::{Rig, Solve};

fn main() -> Result<(), Box<dyn Error>> {
    let out = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "docs".into()));
    std::fs::create_dir_all(&out)?;
    let ctx = GpuContext::new()?;
    let bar = demo::scenes().into_iter().find(|s| s.name == "bar_handles").expect("the demo has the bar");
    let bar_rig = axdeform::pose::parse_rig(Path::new("bar_handles"), &bar.rig_json)?;
    let fish = mesh::read_mesh(Path::new("examples/fish/fish.obj"))?;
    let drag = axdeform::pose::load_rig(Path::new("examples/fish/tail_drag.json"))?;
    let mut whole = drag.clone();
    for h in &mut whole.curves[0].handles {
        h.reach = None;
    }
    let jobs: [(&str, &Mesh, &Rig); 3] =
        [("bar", &bar.mesh, &bar_rig), ("fish_whole", &fish, &whole), ("fish_local", &fish, &drag)];
    println!("{:<34} {:>10} {:>14}", "picture", "peak κ", "Σκ²·ds");
    for (name, rest, rig) in jobs {
        let scene = BoundScene::bind(rig.clone(), rest.positions.clone())?;
        let mut shots = Vec::new();
        for solve in [Solve::LeastChange, Solve::Smooth] {
            let mut r = rig.clone();
            for c in &mut r.curves {
                c.edit.solve = solve;
            }
            let (_, tables) = scene.pose(&r)?;
            let posed = Mesh { positions: scene.deform_cpu(&tables), triangles: rest.triangles.clone() };
            let lines = render::scene_lines(&scene, &r, &posed)?;
            let t = &tables[0];
            let peak = t.samples.iter().map(|s| s.curvature).fold(0.0, f64::max);
            let energy: f64 =
                t.samples.windows(2).map(|w| w[0].curvature.powi(2) * (w[1].arc_length - w[0].arc_length)).sum();
            shots.push((solve, posed, lines, peak, energy));
        }
        // Both solves framed alike, so the pictures compare at one scale.
        let framing = shots
            .iter()
            .map(|s| render::bounds(&s.1, &s.2))
            .fold(None, |acc: Option<(DVec3, DVec3)>, b| Some(acc.map_or(b, |a| (a.0.min(b.0), a.1.max(b.1)))));
        for (solve, posed, lines, peak, energy) in shots {
            let path = out.join(format!("edit_{name}_{}.png", solve.name()));
            let mut outputs = axdeform::output::Outputs::new();
            render::stage_png(&mut outputs, &ctx, &posed, None, &lines, framing, &path)?;
            outputs.commit()?;
            println!("{:<34} {peak:>10.3} {energy:>14.3}", path.file_name().unwrap().to_string_lossy());
        }
    }
    Ok(())
}
