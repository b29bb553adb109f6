//! What slide, keep length and blended curves cost a pose: a sheet of about N vertices between
//! the two arms of a Y (`tests/blend.rs`' scene, denser), posed by the Y's rig plain, with
//! `bind.blend` 0.6 (the vertices near the border follow both arms), with the right arm sliding
//! (every vertex of it moves along) and keeping its length; median milliseconds of a pose and
//! its read-back through `Deformer`, on the CPU reference and on the GPU, in one run.
//!
//! Run: `cargo run --release --example along_costs -- [N]` (default 1,000,000).

use std::sync::Arc;
use std::time::Instant;

use axdeform::glam::DVec3;
use axdeform::gpu::GpuContext;
use axdeform::mesh::Mesh;
use axdeform::{Backend, BoundScene, Deformer};

fn sheet(n: usize) -> Mesh {
    let side = (n as f64).sqrt().ceil() as usize;
    let (x0, x1, y0, y1) = (0.2, 2.0, -1.1, 1.1);
    let mut m = Mesh::default();
    for j in 0..side {
        for i in 0..side {
            let (u, v) = (i as f64 / (side - 1) as f64, j as f64 / (side - 1) as f64);
            m.positions.push(DVec3::new(x0 + (x1 - x0) * u, y0 + (y1 - y0) * v, 0.0));
        }
    }
    let at = |i: usize, j: usize| (j * side + i) as u32;
    for j in 0..side - 1 {
        for i in 0..side - 1 {
            m.triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            m.triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    m
}

fn rig(extra_bind: &str, right_extra: &str) -> String {
    format!(
        r#"{{"version":1,"bind":{{"blend":{extra_bind}}},"curves":[
        {{"name":"left","through_points":[[-2,0,0],[-1,0,0],[0,0,0],[1,0.5,0],[2,1,0]],"frames":{{"up":[0,0,1]}}}},
        {{"name":"right","through_points":[[0,0,0],[0.667,-0.333,0],[1.333,-0.667,0],[2,-1,0]],"frames":{{"up":[0,0,1]}},
          "pose":{{"through_points":[[0,0,0],[0.667,-0.333,-0.4],[1.333,-0.667,-0.8],[2,-1,-1.2]]}}{right_extra}}}]}}"#
    )
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let n: usize = std::env::args().nth(1).map_or(Ok(1_000_000), |a| a.parse())?;
    let mesh = sheet(n);
    let faces: Arc<[[u32; 3]]> = mesh.triangles.clone().into();
    let ctx = GpuContext::new().ok();
    println!("{} vertices; GPU: {}", mesh.positions.len(), ctx.as_ref().map_or("none".into(), |c| c.adapter_name()));
    let cases = [
        ("plain", rig("0", "")),
        ("blend 0.6", rig("0.6", "")),
        ("slide 0.1 (right arm)", rig("0", r#","slide":0.1"#)),
        ("keep length (right arm)", rig("0", r#","length":"keep""#)),
    ];
    let mut out = vec![0f32; 3 * mesh.positions.len()];
    for (name, json) in cases {
        let r = axdeform::rig::parse_rig(std::path::Path::new(name), &json)?;
        let clock = Instant::now();
        let scene = Arc::new(BoundScene::bind(r, mesh.positions.clone())?);
        let bind_ms = clock.elapsed().as_secs_f64() * 1e3;
        let mut row = format!("{name:<26} bind {bind_ms:8.1} ms, {:>7} blended", scene.blends.len());
        for (label, backend, c) in [("cpu", Backend::Cpu, None), ("gpu", Backend::Gpu, ctx.as_ref())] {
            if backend == Backend::Gpu && c.is_none() {
                continue;
            }
            let mut d = Deformer::new(backend, c, scene.clone(), faces.clone())?;
            let rows = bytemuck::cast_slice_mut::<f32, [f32; 3]>(&mut out);
            d.pose(&scene.rig)?;
            d.read_positions_into(rows)?;
            let times: Vec<f64> = (0..7)
                .map(|_| {
                    let clock = Instant::now();
                    d.pose(&scene.rig)
                        .and_then(|()| d.read_positions_into(rows))
                        .map(|()| clock.elapsed().as_secs_f64() * 1e3)
                })
                .collect::<Result<_, _>>()?;
            row.push_str(&format!(", {label} pose + read-back {:7.1} ms", median(times)));
        }
        println!("{row}");
    }
    Ok(())
}
