//! Stage 1, bind: every rest vertex to its closest point over all curves, as axial coordinates
//! (curve, t, u, v, w) (thesis §3.2 eq 5, §3.5 eq 11–12). Done once per rest state, on the CPU.
//!
//! The seed is the nearest rest-curve sample from a k-d tree (O(log K) per vertex). Every curve
//! with a sample within `d₀ + h/2` of the vertex (d₀ the nearest sample distance, h the largest
//! sample spacing) might hold the true closest point, so each such curve is refined by guarded
//! Newton on D(t) = |c(t) − p|² inside the two sample intervals around its nearest sample, and the
//! smallest distance wins (ties: lower curve index, then lower t — deterministic).

pub mod kdtree;

use glam::DVec3;
use rayon::prelude::*;

use crate::curve::BSpline;
use crate::frames::FrameTable;
use crate::rig::Influence;
use kdtree::KdTree;

/// Axial coordinates of one vertex.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Binding {
    /// Index of the curve the vertex follows.
    pub curve: u32,
    /// Parameter of its closest point on the rest curve.
    pub t: f64,
    /// Offset along the rest lx, ly, lz at t (eq 5); w ≠ 0 only past the ends.
    pub u: f64,
    pub v: f64,
    pub w: f64,
    /// Influence weight in [0, 1] (1 without an influence zone).
    pub weight: f64,
}

/// A full Newton step below this (in t) is taken and ends the search: convergence is quadratic, so
/// the error left after it is ~1e-20.
const NEWTON_FINAL_STEP: f64 = 1e-10;
/// The most Newton steps before the result is taken as is.
const NEWTON_MAX_STEPS: u32 = 40;

/// Result of a closest-point search on one curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Closest {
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
    let dist = |t: f64| (curve.position(t) - p).length_squared();
    let mut t = t0;
    let mut d = dist(t);
    let mut iterations = 0;
    while iterations < NEWTON_MAX_STEPS {
        let cp = curve.evaluate(t);
        let r = cp.position - p;
        let g = 2.0 * r.dot(cp.d1);
        let h = 2.0 * (cp.d1.dot(cp.d1) + r.dot(cp.d2));
        if g == 0.0 {
            break;
        }
        iterations += 1;
        let newton = h > 0.0;
        let mut step = if newton { -g / h } else { -g.signum() * (hi - lo) * 0.25 };
        let mut next = (t + step).clamp(lo, hi);
        if newton && (next - t).abs() < NEWTON_FINAL_STEP {
            // Inside the quadratic basin D is flat to rounding: take the step without the guard.
            t = next;
            d = dist(t);
            break;
        }
        // Guard: a step must not increase the distance beyond rounding, else it is halved.
        let slack = d * 1e-12;
        let mut dn = dist(next);
        let mut halvings = 0;
        while dn > d + slack && halvings < 40 {
            step *= 0.5;
            next = (t + step).clamp(lo, hi);
            dn = dist(next);
            halvings += 1;
        }
        if dn > d + slack || next == t {
            break;
        }
        t = next;
        d = dn;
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
    let (lo, hi) = bracket(curve.closed, t0, step);
    let c = newton_closest(curve, p, t0, lo, hi);
    (c.t, c.distance2.sqrt())
}

fn bracket(closed: bool, t: f64, step: f64) -> (f64, f64) {
    if closed { (t - step, t + step) } else { ((t - step).max(0.0), (t + step).min(1.0)) }
}

/// Everything binding needs about the rest curves, built once.
pub struct Binder<'a> {
    curves: &'a [BSpline],
    tables: &'a [FrameTable],
    influence: Vec<Option<Influence>>,
    tree: KdTree,
    /// Half the largest distance between consecutive samples of any curve.
    half_spacing: f64,
    samples: usize,
}

/// Binding statistics, for tests and the report.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BindStats {
    pub max_iterations: u32,
    pub mean_iterations: f64,
}

impl<'a> Binder<'a> {
    /// Indexes the rest curves' samples. `tables[i]` is the rest table of `curves[i]`.
    #[must_use]
    pub fn new(curves: &'a [BSpline], tables: &'a [FrameTable], influence: Vec<Option<Influence>>) -> Self {
        let samples = tables[0].samples.len();
        let mut points = Vec::with_capacity(curves.len() * samples);
        let mut ids = Vec::with_capacity(points.capacity());
        let mut spacing: f64 = 0.0;
        for (ci, table) in tables.iter().enumerate() {
            for (k, s) in table.samples.iter().enumerate() {
                // The repeated seam sample of a closed curve adds nothing.
                if table.closed && k + 1 == table.samples.len() {
                    continue;
                }
                points.push(s.position);
                ids.push((ci * samples + k) as u32);
            }
            for w in table.samples.windows(2) {
                spacing = spacing.max((w[1].position - w[0].position).length());
            }
        }
        Self { curves, tables, influence, tree: KdTree::new(&points, &ids), half_spacing: 0.5 * spacing, samples }
    }

    /// Closest point of `p` over all curves: (curve, closest).
    #[must_use]
    pub fn closest(&self, p: DVec3) -> (u32, Closest) {
        let (_, d0) = self.tree.nearest(p);
        let radius = d0.sqrt() + self.half_spacing * 1.0001 + 1e-12;
        // Each curve's nearest sample inside the radius.
        let mut seeds: smallvec_lite::Seeds = smallvec_lite::Seeds::default();
        self.tree
            .within(p, radius, &mut |id, d2| seeds.offer(id as usize / self.samples, id as usize % self.samples, d2));
        let step = 1.0 / (self.samples - 1) as f64;
        let mut best: Option<(u32, Closest)> = None;
        for &(ci, k, _) in seeds.iter() {
            let curve = &self.curves[ci];
            let t0 = k as f64 * step;
            let (lo, hi) = bracket(curve.closed, t0, step);
            let c = newton_closest(curve, p, t0, lo, hi);
            let better = match &best {
                None => true,
                Some((bc, b)) => {
                    c.distance2 < b.distance2
                        || (c.distance2 == b.distance2 && ((ci as u32) < *bc || (ci as u32 == *bc && c.t < b.t)))
                }
            };
            if better {
                best = Some((ci as u32, c));
            }
        }
        best.expect("the nearest sample is always within the radius")
    }

    /// Binds one vertex.
    #[must_use]
    pub fn bind_point(&self, p: DVec3) -> (Binding, u32) {
        let (curve, c) = self.closest(p);
        let lcf = self.tables[curve as usize].lcf_at(c.t);
        let o = p - lcf.origin;
        let weight = self.influence[curve as usize].map_or(1.0, |z| z.weight(o.length()));
        (
            Binding { curve, t: c.t, u: o.dot(lcf.frame.x), v: o.dot(lcf.frame.y), w: o.dot(lcf.frame.z), weight },
            c.iterations,
        )
    }

    /// Binds every vertex in parallel.
    #[must_use]
    pub fn bind_all(&self, positions: &[DVec3]) -> (Vec<Binding>, BindStats) {
        let out: Vec<(Binding, u32)> = positions.par_iter().map(|&p| self.bind_point(p)).collect();
        let max_iterations = out.iter().map(|b| b.1).max().unwrap_or(0);
        let mean_iterations = out.iter().map(|b| b.1 as f64).sum::<f64>() / out.len().max(1) as f64;
        (out.into_iter().map(|b| b.0).collect(), BindStats { max_iterations, mean_iterations })
    }
}

/// A tiny fixed-capacity list of per-curve seeds (most vertices see one or two curves).
mod smallvec_lite {
    #[derive(Default)]
    pub struct Seeds {
        items: Vec<(usize, usize, f64)>,
    }

    impl Seeds {
        /// Keeps, per curve, the sample with the smallest distance (ties: lower sample index).
        pub fn offer(&mut self, curve: usize, k: usize, d2: f64) {
            if let Some(s) = self.items.iter_mut().find(|s| s.0 == curve) {
                if d2 < s.2 || (d2 == s.2 && k < s.1) {
                    *s = (curve, k, d2);
                }
            } else {
                self.items.push((curve, k, d2));
            }
        }

        pub fn iter(&self) -> impl Iterator<Item = &(usize, usize, f64)> {
            self.items.iter()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frames::FrameSettings;

    /// Brute force: the best of 20,000 samples, then bisection on D' over the two intervals beside it.
    fn brute_force(curve: &BSpline, p: DVec3) -> f64 {
        let n = 20_000;
        let k = (0..=n)
            .min_by(|&a, &b| {
                let da = (curve.position(a as f64 / n as f64) - p).length_squared();
                let db = (curve.position(b as f64 / n as f64) - p).length_squared();
                da.total_cmp(&db)
            })
            .unwrap();
        let (mut lo, mut hi) = ((k as f64 - 1.0) / n as f64, (k as f64 + 1.0) / n as f64);
        if !curve.closed {
            lo = lo.max(0.0);
            hi = hi.min(1.0);
        }
        // Bisection on the sign of D'(t) = 2(c − p)·c', which stays accurate near the minimum
        // where D itself is flat to rounding.
        let slope = |t: f64| {
            let cp = curve.evaluate(t);
            (cp.position - p).dot(cp.d1)
        };
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if slope(mid) > 0.0 { hi = mid } else { lo = mid }
        }
        curve.normalize_t(0.5 * (lo + hi))
    }

    #[test]
    fn newton_binding_agrees_with_brute_force_and_converges_fast() {
        let pts: Vec<DVec3> =
            [[0., 0., 0.], [1., 1., 0.], [2., -0.5, 0.3], [3., 0.2, 0.], [4., 1., -0.5], [5., 0., 0.]]
                .iter()
                .map(|p| DVec3::from_array(*p))
                .collect();
        let curve = BSpline::from_control_points(&pts, 3, false).unwrap();
        let curves = vec![curve.clone()];
        let tables = vec![FrameTable::rest(&curve, 1024, FrameSettings::default())];
        let binder = Binder::new(&curves, &tables, vec![None]);
        let mut state = 99u64;
        let mut rnd = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut max_iter = 0;
        for _ in 0..300 {
            // Points within a tube around the curve, at most half the local radius of curvature
            // away: an ordinary mesh, with a unique, well-conditioned closest point.
            let t = 0.02 + 0.96 * rnd();
            let lcf = tables[0].lcf_at(t);
            let a = rnd() * std::f64::consts::TAU;
            let r = (0.5 / lcf.curvature).min(0.3) * rnd();
            let p = lcf.origin + (lcf.frame.x * a.cos() + lcf.frame.y * a.sin()) * r;
            let (b, iters) = binder.bind_point(p);
            max_iter = max_iter.max(iters);
            let want = brute_force(&curve, p);
            assert!((b.t - want).abs() < 1e-9, "t {} vs brute force {}", b.t, want);
            // The LCF between samples is the table's Hermite interpolant: its tangent differs from
            // the exact one by ~1e-7, so w is that small but not zero.
            assert!(b.w.abs() < 1e-6 * r.max(1e-3), "w = {}", b.w);
        }
        assert!(max_iter <= 5, "Newton took {max_iter} steps");
    }

    #[test]
    fn past_the_ends_w_carries_the_overhang() {
        let pts: Vec<DVec3> = (0..4).map(|i| DVec3::new(i as f64, 0.0, 0.0)).collect();
        let curve = BSpline::from_control_points(&pts, 3, false).unwrap();
        let curves = vec![curve.clone()];
        let tables = vec![FrameTable::rest(&curve, 64, FrameSettings::default())];
        let binder = Binder::new(&curves, &tables, vec![None]);
        let (b, _) = binder.bind_point(DVec3::new(-0.5, 0.2, 0.0));
        assert_eq!(b.t, 0.0);
        assert!((b.w + 0.5).abs() < 1e-12);
        let (b, _) = binder.bind_point(DVec3::new(3.25, 0.0, 0.1));
        assert_eq!(b.t, 1.0);
        assert!((b.w - 0.25).abs() < 1e-12);
    }

    #[test]
    fn vertex_goes_to_the_nearest_of_several_curves_deterministically() {
        let a: Vec<DVec3> = (0..4).map(|i| DVec3::new(i as f64, 0.0, 0.0)).collect();
        let b: Vec<DVec3> = (0..4).map(|i| DVec3::new(i as f64, 2.0, 0.0)).collect();
        let curves = vec![
            BSpline::from_control_points(&a, 3, false).unwrap(),
            BSpline::from_control_points(&b, 3, false).unwrap(),
        ];
        let tables: Vec<FrameTable> =
            curves.iter().map(|c| FrameTable::rest(c, 128, FrameSettings::default())).collect();
        let binder = Binder::new(&curves, &tables, vec![None, None]);
        assert_eq!(binder.bind_point(DVec3::new(1.3, 0.4, 0.0)).0.curve, 0);
        assert_eq!(binder.bind_point(DVec3::new(1.3, 1.7, 0.0)).0.curve, 1);
        // Exactly between: the lower curve index, every time.
        assert_eq!(binder.bind_point(DVec3::new(1.3, 1.0, 0.0)).0.curve, 0);
    }
}
