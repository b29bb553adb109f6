//! `axdeform deform`: one rest mesh, one rig, one posed output mesh.

use std::path::PathBuf;
use std::time::Instant;

use glam::DVec3;

use super::report::Report;
use super::{Backend, require_file};
use crate::error::Error;
use crate::mesh::{self, Mesh};
use crate::rig::load_rig;
use crate::scene::BoundScene;

/// Arguments of `deform`.
#[derive(Clone, Debug)]
pub struct DeformArgs {
    pub mesh: PathBuf,
    pub rig: PathBuf,
    pub out: PathBuf,
    pub backend: Backend,
    pub report: Option<PathBuf>,
}

/// What a deform run produced.
pub struct DeformOutcome {
    pub mesh: Mesh,
    pub report: Report,
}

/// Runs the whole job: read, bind, pose, deform, write. Nothing is written unless every step
/// before the writes succeeded.
pub fn run(args: &DeformArgs) -> Result<DeformOutcome, Error> {
    let mut timings = std::collections::BTreeMap::new();
    mesh::check_output_path(&args.out)?;
    require_file(&args.mesh)?;
    require_file(&args.rig)?;
    let clock = Instant::now();
    let rest = mesh::read_mesh(&args.mesh)?;
    let rig = load_rig(&args.rig)?;
    timings.insert("read".to_owned(), ms(clock));

    let clock = Instant::now();
    let scene = BoundScene::bind(rig, rest.positions.clone());
    timings.insert("bind".to_owned(), ms(clock));

    let mut notes = Vec::new();
    let (backend_name, adapter, positions) = match args.backend {
        Backend::Cpu | Backend::Auto => {
            if args.backend == Backend::Auto {
                notes.push("backend auto: using the CPU reference path".to_owned());
            }
            let clock = Instant::now();
            let (_, tables) = scene.pose(&scene.rig);
            timings.insert("frames".to_owned(), ms(clock));
            let clock = Instant::now();
            let p = scene.deform_cpu(&tables);
            timings.insert("deform".to_owned(), ms(clock));
            ("cpu".to_owned(), None, p)
        }
        Backend::Gpu => return Err(Error::NoAdapter("this build has no GPU path yet".into())),
    };
    let out_mesh = Mesh { positions, triangles: rest.triangles.clone() };
    check_finite(&out_mesh.positions)?;
    let report = Report {
        backend: backend_name,
        adapter,
        vertices: out_mesh.positions.len(),
        faces: out_mesh.triangles.len(),
        curves: scene.rig.curves.len(),
        bind_newton_steps_max: scene.bind_stats.max_iterations,
        bind_newton_steps_mean: scene.bind_stats.mean_iterations,
        detection: None,
        timings_ms: timings,
        notes,
    };
    mesh::write_mesh(&args.out, &out_mesh, None)?;
    if let Some(path) = &args.report {
        report.write(path)?;
    }
    Ok(DeformOutcome { mesh: out_mesh, report })
}

fn ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}

fn check_finite(p: &[DVec3]) -> Result<(), Error> {
    match p.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(Error::Gpu(format!("deformed vertex {i} is not finite"))),
        None => Ok(()),
    }
}
