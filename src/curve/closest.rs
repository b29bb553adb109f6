//! The closest point of a curve to a point: guarded Newton on D(t) = |c(t) − p|² (thesis
//! eq 11–12), and a one-off search that seeds it by a dense scan. Binding (`crate::bind`) seeds it
//! from a spatial index for millions of vertices; the rig parser uses the one-off search for a
//! child curve's default attachment.

use glam::DVec3;

use super::BSpline;

/// A full Newton step below this (in t) is taken and ends the search: convergence is quadratic, so
/// the error left after it is ~1e-20.
const NEWTON_FINAL_STEP: f64 = 1e-10;
/// The most Newton steps before the result is taken as is.
const NEWTON_MAX_STEPS: u32 = 40;

/// Result of a closest-point search on one curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Closest {
    /// Parameter of the closest point.
    pub t: f64,
    /// Squared distance.
    pub distance2: f64,
    /// Newton steps taken.
    pub iterations: u32,
}

/// Guarded Newton on D(t) = |c(t) − p|² from t0, kept inside [lo, hi] (an unwrapped interval on
/// closed curves). The step is t − D'/D'' (eq 12; the thesis prints `+`); where D'' ≤ 0 or a
/// step does not decrease D, it falls back to halving toward the bracket.
#[must_use]
pub fn newton_closest(curve: &BSpline, p: DVec3, t0: f64, lo: f64, hi: f64) -> Closest {
    // One curve evaluation per step: it gives D, D' and D'' at once, and checks the previous step.
    let mut t = t0;
    let mut cp = curve.evaluate(t);
    let mut r = cp.position - p;
    let mut d = r.length_squared();
    let mut iterations = 0;
    while iterations < NEWTON_MAX_STEPS {
        let g = 2.0 * r.dot(cp.d1);
        let h = 2.0 * (cp.d1.dot(cp.d1) + r.dot(cp.d2));
        if g == 0.0 {
            break;
        }
        iterations += 1;
        let newton = h > 0.0;
        let mut step = if newton { -g / h } else { -g.signum() * (hi - lo) * 0.25 };
        let final_step = newton && step.abs() < NEWTON_FINAL_STEP;
        // Guard: a step may not increase the distance beyond rounding, else it is halved.
        let slack = d * 1e-12;
        let mut halvings = 0;
        let (next, next_cp, next_r, next_d) = loop {
            let next = (t + step).clamp(lo, hi);
            let ncp = curve.evaluate(next);
            let nr = ncp.position - p;
            let nd = nr.length_squared();
            if final_step || nd <= d + slack || halvings == 40 {
                break (next, ncp, nr, nd);
            }
            step *= 0.5;
            halvings += 1;
        };
        if !final_step && next_d > d + slack {
            break;
        }
        let moved = next != t;
        (t, cp, r, d) = (next, next_cp, next_r, next_d);
        // Inside the quadratic basin the last full Newton step leaves an error of ~1e-20.
        if final_step || !moved {
            break;
        }
    }
    Closest { t: curve.normalize_t(t), distance2: d, iterations }
}

/// Closest point on one curve by a dense scan and Newton: for one-off queries (hierarchy
/// attachment), not for meshes. Returns (t, distance).
#[must_use]
pub fn closest_point_on(curve: &BSpline, p: DVec3) -> (f64, f64) {
    let n = 512;
    let step = 1.0 / n as f64;
    let k = (0..=n)
        .min_by(|&a, &b| {
            let da = (curve.position(a as f64 * step) - p).length_squared();
            let db = (curve.position(b as f64 * step) - p).length_squared();
            da.total_cmp(&db)
        })
        .unwrap_or(0);
    let t0 = k as f64 * step;
    let (lo, hi) = bracket(curve.closed(), t0, step);
    let c = newton_closest(curve, p, t0, lo, hi);
    (c.t, c.distance2.sqrt())
}

pub(crate) fn bracket(closed: bool, t: f64, step: f64) -> (f64, f64) {
    if closed { (t - step, t + step) } else { ((t - step).max(0.0), (t + step).min(1.0)) }
}
