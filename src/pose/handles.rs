//! LCF handles (thesis §3.6.1; docs/design.md §2 "LCF handles"): the user grabs the frame at a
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
use crate::curve::constrained::{Constraint, Group, Metric, grouped_change, minimal_norm_change};
use crate::frames::{FrameTable, KeyCurve, Keys};
use crate::limits::MAX_KEYS;
use crate::rig::{EditSettings, Handle, Turn};

/// Why a curve's handles cannot be met: which handle, which of its keys (`None`: the handle as
/// a whole), and what is wrong. The rig parser turns it into a JSON path
/// (`curves[0].handles[1].x: x runs along the tangent`).
#[derive(Clone, Debug, PartialEq)]
pub struct HandleError {
    /// Index into the curve's handles.
    pub handle: usize,
    /// The handle's field at fault (`x`, `reach`, …).
    pub field: Option<&'static str>,
    /// What is wrong.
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

/// Checks what can be checked of handles without solving ([`crate::rig::check_handles`]):
/// t in range, finite numbers, non-zero directions, scale not negative, reaches that hold t.
pub fn check(handles: &[Handle], closed: bool) -> Result<(), HandleError> {
    crate::rig::check_handles(handles, closed).map_err(|(i, field, message)| HandleError::new(i, field, message))
}

/// Most distinct control points a curve is refined to so that every handle's reach holds
/// control points to meet it (each refinement doubles the knot spans).
pub const MAX_REFINED_POINTS: usize = 256;

/// With the smooth solve and reaches, knot spans per falloff the curve is refined to.
pub const SPANS_PER_FALLOFF: f64 = 4.0;

/// The distinct control points handle `reach` lets move on `curve`: those whose basis support,
/// widened to the LCF table's sample grid (`samples` samples on [0, 1]), lies inside the reach.
/// The widening is what keeps the table itself unchanged outside the reach: a sample interval
/// that a moved point touches changes as a whole (its chord and its ends' Hermite data).
/// `None`: every point.
#[must_use]
pub fn movable(curve: &BSpline, reach: Option<(f64, f64)>, samples: usize) -> Vec<usize> {
    let m = curve.distinct_points().len();
    let Some((a, b)) = reach else { return (0..m).collect() };
    (0..m).filter(|&j| hull_within(support_hull(curve, j, samples), (a, b), curve.closed())).collect()
}

/// The support of point j rounded outwards to the sample grid: the last sample strictly before
/// its start, the first strictly after its end (open curves clamp to [0, 1]).
fn support_hull(curve: &BSpline, j: usize, samples: usize) -> (f64, f64) {
    let (lo, hi) = curve.support(j);
    let k = (samples - 1) as f64;
    // A margin of 1e-9 samples, so a knot that rounds onto a sample still counts as on it.
    let mut below = ((lo * k - 1e-9).ceil() - 1.0) / k;
    let mut above = ((hi * k + 1e-9).floor() + 1.0) / k;
    if !curve.closed() {
        below = if lo <= 0.0 { 0.0 } else { below.max(0.0) };
        above = if hi >= 1.0 { 1.0 } else { above.min(1.0) };
    }
    (below, above)
}

/// Whether the interval `hull` (possibly past [0, 1] on closed curves) lies inside `reach`.
fn hull_within((lo, hi): (f64, f64), (a, b): (f64, f64), closed: bool) -> bool {
    if !closed {
        return a <= lo && hi <= b;
    }
    let b = if b < a { b + 1.0 } else { b };
    hi - lo < 1.0 && (-2..=2).any(|n| a <= lo + n as f64 && hi + n as f64 <= b)
}

/// A handle's position and tangent rows on `curve` (the tangent at the speed of `speed_of`, the
/// curve before handles), with their field names.
fn handle_rows(
    curve: &BSpline,
    speed_of: &BSpline,
    i: usize,
    h: &Handle,
) -> Result<Vec<(Constraint, &'static str)>, HandleError> {
    let size = speed_of.distinct_points().iter().map(|p| p.length()).fold(1.0, f64::max);
    let mut rows = Vec::new();
    if let Some(p) = h.position {
        rows.push((Constraint { row: curve.basis_row(h.t, 0), target: p }, "position"));
    }
    if let Some(d) = h.tangent {
        let speed = speed_of.evaluate(h.t).d1.length();
        if speed <= 1e-12 * size {
            return Err(HandleError::new(
                i,
                "tangent",
                format!("the curve has no speed at t = {} before handles, so the tangent has no length to keep", h.t),
            ));
        }
        rows.push((Constraint { row: curve.basis_row(h.t, 1), target: d.normalize() * speed }, "tangent"));
    }
    Ok(rows)
}

/// Whether `rows`, restricted to the points `keep`, still constrain independently (each keeps
/// a real share of its weight, and two are not parallel).
fn independent_on(rows: &[Constraint], keep: &[usize]) -> bool {
    let restricted: Vec<Vec<(usize, f64)>> = rows
        .iter()
        .map(|c| {
            let norm = c.row.iter().map(|e| e.1 * e.1).sum::<f64>().sqrt().max(f64::MIN_POSITIVE);
            c.row.iter().filter(|e| keep.contains(&e.0)).map(|&(j, w)| (j, w / norm)).collect()
        })
        .collect();
    let dot = |a: &[(usize, f64)], b: &[(usize, f64)]| -> f64 {
        a.iter().map(|&(j, w)| w * b.iter().find(|e| e.0 == j).map_or(0.0, |e| e.1)).sum()
    };
    let norms: Vec<f64> = restricted.iter().map(|r| dot(r, r)).collect();
    if norms.iter().any(|&n| n < 1e-12) {
        return false;
    }
    if restricted.len() == 2 {
        let c = dot(&restricted[0], &restricted[1]);
        return norms[0] * norms[1] - c * c > 1e-10 * norms[0] * norms[1];
    }
    true
}

/// The narrowest reach around `t` whose points can meet `rows` on `curve`: over the runs of
/// consecutive points with weight at t, the sample-grid hull of the narrowest run that holds
/// independent rows. Rounded outwards to 1e-4.
fn narrowest_reach(curve: &BSpline, rows: &[Constraint], t: f64, samples: usize) -> Option<(f64, f64)> {
    let mut order: Vec<usize> = Vec::new();
    for c in rows {
        for &(j, _) in &c.row {
            if !order.contains(&j) {
                order.push(j);
            }
        }
    }
    let mut best: Option<(f64, f64)> = None;
    for start in 0..order.len() {
        for end in start..order.len() {
            let run = &order[start..=end];
            if !independent_on(rows, run) {
                continue;
            }
            // The run's hull, each support placed around t (closed curves: modulo 1).
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for &j in run {
                let (a, b) = support_hull(curve, j, samples);
                let shift = if curve.closed() { (t - a).div_euclid(1.0) } else { 0.0 };
                let (a, b) = if curve.closed() && b + shift < t {
                    (a + shift + 1.0, b + shift + 1.0)
                } else {
                    (a + shift, b + shift)
                };
                lo = lo.min(a);
                hi = hi.max(b);
            }
            if best.is_none_or(|(a, b)| hi - lo < b - a) {
                best = Some((lo, hi));
            }
        }
    }
    best.map(|(lo, hi)| {
        let (lo, hi) = ((lo * 1e4).floor() / 1e4, (hi * 1e4).ceil() / 1e4);
        if curve.closed() { (lo.rem_euclid(1.0), hi.rem_euclid(1.0)) } else { (lo.max(0.0), hi.min(1.0)) }
    })
}

/// Step 1: the curve of least control-point change (or the smoothest, `edit.solve`) that meets
/// every position and tangent. `curve` is the pose before handles (for a child, already carried
/// by its parent); `samples` is the LCF table's sample count (reaches are kept on its grid).
///
/// Each handle changes the curve by the least change within its reach that meets its own
/// constraints and holds every other handle's (their rows of its change are zero); the curve's
/// change is the sum, so every handle is met and none moves what another's reach does not
/// hold. Handles without a reach share one change over every point: today's joint solve.
/// Where a reach holds too few control points for its handle, the curve is refined (knots
/// inserted, the same curve on more points) until every reach does, up to
/// [`MAX_REFINED_POINTS`].
pub fn solve_curve(
    curve: &BSpline,
    handles: &[Handle],
    edit: &EditSettings,
    samples: usize,
) -> Result<BSpline, HandleError> {
    check(handles, curve.closed())?;
    if !handles.iter().any(Handle::moves_curve) {
        return Ok(curve.clone());
    }
    let reached = handles.iter().any(|h| h.reach.is_some() && h.moves_curve());
    // Refine until every reach holds points that can meet its handle alone.
    let mut base = curve.clone();
    loop {
        let mut short = None;
        for (i, h) in handles.iter().enumerate().filter(|(_, h)| h.reach.is_some() && h.moves_curve()) {
            let rows: Vec<Constraint> = handle_rows(&base, curve, i, h)?.into_iter().map(|r| r.0).collect();
            if !independent_on(&rows, &movable(&base, h.reach, samples)) {
                short = Some((i, rows));
                break;
            }
        }
        let Some((i, rows)) = short else { break };
        let next = base.refined();
        if next.distinct_points().len() > MAX_REFINED_POINTS {
            let h = &handles[i];
            let (a, b) = h.reach.expect("only reached handles fall short");
            let what = if h.position.is_some() && h.tangent.is_some() {
                "position and tangent"
            } else if h.position.is_some() {
                "position"
            } else {
                "tangent"
            };
            let narrowest = narrowest_reach(&base, &rows, h.t, samples)
                .map_or_else(String::new, |(x, y)| format!("; the narrowest reach that would do is [{x}, {y}]"));
            return Err(HandleError::new(
                i,
                "reach",
                format!(
                    "reach [{a}, {b}] is too narrow to meet the {what} at t = {} (no control point's support fits inside it, even refined to {} points){narrowest}",
                    h.t,
                    base.distinct_points().len()
                ),
            ));
        }
        base = next;
    }
    // The smooth solve spreads a change over `falloff`: within reaches, the control net must
    // resolve that, so the curve is refined until its knot spans are a quarter of it.
    if reached && edit.solve == crate::rig::Solve::Smooth {
        let widest = |c: &BSpline| c.knots().windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
        while widest(&base) > edit.falloff / SPANS_PER_FALLOFF {
            let next = base.refined();
            if next.distinct_points().len() > MAX_REFINED_POINTS {
                break;
            }
            base = next;
        }
    }
    let mut constraints = Vec::new();
    let mut owners: Vec<(usize, &'static str)> = Vec::new();
    let mut groups: Vec<Group> = Vec::new();
    for (i, h) in handles.iter().enumerate() {
        let rows = handle_rows(&base, curve, i, h)?;
        if rows.is_empty() {
            continue;
        }
        let points = movable(&base, h.reach, samples);
        let g = match groups.iter().position(|g| g.movable == points) {
            Some(g) => g,
            None => {
                groups.push(Group { movable: points, own: Vec::new() });
                groups.len() - 1
            }
        };
        for (row, field) in rows {
            groups[g].own.push(constraints.len());
            constraints.push(row);
            owners.push((i, field));
        }
    }
    let m = base.distinct_points().len();
    let metric = edit.metric(m, base.closed());
    let named = |involved: &[usize], condition: f64| {
        let first = owners[involved[0]];
        let mut names: Vec<String> =
            involved.iter().map(|&c| format!("handles[{}].{}", owners[c].0, owners[c].1)).collect();
        names.dedup();
        HandleError {
            handle: first.0,
            field: Some(first.1),
            message: format!(
                "these constraints cannot all be met by moving the curve's {m} control points{}: {} (condition number {condition:.1e}; two positions or tangents at one t, or more constraints than the control points can take)",
                if reached { " within the handles' reaches" } else { "" },
                names.join(", "),
            ),
        }
    };
    let points = if groups.len() == 1 && groups[0].movable.len() == m && metric == Metric::LeastChange {
        // Every handle over every point by the least change: the joint solve itself.
        minimal_norm_change(base.distinct_points(), &constraints).map_err(|d| named(&d.involved, d.condition))?
    } else {
        grouped_change(base.distinct_points(), &constraints, &groups, metric)
            .map_err(|d| named(&d.involved, d.condition))?
    };
    base.with_distinct_points(&points).map_err(|e| HandleError {
        handle: owners.first().map_or(0, |o| o.0),
        field: owners.first().map(|o| o.1),
        message: format!("the solve gave no curve: {e}"),
    })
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
                // Own keys are distinct in a valid rig (`Rig::validate`); named all the same.
                (None, None) => (0, format!("the curve's own {what} keys (twice at one t)")),
            };
            return Err(HandleError::new(
                handle,
                field(handle),
                format!("{other} already sets the {what} at t = {} (one {what} key per t)", w[0].0),
            ));
        }
    }
    if keys.len() > MAX_KEYS {
        let handle = keys.iter().filter_map(|k| k.2).max().unwrap_or(0);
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
        let s = solve_curve(&c, &[h], &EditSettings::default(), 1024).unwrap();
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
