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
    /// See `u`.
    pub v: f64,
    /// See `u`.
    pub w: f64,
    /// Influence weight in [0, 1] (1 without an influence zone).
    pub weight: f64,
}

use crate::curve::closest::bracket;
pub use crate::curve::closest::{Closest, closest_point_on, newton_closest};

/// The most curves one vertex blends (`bind.blend`, docs/design.md §2).
pub const MAX_BLEND: usize = 4;

/// A vertex bound to several curves (`bind.blend`): its bindings, nearest first (the first is
/// its binding in the scene's list), and their weights, which sum to 1. Its posed position is
/// Σ wᵢ·pᵢ, pᵢ its place by binding i (each blended with the rest by its own influence zone).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Blend {
    /// The vertex.
    pub vertex: u32,
    /// How many parts (2 to [`MAX_BLEND`]).
    pub count: usize,
    /// Its bindings, nearest curve first.
    pub parts: [Binding; MAX_BLEND],
    /// Their weights.
    pub weights: [f64; MAX_BLEND],
}

impl Blend {
    fn new(vertex: u32, parts: &[(Binding, f64)]) -> Self {
        let mut b = Self { vertex, count: parts.len(), parts: [parts[0].0; MAX_BLEND], weights: [0.0; MAX_BLEND] };
        for (k, (binding, w)) in parts.iter().enumerate() {
            (b.parts[k], b.weights[k]) = (*binding, *w);
        }
        b
    }

    /// (binding, weight) of each part, nearest first.
    pub fn each(&self) -> impl Iterator<Item = (&Binding, f64)> {
        self.parts[..self.count].iter().zip(self.weights[..self.count].iter().copied())
    }
}

/// Every how many samples the seed index keeps one (see [`Binder::closest`]).
const SEED_STRIDE: usize = 16;

/// Everything binding needs about the rest curves, built once.
pub struct Binder<'a> {
    curves: &'a [BSpline],
    tables: &'a [FrameTable],
    influence: Vec<Option<Influence>>,
    /// A k-d tree over every `SEED_STRIDE`-th sample of every curve (and each open curve's last).
    seeds: KdTree,
    /// The largest distance between consecutive samples of any curve.
    spacing: f64,
    samples: usize,
    /// Sample positions per curve, packed (the tables' samples are 200 bytes each; the window
    /// scans read only positions).
    positions: Vec<Vec<DVec3>>,
}

/// Binding statistics, for tests and the report.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct BindStats {
    /// Most Newton steps any vertex took.
    pub max_iterations: u32,
    /// Mean Newton steps a vertex.
    pub mean_iterations: f64,
}

impl<'a> Binder<'a> {
    /// Indexes the rest curves' samples. `tables[i]` is the rest table of `curves[i]`.
    #[must_use]
    pub fn new(curves: &'a [BSpline], tables: &'a [FrameTable], influence: Vec<Option<Influence>>) -> Self {
        let samples = tables[0].samples.len();
        let mut points = Vec::new();
        let mut ids = Vec::new();
        let mut spacing: f64 = 0.0;
        for (ci, table) in tables.iter().enumerate() {
            // The repeated seam sample of a closed curve adds nothing.
            let last = if table.closed { samples - 2 } else { samples - 1 };
            for k in (0..=last).step_by(SEED_STRIDE).chain(std::iter::once(last)) {
                points.push(table.samples[k].position);
                ids.push((ci * samples + k) as u32);
            }
            for w in table.samples.windows(2) {
                spacing = spacing.max((w[1].position - w[0].position).length());
            }
        }
        let positions = tables.iter().map(|t| t.samples.iter().map(|s| s.position).collect()).collect();
        Self { curves, tables, influence, seeds: KdTree::new(&points, &ids), spacing, samples, positions }
    }

    /// The nearest sample of each curve that could hold the closest point: (curve, sample, d²).
    ///
    /// A k-d tree over every sample is slow exactly where binding lives: a vertex at distance r
    /// from a curve sampled every h has ~2r/h samples inside its nearest-neighbour ball, and the
    /// tree visits them all. So the tree holds every 16th sample; every fine sample lies within
    /// `window` (8 samples' arc) of one of them, so the fine sample nearest to p sits in the window
    /// of a seed no farther than d₀ + window (d₀ the nearest seed's distance). Seeds are scanned
    /// in order of distance and a window is skipped once its seed is farther than
    /// best + window: the result is the exact nearest fine sample of every curve within reach.
    ///
    /// With `extra` > 0 (a blend's distance) every curve whose nearest sample is within `extra`
    /// of the best is kept, not only those that tie with it.
    fn nearest_samples(&self, p: DVec3, extra: f64, out: &mut Vec<(usize, usize, f64)>) {
        let window = (SEED_STRIDE / 2 + 1) as f64 * self.spacing;
        let (_, d0) = self.seeds.nearest(p);
        // Seeds in reach: a handful on ordinary meshes, kept on the stack.
        let mut stack = [(0u32, 0.0f64); 32];
        let mut count = 0;
        let mut spill: Vec<(u32, f64)> = Vec::new();
        self.seeds.within(p, d0.sqrt() + extra + window, &mut |id, d2| {
            if count < stack.len() {
                stack[count] = (id, d2);
                count += 1;
            } else {
                spill.push((id, d2));
            }
        });
        let near: &mut [(u32, f64)] = if spill.is_empty() {
            &mut stack[..count]
        } else {
            spill.extend_from_slice(&stack[..count]);
            &mut spill
        };
        near.sort_unstable_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        let mut best = f64::INFINITY;
        let half = SEED_STRIDE / 2 + 1;
        for &(id, d2) in near.iter() {
            if d2.sqrt() - window > best + extra + self.spacing {
                break;
            }
            let (ci, k) = (id as usize / self.samples, id as usize % self.samples);
            let closed = self.tables[ci].closed;
            let positions = &self.positions[ci];
            let period = if closed { self.samples - 1 } else { self.samples };
            // Best sample of this window, ties to the lower index.
            let (mut wk, mut wd) = (usize::MAX, f64::INFINITY);
            let (from, to) = (k as isize - half as isize, k as isize + half as isize);
            for raw in from..=to {
                let kk = if closed {
                    raw.rem_euclid(period as isize) as usize
                } else if raw < 0 || raw >= period as isize {
                    continue;
                } else {
                    raw as usize
                };
                let dd = (positions[kk] - p).length_squared();
                if dd < wd || (dd == wd && kk < wk) {
                    (wk, wd) = (kk, dd);
                }
            }
            best = best.min(wd.sqrt());
            match out.iter_mut().find(|s| s.0 == ci) {
                Some(s) if wd < s.2 || (wd == s.2 && wk < s.1) => *s = (ci, wk, wd),
                Some(_) => {}
                None => out.push((ci, wk, wd)),
            }
        }
        // Only curves whose nearest sample is within half a spacing of the best (plus the
        // blend's reach) can hold a closest point that counts.
        out.retain(|s| s.2.sqrt() <= best + extra + 0.5 * self.spacing * 1.0001 + 1e-12);
    }

    /// Closest point of `p` over all curves: (curve, closest).
    #[must_use]
    pub fn closest(&self, p: DVec3) -> (u32, Closest) {
        let mut seeds = Vec::with_capacity(2);
        self.nearest_samples(p, 0.0, &mut seeds);
        let step = 1.0 / (self.samples - 1) as f64;
        let mut best: Option<(u32, Closest)> = None;
        for &(ci, k, _) in &seeds {
            let c = self.refine(ci, k, p, step);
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
        best.expect("the nearest seed's window always yields a sample")
    }

    /// Newton from sample `k` of curve `ci` to the closest point of `p` near it.
    fn refine(&self, ci: usize, k: usize, p: DVec3, step: f64) -> Closest {
        let curve = &self.curves[ci];
        let t0 = k as f64 * step;
        let (lo, hi) = bracket(curve.closed(), t0, step);
        newton_closest(curve, p, t0, lo, hi)
    }

    /// The binding of `p` to curve `curve` at its closest point there.
    fn binding_at(&self, p: DVec3, curve: u32, c: &Closest) -> Binding {
        let lcf = self.tables[curve as usize].lcf_at(c.t);
        let o = p - lcf.origin;
        let weight = self.influence[curve as usize].map_or(1.0, |z| z.weight(o.length()));
        Binding { curve, t: c.t, u: o.dot(lcf.frame.x), v: o.dot(lcf.frame.y), w: o.dot(lcf.frame.z), weight }
    }

    /// Binds one vertex to every curve within `blend` of its nearest curve's distance d₀ (at most
    /// [`MAX_BLEND`], nearest first; ties to the lower curve index), each at its own closest point,
    /// with weights wᵢ = S(1 − (dᵢ − d₀)/blend) / Σⱼ S(1 − (dⱼ − d₀)/blend), S the smoothstep
    /// (docs/design.md §2 "Blended curves"): they sum to 1 and fall to 0 as dᵢ − d₀ → blend, so
    /// the blended position is continuous where the nearest curve changes. The first part is
    /// [`Binder::bind_point`]'s binding.
    #[must_use]
    pub fn bind_point_blended(&self, p: DVec3, blend: f64) -> (Vec<(Binding, f64)>, u32) {
        let (nearest, closest) = self.closest(p);
        let mut iterations = closest.iterations;
        let mut parts = vec![(nearest, closest.distance2.sqrt(), self.binding_at(p, nearest, &closest))];
        if blend > 0.0 {
            let mut seeds = Vec::with_capacity(MAX_BLEND);
            self.nearest_samples(p, blend, &mut seeds);
            let step = 1.0 / (self.samples - 1) as f64;
            let d0 = parts[0].1;
            for &(ci, k, _) in seeds.iter().filter(|s| s.0 as u32 != nearest) {
                let c = self.refine(ci, k, p, step);
                iterations = iterations.max(c.iterations);
                let d = c.distance2.sqrt();
                if d < d0 + blend {
                    parts.push((ci as u32, d, self.binding_at(p, ci as u32, &c)));
                }
            }
            parts[1..].sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
            parts.truncate(MAX_BLEND);
        }
        let d0 = parts[0].1;
        let smooth = |x: f64| x * x * (3.0 - 2.0 * x);
        let raw: Vec<f64> = parts
            .iter()
            .map(|(_, d, _)| if blend > 0.0 { smooth((1.0 - (d - d0) / blend).clamp(0.0, 1.0)) } else { 1.0 })
            .collect();
        let sum: f64 = raw.iter().sum();
        (parts.iter().zip(&raw).map(|((_, _, b), w)| (*b, w / sum)).collect(), iterations)
    }

    /// [`Binder::bind_all`] with blending (`bind.blend` > 0): every vertex's binding to its
    /// nearest curve, and the vertices bound to several ([`Blend`]), in vertex order.
    #[must_use]
    pub fn bind_all_blended(&self, positions: &[DVec3], blend: f64) -> (Vec<Binding>, Vec<Blend>, BindStats) {
        let out: Vec<(Vec<(Binding, f64)>, u32)> =
            positions.par_iter().map(|&p| self.bind_point_blended(p, blend)).collect();
        let max_iterations = out.iter().map(|b| b.1).max().unwrap_or(0);
        let mean_iterations = out.iter().map(|b| b.1 as f64).sum::<f64>() / out.len().max(1) as f64;
        let bindings = out.iter().map(|(parts, _)| parts[0].0).collect();
        let blends = out
            .iter()
            .enumerate()
            .filter(|(_, (parts, _))| parts.len() > 1)
            .map(|(i, (parts, _))| Blend::new(i as u32, parts))
            .collect();
        (bindings, blends, BindStats { max_iterations, mean_iterations })
    }

    /// Binds one vertex.
    #[must_use]
    pub fn bind_point(&self, p: DVec3) -> (Binding, u32) {
        let (curve, c) = self.closest(p);
        (self.binding_at(p, curve, &c), c.iterations)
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
        if !curve.closed() {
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

#[cfg(test)]
mod seed_tests {
    use super::*;
    use crate::frames::FrameSettings;

    /// The two-level seed finds the same nearest sample as a linear scan, on a curve that
    /// folds back near itself (where a wrong seed would land in the wrong basin).
    #[test]
    fn seeds_find_the_exact_nearest_sample() {
        let pts: Vec<DVec3> = [[0., 0., 0.], [3., 0., 0.], [3., 0.5, 0.], [0., 0.5, 0.], [0., 1.0, 0.2], [3., 1.0, 0.]]
            .iter()
            .map(|p| DVec3::from_array(*p))
            .collect();
        for closed in [false, true] {
            let curve = BSpline::through_points(&pts, 3, closed).unwrap();
            let curves = vec![curve];
            let tables = vec![FrameTable::rest(&curves[0], 512, FrameSettings::default())];
            let binder = Binder::new(&curves, &tables, vec![None]);
            let mut state = 7u64;
            let mut rnd = || {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (state >> 11) as f64 / (1u64 << 53) as f64
            };
            for _ in 0..2000 {
                let p = DVec3::new(rnd() * 4.0 - 0.5, rnd() * 2.0 - 0.5, rnd() - 0.5);
                let mut got = Vec::new();
                binder.nearest_samples(p, 0.0, &mut got);
                let last = if closed { 510 } else { 511 };
                let want = (0..=last)
                    .min_by(|&a, &b| {
                        let da = (tables[0].samples[a].position - p).length_squared();
                        let db = (tables[0].samples[b].position - p).length_squared();
                        da.total_cmp(&db).then(a.cmp(&b))
                    })
                    .unwrap();
                assert_eq!(got.len(), 1);
                assert_eq!(got[0].1, want, "p = {p:?}");
            }
        }
    }
}
