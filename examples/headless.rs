//! A headless application, the README's library example verbatim (a test checks that they are
//! one and runs this): a mesh from arrays, a rig in code, the CPU reference's pose in one call,
//! the same pose on the GPU (or, without one, the fast CPU backend) read back as f64 and
//! compared, then detection.
//!
//! Run: `cargo run --release --example headless`.

use std::sync::Arc;

use axdeform::prelude::*;

fn main() -> Result<(), Error> {
    // A tube of radius 0.2 along +X, 0 to 3: 61 rings of 16 vertices.
    let (rings, around) = (61u32, 16u32);
    let mut positions = Vec::new();
    for i in 0..rings {
        for j in 0..around {
            let (x, a) =
                (3.0 * f64::from(i) / f64::from(rings - 1), std::f64::consts::TAU * f64::from(j) / f64::from(around));
            positions.push(DVec3::new(x, 0.2 * a.cos(), 0.2 * a.sin()));
        }
    }
    let mut triangles = Vec::new();
    for i in 0..rings - 1 {
        for j in 0..around {
            let (a, b) = (i * around + j, i * around + (j + 1) % around);
            triangles.push([a, a + around, b]);
            triangles.push([b, a + around, b + around]);
        }
    }
    let mesh = Mesh::new(positions, triangles)?; // checked: corners in range, positions finite

    // The rig in code: one straight curve along the tube; bound once, on the CPU.
    let points: Vec<DVec3> = (0..6).map(|i| DVec3::new(0.6 * f64::from(i), 0.0, 0.0)).collect();
    let rig = RigBuilder::new().curve(CurveBuilder::control_points("spine", &points)).build()?;
    let scene = Arc::new(BoundScene::bind(rig, mesh.positions.clone())?);

    // A pose: the middle lifted and turned 60°. A lone position handle moves the whole curve,
    // its ends included; the two end handles hold them where they are.
    let mut posed = scene.rig.clone();
    posed.curves[0].handles = vec![
        Handle::at(0.0).position(DVec3::ZERO),
        Handle::at(0.5).position(DVec3::new(1.5, 0.6, 0.0)).twist_degrees(60.0),
        Handle::at(1.0).position(DVec3::new(3.0, 0.0, 0.0)),
    ];

    // The CPU reference (f64), one call.
    let reference = scene.deform(&posed)?;

    // The same pose on the GPU, or on the fast CPU backend where none opens.
    let (backend, ctx) = match GpuContext::new() {
        Ok(ctx) => (Backend::Gpu, Some(ctx)),
        Err(e) => {
            println!("{e}: posing on the fast CPU backend");
            (Backend::CpuFast, None)
        }
    };
    let mut deformer = Deformer::new(backend, ctx.as_ref(), Arc::clone(&scene), mesh.triangles.clone().into())?;
    deformer.pose(&posed)?;
    let posed_positions = deformer.positions()?; // Vec<DVec3>, mesh order, whatever the backend
    let gap = reference.iter().zip(&posed_positions).map(|(a, b)| (*a - *b).length()).fold(0.0, f64::max);
    println!(
        "{} vertices on {}: largest distance from the CPU reference {:.1e} of the diagonal",
        reference.len(),
        deformer.backend_name(),
        gap / mesh.bbox_diagonal()
    );

    // The GPU engine itself, where an app records its own passes: resolve, pose, read back.
    if let Some(ctx) = &ctx {
        let mut engine = GpuEngine::new(ctx, &scene)?;
        engine.pose(&pose::hierarchy::resolve(&posed, &scene.rest_tables)?)?;
        let read = engine.read_positions_f64()?;
        println!("GpuEngine alike: {}", read == posed_positions);
    }

    // Detection on the backend that posed (this gentle bend runs into nothing).
    let found = deformer.detect()?;
    println!("flagged {} vertices, {} folded", found.flagged.len(), found.folds.len());
    Ok(())
}
