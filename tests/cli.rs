//! The command line as users run it: exit codes, one-line errors, no partial output.

use std::path::Path;
use std::process::Command;

use axdeform::mesh;
use axdeform::shapes;

use crate::common::scratch;

pub fn axdeform() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_axdeform"));
    c.env("XDG_RUNTIME_DIR", std::env::temp_dir());
    c
}

/// `axdeform` whose `auto` takes `ctx`'s adapter even where it is software (lavapipe, which
/// `auto` otherwise passes over for the fast CPU backend): `WGPU_ADAPTER_NAME` names it.
pub fn axdeform_auto_on(ctx: &axdeform::gpu::GpuContext) -> Command {
    let mut c = axdeform();
    c.env("WGPU_ADAPTER_NAME", &ctx.info.name);
    c
}

/// Runs and returns (exit code, stderr).
pub fn run(args: &[&str]) -> (i32, String) {
    let out = axdeform().args(args).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// `axdeform deform --mesh M --rig R --out O --backend cpu`, then `extra`: (exit code, stderr).
pub fn deform_cpu(mesh: &Path, rig: &Path, out: &Path, extra: &[&str]) -> (i32, String) {
    let (mesh, rig, out) = (mesh.display().to_string(), rig.display().to_string(), out.display().to_string());
    let mut args = vec!["deform", "--mesh", &mesh, "--rig", &rig, "--out", &out, "--backend", "cpu"];
    args.extend_from_slice(extra);
    run(&args)
}

const ROD_RIG: &str = r#"{"version":1,"curves":[{"name":"rod","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]],
  "pose":{"control_points":[[0,0,0],[1,0.5,0],[2,0.5,0],[3,0,0]]},
  "twist":{"keys":[{"t":0,"degrees":0},{"t":1,"degrees":90}]}}]}"#;

fn setup(name: &str) -> std::path::PathBuf {
    let dir = scratch(name);
    mesh::write_mesh(&dir.join("rod.obj"), &shapes::tube(0.0, 3.0, 0.2, 20, 8), None).unwrap();
    std::fs::write(dir.join("rod.json"), ROD_RIG).unwrap();
    dir
}

fn p(dir: &Path, name: &str) -> String {
    dir.join(name).display().to_string()
}

/// `deform` of the set-up rod to `out` on `backend`.
fn rod_deform(dir: &Path, out: &str, backend: &str) -> Vec<String> {
    ["deform", "--mesh", &p(dir, "rod.obj"), "--rig", &p(dir, "rod.json"), "--out", out, "--backend", backend]
        .iter()
        .map(|s| s.to_string())
        .collect()
}

#[test]
fn deform_writes_mesh_and_report() {
    let dir = setup("cli_deform");
    let (code, err) = run(&[
        "deform",
        "--mesh",
        &p(&dir, "rod.obj"),
        "--rig",
        &p(&dir, "rod.json"),
        "--out",
        &p(&dir, "out.ply"),
        "--backend",
        "cpu",
        "--report",
        &p(&dir, "r.json"),
    ]);
    assert_eq!(code, 0, "{err}");
    let out = mesh::read_mesh(&dir.join("out.ply")).unwrap();
    assert_eq!(out.positions.len(), 20 * 8 + 2);
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("r.json")).unwrap()).unwrap();
    assert_eq!(report["backend"], "cpu");
    assert_eq!(report["vertices"], 162);
    assert!(report["timings_ms"]["bind"].is_number());
}

#[test]
fn bad_inputs_exit_2_with_one_line_and_no_output() {
    let dir = setup("cli_bad");
    std::fs::write(dir.join("bad.json"), r#"{"version":1,"curves":[{"name":"rod","degree":9,"control_points":[]}]}"#)
        .unwrap();
    std::fs::write(dir.join("bad.obj"), "v 0 0 0\nf 1 2 3\n").unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec![p(&dir, "rod.obj"), p(&dir, "bad.json"), p(&dir, "out.obj")],
            "bad.json: curves[0].degree: 9 is out of range",
        ),
        (vec![p(&dir, "bad.obj"), p(&dir, "rod.json"), p(&dir, "out.obj")], "bad.obj: line 2: face refers to vertex 2"),
        (vec![p(&dir, "missing.obj"), p(&dir, "rod.json"), p(&dir, "out.obj")], "missing.obj: no such file"),
        (vec![p(&dir, "rod.obj"), p(&dir, "rod.json"), p(&dir, "out.stl")], "out.stl: unknown output format `.stl`"),
        (vec![p(&dir, "rod.obj"), p(&dir, "rod.json"), p(&dir, "no/such/dir/out.obj")], "out.obj"),
    ];
    for (files, want) in cases {
        let (code, err) =
            run(&["deform", "--mesh", &files[0], "--rig", &files[1], "--out", &files[2], "--backend", "cpu"]);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains(want), "got `{err}`, want `{want}`");
        assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
        assert!(!Path::new(&files[2]).exists(), "no partial output");
    }
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n.to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
}

#[test]
fn gpu_and_cpu_backends_write_the_same_mesh() {
    let Some(ctx) = crate::common::gpu("gpu_and_cpu_backends_write_the_same_mesh") else {
        return;
    };
    let dir = setup("cli_backends");
    let mut outs = Vec::new();
    // `auto` twice: as it chooses (a software adapter passed over for cpu-fast), and told to
    // take the test's adapter.
    for backend in ["cpu", "cpu-fast", "gpu", "auto", "auto-gpu"] {
        let out = p(&dir, &format!("{backend}.ply"));
        let report = p(&dir, &format!("{backend}.json"));
        let mut command = if backend == "auto-gpu" { axdeform_auto_on(ctx) } else { axdeform() };
        let o = command
            .args([
                "deform",
                "--mesh",
                &p(&dir, "rod.obj"),
                "--rig",
                &p(&dir, "rod.json"),
                "--out",
                &out,
                "--backend",
                backend.trim_end_matches("-gpu"),
                "--report",
                &report,
            ])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(0), "{backend}: {err}");
        let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
        let software = ctx.info.device_type == wgpu::DeviceType::Cpu;
        match backend {
            "auto-gpu" => {
                assert!(err.contains("backend auto: using GPU adapter"), "auto says what it picked: {err}");
                assert_eq!(r["backend"], "gpu");
            }
            "auto" if software => {
                assert!(err.contains("is software") && err.contains("cpu-fast"), "auto says why: {err}");
                assert_eq!(r["backend"], "cpu-fast");
                assert!(r["notes"].to_string().contains("is software"), "the report says so too: {r}");
            }
            "auto" => assert_eq!(r["backend"], "gpu"),
            other => assert_eq!(r["backend"], other),
        }
        if r["backend"] == "gpu" {
            assert!(r["adapter"].as_str().is_some_and(|a| !a.is_empty()));
        }
        outs.push(mesh::read_mesh(Path::new(&out)).unwrap());
    }
    let diag = outs[0].bbox_diagonal();
    for o in &outs[1..] {
        assert_eq!(o.triangles, outs[0].triangles);
        let worst = crate::common::max_distance(&o.positions, &outs[0].positions);
        assert!(worst <= 1e-5 * diag, "backends differ by {worst}");
    }
}

#[test]
fn gpu_backend_without_an_adapter_exits_3() {
    let dir = setup("cli_no_adapter");
    let out = p(&dir, "out.obj");
    let o = axdeform()
        .env("WGPU_ADAPTER_NAME", "no-such-adapter-anywhere")
        .args(rod_deform(&dir, &out, "gpu"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(err.contains("no GPU adapter"), "{err}");
    assert!(!Path::new(&out).exists());
    // auto falls back to the fast CPU backend and says so.
    let o = axdeform()
        .env("WGPU_ADAPTER_NAME", "no-such-adapter-anywhere")
        .args(rod_deform(&dir, &out, "auto"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(err.contains("using the fast CPU backend (cpu-fast)"), "{err}");
    assert!(Path::new(&out).exists());
}

#[test]
fn info_lists_adapters() {
    let o = axdeform().arg("info").output().unwrap();
    assert_eq!(o.status.code(), Some(0));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("selected: ") && text.contains("auto poses on: "), "{text}");
    if crate::common::gpu("info_lists_adapters").is_some() {
        assert!(text.contains("adapter: ") && text.contains("max_storage_buffer_binding_size"), "{text}");
    }
}

#[test]
#[cfg_attr(not(feature = "fault-injection"), ignore = "the fault hook: cargo test --features fault-injection")]
fn auto_falls_back_to_cpu_when_the_gpu_fails_mid_run() {
    let Some(ctx) = crate::common::gpu("auto_falls_back_to_cpu_when_the_gpu_fails_mid_run") else {
        return;
    };
    let dir = setup("cli_lost_device");
    let out = p(&dir, "out.obj");
    let args = ["deform", "--mesh", &p(&dir, "rod.obj"), "--rig", &p(&dir, "rod.json"), "--out", &out];
    let o = axdeform_auto_on(ctx)
        .env("AXDEFORM_TEST_LOSE_DEVICE", "1")
        .args(args)
        .args(["--backend", "auto"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(err.contains("GPU failed") && err.contains("using the fast CPU backend (cpu-fast)"), "{err}");
    assert!(Path::new(&out).exists());
    std::fs::remove_file(&out).unwrap();
    // With --backend gpu the failure is the answer: exit 1, one line, no output.
    let o = axdeform().env("AXDEFORM_TEST_LOSE_DEVICE", "1").args(args).args(["--backend", "gpu"]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("axdeform: GPU error: device lost: "), "{err}");
    assert!(!Path::new(&out).exists());
}

#[test]
fn meshes_past_the_vertex_limit_are_refused() {
    let dir = setup("cli_memory");
    let out = p(&dir, "out.obj");
    // A limit of 39 vertices; the rod has 162.
    let o = axdeform().env("AXDEFORM_MAX_VERTICES", "39").args(rod_deform(&dir, &out, "cpu")).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("rod.obj: line 41: mesh too large: 40 vertices are more than the 39 a mesh may have"),
        "{err}"
    );
    assert!(!Path::new(&out).exists());
}

#[test]
fn bench_prevent_times_the_stop_at_contact_on_each_backend() {
    let with_gpu = crate::common::gpu("bench_prevent_times_the_stop_at_contact_on_each_backend").is_some();
    for backend in if with_gpu { vec!["cpu", "cpu-fast", "gpu"] } else { vec!["cpu", "cpu-fast"] } {
        let o = axdeform()
            .args(["bench", "--vertices", "4096", "--frames", "1", "--backend", backend, "--json", "--prevent"])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
        let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert!(r["stages"]["prevent"]["ms"].as_f64().unwrap() > 0.0, "{r}");
        let note = r["notes"].as_array().unwrap().iter().filter_map(|n| n.as_str()).find(|n| n.starts_with("prevent:"));
        assert!(note.is_some_and(|n| n.contains("in 8 steps")), "{r}");
    }
    // Without --prevent the stage is not run.
    let o = axdeform()
        .args(["bench", "--vertices", "4096", "--frames", "1", "--backend", "cpu", "--json"])
        .output()
        .unwrap();
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(r["stages"].get("prevent").is_none());
}

#[test]
fn bench_json_has_the_contract_fields() {
    let with_gpu = crate::common::gpu("bench_json_has_the_contract_fields").is_some();
    for backend in if with_gpu { vec!["cpu", "cpu-fast", "gpu"] } else { vec!["cpu", "cpu-fast"] } {
        let o = axdeform()
            .args(["bench", "--vertices", "20000", "--frames", "3", "--backend", backend, "--json"])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
        let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(r["backend"], backend);
        assert_eq!(r["frames"], 3);
        assert!(r["vertices"].as_u64().unwrap() >= 19_000);
        let mut stages = vec!["bind", "frames", "deform", "detect", "normals"];
        match backend {
            "gpu" => stages.extend(["upload", "readback", "draw"]),
            // Its upload is the layout for the kernel, once per rest state.
            "cpu-fast" => stages.push("upload"),
            _ => {}
        }
        for stage in stages {
            assert!(r["stages"][stage]["ms"].as_f64().unwrap() > 0.0, "{backend} {stage}");
            assert!(r["stages"][stage]["vertices_per_s"].as_f64().unwrap() > 0.0, "{backend} {stage}");
        }
        for key in ["pose_ms", "frame_ms", "frame_ms_with_detection", "bandwidth_gbs", "ceiling_vertices_per_s"] {
            assert!(r[key].as_f64().unwrap() > 0.0, "{backend} {key}");
        }
        assert!(r["ceiling_source"].as_str().unwrap().contains("copy"), "{}", r["ceiling_source"]);
        // Binding read, position and detect flags written: 24 + 12 + 4 on the CPU path; the GPU
        // reads the bench rod's compact bindings (t, u, v: 12 bytes); cpu-fast its span and
        // s, u, v, w (20 bytes) and writes the position and the fold measure.
        let want = match backend {
            "gpu" => 28,
            "cpu-fast" => 36,
            _ => 40,
        };
        assert_eq!(r["bytes_per_vertex"], want, "{backend}");
    }
    let bad = run(&["bench", "--vertices", "3"]);
    assert_eq!(bad.0, 2, "{}", bad.1);
}
