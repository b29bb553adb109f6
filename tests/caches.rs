//! Point caches and frame ranges (`animate --pc2 --usd --frames A..B`): the PC2 read back by the
//! published layout holds every PLY frame's numbers exactly, the USD layer says its frames and
//! units, frame ranges written on their own equal the same frames of the whole run byte for byte
//! (with prevention too: a range starts from where the whole run holds it back), and bad ranges
//! are one line naming `--frames`, with nothing written.

use std::path::{Path, PathBuf};

use axdeform::cache::pc2;
use axdeform::mesh;

use crate::cli::run;
use crate::common::scratch;

const FISH: &str = "examples/fish/fish.obj";
const SWIM: &str = "examples/fish/swim.json";

fn animate(dir: &Path, rig: &str, extra: &[&str]) -> PathBuf {
    let out = dir.display().to_string();
    let (pc2, usd) = (dir.join("fish.pc2").display().to_string(), dir.join("fish.usda").display().to_string());
    let mut args = vec![
        "animate",
        "--mesh",
        FISH,
        "--rig",
        rig,
        "--out-dir",
        &out,
        "--backend",
        "cpu",
        "--pc2",
        &pc2,
        "--usd",
        &usd,
    ];
    args.extend_from_slice(extra);
    let (code, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    dir.to_owned()
}

fn frame(dir: &Path, i: usize) -> PathBuf {
    dir.join(format!("frame_{i:04}.ply"))
}

fn f32_positions(path: &Path) -> Vec<[f32; 3]> {
    mesh::read_mesh(path).unwrap().positions.iter().map(|p| p.as_vec3().to_array()).collect()
}

#[test]
fn the_pc2_cache_holds_every_frame_as_the_ply_frames_do() {
    let dir = animate(&scratch("cache_pc2"), SWIM, &[]);
    let pc2::Pc2 { vertices: n, start_frame: start, sample_rate: rate, samples } =
        pc2::read(&std::fs::read(dir.join("fish.pc2")).unwrap()).unwrap();
    assert_eq!((start, rate, samples.len()), (0.0, 1.0, 25), "25 frames from frame 0, one a frame");
    for (i, sample) in samples.iter().enumerate() {
        let ply = f32_positions(&frame(&dir, i));
        assert_eq!(n, ply.len());
        assert_eq!(sample, &ply, "frame {i}: the same f32 numbers");
    }
    let usd = std::fs::read_to_string(dir.join("fish.usda")).unwrap();
    for want in [
        "startTimeCode = 0",
        "endTimeCode = 24",
        "timeCodesPerSecond = 24",
        "framesPerSecond = 24",
        "upAxis = \"Y\"",
        "metersPerUnit = 1",
        "defaultPrim = \"axdeform\"",
    ] {
        assert!(usd.contains(want), "{want} missing");
    }
    assert_eq!(usd.matches("\n        12: [").count(), 3, "points, normals and extent at frame 12");
}

#[test]
fn frame_ranges_equal_the_whole_runs_frames_byte_for_byte() {
    let whole = animate(&scratch("cache_whole"), SWIM, &[]);
    let whole_pc2 = pc2::read(&std::fs::read(whole.join("fish.pc2")).unwrap()).unwrap().samples;
    let mut seen = 0;
    for (a, b) in [(0, 7), (8, 15), (16, 24)] {
        let dir = animate(&scratch(&format!("cache_range_{a}")), SWIM, &["--frames", &format!("{a}..{b}")]);
        for i in 0..25 {
            let (got, want) = (frame(&dir, i), frame(&whole, i));
            if (a..=b).contains(&i) {
                assert_eq!(std::fs::read(&got).unwrap(), std::fs::read(&want).unwrap(), "frame {i} of {a}..{b}");
                seen += 1;
            } else {
                assert!(!got.exists(), "frame {i} is not in {a}..{b}");
            }
        }
        let chunk = pc2::read(&std::fs::read(dir.join("fish.pc2")).unwrap()).unwrap();
        assert_eq!(chunk.start_frame, a as f32, "the chunk's cache starts at its first frame");
        assert_eq!(chunk.samples, whole_pc2[a..=b].to_vec(), "{a}..{b}: the whole run's samples");
        let usd = std::fs::read_to_string(dir.join("fish.usda")).unwrap();
        assert!(usd.contains(&format!("startTimeCode = {a}\n")) && usd.contains(&format!("endTimeCode = {b}\n")));
        let whole_usd = std::fs::read_to_string(whole.join("fish.usda")).unwrap();
        let line =
            |text: &str, i: usize| text.lines().find(|l| l.starts_with(&format!("        {i}: "))).unwrap().to_owned();
        assert_eq!(line(&usd, b), line(&whole_usd, b), "frame {b}'s points in the chunk's layer");
    }
    assert_eq!(seen, 25, "the chunks cover the run");
}

#[test]
fn a_prevented_range_starts_where_the_whole_run_holds_it_back() {
    let rig = "examples/rod/tighten.json";
    let mesh = "examples/rod/rod.obj";
    let run_dir = |name: &str, extra: &[&str]| {
        let dir = scratch(name);
        let out = dir.display().to_string();
        let mut args =
            vec!["animate", "--mesh", mesh, "--rig", rig, "--out-dir", &out, "--backend", "cpu", "--prevent"];
        args.extend_from_slice(extra);
        let (code, err) = run(&args);
        assert_eq!(code, 0, "{err}");
        dir
    };
    let whole = run_dir("cache_prevent_whole", &[]);
    let part = run_dir("cache_prevent_part", &["--frames", "6..8"]);
    for i in 6..=8 {
        assert_eq!(std::fs::read(frame(&part, i)).unwrap(), std::fs::read(frame(&whole, i)).unwrap(), "frame {i}");
    }
    assert!(!frame(&part, 5).exists());
    let list: serde_json::Value = serde_json::from_slice(&std::fs::read(part.join("animation.json")).unwrap()).unwrap();
    let frames: Vec<u64> = list["frames"].as_array().unwrap().iter().map(|f| f["frame"].as_u64().unwrap()).collect();
    assert_eq!(frames, vec![6, 7, 8], "animation.json lists the frames written");
}

#[test]
fn bad_frame_ranges_are_one_line_naming_frames_and_nothing_is_written() {
    for (range, want) in [
        ("5..2", "--frames: the range 5..2 runs backwards"),
        ("0..25", "--frames: frame 25 is past the animation's last, 24 (25 frames at 24 fps)"),
        ("a..3", "--frames: `a` in `a..3` is not a frame number"),
        ("7", "--frames: `7` is not a range A..B (both included)"),
    ] {
        let dir = scratch("cache_bad_range");
        let out = dir.join("out");
        let pc2 = dir.join("x.pc2");
        let (o, p) = (out.display().to_string(), pc2.display().to_string());
        let (code, err) = run(&[
            "animate",
            "--mesh",
            FISH,
            "--rig",
            SWIM,
            "--out-dir",
            &o,
            "--backend",
            "cpu",
            "--pc2",
            &p,
            "--frames",
            range,
        ]);
        assert_eq!(code, 2, "{range}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains(want), "{range}: {err}");
        assert!(!out.exists() && !pc2.exists(), "{range}: nothing written");
    }
}
