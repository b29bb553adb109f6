//! What the viewer's 3D draw costs without a window (BENCHMARKS.md, *The viewer's frame*): the
//! scene posed once, then its mesh drawn by the viewer's renderer into a 1200 × 800 target (the
//! 3D view 900 × 800, as the viewer lays out its default window), each draw submitted alone.
//!
//! Run: `cargo run --release --example draw_costs -- [fish|tube] [away]` — the demo's fish (1,922
//! vertices) or a 100,000-vertex tube (400 rings of 250, bent): the median and the least of 120
//! draws. `away` turns the camera from the mesh (every triangle clipped): what the pass costs
//! with nothing to shade, its clear and store. `DRAW_PNG=path` writes the last frame.

use std::error::Error;
use std::time::Instant;

use axdeform::BoundScene;
use axdeform::gpu::GpuContext;
use axdeform::rig::parse_rig;
use axdeform::view::camera::{Camera, Rect, framing_box};
use axdeform::view::draw::{self, Colours};

const TUBE_RIG: &str = r#"{"version":1,"curves":[{"name":"rod","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]],
    "pose":{"control_points":[[0,0,0],[1,0.3,0],[2,0.5,0.2],[3,0.2,0.4]]}}]}"#;

fn main() -> Result<(), Box<dyn Error>> {
    let ctx = GpuContext::new()?;
    let name = std::env::args().nth(1).unwrap_or_else(|| "fish".into());
    let (mesh, rig_json) = if name == "tube" {
        (axdeform::shapes::tube(0.0, 3.0, 0.25, 400, 250), TUBE_RIG.to_owned())
    } else {
        let s = axdeform::scenes::demo_scenes().into_iter().find(|s| s.name == name).ok_or("no such demo scene")?;
        (s.mesh, s.rig_json)
    };
    let rig = parse_rig(std::path::Path::new(&name), &rig_json)?;
    let scene = BoundScene::bind(rig.clone(), mesh.positions.clone())?;
    let format = wgpu::TextureFormat::Bgra8Unorm;
    let (mut engine, mut renderer) = draw::engine_and_renderer(&ctx, format, &scene, &mesh.triangles)?;
    let (posed, tables) = scene.pose(&rig)?;
    engine.pose(&posed)?;
    let (lo, hi) = framing_box(&scene.rest_positions, &tables);
    let mut camera = Camera::framing(lo, hi, Rect { x: 0.0, y: 0.0, width: 900.0, height: 800.0 });
    let away = std::env::args().nth(2).is_some_and(|a| a == "away");
    if away {
        // From the same eye, the other way: the target mirrored through the eye, the view
        // direction reversed (yaw turned half round, pitch negated).
        let eye = camera.eye();
        camera.target = eye * 2.0 - camera.target;
        camera.yaw += std::f64::consts::PI;
        camera.pitch = -camera.pitch;
        assert!((camera.eye() - eye).length() < 1e-9 * camera.distance, "the eye stays put");
    }
    renderer.prepare(&camera, &[]);
    let texture = draw::copyable_target(&ctx, "draw_costs", format, (1200, 800));
    let target = texture.create_view(&Default::default());
    let mut times = Vec::new();
    for _ in 0..120 {
        let clock = Instant::now();
        engine.run(|e| {
            let pass = renderer.encode(
                e,
                &target,
                (1200, 800),
                &camera,
                engine.positions(),
                engine.normals(),
                engine.flags(),
                Colours::Plain,
            );
            drop(pass);
        })?;
        times.push(clock.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    let what = if away { "the camera turned away" } else { "draw" };
    println!(
        "{name}: {} vertices, {what} {:.3} ms (median of 120; least {:.3})",
        mesh.positions.len(),
        times[60],
        times[0]
    );
    if let Ok(path) = std::env::var("DRAW_PNG") {
        draw::write_png(&ctx, &texture, std::path::Path::new(&path))?;
    }
    Ok(())
}
