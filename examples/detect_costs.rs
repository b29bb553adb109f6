//! What detection costs on big meshes, per backend (BENCHMARKS.md, "Detection whole on the GPU"):
//! a generated tube of radius 0.25 and length 3 with near-square faces, posed two ways —
//!
//! - `bend`: a clean gentle bend under `exact: "all"` (every face pair tested);
//! - `hairpin`: the rod folded back onto itself under the default `exact: "candidates"`.
//!
//! For each, the CPU reference (`Detector::detect_cpu`) and the GPU engine (whole on the GPU):
//! the first pose (which builds the rest's contacts when it has something to judge) and the
//! same pose again (steady state), the GPU both with its result read back and without.
//!
//! Run: `cargo run --release --example detect_costs -- [bend|hairpin] [VERTICES]` (defaults:
//! both, 1,000,000; the bend uses half as many vertices, about a million triangles).
//! `DETECT_REPEAT=n` runs the GPU's pose n times more and prints each result (determinism).

use std::error::Error;
use std::time::Instant;

use axdeform::BoundScene;
use axdeform::detect::{Detection, Detector};
use axdeform::gpu::{GpuContext, GpuEngine};
use axdeform::pose::hierarchy;
use axdeform::rig::parse_rig;

fn rig(case: &str) -> String {
    let (pose, exact) = match case {
        "bend" => ("[[0,0,0],[1,0,0.1],[2,0,0.3],[3,0,0.6]]", "all"),
        _ => ("[[0,0,0],[1.4,0,0],[1.7,0,0.2],[1.4,0,0.4],[0,0,0.4]]", "candidates"),
    };
    let rest = if case == "bend" {
        "[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]"
    } else {
        "[[0,0,0],[0.75,0,0],[1.5,0,0],[2.25,0,0],[3,0,0]]"
    };
    format!(
        r#"{{"version":1,"detect":{{"exact":"{exact}"}},
        "curves":[{{"name":"rod","through_points":{rest},"pose":{{"through_points":{pose}}}}}]}}"#
    )
}

fn ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}

fn summary(d: &Detection) -> String {
    format!(
        "flagged {}, folds {}, crossing pairs {}, faces tested {}, rest pairs {:?}",
        d.flagged.len(),
        d.folds.len(),
        d.crossing_faces,
        d.exact_faces,
        d.rest_crossing_faces
    )
}

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let cases: Vec<&str> = match args.first().map(String::as_str) {
        Some(c @ ("bend" | "hairpin")) => vec![c],
        _ => vec!["bend", "hairpin"],
    };
    let vertices: usize = args.iter().find_map(|a| a.parse().ok()).unwrap_or(1_000_000);
    let ctx = GpuContext::new()?;
    println!("adapter: {}", ctx.adapter_name());
    for case in cases {
        let n = if case == "bend" { vertices / 2 } else { vertices };
        // Near-square faces: as many vertices around as the circumference holds at the rings'
        // spacing.
        let around = ((n as f64) * std::f64::consts::TAU * 0.25 / 3.0).sqrt().round() as usize;
        let mesh = axdeform::shapes::tube(0.0, 3.0, 0.25, n / around, around);
        let rig = parse_rig(std::path::Path::new("<detect_costs>"), &rig(case))?;
        let clock = Instant::now();
        let scene = BoundScene::bind(rig, mesh.positions.clone())?;
        let bind = ms(clock);
        let clock = Instant::now();
        let detector = Detector::of_scene(&scene, &mesh.triangles).unwrap();
        let setup = ms(clock);
        println!(
            "{case}: {} vertices, {} triangles; bind {bind:.0} ms, detection setup {setup:.0} ms",
            mesh.positions.len(),
            mesh.triangles.len()
        );
        let (_, tables) = scene.pose(&scene.rig)?;
        let positions = scene.deform_cpu(&tables);
        // The CPU reference: the first pose builds the rest's contacts if it needs them.
        let clock = Instant::now();
        let first = detector.detect_cpu(&scene.bindings, &tables, &positions);
        let cpu_first = ms(clock);
        let clock = Instant::now();
        let again = detector.detect_cpu(&scene.bindings, &tables, &positions);
        let cpu_again = ms(clock);
        assert_eq!(first, again);
        println!("  cpu: first pose {cpu_first:.0} ms, again {cpu_again:.0} ms; {}", summary(&again));
        // The GPU engine, with a detector of its own (so the rest's contacts are built anew).
        let detector = Detector::of_scene(&scene, &mesh.triangles).unwrap();
        let mut engine = GpuEngine::new(&ctx, &scene)?;
        engine.set_faces(&mesh.triangles)?;
        engine.set_detection(true, &scene.rig);
        let clock = Instant::now();
        engine.prepare_detection(&detector)?;
        let prepare = ms(clock);
        let posed = hierarchy::resolve(&scene.rig, &scene.rest_tables)?;
        engine.pose(&posed)?;
        let detect_pose = |engine: &mut GpuEngine| -> Result<(), Box<dyn Error>> {
            let (_, tables) = scene.pose(&scene.rig)?;
            engine.upload_detection(&detector.sections, &detector.broad_phase(&tables))?;
            engine.run(|e| engine.encode_detect(e))?;
            Ok(())
        };
        // Warm-up: the first dispatch of each pipeline compiles it on a software adapter.
        detect_pose(&mut engine)?;
        let clock = Instant::now();
        detect_pose(&mut engine)?;
        let found = engine.read_detection_of(&detector)?;
        let gpu_first = ms(clock);
        let clock = Instant::now();
        detect_pose(&mut engine)?;
        let gpu_run = ms(clock);
        let clock = Instant::now();
        let again = engine.read_detection()?;
        let gpu_read = ms(clock);
        // DETECT_REPEAT=n: the same pose n times more, each result summarized (determinism).
        let repeat: usize = std::env::var("DETECT_REPEAT").ok().and_then(|n| n.parse().ok()).unwrap_or(0);
        for _ in 0..repeat {
            detect_pose(&mut engine)?;
            println!("  repeat: {}", summary(&engine.read_detection()?));
        }
        if found != again {
            println!("  gpu first pose: {}", summary(&found));
        }
        println!(
            "  gpu: prepare {prepare:.0} ms; first pose {gpu_first:.0} ms (with the rest's contacts when needed); again {gpu_run:.0} ms on the GPU + {gpu_read:.0} ms to read the result; {}",
            summary(&again)
        );
    }
    Ok(())
}
