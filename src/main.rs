//! The `axdeform` command line (docs/design.md §4).

use std::path::PathBuf;
use std::process::ExitCode;

use axdeform::commands::{self, Backend};
use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "axdeform", version, about = "Axial deformation with controllable local coordinate frames")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Deform a mesh with a rig and write the posed mesh (all outputs are written, or none).
    Deform {
        /// Rest mesh (.obj, .ply, .gltf or .glb).
        #[arg(long)]
        mesh: PathBuf,
        /// Rig file (JSON, version 1).
        #[arg(long)]
        rig: PathBuf,
        /// Output mesh (.obj, .ply, .glb, or .gltf with its buffer beside it as NAME.bin).
        #[arg(long)]
        out: PathBuf,
        #[arg(long, value_enum, default_value = "auto")]
        backend: Backend,
        /// Write a JSON report here.
        #[arg(long)]
        report: Option<PathBuf>,
        /// Also render the posed mesh, its curves, a few LCF axes and its handles to this PNG.
        /// Drawing needs a GPU adapter (lavapipe counts) with any backend, cpu included: without
        /// one, exit 3.
        #[arg(long)]
        png: Option<PathBuf>,
        /// Detect self-intersection: the fold test (eq 31-32), the overlap test (axial winding
        /// count, or the thesis's plane-pair test) and the exact face pass; vertices in
        /// self-intersecting regions red, fold-only vertices orange (mesh colours and picture),
        /// both listed in the report.
        #[arg(long)]
        detect: bool,
        /// Stop a pose that would run into itself at the contact (as `detect.prevent` in the rig):
        /// the output is the furthest blend from the rest towards the pose, to 1/256, that
        /// detection finds clean (implies --detect; the report's `prevent` says how far).
        #[arg(long)]
        prevent: bool,
    },
    /// Run the embedded demo scenes (the thesis's experiments, with detection) and write a mesh,
    /// a report and, where a GPU adapter opens, a picture of each, with a summary table.
    Demo {
        /// Output folder.
        #[arg(long, default_value = "axdeform-demo")]
        out: PathBuf,
        #[arg(long, value_enum, default_value = "auto")]
        backend: Backend,
    },
    /// Play the rig's animation keyframes at its fps: one posed mesh (and PNG) per frame, all
    /// written or none.
    Animate {
        /// Rest mesh (.obj, .ply, .gltf or .glb).
        #[arg(long)]
        mesh: PathBuf,
        /// Rig file with `animation.keyframes`.
        #[arg(long)]
        rig: PathBuf,
        /// Folder for frame_NNNN.ply (made if missing).
        #[arg(long)]
        out_dir: PathBuf,
        #[arg(long, value_enum, default_value = "auto")]
        backend: Backend,
        /// Also render each frame to frame_NNNN.png, every frame through one camera (framing the
        /// whole motion). Drawing needs a GPU adapter with any backend, cpu included: without
        /// one, exit 3.
        #[arg(long)]
        png: bool,
        /// Also write DIR/animation.glb: the rest mesh with one morph target per frame and an
        /// animation that plays them at the rig's fps (STEP: each frame as posed).
        #[arg(long)]
        glb: bool,
        /// With --glb, keep every Nth frame (the file grows with vertices × kept frames × 24 bytes).
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
        glb_every: u64,
        /// Stop each frame that would run into itself at the contact (as `detect.prevent`): a
        /// frame is the furthest blend from the previous output frame towards its keyframe pose
        /// that detection finds clean; DIR/animation.json lists each frame's fraction.
        #[arg(long)]
        prevent: bool,
        /// Also write a PC2 point cache of the frames (Blender's Mesh Cache, 3ds Max, Houdini).
        #[arg(long, value_name = "OUT.pc2")]
        pc2: Option<PathBuf>,
        /// Also write a USD text layer (.usda): one Mesh, points and normals a time sample a frame.
        #[arg(long, value_name = "OUT.usda")]
        usd: Option<PathBuf>,
        /// Only frames A..B, both included, numbered as the whole run numbers them (each exactly
        /// what the whole run writes for it; caches start at frame A): split a bake across machines.
        #[arg(long, value_name = "A..B")]
        frames: Option<String>,
    },
    /// Time every stage on a generated dense rod, beside the measured bandwidth ceiling.
    Bench {
        /// Vertices of the generated tube (about; whole rings of 64).
        #[arg(long, default_value_t = 1_000_000)]
        vertices: usize,
        /// Poses to time (each stage's median is reported).
        #[arg(long, default_value_t = 20)]
        frames: usize,
        #[arg(long, value_enum, default_value = "auto")]
        backend: Backend,
        /// Print one JSON object instead of the table.
        #[arg(long)]
        json: bool,
        /// Also time prevention: the rod bent into a U too tight for it, stopped at the contact
        /// (bisection steps × (pose + detection)).
        #[arg(long)]
        prevent: bool,
    },
    /// Render a mesh to a PNG headlessly (wgpu render pipeline; lavapipe works).
    Render {
        /// Mesh to draw (.obj, .ply, .gltf or .glb).
        #[arg(long)]
        mesh: PathBuf,
        /// Picture to write (.png).
        #[arg(long)]
        png: PathBuf,
    },
    /// List GPU adapters and their limits.
    Info,
    /// Print the posed LCFs (origin, lx, ly, lz, θ, scale) as JSON, after the rig's handles are
    /// solved: the frames `deform` uses.
    Lcf {
        /// Rig file (JSON, version 1).
        #[arg(long)]
        rig: PathBuf,
        /// Only this curve (default: every curve).
        #[arg(long)]
        curve: Option<String>,
        /// Comma-separated parameters in [0, 1] (default: 0, 0.5, 1 and every handle's t).
        #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
        t: Option<Vec<f64>>,
        /// Print the rest LCFs instead (untwisted, unscaled: the frames binding measures in).
        #[arg(long)]
        rest: bool,
    },
    /// Open a window on the posed mesh: drag a handle's origin (move), ring (twist) or lz arrow
    /// (tilt) and the curve, the frames between and the mesh follow. Right drag orbits, middle
    /// (or shift + right) pans, the wheel zooms, F frames all; A adds a handle on the curve under
    /// the cursor, Delete deletes the selected one, Ctrl+Z / Ctrl+Shift+Z undo / redo, Ctrl+S
    /// writes the rig to --save-rig, Ctrl+Q quits. Needs a display and a GPU adapter that can
    /// present to it (lavapipe under Xvfb works): without one, exit 3. (Feature `viewer`.)
    #[cfg(feature = "viewer")]
    View {
        /// Rest mesh (.obj, .ply, .gltf or .glb).
        #[arg(long)]
        mesh: PathBuf,
        /// Rig file (JSON, version 1).
        #[arg(long)]
        rig: PathBuf,
        /// Detect self-intersection live: red where surfaces run into each other, orange folds.
        #[arg(long)]
        detect: bool,
        /// Where Ctrl+S writes the rig as viewed (deform with it reproduces the view).
        #[arg(long)]
        save_rig: Option<PathBuf>,
        /// Window size in pixels, WIDTHxHEIGHT.
        #[arg(long, default_value = "1200x800")]
        size: String,
        /// Replay a session (docs/design.md §9: waits, handle drags, mouse, keys, screenshots, rig
        /// saves, quit), then exit 0. A JSON line per step is printed on stdout.
        #[arg(long)]
        script: Option<PathBuf>,
        /// Start with "stop at contact" on (as `detect.prevent` does): a drag that would make the
        /// mesh run into itself stops where it touches.
        #[arg(long)]
        prevent: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Deform { mesh, rig, out, backend, report, png, detect, prevent } => {
            commands::deform::run(&commands::deform::DeformArgs {
                mesh,
                rig,
                out,
                backend,
                report,
                png,
                detect,
                prevent,
            })
            .map(|o| {
                for n in &o.report.notes {
                    eprintln!("axdeform: {n}");
                }
            })
        }
        Command::Demo { out, backend } => commands::demo::run(&out, backend).map(|rows| {
            print!("{}", commands::demo::table(&rows));
            println!("meshes and reports written to {}", out.display());
        }),
        Command::Bench { vertices, frames, backend, json, prevent } => {
            commands::bench::run(vertices, frames, backend, prevent).map(|r| {
                if json {
                    println!("{}", serde_json::to_string(&r).expect("report serializes"));
                } else {
                    print!("{}", commands::bench::table(&r));
                }
            })
        }
        Command::Animate { mesh, rig, out_dir, backend, png, glb, glb_every, prevent, pc2, usd, frames } => (|| {
            let frames = frames.as_deref().map(commands::animate::parse_frame_range).transpose()?;
            let args = commands::animate::AnimateArgs {
                mesh,
                rig,
                out_dir,
                backend,
                png,
                glb,
                glb_every: glb_every as usize,
                prevent,
                progress: true,
                pc2,
                usd,
                frames,
            };
            commands::animate::run(&args)
                .map(|frames| println!("{} frames written to {}", frames.len(), args.out_dir.display()))
        })(
        ),
        Command::Render { mesh, png } => commands::render::run(&mesh, &png),
        Command::Lcf { rig, curve, t, rest } => commands::lcf::run(&commands::lcf::LcfArgs { rig, curve, t, rest })
            .map(|r| {
                println!("{}", serde_json::to_string_pretty(&r).expect("frames serialize"));
            }),
        #[cfg(feature = "viewer")]
        Command::View { mesh, rig, detect, save_rig, size, script, prevent } => axdeform::view::parse_size(&size)
            .and_then(|size| {
                axdeform::view::run(&axdeform::view::Options { mesh, rig, detect, save_rig, size, script, prevent })
            }),
        Command::Info => {
            print!("{}", commands::info::report());
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("axdeform: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
