//! The session log: one JSON line per scripted step on stdout (what the viewer tests read).

use std::io::Write as _;

use serde_json::json;

use crate::view::camera::Camera;

pub(super) fn camera_json(c: &Camera) -> serde_json::Value {
    json!({
        "target": [c.target.x, c.target.y, c.target.z],
        "distance": c.distance, "yaw": c.yaw, "pitch": c.pitch, "fov_y": c.fov_y,
        "view": [c.view.x, c.view.y, c.view.width, c.view.height],
    })
}

/// Prints one line of the session log (script runs: what the tests read).
pub(super) fn log(value: serde_json::Value) {
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{value}");
    let _ = out.flush();
}

pub(super) fn median(values: &[f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}
