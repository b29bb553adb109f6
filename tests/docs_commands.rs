//! Every command the README and the guide pages (`docs/*.md`) show in their shell blocks: a
//! command line with real arguments runs, on files of those names the test writes, and exits 0;
//! a synopsis (`[--flag]`, `a|b`, `...`) names only flags its command takes; a script, example
//! or file a line names exists. The README's Rust example is `examples/headless.rs` verbatim,
//! and that example runs.

use std::path::{Path, PathBuf};
use std::process::Command;

use axdeform::{mesh, shapes};

use crate::common::scratch;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every line of every `sh` block in the README and the guide pages, its comment cut off, with
/// the page it is on. A line ending in a synopsis continuation (an indented `[--flag]` line) is
/// joined to the one before.
fn shown_commands() -> Vec<(String, String)> {
    let mut pages = vec![root().join("README.md")];
    let mut guide: Vec<PathBuf> = std::fs::read_dir(root().join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    guide.sort();
    pages.extend(guide);
    let mut out: Vec<(String, String)> = Vec::new();
    for page in pages {
        let text = std::fs::read_to_string(&page).unwrap();
        let name = page.strip_prefix(root()).unwrap().display().to_string();
        let mut inside = false;
        for line in text.lines() {
            if let Some(lang) = line.strip_prefix("```") {
                inside = !inside && matches!(lang.trim(), "sh" | "bash" | "console");
                continue;
            }
            if !inside {
                continue;
            }
            let command = line.split("  #").next().unwrap().trim_end();
            if command.trim().is_empty() || command.trim_start().starts_with('#') {
                continue;
            }
            if command.starts_with(' ')
                && let Some(last) = out.last_mut()
            {
                last.1.push(' ');
                last.1.push_str(command.trim());
                continue;
            }
            out.push((name.clone(), command.trim().to_owned()));
        }
    }
    out
}

fn is_synopsis(command: &str) -> bool {
    command.contains('|') || command.contains('[') || command.contains("...")
}

/// The files the shown command lines name: a rod, its rig (a bend and a short animation), the
/// rod as a glTF, and the repository's examples.
fn fixtures() -> PathBuf {
    let dir = scratch("docs_commands");
    let rod = shapes::tube(0.0, 3.0, 0.2, 24, 12);
    mesh::write_mesh(&dir.join("rest.obj"), &rod, None).unwrap();
    mesh::write_mesh(&dir.join("mesh.obj"), &rod, None).unwrap();
    mesh::write_mesh(&dir.join("asset.glb"), &rod, None).unwrap();
    let rig = r#"{"version":1,"samples_per_curve":128,"curves":[{"name":"rod","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]],
      "pose":{"control_points":[[0,0,0],[1,0.4,0],[2,0.4,0],[3,0,0]]}}],
      "animation":{"fps":4,"keyframes":[
        {"time":0,"curves":{"rod":{"pose":{"control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]}}}},
        {"time":1,"curves":{"rod":{"pose":{"control_points":[[0,0,0],[1,0.4,0],[2,0.4,0],[3,0,0]]}}}}]}}"#;
    std::fs::write(dir.join("rig.json"), rig).unwrap();
    std::os::unix::fs::symlink(root().join("examples"), dir.join("examples")).unwrap();
    dir
}

fn help(sub: &str) -> String {
    let o = crate::cli::axdeform().args([sub, "--help"]).output().unwrap();
    assert!(o.status.success(), "axdeform {sub} --help");
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The flags (`--name`) of a command line.
fn flags(command: &str) -> Vec<&str> {
    command
        .split(|c: char| c.is_whitespace() || c == '[' || c == ']')
        .filter(|w| w.starts_with("--") && w.len() > 2)
        .map(|w| w.split('=').next().unwrap())
        .collect()
}

#[test]
fn every_command_the_readme_and_the_guide_show_works() {
    let commands = shown_commands();
    assert!(commands.len() > 20, "the pages show commands: {commands:?}");
    let dir = fixtures();
    let (mut ran, mut synopses, mut named) = (0, 0, 0);
    for (page, line) in &commands {
        let cargo_bin = line.strip_prefix("cargo run --release -- ");
        if let Some(args) = line.strip_prefix("axdeform ").or(cargo_bin) {
            let words: Vec<&str> = args.split_whitespace().collect();
            let sub = words[0];
            let known = help(sub);
            for flag in flags(args) {
                assert!(known.contains(flag), "{page}: `{line}`: `axdeform {sub}` has no {flag}");
            }
            // The window is the viewer tests' (a display); the demo is tests/demo.rs's.
            if is_synopsis(line) || sub == "view" || sub == "demo" {
                for file in words.iter().filter(|w| w.starts_with("examples/")) {
                    assert!(root().join(file).exists(), "{page}: `{line}`: {file} is not in the repository");
                }
                synopses += 1;
                continue;
            }
            let o = crate::cli::axdeform().args(&words).current_dir(&dir).output().unwrap();
            assert!(o.status.success(), "{page}: `{line}` failed:\n{}", String::from_utf8_lossy(&o.stderr));
            ran += 1;
        } else if let Some(example) = line.strip_prefix("cargo run --release --example ") {
            let name = example.split_whitespace().next().unwrap();
            assert!(root().join("examples").join(format!("{name}.rs")).exists(), "{page}: `{line}`: no example {name}");
            named += 1;
        } else if let Some(script) = line.strip_prefix("bash ").or(line.strip_prefix("python ")) {
            let file = script.split_whitespace().next().unwrap();
            assert!(root().join(file).exists(), "{page}: `{line}`: no {file}");
            named += 1;
        } else if line.starts_with("cargo test")
            || line.starts_with("pip install ./python")
            || line.starts_with("pytest ")
            || line.starts_with("maturin build")
            || line.starts_with("blender ")
        {
            // The suite itself, and the Python and Blender steps `.ci/run` takes.
            for path in
                line.split_whitespace().filter(|w| w.contains('/') && !w.contains("*") && !w.starts_with("target/"))
            {
                assert!(root().join(path.trim_start_matches("./")).exists(), "{page}: `{line}`: no {path}");
            }
            named += 1;
        } else {
            panic!("{page}: `{line}`: a command this test does not know how to check");
        }
    }
    assert!(ran >= 5 && synopses >= 5 && named >= 5, "ran {ran}, synopses {synopses}, named {named}");
}

#[test]
fn the_readmes_rust_example_is_the_headless_example_and_runs() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let start = readme.find("```rust\n").expect("the README shows Rust") + "```rust\n".len();
    let shown = &readme[start..start + readme[start..].find("```").unwrap()];
    let example = std::fs::read_to_string(root().join("examples/headless.rs")).unwrap();
    let code: String =
        example.lines().skip_while(|l| l.starts_with("//!") || l.is_empty()).map(|l| format!("{l}\n")).collect();
    assert_eq!(shown, code, "README.md's Rust block and examples/headless.rs differ");
    // `cargo test` builds the examples beside the test binaries.
    let exe = std::env::current_exe().unwrap();
    let built = exe.parent().and_then(Path::parent).unwrap().join("examples").join("headless");
    assert!(built.exists(), "{} was not built", built.display());
    let o = Command::new(&built).env("XDG_RUNTIME_DIR", std::env::temp_dir()).output().unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let gap: f64 = stdout
        .split("largest distance from the CPU reference ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no distance in: {stdout}"));
    assert!(gap <= 8e-7, "GPU (or cpu-fast) vs CPU: {gap:e} of the diagonal\n{stdout}");
    assert!(stdout.contains("flagged 0 vertices"), "{stdout}");
    if stdout.contains(" on gpu:") {
        assert!(stdout.contains("GpuEngine alike: true"), "{stdout}");
    }
}
