//! What each of a pose's GPU dispatches costs, timed alone (BENCHMARKS.md, *The viewer's frame*),
//! and how far the GPU's positions are from the CPU reference's.
//!
//! Run: `cargo run --release --example pose_passes -- [SCENE]` — a demo scene's name (default
//! `fish`) or `bench` (the bench rod at 2,000 vertices): the median of 80 submissions of each of
//! the frames stage's dispatches, the stage, the deform and normals passes, and a whole pose
//! (upload included), each submitted alone and waited for.
//! `cargo run --release --example pose_passes -- gaps`: for every demo and detection scene, the
//! largest distance between a GPU and a CPU vertex as a fraction of the mesh's diagonal.

use std::error::Error;
use std::time::Instant;

use axdeform::BoundScene;
use axdeform::gpu::{GpuContext, GpuEngine};
use axdeform::rig::parse_rig;
use axdeform::scenes::Scene;
use glam::DVec3;

fn bound(s: &Scene) -> Result<(axdeform::rig::Rig, BoundScene), Box<dyn Error>> {
    let rig = parse_rig(std::path::Path::new(s.name), &s.rig_json)?;
    let scene = BoundScene::bind(rig.clone(), s.mesh.positions.clone())?;
    Ok((rig, scene))
}

fn gaps(ctx: &GpuContext) -> Result<(), Box<dyn Error>> {
    for s in axdeform::scenes::demo_scenes().into_iter().chain(axdeform::scenes::detection_scenes()) {
        let (rig, scene) = bound(&s)?;
        let mut engine = GpuEngine::new(ctx, &scene)?;
        let (posed, tables) = scene.pose(&rig)?;
        engine.pose(&posed)?;
        let gpu = engine.read_positions()?;
        let cpu = scene.deform_cpu(&tables);
        let (lo, hi) = cpu.iter().fold((DVec3::MAX, DVec3::MIN), |(a, b), p| (a.min(*p), b.max(*p)));
        let gap = cpu
            .iter()
            .zip(&gpu)
            .map(|(c, g)| (*c - DVec3::new(g[0].into(), g[1].into(), g[2].into())).length())
            .fold(0.0, f64::max);
        println!("{:20} {:.2e} of the diagonal", s.name, gap / (hi - lo).length());
    }
    Ok(())
}

fn main() -> Result<(), Box<dyn Error>> {
    let ctx = GpuContext::new()?;
    println!("adapter: {}", ctx.adapter_name());
    let name = std::env::args().nth(1).unwrap_or_else(|| "fish".into());
    if name == "gaps" {
        return gaps(&ctx);
    }
    let s = if name == "bench" {
        Scene {
            name: "bench",
            figure: "",
            mesh: axdeform::scenes::bench_tube(2000),
            rig_json: axdeform::scenes::bench_rig_json(1),
            intersecting: false,
        }
    } else {
        axdeform::scenes::demo_scenes().into_iter().find(|s| s.name == name).ok_or("no such demo scene")?
    };
    let (rig, scene) = bound(&s)?;
    let mut engine = GpuEngine::new(&ctx, &scene)?;
    engine.set_faces(&s.mesh.triangles)?;
    let (posed, _) = scene.pose(&rig)?;
    engine.pose(&posed)?;
    let time = |f: &dyn Fn(&mut wgpu::CommandEncoder)| -> Result<f64, Box<dyn Error>> {
        let mut v = Vec::new();
        for _ in 0..80 {
            let clock = Instant::now();
            engine.run(f)?;
            v.push(clock.elapsed().as_secs_f64() * 1e3);
        }
        v.sort_by(f64::total_cmp);
        Ok(v[v.len() / 2])
    };
    println!("{name}: {} vertices; medians of 80 submissions, each alone", s.mesh.positions.len());
    println!("  empty submission {:.3} ms", time(&|_| {})?);
    for (i, n) in ["frames (per sample)", "frames scan", "frames theta", "frames spans"].iter().enumerate() {
        println!("  {n} {:.3} ms", time(&|e| engine.encode_frames_passes(e, &[i]))?);
    }
    println!("  frames stage {:.3} ms", time(&|e| engine.encode_frames(e))?);
    println!("  deform {:.3} ms", time(&|e| engine.encode_deform(e))?);
    println!("  normals {:.3} ms", time(&|e| engine.encode_normals(e))?);
    // The whole pose re-uploads its curves, so it times `pose` itself (which waits, as `run` does).
    let mut whole = Vec::new();
    for _ in 0..80 {
        let clock = Instant::now();
        engine.pose(&posed)?;
        whole.push(clock.elapsed().as_secs_f64() * 1e3);
    }
    whole.sort_by(f64::total_cmp);
    println!("  whole pose, upload included {:.3} ms", whole[whole.len() / 2]);
    Ok(())
}
