//! Reading rig files: every error names the file and the JSON path (docs/design.md §3).

use std::path::Path;

use glam::DVec3;

use super::json::{Child, Node, Object, parse_document};
use super::*;
use crate::error::Error;
use crate::frames::{FrameMethod, Interpolation};
use crate::limits::MAX_KEYS;

/// Reads and checks a rig file.
pub fn load_rig(path: &Path) -> Result<Rig, Error> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_rig(path, &text)
}

/// Checks a rig document; `file` is only used to name the source in errors.
pub fn parse_rig(file: &Path, text: &str) -> Result<Rig, Error> {
    let doc = parse_document(file, text)?;
    let root = Node::root(file, &doc);
    let top = root.object(&["version", "samples_per_curve", "curves", "detect", "animation", "bind"])?;
    match top.get("version") {
        Some(v) => {
            let version = v.node().integer(0..=u64::MAX)?;
            if version != 1 {
                return Err(v.node().error(format!("unsupported rig version {version} (this build reads version 1)")));
            }
        }
        None => return Err(root.error("missing required key `version` (must be 1)")),
    }
    let samples_per_curve = match top.get("samples_per_curve") {
        Some(v) => v.node().integer(16..=65_536)? as usize,
        None => DEFAULT_SAMPLES,
    };
    let curves_node = top.require("curves")?;
    let items = curves_node.node().array()?;
    if items.is_empty() {
        return Err(curves_node.node().error("a rig needs at least one curve"));
    }
    let mut curves = Vec::with_capacity(items.len());
    let mut parents: Vec<Option<(String, Option<f64>, String)>> = Vec::new();
    for item in &items {
        let (curve, parent) = parse_curve(item.node())?;
        if curves.iter().any(|c: &CurveRig| c.name == curve.name) {
            return Err(item
                .node()
                .object(&CURVE_KEYS)?
                .require("name")?
                .node()
                .error(format!("duplicate curve name `{}`", curve.name)));
        }
        curves.push(curve);
        parents.push(parent);
    }
    // Resolve parent names, then refuse cycles.
    for (i, p) in parents.iter().enumerate() {
        if let Some((name, t, path)) = p {
            let Some(j) = curves.iter().position(|c| &c.name == name) else {
                return Err(Error::Rig {
                    file: file.to_owned(),
                    place: format!("{path}.curve"),
                    message: format!("unknown parent curve `{name}`"),
                });
            };
            let t = match t {
                Some(t) => *t,
                None => crate::curve::closest::closest_point_on(&curves[j].rest, curves[i].rest.position(0.0)).0,
            };
            curves[i].parent = Some(ParentLink { curve: j, t });
        }
    }
    for (i, p) in parents.iter().enumerate() {
        let mut seen = vec![false; curves.len()];
        let mut at = i;
        while let Some(link) = curves[at].parent {
            if seen[at] {
                return Err(Error::Rig {
                    file: file.to_owned(),
                    place: p.as_ref().map_or_else(|| format!("curves[{i}]"), |p| p.2.clone()),
                    message: format!("parent chain of `{}` is a cycle", curves[i].name),
                });
            }
            seen[at] = true;
            at = link.curve;
        }
    }
    let detect = match top.get("detect") {
        Some(d) => parse_detect(d.node())?,
        None => DetectSettings::default(),
    };
    let animation = match top.get("animation") {
        Some(a) => Some(parse_animation(a.node(), &curves)?),
        None => None,
    };
    let bind = match top.get("bind") {
        Some(b) => parse_bind(b.node())?,
        None => BindSettings::default(),
    };
    let rig = Rig { samples_per_curve, curves, detect, animation, bind };
    // Every rule once more on the value: what the checks above may not have caught, the
    // rules a rig built in code must keep too.
    rig.validate().map_err(|e| match e {
        Error::Invalid { place, message } => Error::Rig { file: file.to_owned(), place, message },
        other => other,
    })?;
    Ok(rig)
}

fn kind_name(kind: PointKind) -> &'static str {
    match kind {
        PointKind::Control => "control_points",
        PointKind::Through => "through_points",
    }
}

/// A keyframe's key set must sit at the curve's own key parameters, so keyframes blend value by
/// value (a set at other `t`s would have to cut over abruptly).
fn same_key_ts(node: Node<'_>, given: &Keys, own: &Keys, what: &str) -> Result<(), Error> {
    let ts = |k: &Keys| k.keys.iter().map(|k| k.0).collect::<Vec<f64>>();
    if ts(given) != ts(own) {
        return Err(node.error(format!(
            "keyframe {what} keys at t = {:?} but the curve's own {what} keys are at t = {:?}: give the curve keys at the same t (blends pair keys up)",
            ts(given),
            ts(own)
        )));
    }
    Ok(())
}

const HANDLE_KEYS: [&str; 7] = ["t", "position", "tangent", "x", "twist_degrees", "scale", "reach"];

/// A curve's `handles` (docs/design.md §2 "LCF handles", §3).
fn parse_handles(node: Node<'_>, closed: bool) -> Result<Vec<Handle>, Error> {
    let mut handles = Vec::new();
    for item in node.array()? {
        let n = item.node();
        let o = n.object(&HANDLE_KEYS)?;
        let t_child = o.require("t")?;
        let t = unit_interval(t_child.node())?;
        if closed && t >= 1.0 {
            return Err(t_child.node().error("on a closed curve t must be below 1 (t = 1 is t = 0)"));
        }
        let mut h = Handle::at(t);
        if let Some(p) = o.get("position") {
            h.position = Some(p.node().vec3()?);
        }
        for key in ["tangent", "x"] {
            if let Some(v) = o.get(key) {
                let d = v.node().vec3()?;
                if d.length() < 1e-12 {
                    return Err(v.node().error(format!("{key} must not be the zero vector")));
                }
                if key == "tangent" {
                    h.tangent = Some(d);
                } else {
                    h.turn = Some(Turn::X(d));
                }
            }
        }
        if let Some(d) = o.get("twist_degrees") {
            if h.turn.is_some() {
                return Err(d.node().error("give x or twist_degrees, not both (each sets the turn about lz)"));
            }
            h.turn = Some(Turn::Twist(d.node().number()?.to_radians()));
        }
        if let Some(v) = o.get("scale") {
            let s = v.node().number()?;
            if s < 0.0 {
                return Err(v.node().error("scale must not be negative"));
            }
            h.scale = Some(s);
        }
        if let Some(r) = o.get("reach") {
            h.reach = Some(parse_reach(r.node(), t, closed)?);
        }
        handles.push(h);
    }
    Ok(handles)
}

/// A handle's `reach: [a, b]`: two parameters of the curve with the handle's t between them
/// (on a closed curve a > b wraps across the seam).
fn parse_reach(node: Node<'_>, t: f64, closed: bool) -> Result<(f64, f64), Error> {
    let items = node.array()?;
    if items.len() != 2 {
        return Err(node.error(format!("reach needs two parameters [a, b], got {}", items.len())));
    }
    let (a, b) = (unit_interval(items[0].node())?, unit_interval(items[1].node())?);
    if closed && (a >= 1.0 || b >= 1.0) {
        return Err(node.error("on a closed curve a reach's ends must be below 1 (t = 1 is t = 0)"));
    }
    if !reach_contains((a, b), t, closed) {
        let why = if !closed && a > b {
            format!("reach [{a}, {b}] runs backwards (a must not exceed b; only closed curves wrap)")
        } else {
            format!("reach [{a}, {b}] does not contain the handle's t = {t}")
        };
        return Err(node.error(why));
    }
    Ok((a, b))
}

/// A curve's `edit` settings: which solve its handles use and over what falloff.
fn parse_edit(node: Node<'_>) -> Result<EditSettings, Error> {
    let o = node.object(&["solve", "falloff"])?;
    let mut e = EditSettings::default();
    if let Some(v) = o.get("solve") {
        e.solve = match v.node().string()? {
            "least_change" => Solve::LeastChange,
            "smooth" => Solve::Smooth,
            other => return Err(v.node().error(format!("unknown solve `{other}` (least_change, smooth)"))),
        };
    }
    if let Some(v) = o.get("falloff") {
        let f = v.node().number()?;
        if !(f > 0.0 && f <= 4.0) {
            return Err(v.node().error(format!("falloff = {f} must be in (0, 4] (a parameter length)")));
        }
        e.falloff = f;
    }
    Ok(e)
}

/// A keyframe's handles must match the curve's own one for one: same t, same constraints (so a
/// blend never makes a constraint appear or vanish between keyframes).
fn check_keyframe_handles(node: Node<'_>, own: &[Handle], given: &[Handle]) -> Result<(), Error> {
    if own.len() != given.len() {
        return Err(node.error(format!(
            "a keyframe gives {} handles but the curve has {}: give the same handles (same count and t)",
            given.len(),
            own.len()
        )));
    }
    let items = node.array()?;
    for (i, (a, b)) in own.iter().zip(given).enumerate() {
        let what = |h: &Handle| {
            let turn = match h.turn {
                Some(Turn::X(_)) => "x",
                Some(Turn::Twist(_)) => "twist_degrees",
                None => "",
            };
            (h.position.is_some(), h.tangent.is_some(), turn, h.scale.is_some())
        };
        let o = items[i].node().object(&HANDLE_KEYS)?;
        if a.t != b.t {
            return Err(o
                .require("t")?
                .node()
                .error(format!("t = {} but the curve's handles[{i}] is at t = {}", b.t, a.t)));
        }
        if what(a) != what(b) {
            return Err(items[i]
                .node()
                .error(format!("handles[{i}] must give the same keys as the curve's own handles[{i}]")));
        }
        if a.reach != b.reach {
            let reach = o.get("reach");
            let at = match &reach {
                Some(r) => r.node(),
                None => items[i].node(),
            };
            return Err(at.error(format!(
                "handles[{i}] must give the same reach as the curve's own handles[{i}] ({}): a reach is not blended",
                a.reach.map_or_else(|| "none".to_owned(), |(x, y)| format!("[{x}, {y}]"))
            )));
        }
    }
    Ok(())
}

const CURVE_KEYS: [&str; 15] = [
    "name",
    "degree",
    "closed",
    "control_points",
    "through_points",
    "pose",
    "frames",
    "twist",
    "scale",
    "influence",
    "parent",
    "handles",
    "edit",
    "slide",
    "length",
];

/// Parent as written: (name, t, JSON path of the `parent` object).
type ParentRef = Option<(String, Option<f64>, String)>;

fn parse_curve(node: Node<'_>) -> Result<(CurveRig, ParentRef), Error> {
    let obj = node.object(&CURVE_KEYS)?;
    let name_node = obj.require("name")?;
    let name = name_node.node().string()?.to_owned();
    if name.is_empty() {
        return Err(name_node.node().error("curve name must not be empty"));
    }
    let degree = match obj.get("degree") {
        Some(d) => d.node().integer(1..=crate::curve::MAX_DEGREE as u64)? as usize,
        None => 3,
    };
    let closed = match obj.get("closed") {
        Some(c) => c.node().boolean()?,
        None => false,
    };
    let (rest_points, rest_at) = points_of(node, &obj, "rest geometry")?;
    let rest = build_spline(&rest_at, &rest_points, degree, closed)?;
    let (pose_points, pose) = match obj.get("pose") {
        Some(p) => {
            let pn = p.node();
            let po = pn.object(&["control_points", "through_points"])?;
            let (pts, at) = points_of(pn, &po, "pose geometry")?;
            if pts.points.len() != rest_points.points.len() {
                return Err(at.node().error(format!(
                    "pose has {} points but the rest curve has {}",
                    pts.points.len(),
                    rest_points.points.len()
                )));
            }
            let s = build_spline(&at, &pts, degree, closed)?;
            (pts, s)
        }
        None => (rest_points.clone(), rest.clone()),
    };
    let frames = match obj.get("frames") {
        Some(f) => parse_frames(f.node())?,
        None => FrameSettings::default(),
    };
    let twist = match obj.get("twist") {
        Some(t) => parse_keys(t.node(), "degrees", closed, |d| Ok(d.to_radians()))?,
        None => Keys::none(),
    };
    let scale = match obj.get("scale") {
        Some(s) => parse_keys(s.node(), "value", closed, |v| {
            if v < 0.0 { Err("scale must not be negative".to_owned()) } else { Ok(v) }
        })?,
        None => Keys::none(),
    };
    let influence = match obj.get("influence") {
        Some(i) => {
            let n = i.node();
            let o = n.object(&["r_min", "r_max"])?;
            let r_min = o.require("r_min")?.node().number()?;
            let r_max_child = o.require("r_max")?;
            let r_max = r_max_child.node().number()?;
            if r_min < 0.0 {
                return Err(o.require("r_min")?.node().error("r_min must not be negative"));
            }
            if r_max <= r_min {
                return Err(r_max_child.node().error("r_max must be greater than r_min"));
            }
            Some(Influence { r_min, r_max })
        }
        None => None,
    };
    let parent = match obj.get("parent") {
        Some(p) => {
            let n = p.node();
            let o = n.object(&["curve", "t"])?;
            let pname = o.require("curve")?.node().string()?.to_owned();
            if pname == name {
                return Err(o.require("curve")?.node().error("a curve cannot be its own parent (cycle)"));
            }
            let t = match o.get("t") {
                Some(t) => Some(unit_interval(t.node())?),
                None => None,
            };
            Some((pname, t, n.path().to_owned()))
        }
        None => None,
    };
    let handles = match obj.get("handles") {
        Some(h) => parse_handles(h.node(), closed)?,
        None => Vec::new(),
    };
    let edit = match obj.get("edit") {
        Some(e) => parse_edit(e.node())?,
        None => EditSettings::default(),
    };
    let slide = match obj.get("slide") {
        Some(s) => s.node().number()?,
        None => 0.0,
    };
    let length = match obj.get("length") {
        Some(l) => match l.node().string()? {
            "stretch" => LengthMode::Stretch,
            "keep" => LengthMode::Keep,
            other => return Err(l.node().error(format!("unknown length `{other}` (stretch, keep)"))),
        },
        None => LengthMode::Stretch,
    };
    let curve = CurveRig {
        slide,
        length,
        handles,
        edit,
        name,
        degree,
        closed,
        rest_points,
        pose_points,
        rest,
        pose,
        frames,
        twist,
        scale,
        influence,
        parent: None,
    };
    Ok((curve, parent))
}

/// The points of a rest or pose object: exactly one of `control_points` and `through_points`.
fn points_of<'a>(node: Node<'_>, obj: &Object<'a>, what: &str) -> Result<(CurvePoints, Child<'a>), Error> {
    let (cp, tp) = (obj.get("control_points"), obj.get("through_points"));
    let (kind, child) = match (cp, tp) {
        (Some(c), None) => (PointKind::Control, c),
        (None, Some(t)) => (PointKind::Through, t),
        (Some(_), Some(t)) => {
            return Err(t.node().error("give control_points or through_points, not both"));
        }
        (None, None) => {
            return Err(node.error(format!("{what} missing: give control_points or through_points")));
        }
    };
    let points = child.node().array()?.iter().map(|p| p.node().vec3()).collect::<Result<Vec<DVec3>, Error>>()?;
    Ok((CurvePoints { kind, points }, child))
}

fn build_spline(at: &Child<'_>, pts: &CurvePoints, degree: usize, closed: bool) -> Result<BSpline, Error> {
    pts.spline(degree, closed)
        .map_err(|e| at.node().error(format!("{e} (degree {degree}{})", if closed { ", closed" } else { "" })))
}

fn unit_interval(node: Node<'_>) -> Result<f64, Error> {
    let t = node.number()?;
    if !(0.0..=1.0).contains(&t) {
        return Err(node.error(format!("t = {t} is outside [0, 1]")));
    }
    Ok(t)
}

fn parse_frames(node: Node<'_>) -> Result<FrameSettings, Error> {
    let o = node.object(&["method", "up", "fallback"])?;
    let mut s = FrameSettings::default();
    if let Some(m) = o.get("method") {
        s.method = match m.node().string()? {
            "normal_projection" => FrameMethod::NormalProjection,
            "frenet" => FrameMethod::Frenet,
            "rotation_minimizing" => FrameMethod::RotationMinimizing,
            other => {
                return Err(m.node().error(format!(
                    "unknown frame method `{other}` (normal_projection, frenet, rotation_minimizing)"
                )));
            }
        };
    }
    for (key, slot) in [("up", &mut s.up), ("fallback", &mut s.fallback)] {
        if let Some(v) = o.get(key) {
            let vec = v.node().vec3()?;
            if vec.length() < 1e-12 {
                return Err(v.node().error(format!("{key} must not be the zero vector")));
            }
            *slot = vec;
        }
    }
    Ok(s)
}

fn parse_keys(
    node: Node<'_>,
    value_key: &str,
    closed: bool,
    convert: impl Fn(f64) -> Result<f64, String>,
) -> Result<Keys, Error> {
    let o = node.object(&["interpolation", "keys"])?;
    let interpolation = match o.get("interpolation") {
        Some(i) => match i.node().string()? {
            "linear" => Interpolation::Linear,
            "cosine" => Interpolation::Cosine,
            "cubic" => Interpolation::Cubic,
            other => {
                return Err(i.node().error(format!("unknown interpolation `{other}` (linear, cosine, cubic)")));
            }
        },
        None => Interpolation::Cosine,
    };
    let mut keys: Vec<(f64, f64)> = Vec::new();
    if let Some(k) = o.get("keys") {
        for (index, item) in k.node().array()?.iter().enumerate() {
            let n = item.node();
            if index == MAX_KEYS {
                return Err(n.error(format!("at most {MAX_KEYS} keys in a set (the GPU scan solves them in place)")));
            }
            let ko = n.object(&["t", value_key])?;
            let t_child = ko.require("t")?;
            let t = unit_interval(t_child.node())?;
            if closed && t >= 1.0 {
                return Err(t_child.node().error("on a closed curve t must be below 1 (t = 1 is t = 0)"));
            }
            if let Some(&(prev, _)) = keys.last() {
                if t == prev {
                    return Err(t_child.node().error(format!("duplicate key at t = {t}")));
                }
                if t < prev {
                    return Err(t_child.node().error(format!("keys must be sorted by t ({t} follows {prev})")));
                }
            }
            let v_child = ko.require(value_key)?;
            let v = convert(v_child.node().number()?).map_err(|m| v_child.node().error(m))?;
            keys.push((t, v));
        }
    }
    Ok(Keys { interpolation, keys })
}

fn parse_detect(node: Node<'_>) -> Result<DetectSettings, Error> {
    let o = node.object(&["local", "global", "local_criterion", "global_criterion", "exact", "prevent"])?;
    let mut d = DetectSettings::default();
    if let Some(v) = o.get("local") {
        d.local = v.node().boolean()?;
    }
    if let Some(v) = o.get("global") {
        d.global = v.node().boolean()?;
    }
    if let Some(v) = o.get("local_criterion") {
        d.local_criterion = match v.node().string()? {
            "principal_normal" => LocalCriterion::PrincipalNormal,
            "conservative" => LocalCriterion::Conservative,
            other => {
                return Err(v
                    .node()
                    .error(format!("unknown local_criterion `{other}` (principal_normal, conservative)")));
            }
        };
    }
    if let Some(v) = o.get("global_criterion") {
        d.global_criterion = match v.node().string()? {
            "winding" => GlobalCriterion::Winding,
            "thesis" => GlobalCriterion::Thesis,
            other => {
                return Err(v.node().error(format!("unknown global_criterion `{other}` (winding, thesis)")));
            }
        };
    }
    if let Some(v) = o.get("exact") {
        d.exact = match v.node().string()? {
            "candidates" => ExactMode::Candidates,
            "all" => ExactMode::All,
            other => return Err(v.node().error(format!("unknown exact `{other}` (candidates, all)"))),
        };
    }
    if let Some(v) = o.get("prevent") {
        d.prevent = v.node().boolean()?;
        if d.prevent && !d.can_prevent() {
            return Err(v.node().error(super::PREVENT_NEEDS_DETECTION));
        }
    }
    Ok(d)
}

/// `bind`: how vertices are bound (`blend`, a distance in model units, finite and ≥ 0).
fn parse_bind(node: Node<'_>) -> Result<BindSettings, Error> {
    let o = node.object(&["blend"])?;
    let mut b = BindSettings::default();
    if let Some(v) = o.get("blend") {
        let d = v.node().number()?;
        if d < 0.0 {
            return Err(v.node().error(format!("blend = {d} must not be negative (a distance in model units)")));
        }
        b.blend = d;
    }
    Ok(b)
}

fn parse_animation(node: Node<'_>, curves: &[CurveRig]) -> Result<Animation, Error> {
    let o = node.object(&["fps", "keyframes"])?;
    let fps = match o.get("fps") {
        Some(f) => {
            let v = f.node().number()?;
            if !(v > 0.0 && v <= 1000.0) {
                return Err(f.node().error("fps must be in (0, 1000]"));
            }
            v
        }
        None => 30.0,
    };
    let mut keyframes: Vec<Keyframe> = Vec::new();
    if let Some(k) = o.get("keyframes") {
        for item in k.node().array()? {
            let n = item.node();
            let ko = n.object(&["time", "curves"])?;
            let tc = ko.require("time")?;
            let time = tc.node().number()?;
            if time < 0.0 {
                return Err(tc.node().error("time must not be negative"));
            }
            if let Some(prev) = keyframes.last()
                && time <= prev.time
            {
                return Err(tc
                    .node()
                    .error(format!("keyframes must have increasing times ({time} follows {})", prev.time)));
            }
            let mut entries = Vec::new();
            if let Some(c) = ko.get("curves") {
                let cn = c.node();
                let json::Json::Object(members) = cn.value else {
                    return Err(cn.error("expected an object mapping curve names to poses"));
                };
                let names: Vec<&str> = members.iter().map(|(k, _)| k.as_str()).collect();
                let co = cn.object(&names)?;
                for name in names {
                    let child = co.get(name).expect("listed key");
                    let Some(ci) = curves.iter().position(|c| c.name == name) else {
                        return Err(child.node().error(format!("unknown curve `{name}`")));
                    };
                    let curve = &curves[ci];
                    let en = child.node();
                    let eo = en.object(&["pose", "twist", "scale", "handles", "slide"])?;
                    let mut key = CurveKey::default();
                    if let Some(p) = eo.get("pose") {
                        let pn = p.node();
                        let po = pn.object(&["control_points", "through_points"])?;
                        let (pts, at) = points_of(pn, &po, "pose geometry")?;
                        if pts.points.len() != curve.rest_points.points.len() {
                            return Err(at.node().error(format!(
                                "pose has {} points but the rest curve has {}",
                                pts.points.len(),
                                curve.rest_points.points.len()
                            )));
                        }
                        if pts.kind != curve.pose_points.kind {
                            let (given, own) = (kind_name(pts.kind), kind_name(curve.pose_points.kind));
                            return Err(at.node().error(format!(
                                "the keyframe gives {given} but the curve's pose is {own}: blends need one kind"
                            )));
                        }
                        build_spline(&at, &pts, curve.degree, curve.closed)?;
                        key.pose = Some(pts);
                    }
                    if let Some(t) = eo.get("twist") {
                        let keys = parse_keys(t.node(), "degrees", curve.closed, |d| Ok(d.to_radians()))?;
                        same_key_ts(t.node(), &keys, &curve.twist, "twist")?;
                        key.twist = Some(keys);
                    }
                    if let Some(s) = eo.get("scale") {
                        let keys = parse_keys(s.node(), "value", curve.closed, |v| {
                            if v < 0.0 { Err("scale must not be negative".to_owned()) } else { Ok(v) }
                        })?;
                        same_key_ts(s.node(), &keys, &curve.scale, "scale")?;
                        key.scale = Some(keys);
                    }
                    if let Some(v) = eo.get("slide") {
                        key.slide = Some(v.node().number()?);
                    }
                    if let Some(h) = eo.get("handles") {
                        let given = parse_handles(h.node(), curve.closed)?;
                        check_keyframe_handles(h.node(), &curve.handles, &given)?;
                        key.handles = Some(given);
                    }
                    entries.push((ci, key));
                }
            }
            keyframes.push(Keyframe { time, curves: entries });
        }
    }
    Ok(Animation { fps, keyframes })
}
