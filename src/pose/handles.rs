//! LCF handles (thesis §3.6.1; DESIGN.md §2 "LCF handles"): the user grabs the frame at a
//! parameter t of a curve and says where it must be and how it must point; the curve and the
//! frames between follow.
//!
//! Solved once per pose, per curve, on the CPU, in two steps:
//!
//! 1. **The curve.** Every `position` (c(t) = p) and `tangent` (c′(t) = |c₀′(t)|·unit(d), the
//!    speed of the curve before handles kept) is a linear row in the distinct control points;
//!    the change of least Σ|ΔPⱼ|² that meets them all is [`minimal_norm_change`]. A position
//!    handle moves only the control points whose basis is non-zero at its t.
//! 2. **The frames.** `x`, `twist_degrees` and `scale` become keys in the curve's own twist and
//!    scale sets, so the LCFs between handles interpolate exactly as between keys. `x` asks
//!    that lx(t) be x projected onto the solved curve's normal plane: its key is the angle that
//!    takes the frame method's lx there (the closing spread of carried frames on closed curves
//!    included) to that direction, wrapped to within half a turn of the twist the curve's own
//!    keys give at t, so a handle never adds a turn the user did not ask for.
//!
//! The cost is per curve: a k × k decomposition for k constraints and, only for `x` handles, a
//! key-free LCF table of the solved curve (O(samples)). Nothing here walks vertices.

use std::f64::consts::{PI, TAU};

use glam::DVec3;

use crate::curve::BSpline;
use crate::curve::constrained::{Constraint, minimal_norm_change};
use crate::frames::{FrameTable, KeyCurve, Keys};
use crate::limits::MAX_KEYS;
use crate::rig::{Handle, Turn};

/// Why a curve's handles cannot be met: which handle, which of its keys (`None`: the handle as
/// a whole), and what is wrong. The rig parser turns it into a JSON path
/// (`curves[0].handles[1].x: x runs along the tangent`).
#[derive(Clone, Debug, PartialEq)]
pub struct HandleError {
    pub handle: usize,
    pub field: Option<&'static str>,
    pub message: String,
}

impl HandleError {
    fn new(handle: usize, field: &'static str, message: impl Into<String>) -> Self {
        Self { handle, field: Some(field), message: message.into() }
    }

    /// The place inside a curve: `handles[1].x`.
    #[must_use]
    pub fn place(&self) -> String {
        match self.field {
            Some(f) => format!("handles[{}].{f}", self.handle),
            None => format!("handles[{}]", self.handle),
        }
    }
}

/// Below this sine of the angle between `x` and the solved tangent, x names no direction in the
/// normal plane (`x` runs along the tangent).
pub const X_ALONG_TANGENT: f64 = 1e-6;

/// Checks what can be checked of handles without solving: t in range, finite numbers, non-zero
/// directions, scale not negative.
pub fn check(handles: &[Handle], closed: bool) -> Result<(), HandleError> {
    for (i, h) in handles.iter().enumerate() {
        if !h.t.is_finite() || !(0.0..=1.0).contains(&h.t) {
            return Err(HandleError::new(i, "t", format!("t = {} is outside [0, 1]", h.t)));
        }
        if closed && h.t >= 1.0 {
            return Err(HandleError::new(i, "t", "on a closed curve t must be below 1 (t = 1 is t = 0)"));
        }
        if h.position.is_some_and(|p| !p.is_finite()) {
            return Err(HandleError::new(i, "position", "position is not finite"));
        }
        if let Some(d) = h.tangent {
            if !d.is_finite() {
                return Err(HandleError::new(i, "tangent", "tangent is not finite"));
            }
            if d.length() < 1e-12 {
                return Err(HandleError::new(i, "tangent", "tangent must not be the zero vector"));
            }
        }
        match h.turn {
            Some(Turn::X(x)) if !x.is_finite() => return Err(HandleError::new(i, "x", "x is not finite")),
            Some(Turn::X(x)) if x.length() < 1e-12 => {
                return Err(HandleError::new(i, "x", "x must not be the zero vector"));
            }
            Some(Turn::Twist(a)) if !a.is_finite() => {
                return Err(HandleError::new(i, "twist_degrees", "twist_degrees is not finite"));
            }
            _ => {}
        }
        if let Some(s) = h.scale
            && !(s.is_finite() && s >= 0.0)
        {
            return Err(HandleError::new(i, "scale", "scale must be finite and not negative"));
        }
    }
    Ok(())
}

/// Step 1: the curve of least control-point change that meets every position and tangent.
/// `curve` is the pose before handles (for a child, already carried by its parent).
pub fn solve_curve(curve: &BSpline, handles: &[Handle]) -> Result<BSpline, HandleError> {
    check(handles, curve.closed)?;
    let mut constraints = Vec::new();
    let mut owners: Vec<(usize, &'static str)> = Vec::new();
    let size = curve.distinct_points().iter().map(|p| p.length()).fold(1.0, f64::max);
    for (i, h) in handles.iter().enumerate() {
        if let Some(p) = h.position {
            constraints.push(Constraint { row: curve.basis_row(h.t, 0), target: p });
            owners.push((i, "position"));
        }
        if let Some(d) = h.tangent {
            let speed = curve.evaluate(h.t).d1.length();
            if speed <= 1e-12 * size {
                return Err(HandleError::new(
                    i,
                    "tangent",
                    format!(
                        "the curve has no speed at t = {} before handles, so the tangent has no length to keep",
                        h.t
                    ),
                ));
            }
            constraints.push(Constraint { row: curve.basis_row(h.t, 1), target: d.normalize() * speed });
            owners.push((i, "tangent"));
        }
    }
    if constraints.is_empty() {
        return Ok(curve.clone());
    }
    let points = minimal_norm_change(curve.distinct_points(), &constraints).map_err(|dep| {
        let first = owners[dep.involved[0]];
        let mut named: Vec<String> =
            dep.involved.iter().map(|&c| format!("handles[{}].{}", owners[c].0, owners[c].1)).collect();
        named.dedup();
        HandleError {
            handle: first.0,
            field: Some(first.1),
            message: format!(
                "these constraints cannot all be met by moving the curve's {} control points: {} (condition number {:.1e}; two positions or tangents at one t, or more constraints than the control points can take)",
                curve.distinct_points().len(),
                named.join(", "),
                dep.condition
            ),
        }
    })?;
    Ok(curve.with_distinct_points(&points))
}

/// Step 2: the curve's own twist and scale keys with the handles' keys merged in (sorted by t).
/// `solved` builds the key-free LCF table of the solved curve (its base frames, closing spread
/// and arc length); it is called only where an `x` handle needs it.
pub fn merge_keys(
    solved: impl FnOnce() -> FrameTable,
    twist: &Keys,
    scale: &Keys,
    handles: &[Handle],
) -> Result<(Keys, Keys), HandleError> {
    // The key-free table of the solved curve (O(samples)) and the own twist on it, built only
    // when an `x` handle needs an angle measured on the curve's frames.
    let mut solved = Some(solved);
    let mut measured: Option<(FrameTable, KeyCurve)> = None;
    let mut twist_keys: Vec<(f64, f64, Option<usize>)> = twist.keys.iter().map(|k| (k.0, k.1, None)).collect();
    let mut scale_keys: Vec<(f64, f64, Option<usize>)> = scale.keys.iter().map(|k| (k.0, k.1, None)).collect();
    for (i, h) in handles.iter().enumerate() {
        match h.turn {
            Some(Turn::Twist(a)) => twist_keys.push((h.t, a, Some(i))),
            Some(Turn::X(x)) => {
                if let Some(build) = solved.take() {
                    let table = build();
                    let arcs = twist.keys.iter().map(|k| table.arc_length_at(k.0)).collect();
                    let own = KeyCurve::resolve(twist, arcs, table.length, table.closed, 0.0);
                    measured = Some((table, own));
                }
                let (table, own_twist) = measured.as_ref().expect("built for the first x handle");
                twist_keys.push((h.t, x_key(table, own_twist, h.t, x, i)?, Some(i)));
            }
            None => {}
        }
        if let Some(s) = h.scale {
            scale_keys.push((h.t, s, Some(i)));
        }
    }
    let twist_field = |i: usize| match handles[i].turn {
        Some(Turn::X(_)) => "x",
        _ => "twist_degrees",
    };
    Ok((
        Keys { interpolation: twist.interpolation, keys: one_set(twist_keys, "twist", twist_field)? },
        Keys { interpolation: scale.interpolation, keys: one_set(scale_keys, "scale", |_| "scale")? },
    ))
}

/// The twist key that turns the frame method's lx at t onto x (projected), wrapped into
/// (θ₀ − π, θ₀ + π] around the curve's own twist θ₀ there.
fn x_key(solved: &FrameTable, own_twist: &KeyCurve, t: f64, x: DVec3, handle: usize) -> Result<f64, HandleError> {
    let lcf = solved.lcf_at(t);
    let z = lcf.frame.z;
    let across = x - z * x.dot(z);
    if across.length() <= X_ALONG_TANGENT * x.length() {
        return Err(HandleError::new(
            handle,
            "x",
            format!(
                "x runs along the tangent (the solved curve's lz at t = {t} is [{:.4}, {:.4}, {:.4}]): it names no direction in the normal plane",
                z.x, z.y, z.z
            ),
        ));
    }
    let target = across.normalize();
    // lx' = cos δ·lx + sin δ·ly (Frame::twisted), so δ is target's angle in the (lx, ly) plane.
    let delta = target.dot(lcf.frame.y).atan2(target.dot(lcf.frame.x));
    let theta0 = own_twist.value(solved.arc_length_at(t));
    let mut key = delta + ((theta0 - delta) / TAU).round() * TAU;
    if key <= theta0 - PI {
        key += TAU;
    } else if key > theta0 + PI {
        key -= TAU;
    }
    Ok(key)
}

/// Sorts one key set and refuses two keys at one t or more than [`MAX_KEYS`]; errors name the
/// handle (a handle key is never silently dropped in favour of another).
fn one_set(
    mut keys: Vec<(f64, f64, Option<usize>)>,
    what: &str,
    field: impl Fn(usize) -> &'static str,
) -> Result<Vec<(f64, f64)>, HandleError> {
    keys.sort_by(|a, b| a.0.total_cmp(&b.0));
    for w in keys.windows(2) {
        if w[0].0 == w[1].0 {
            let (handle, other) = match (w[0].2, w[1].2) {
                // The later handle is the one that meets a key already set.
                (Some(a), Some(b)) => (a.max(b), format!("handles[{}]", a.min(b))),
                (Some(h), None) | (None, Some(h)) => (h, format!("a {what} key of the curve")),
                (None, None) => unreachable!("own keys are distinct (checked at load)"),
            };
            return Err(HandleError::new(
                handle,
                field(handle),
                format!("{other} already sets the {what} at t = {} (one {what} key per t)", w[0].0),
            ));
        }
    }
    if keys.len() > MAX_KEYS {
        let handle = keys.iter().filter_map(|k| k.2).max().expect("only handles add keys past the limit");
        return Err(HandleError::new(
            handle,
            field(handle),
            format!("the curve's {what} keys and its handles' make {} keys; at most {MAX_KEYS}", keys.len()),
        ));
    }
    Ok(keys.into_iter().map(|k| (k.0, k.1)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frames::{FrameSettings, Interpolation};

    fn rod() -> BSpline {
        let pts: Vec<DVec3> = (0..8).map(|i| DVec3::new(i as f64 * 0.5, 0.0, 0.0)).collect();
        BSpline::from_control_points(&pts, 3, false).unwrap()
    }

    #[test]
    fn position_and_tangent_are_met_with_the_old_speed() {
        let c = rod();
        let speed = c.evaluate(0.4).d1.length();
        let h = Handle::at(0.4).position(DVec3::new(1.5, 0.7, 0.2)).tangent(DVec3::new(1.0, 1.0, 0.0));
        let s = solve_curve(&c, &[h]).unwrap();
        let at = s.evaluate(0.4);
        assert!((at.position - DVec3::new(1.5, 0.7, 0.2)).length() < 1e-12 * 1.7);
        assert!((at.d1.normalize() - DVec3::new(1.0, 1.0, 0.0).normalize()).length() < 1e-12);
        assert!((at.d1.length() - speed).abs() < 1e-12 * speed);
    }

    #[test]
    fn x_key_wraps_around_the_own_twist() {
        let c = rod();
        let settings = FrameSettings::default();
        let table = FrameTable::rest(&c, 256, settings);
        // Own keys give θ₀ = 3 turns + a bit at t = 0.5; the handle's key must land within half
        // a turn of it, and lx must point along x.
        let own =
            Keys { interpolation: Interpolation::Linear, keys: vec![(0.0, 6.0 * PI + 0.1), (1.0, 6.0 * PI + 0.1)] };
        let h = Handle::at(0.5).x(DVec3::new(0.0, 1.0, 1.0));
        let (twist, _) = merge_keys(|| table.clone(), &own, &Keys::none(), &[h]).unwrap();
        let key = twist.keys[1];
        assert_eq!(key.0, 0.5);
        assert!((key.1 - (6.0 * PI + 0.1)).abs() <= PI, "{key:?}");
        let lx = table.lcf_at(0.5).frame.twisted(key.1).x;
        assert!((lx - DVec3::new(0.0, 1.0, 1.0).normalize()).length() < 1e-12, "{lx:?}");
    }

    #[test]
    fn key_clashes_name_the_handle_and_what_it_meets() {
        let table = FrameTable::rest(&rod(), 64, FrameSettings::default());
        let own = Keys { interpolation: Interpolation::Cosine, keys: vec![(0.5, 0.0)] };
        let err =
            merge_keys(|| table.clone(), &own, &Keys::none(), &[Handle::at(0.25), Handle::at(0.5).twist_degrees(30.0)])
                .unwrap_err();
        assert_eq!(err.place(), "handles[1].twist_degrees");
        assert!(err.message.contains("a twist key of the curve"), "{}", err.message);
        let err = merge_keys(
            || table.clone(),
            &Keys::none(),
            &Keys::none(),
            &[Handle::at(0.3).scale(1.0), Handle::at(0.3).scale(2.0)],
        )
        .unwrap_err();
        assert_eq!(err.place(), "handles[1].scale");
        assert!(err.message.contains("handles[0]"), "{}", err.message);
    }
}
