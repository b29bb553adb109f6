//! Writing rig values as rig files (docs/design.md §3): what [`super::parse_rig`] reads back to the
//! same value, so a rig built in code ([`super::RigBuilder`]), edited in Python or Blender, or
//! changed by the viewer can be saved and run by `axdeform deform`.
//!
//! Every field is written explicitly (the defaults too), so a file says what it does; a child's
//! attachment `t` is written as resolved. Twist is written in degrees, as the file gives it.

use serde_json::{Map, Value, json};

use super::*;
use crate::frames::{FrameMethod, Interpolation};

fn vec3(p: DVec3) -> Value {
    json!([p.x, p.y, p.z])
}

/// A handle as the rig file writes it.
#[must_use]
pub fn handle_json(h: &Handle) -> Value {
    let mut o = Map::new();
    o.insert("t".into(), json!(h.t));
    if let Some(p) = h.position {
        o.insert("position".into(), vec3(p));
    }
    if let Some(d) = h.tangent {
        o.insert("tangent".into(), vec3(d));
    }
    match h.turn {
        Some(Turn::X(x)) => {
            o.insert("x".into(), vec3(x));
        }
        Some(Turn::Twist(a)) => {
            o.insert("twist_degrees".into(), json!(a.to_degrees()));
        }
        None => {}
    }
    if let Some(s) = h.scale {
        o.insert("scale".into(), json!(s));
    }
    if let Some((a, b)) = h.reach {
        o.insert("reach".into(), json!([a, b]));
    }
    Value::Object(o)
}

/// `{"control_points": […]}` or `{"through_points": […]}`.
fn points_json(p: &CurvePoints) -> (&'static str, Value) {
    let key = match p.kind {
        PointKind::Control => "control_points",
        PointKind::Through => "through_points",
    };
    (key, Value::Array(p.points.iter().map(|&q| vec3(q)).collect()))
}

fn interpolation_name(i: Interpolation) -> &'static str {
    match i {
        Interpolation::Linear => "linear",
        Interpolation::Cosine => "cosine",
        Interpolation::Cubic => "cubic",
    }
}

/// A key set: twist in degrees (`to_value` turns the stored radians back), scale as it is.
fn keys_json(keys: &Keys, value_key: &str, to_value: impl Fn(f64) -> f64) -> Value {
    let list: Vec<Value> = keys.keys.iter().map(|&(t, v)| json!({"t": t, value_key: to_value(v)})).collect();
    json!({"interpolation": interpolation_name(keys.interpolation), "keys": list})
}

fn method_name(m: FrameMethod) -> &'static str {
    match m {
        FrameMethod::NormalProjection => "normal_projection",
        FrameMethod::Frenet => "frenet",
        FrameMethod::RotationMinimizing => "rotation_minimizing",
    }
}

fn curve_json(rig: &Rig, c: &CurveRig) -> Value {
    let mut o = Map::new();
    o.insert("name".into(), json!(c.name));
    o.insert("degree".into(), json!(c.degree));
    o.insert("closed".into(), json!(c.closed));
    let (key, rest) = points_json(&c.rest_points);
    o.insert(key.into(), rest);
    if c.pose_points != c.rest_points {
        let (key, pose) = points_json(&c.pose_points);
        o.insert("pose".into(), json!({ key: pose }));
    }
    o.insert(
        "frames".into(),
        json!({"method": method_name(c.frames.method), "up": vec3(c.frames.up), "fallback": vec3(c.frames.fallback)}),
    );
    o.insert("twist".into(), keys_json(&c.twist, "degrees", f64::to_degrees));
    o.insert("scale".into(), keys_json(&c.scale, "value", |v| v));
    if let Some(i) = c.influence {
        o.insert("influence".into(), json!({"r_min": i.r_min, "r_max": i.r_max}));
    }
    if let Some(p) = c.parent
        && let Some(parent) = rig.curves.get(p.curve)
    {
        o.insert("parent".into(), json!({"curve": parent.name, "t": p.t}));
    }
    if !c.handles.is_empty() {
        o.insert("handles".into(), Value::Array(c.handles.iter().map(handle_json).collect()));
    }
    o.insert("edit".into(), json!({"solve": c.edit.solve.name(), "falloff": c.edit.falloff}));
    o.insert("slide".into(), json!(c.slide));
    o.insert("length".into(), json!(c.length.name()));
    Value::Object(o)
}

fn curve_key_json(k: &CurveKey) -> Value {
    let mut o = Map::new();
    if let Some(p) = &k.pose {
        let (key, pose) = points_json(p);
        o.insert("pose".into(), json!({ key: pose }));
    }
    if let Some(t) = &k.twist {
        o.insert("twist".into(), keys_json(t, "degrees", f64::to_degrees));
    }
    if let Some(s) = &k.scale {
        o.insert("scale".into(), keys_json(s, "value", |v| v));
    }
    if let Some(h) = &k.handles {
        o.insert("handles".into(), Value::Array(h.iter().map(handle_json).collect()));
    }
    if let Some(s) = k.slide {
        o.insert("slide".into(), json!(s));
    }
    Value::Object(o)
}

impl Rig {
    /// The rig as a rig file's JSON document (version 1): [`super::parse_rig`] of it gives this
    /// rig back (twist values to the rounding of degrees and back).
    #[must_use]
    pub fn to_json(&self) -> Value {
        let d = &self.detect;
        let mut top = Map::new();
        top.insert("version".into(), json!(1));
        top.insert("samples_per_curve".into(), json!(self.samples_per_curve));
        top.insert("curves".into(), Value::Array(self.curves.iter().map(|c| curve_json(self, c)).collect()));
        top.insert(
            "detect".into(),
            json!({
                "local": d.local,
                "global": d.global,
                "local_criterion": d.local_criterion.name(),
                "global_criterion": d.global_criterion.name(),
                "exact": d.exact.name(),
                "prevent": d.prevent,
            }),
        );
        top.insert("bind".into(), json!({"blend": self.bind.blend}));
        if let Some(a) = &self.animation {
            let frames: Vec<Value> = a
                .keyframes
                .iter()
                .map(|k| {
                    let curves: Map<String, Value> = k
                        .curves
                        .iter()
                        .filter_map(|(ci, key)| self.curves.get(*ci).map(|c| (c.name.clone(), curve_key_json(key))))
                        .collect();
                    json!({"time": k.time, "curves": curves})
                })
                .collect();
            top.insert("animation".into(), json!({"fps": a.fps, "keyframes": frames}));
        }
        Value::Object(top)
    }

    /// [`Rig::to_json`] as indented text, ending in a newline.
    #[must_use]
    pub fn to_json_string(&self) -> String {
        let mut text = serde_json::to_string_pretty(&self.to_json()).expect("a rig document serializes");
        text.push('\n');
        text
    }
}
