//! Slide and length (docs/design.md §2): where on the posed curve a vertex takes its frame.
//! Twin of `along` in `wgsl/shared/along.wgsl`.
//!
//! A vertex bound at t has rest arc length ℓ = L_rest(t); on the posed curve L(t) is the arc
//! length to t and L the whole length. `length: "stretch"` (the default) puts its frame at posed
//! arc length L(t) + slide·L — at slide 0 exactly its t, today's map — and `"keep"` at
//! ℓ + slide·L, so the mesh keeps its rest length along the axis. A closed curve wraps the arc
//! length modulo L. On an open curve an arc length before 0 or past L continues straight along
//! the end's frame, as a vertex bound past an end (w ≠ 0) does: the excess is added to w and the
//! frame taken at the end, so nothing folds back. Twist and scale keys stay at their t on the
//! curve (a key is a place on the track, not on the train); u, v (and w) are unchanged.

use crate::bind::Binding;
use crate::frames::FrameTable;

/// The binding a pose places `b` by: its t moved to where its curve's slide and length put it
/// on `posed` (w grown past an open curve's ends), or `b` itself where the curve moves nothing.
/// `rest` is the curve's rest table (the rest arc length `keep` holds).
#[must_use]
pub fn along(b: &Binding, rest: &FrameTable, posed: &FrameTable) -> Binding {
    let a = posed.along;
    if !a.moves() {
        return *b;
    }
    let total = posed.length;
    let start = if a.keep { rest.arc_length_at(b.t) } else { posed.arc_length_at(b.t) };
    let arc = start + a.slide * total;
    let mut out = *b;
    if posed.closed {
        if total > 0.0 {
            out.t = posed.t_at_arc_length(arc.rem_euclid(total));
        }
    } else if arc < 0.0 {
        (out.t, out.w) = (0.0, b.w + arc);
    } else if arc > total {
        (out.t, out.w) = (1.0, b.w + (arc - total));
    } else {
        out.t = posed.t_at_arc_length(arc);
    }
    out
}

/// [`along`] for every binding (the scene's, or one curve's parts of blended vertices).
#[must_use]
pub fn along_all(bindings: &[Binding], rest: &[FrameTable], posed: &[FrameTable]) -> Vec<Binding> {
    use rayon::prelude::*;
    bindings.par_iter().map(|b| along(b, &rest[b.curve as usize], &posed[b.curve as usize])).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curve::BSpline;
    use crate::frames::{Along, FrameSettings};
    use glam::DVec3;

    fn straight(length: f64, closed: bool) -> FrameTable {
        let pts: Vec<DVec3> = if closed {
            (0..12)
                .map(|i| {
                    let a = std::f64::consts::TAU * i as f64 / 12.0;
                    DVec3::new(a.cos(), 0.0, a.sin()) * length / std::f64::consts::TAU
                })
                .collect()
        } else {
            (0..6).map(|i| DVec3::new(length * i as f64 / 5.0, 0.0, 0.0)).collect()
        };
        FrameTable::rest(&BSpline::through_points(&pts, 3, closed).unwrap(), 512, FrameSettings::default())
    }

    #[test]
    fn arc_length_inverts_to_rounding() {
        let table = straight(3.0, false);
        for k in 0..=100 {
            let t = k as f64 / 100.0;
            let back = table.t_at_arc_length(table.arc_length_at(t));
            assert!((back - t).abs() < 1e-12, "t = {t}: {back}");
        }
    }

    #[test]
    fn slide_moves_by_arc_length_and_runs_straight_past_the_ends() {
        let rest = straight(3.0, false);
        let mut posed = rest.clone();
        posed.along = Along { slide: 0.25, keep: false };
        let b = Binding { curve: 0, t: 0.5, u: 0.1, v: 0.0, w: 0.0, weight: 1.0 };
        let moved = along(&b, &rest, &posed);
        let l = posed.length;
        assert!((posed.arc_length_at(moved.t) - (posed.arc_length_at(0.5) + 0.25 * l)).abs() < 1e-12);
        // Past the end: t = 1 and the excess along lz.
        let end = Binding { t: 0.9, ..b };
        let past = along(&end, &rest, &posed);
        assert_eq!(past.t, 1.0);
        assert!((past.w - (posed.arc_length_at(0.9) + 0.25 * l - l)).abs() < 1e-12);
        // Slide 0 and stretch: the binding itself, bit for bit.
        posed.along = Along::default();
        assert_eq!(along(&b, &rest, &posed), b);
    }

    #[test]
    fn closed_curves_wrap_and_keep_holds_the_rest_arc_length() {
        let rest = straight(4.0, true);
        let mut posed = rest.clone();
        posed.along = Along { slide: 0.75, keep: false };
        let b = Binding { curve: 0, t: 0.5, u: 0.0, v: 0.1, w: 0.0, weight: 1.0 };
        let moved = along(&b, &rest, &posed);
        assert!((moved.t - 0.25).abs() < 1e-9, "0.5 + 0.75 wraps to 0.25 on a uniform circle: {}", moved.t);
        assert_eq!(moved.w, 0.0);
        // A posed curve twice as long: keep puts the vertex at its rest arc length.
        let long = straight(6.0, false);
        let mut posed = straight(12.0, false);
        posed.along = Along { slide: 0.0, keep: true };
        let b = Binding { curve: 0, t: 0.5, u: 0.1, v: 0.0, w: 0.0, weight: 1.0 };
        let kept = along(&b, &long, &posed);
        assert!((posed.arc_length_at(kept.t) - long.arc_length_at(0.5)).abs() < 1e-9);
    }
}
