//! [`Rig::validate`]: the rules a rig file must keep, checked on a rig value however it was built
//! (the parser, [`super::RigBuilder`], or fields set in code), so that every entry point taking a
//! `Rig` answers `Ok` or an `Err` naming the JSON path the bad field would have — never a panic
//! or a hang. The parser runs it on what it built as a last check.

use glam::DVec3;

use super::{Animation, CurvePoints, CurveRig, Rig};
use crate::curve::{BSpline, MAX_DEGREE};
use crate::error::Error;
use crate::frames::Keys;
use crate::limits::MAX_KEYS;
use crate::rig::{Handle, Turn};

/// Fewest and most LCF samples a curve (the parser's bounds).
pub const SAMPLES: std::ops::RangeInclusive<usize> = 16..=65_536;

fn invalid(place: impl Into<String>, message: impl Into<String>) -> Error {
    Error::Invalid { place: place.into(), message: message.into() }
}

impl Rig {
    /// Checks every rule of the rig file (docs/design.md §3) on this value: sample count, curve names,
    /// degrees, points and splines (finite, consistent with the points, as many pose as rest
    /// points), frames, key sets (t in range, strictly increasing, at most [`MAX_KEYS`], finite,
    /// scales not negative), influence radii, parents (in range, no cycle), handles (t, finite
    /// numbers, directions, reaches), edit settings and the animation (times, curves, and keyframes
    /// that pair with the curves' own keys and handles). Errors are [`Error::Invalid`] with the
    /// place a rig file would name (`curves[1].twist.keys[2].t`).
    pub fn validate(&self) -> Result<(), Error> {
        if !SAMPLES.contains(&self.samples_per_curve) {
            return Err(invalid(
                "samples_per_curve",
                format!("{} is outside {}..={}", self.samples_per_curve, SAMPLES.start(), SAMPLES.end()),
            ));
        }
        if self.curves.is_empty() {
            return Err(invalid("curves", "a rig needs at least one curve"));
        }
        if self.detect.prevent && !self.detect.can_prevent() {
            return Err(invalid("detect.prevent", super::PREVENT_NEEDS_DETECTION));
        }
        if !(self.bind.blend.is_finite() && self.bind.blend >= 0.0) {
            return Err(invalid("bind.blend", "blend must be a finite distance, not negative"));
        }
        for (i, c) in self.curves.iter().enumerate() {
            if self.curves[..i].iter().any(|o| o.name == c.name) {
                return Err(invalid(format!("curves[{i}].name"), format!("duplicate curve name `{}`", c.name)));
            }
            check_curve(i, c, self.curves.len())?;
        }
        // Parents: in range (checked above), and no chain comes back to where it started.
        for i in 0..self.curves.len() {
            let mut at = i;
            for _ in 0..=self.curves.len() {
                match self.curves[at].parent {
                    Some(link) => at = link.curve,
                    None => break,
                }
                if at == i {
                    return Err(invalid(
                        format!("curves[{i}].parent"),
                        format!("parent chain of `{}` is a cycle", self.curves[i].name),
                    ));
                }
            }
            if self.curves[at].parent.is_some() {
                return Err(invalid(format!("curves[{i}].parent"), "the parent chain runs into a cycle"));
            }
        }
        if let Some(a) = &self.animation {
            check_animation(a, &self.curves)?;
        }
        Ok(())
    }
}

fn finite(v: DVec3) -> bool {
    v.is_finite()
}

fn check_curve(i: usize, c: &CurveRig, curves: usize) -> Result<(), Error> {
    let at = |field: &str| format!("curves[{i}].{field}");
    if c.name.is_empty() {
        return Err(invalid(at("name"), "curve name must not be empty"));
    }
    if !(1..=MAX_DEGREE).contains(&c.degree) {
        return Err(invalid(at("degree"), format!("degree {} is outside 1..={MAX_DEGREE}", c.degree)));
    }
    for (what, points, spline) in [("rest", &c.rest_points, &c.rest), ("pose", &c.pose_points, &c.pose)] {
        check_points(&at(what), points, c.degree, c.closed)?;
        check_spline(&at(what), spline, c.degree, c.closed)?;
        // One source: the spline every path evaluates is the one its points make (posing reads
        // the spline; prevention's blends and `Rig::at_time` read the points).
        if points.spline(c.degree, c.closed).as_ref() != Ok(spline) {
            return Err(invalid(
                at(what),
                format!(
                    "the {what} spline is not the one its points make: change both together (CurveRig::set_{what})"
                ),
            ));
        }
    }
    if c.pose_points.points.len() != c.rest_points.points.len() {
        return Err(invalid(
            at("pose"),
            format!(
                "pose has {} points but the rest curve has {}",
                c.pose_points.points.len(),
                c.rest_points.points.len()
            ),
        ));
    }
    for (what, v) in [("frames.up", c.frames.up), ("frames.fallback", c.frames.fallback)] {
        if !finite(v) || v.length() < 1e-12 {
            return Err(invalid(at(what), "must be a finite, non-zero vector"));
        }
    }
    check_keys(&at("twist"), &c.twist, c.closed, false)?;
    check_keys(&at("scale"), &c.scale, c.closed, true)?;
    if !c.slide.is_finite() {
        return Err(invalid(at("slide"), "slide is not finite"));
    }
    if let Some(inf) = c.influence {
        if !(inf.r_min.is_finite() && inf.r_min >= 0.0) {
            return Err(invalid(at("influence.r_min"), "r_min must be finite and not negative"));
        }
        if !(inf.r_max.is_finite() && inf.r_max > inf.r_min) {
            return Err(invalid(at("influence.r_max"), "r_max must be greater than r_min"));
        }
    }
    if let Some(p) = c.parent {
        if p.curve >= curves {
            return Err(invalid(
                at("parent.curve"),
                format!("parent index {} is past the rig's {curves} curves", p.curve),
            ));
        }
        if p.curve == i {
            return Err(invalid(at("parent.curve"), "a curve cannot be its own parent (cycle)"));
        }
        if !(p.t.is_finite() && (0.0..=1.0).contains(&p.t)) {
            return Err(invalid(at("parent.t"), format!("t = {} is outside [0, 1]", p.t)));
        }
    }
    check_handles(&at("handles"), &c.handles, c.closed)?;
    if !(c.edit.falloff > 0.0 && c.edit.falloff <= 4.0) {
        return Err(invalid(
            at("edit.falloff"),
            format!("falloff = {} must be in (0, 4] (a parameter length)", c.edit.falloff),
        ));
    }
    Ok(())
}

/// The points make a curve of this degree (what `CurvePoints::spline` would refuse, checked in
/// O(points): this runs on every pose).
fn check_points(place: &str, points: &CurvePoints, degree: usize, _closed: bool) -> Result<(), Error> {
    let p = &points.points;
    if let Some(k) = p.iter().position(|q| !finite(*q)) {
        return Err(invalid(format!("{place}[{k}]"), "point is not finite"));
    }
    if p.len() < degree + 1 {
        return Err(invalid(place, format!("needs at least {} points", degree + 1)));
    }
    let first = p[0];
    if p.iter().all(|q| (*q - first).length() <= 1e-12 * (1.0 + first.length())) {
        return Err(invalid(place, "all points coincide: the curve has zero length"));
    }
    if points.kind == super::PointKind::Through
        && p.windows(2).any(|w| (w[1] - w[0]).length() <= 1e-12 * (1.0 + w[0].length()))
    {
        return Err(invalid(place, "points repeat consecutively: no curve passes through them"));
    }
    Ok(())
}

/// A spline whose fields were set in code must still be one the engine can evaluate.
fn check_spline(place: &str, s: &BSpline, degree: usize, closed: bool) -> Result<(), Error> {
    if s.degree() != degree || s.closed() != closed {
        return Err(invalid(place, "the spline's degree or closure is not the curve's"));
    }
    if !s.is_consistent() {
        return Err(invalid(
            place,
            "the spline's knots and control points do not make a curve (build it with BSpline::from_control_points)",
        ));
    }
    Ok(())
}

fn check_keys(place: &str, keys: &Keys, closed: bool, scale: bool) -> Result<(), Error> {
    if keys.keys.len() > MAX_KEYS {
        return Err(invalid(format!("{place}.keys[{MAX_KEYS}]"), format!("at most {MAX_KEYS} keys in a set")));
    }
    for (k, &(t, v)) in keys.keys.iter().enumerate() {
        let here = format!("{place}.keys[{k}]");
        if !(t.is_finite() && (0.0..=1.0).contains(&t)) {
            return Err(invalid(format!("{here}.t"), format!("t = {t} is outside [0, 1]")));
        }
        if closed && t >= 1.0 {
            return Err(invalid(format!("{here}.t"), "on a closed curve t must be below 1 (t = 1 is t = 0)"));
        }
        if k > 0 && t <= keys.keys[k - 1].0 {
            let prev = keys.keys[k - 1].0;
            let why = if t == prev {
                format!("duplicate key at t = {t}")
            } else {
                format!("keys must be sorted by t ({t} follows {prev})")
            };
            return Err(invalid(format!("{here}.t"), why));
        }
        let field = if scale { "value" } else { "degrees" };
        if !v.is_finite() {
            return Err(invalid(format!("{here}.{field}"), "not finite"));
        }
        if scale && v < 0.0 {
            return Err(invalid(format!("{here}.{field}"), "scale must not be negative"));
        }
    }
    Ok(())
}

fn check_handles(place: &str, handles: &[Handle], closed: bool) -> Result<(), Error> {
    super::handle::check(handles, closed)
        .map_err(|(i, field, message)| invalid(format!("{place}[{i}].{field}"), message))
}

fn check_animation(a: &Animation, curves: &[CurveRig]) -> Result<(), Error> {
    if !(a.fps > 0.0 && a.fps <= 1000.0) {
        return Err(invalid("animation.fps", "fps must be in (0, 1000]"));
    }
    for (j, k) in a.keyframes.iter().enumerate() {
        let at = format!("animation.keyframes[{j}]");
        if !(k.time.is_finite() && k.time >= 0.0) {
            return Err(invalid(format!("{at}.time"), "time must be finite and not negative"));
        }
        if j > 0 && k.time <= a.keyframes[j - 1].time {
            return Err(invalid(
                format!("{at}.time"),
                format!("keyframes must have increasing times ({} follows {})", k.time, a.keyframes[j - 1].time),
            ));
        }
        for (n, (ci, key)) in k.curves.iter().enumerate() {
            let Some(curve) = curves.get(*ci) else {
                return Err(invalid(
                    format!("{at}.curves"),
                    format!("entry {n} names curve index {ci}, past the rig's {}", curves.len()),
                ));
            };
            let here = format!("{at}.curves.{}", curve.name);
            if k.curves[..n].iter().any(|(o, _)| o == ci) {
                return Err(invalid(here, "the keyframe gives this curve twice"));
            }
            if key.slide.is_some_and(|v| !v.is_finite()) {
                return Err(invalid(format!("{here}.slide"), "slide is not finite"));
            }
            if let Some(p) = &key.pose {
                check_points(&format!("{here}.pose"), p, curve.degree, curve.closed)?;
                if p.points.len() != curve.rest_points.points.len() || p.kind != curve.pose_points.kind {
                    return Err(invalid(
                        format!("{here}.pose"),
                        "a keyframe's pose must give as many points as the curve, of the same kind (blends pair them)",
                    ));
                }
            }
            for (what, given, own, scale) in
                [("twist", &key.twist, &curve.twist, false), ("scale", &key.scale, &curve.scale, true)]
            {
                if let Some(g) = given {
                    check_keys(&format!("{here}.{what}"), g, curve.closed, scale)?;
                    let ts = |k: &Keys| k.keys.iter().map(|k| k.0).collect::<Vec<f64>>();
                    if ts(g) != ts(own) {
                        return Err(invalid(
                            format!("{here}.{what}"),
                            format!("keyframe {what} keys must sit at the curve's own key t's (blends pair keys up)"),
                        ));
                    }
                }
            }
            if let Some(h) = &key.handles {
                check_handles(&format!("{here}.handles"), h, curve.closed)?;
                let kind = |h: &Handle| {
                    let turn = match h.turn {
                        Some(Turn::X(_)) => 1,
                        Some(Turn::Twist(_)) => 2,
                        None => 0,
                    };
                    (h.t, h.position.is_some(), h.tangent.is_some(), turn, h.scale.is_some(), h.reach)
                };
                if h.len() != curve.handles.len() || h.iter().zip(&curve.handles).any(|(a, b)| kind(a) != kind(b)) {
                    return Err(invalid(
                        format!("{here}.handles"),
                        "a keyframe must give the curve's handles one for one: same t, the same constraints, the same reach",
                    ));
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::parse_rig;

    fn rig() -> Rig {
        parse_rig(
            std::path::Path::new("t.json"),
            r#"{"version":1,"curves":[{"name":"a","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]},
                {"name":"b","control_points":[[0,1,0],[1,1,0],[2,1,0],[3,1,0]],"parent":{"curve":"a"}}]}"#,
        )
        .unwrap()
    }

    #[test]
    fn a_parsed_rig_is_valid_and_each_broken_rule_is_named() {
        let r = rig();
        r.validate().unwrap();
        let broken = |f: &dyn Fn(&mut Rig), want: &str| {
            let mut b = r.clone();
            f(&mut b);
            let e = b.validate().unwrap_err().to_string();
            assert!(e.contains(want), "{want}: {e}");
        };
        broken(
            &|b| b.curves[0].parent = Some(super::super::ParentLink { curve: 1, t: 0.0 }),
            "curves[0].parent: parent chain of `a` is a cycle",
        );
        broken(
            &|b| b.curves[1].parent = Some(super::super::ParentLink { curve: 7, t: 0.0 }),
            "curves[1].parent.curve: parent index 7",
        );
        broken(&|b| b.curves[1].name = "a".into(), "curves[1].name: duplicate curve name `a`");
        broken(
            &|b| b.curves[0].twist.keys = vec![(0.5, 0.0), (0.5, 1.0)],
            "curves[0].twist.keys[1].t: duplicate key at t = 0.5",
        );
        broken(
            &|b| b.curves[0].scale.keys = vec![(0.5, -1.0)],
            "curves[0].scale.keys[0].value: scale must not be negative",
        );
        broken(
            &|b| b.curves[0].twist.keys = (0..65).map(|k| (k as f64 / 100.0, 0.0)).collect(),
            "curves[0].twist.keys[64]",
        );
        broken(
            &|b| b.curves[0].handles = vec![Handle::at(0.5).position(DVec3::new(f64::NAN, 0.0, 0.0))],
            "curves[0].handles[0].position",
        );
        broken(&|b| b.curves[0].frames.up = DVec3::ZERO, "curves[0].frames.up");
        // A curve's points cannot be changed without its cache (its fields are private); the
        // pose spline and its points must agree.
        broken(
            &|b| b.curves[0].pose = b.curves[0].rest.map_points(|p| p * 2.0),
            "curves[0].pose: the pose spline is not the one its points make",
        );
        broken(
            &|b| {
                let mut points = b.curves[0].pose_points.clone();
                points.points[1].y += 1.0;
                b.curves[0].pose_points = points;
            },
            "curves[0].pose: the pose spline is not the one its points make",
        );
        broken(&|b| b.samples_per_curve = 3, "samples_per_curve");
    }
}
