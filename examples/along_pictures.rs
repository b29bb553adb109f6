//! The pictures of README's *Slide, keep length and blended curves* (docs/rig.md): a rod slid
//! along an S track at three slide values; a rod on a curve drawn 1.5× longer, stretched and
//! with its length kept; the octopus's arm roots without and with blend, close up. Prints the
//! numbers each picture shows.
//!
//! Run: `cargo run --release --example along_pictures -- OUT_DIR` (needs a GPU adapter for the
//! pictures; lavapipe works).

use std::error::Error;
use std::path::{Path, PathBuf};

use axdeform::glam::DVec3;
use axdeform::gpu::GpuContext;
use axdeform::mesh::Mesh;
use axdeform::render::{self, Shot};
use axdeform::{BoundScene, shapes};

fn posed(mesh: &Mesh, json: &str) -> Result<(BoundScene, Mesh), Box<dyn Error>> {
    let scene = BoundScene::bind(axdeform::rig::parse_rig(Path::new("picture"), json)?, mesh.positions.clone())?;
    let (_, tables) = scene.pose(&scene.rig)?;
    let positions = scene.deform_cpu(&tables);
    Ok((scene, Mesh { positions, triangles: mesh.triangles.clone() }))
}

fn shot(mesh: &Mesh, json: &str) -> Result<Shot, Box<dyn Error>> {
    let (scene, posed) = posed(mesh, json)?;
    Ok(Shot::of_scene(&scene, &scene.rig, posed, None)?)
}

fn save(
    ctx: &GpuContext,
    rows: &[Vec<&Shot>],
    w: u32,
    h: u32,
    framing: Option<(DVec3, DVec3)>,
    path: &Path,
) -> Result<(), Box<dyn Error>> {
    let (width, height, rgba) = render::tiles_rgba(ctx, rows, w, h, framing)?;
    render::encode_png(std::io::BufWriter::new(std::fs::File::create(path)?), width, height, &rgba)?;
    println!("{}", path.display());
    Ok(())
}

fn main() -> Result<(), Box<dyn Error>> {
    let out = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "docs".into()));
    std::fs::create_dir_all(&out)?;
    let ctx = GpuContext::new()?;

    // A rod a quarter of its track's length, slid along an S (its length kept).
    let rod = shapes::tube(0.0, 1.2, 0.12, 48, 16);
    let track = |slide: f64| {
        format!(
            r#"{{"version":1,"curves":[{{"name":"track","frames":{{"up":[0,0,1]}},
            "through_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0],[5,0,0]],
            "pose":{{"through_points":[[0,0,0],[1,0.9,0],[2,1.2,0],[3,-0.2,0],[4,-1.2,0],[5,-0.9,0]]}},
            "length":"keep","slide":{slide}}}]}}"#
        )
    };
    let slides = [0.0, 0.35, 0.7];
    let shots: Vec<Shot> = slides.iter().map(|&s| shot(&rod, &track(s))).collect::<Result<_, _>>()?;
    save(&ctx, &[shots.iter().collect()], 420, 360, None, &out.join("slide_s.png"))?;
    println!("slide: {slides:?} of the track's arc length");

    // A rod on a curve drawn 1.5× longer: stretched with it, and kept at its own length.
    let rod = shapes::tube(0.0, 3.0, 0.15, 60, 16);
    let longer = |length: &str| {
        format!(
            r#"{{"version":1,"curves":[{{"name":"rod","frames":{{"up":[0,0,1]}},
            "control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]],
            "pose":{{"control_points":[[0,0,0],[1.5,0.6,0],[3,0.6,0],[4.4,0,0]]}},"length":"{length}"}}]}}"#
        )
    };
    let stretch = shot(&rod, &longer("stretch"))?;
    let keep = shot(&rod, &longer("keep"))?;
    save(&ctx, &[vec![&stretch, &keep]], 560, 320, None, &out.join("keep_stretch.png"))?;
    let (scene, _) = posed(&rod, &longer("keep"))?;
    let (_, tables) = scene.pose(&scene.rig)?;
    println!(
        "keep vs stretch: the posed curve is {:.2} long, the rod {:.2}",
        tables[0].length, scene.rest_tables[0].length
    );

    // The octopus's arm roots: without blend the head's and the arms' vertices near a root follow
    // one curve each and part; with blend they follow both and stay together.
    let o = axdeform::scenes::demo_scenes().into_iter().find(|s| s.name == "octopus").expect("the demo's octopus");
    let mut value: serde_json::Value = serde_json::from_str(&o.rig_json)?;
    let plain = shot(&o.mesh, &value.to_string())?;
    value["bind"] = serde_json::json!({"blend": 0.3});
    let blended_json = value.to_string();
    let blended = shot(&o.mesh, &blended_json)?;
    let (scene, _) = posed(&o.mesh, &blended_json)?;
    println!("blend 0.3: {} of {} vertices follow several curves", scene.blends.len(), o.mesh.positions.len());
    // Close up on arm0's root.
    let (_, tables) = scene.pose(&scene.rig)?;
    let root = tables[1].lcf_at(0.0).origin;
    let close = (root - DVec3::splat(0.55), root + DVec3::splat(0.55));
    save(&ctx, &[vec![&plain, &blended]], 520, 440, Some(close), &out.join("blend_octopus.png"))?;
    Ok(())
}
