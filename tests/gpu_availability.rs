//! Whether this run tests the GPU path at all, said where a plain `cargo test` shows it.

use std::io::Write;

/// Counts the suite's GPU tests (the calls of `common::gpu`) and says, outside libtest's output
/// capture, whether they run on an adapter or are skipped and why. Under
/// `AXDEFORM_REQUIRE_GPU=1` (CI) a missing adapter fails here as well as in each GPU test.
#[test]
fn gpu_tests_run_or_say_why_they_are_skipped() {
    let root = env!("CARGO_MANIFEST_DIR");
    let mut count = 0;
    for entry in std::fs::read_dir(format!("{root}/tests")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "rs") {
            let text = std::fs::read_to_string(&path).unwrap();
            count += text.matches("gpu(\"").count();
        }
    }
    assert!(count >= 20, "the suite has {count} GPU tests");
    let mut err = std::io::stderr();
    match axdeform::gpu::GpuContext::new() {
        Ok(ctx) => {
            let _ = writeln!(err, "GPU: {count} GPU tests run on {}", ctx.adapter_name());
        }
        Err(e) => {
            let _ = writeln!(
                err,
                "GPU: {count} GPU tests SKIPPED (they pass without testing anything): {e}. Install an adapter (apt-get install mesa-vulkan-drivers) or set AXDEFORM_REQUIRE_GPU=1 to fail instead."
            );
            assert!(
                std::env::var("AXDEFORM_REQUIRE_GPU").map_or(true, |v| v != "1"),
                "AXDEFORM_REQUIRE_GPU=1 but no GPU adapter: {e}"
            );
        }
    }
}
