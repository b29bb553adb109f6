//! Broad phase of the overlap test: which curve segments (sample k to k+1 of a posed curve) a
//! vertex bound to a given segment must look at. Built per pose on the CPU from the posed tables
//! (O(segments), no vertex involved) and shared by both backends, so they visit the same
//! partners.
//!
//! Every segment gets a bounding sphere around the part of space its sections sweep: the chord's
//! midpoint, radius half the chord (with room for the curve's bow) plus the section's reach
//! (scaled by the pose) plus, at an open end, the cap's height. A vertex lies in its own
//! segment's sphere, and any section it could be inside belongs to a segment whose sphere meets
//! that one; so the candidates of a segment are the segments whose spheres overlap its sphere.
//!
//! Each list then loses the segment's **monotone window**: the run of its own curve around it
//! over which κ_max·(R + W) < 1, with R the segment's reach, W the arc length from the segment to
//! the run's farther end and κ_max the largest curvature there. That makes T(t)·(p − c(t))
//! strictly decreasing over the run for every vertex of the segment, so the vertex's own plane is
//! the only one through it there. A segment whose list ends empty is **clean**: its vertices have
//! winding count 1 without a look.

use glam::DVec3;

use super::sections::Sections;
use crate::frames::FrameTable;

/// Candidate lists of every segment, CSR: segment g = curve·(K−1) + k lists
/// `candidates[offsets[g]..offsets[g+1]]` (global segment indices, sorted); empty = clean.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BroadPhase {
    /// Segments per curve (K − 1).
    pub segments_per_curve: usize,
    /// CSR offsets, one a segment plus one.
    pub offsets: Vec<u32>,
    /// Candidate segments of every segment, one after the other.
    pub candidates: Vec<u32>,
    /// Bounding sphere of every segment (centre, radius): a vertex outside a candidate's sphere
    /// can be neither crossed inside its sections nor be its own crossing, so the per-vertex
    /// pass skips it after one distance.
    pub spheres: Vec<(DVec3, f64)>,
}

/// Bounding sphere of one posed segment.
#[derive(Clone, Copy, Debug)]
struct Sphere {
    centre: DVec3,
    /// Its own vertices' ball grown by the near band (what the per-vertex pass skips by).
    radius: f64,
    /// The ball grown by half the near band: two segments can be near each other only where
    /// their balls lie within one near band, so the pair search sums two of these.
    half_near: f64,
    /// The radius without the near band: the ball that holds the segment's own vertices (the
    /// band reaches from another part's section towards them, not from them).
    ball: f64,
    /// Reach of the sections (scaled), without the chord or the cap.
    reach: f64,
}

impl BroadPhase {
    /// Candidate lists for a pose; `allow_clean` drops each segment's monotone window (the
    /// winding count; the thesis's test has no such shortcut).
    #[must_use]
    pub fn build(tables: &[FrameTable], sections: &Sections, allow_clean: bool) -> Self {
        let k_count = sections.samples_per_curve;
        let per_curve = k_count - 1;
        let mut spheres = Vec::with_capacity(tables.len() * per_curve);
        let diag = scene_size(tables, sections);
        for (c, table) in tables.iter().enumerate() {
            let scale_at = |k: usize| table.scale_at_arc(table.samples[k].arc_length).abs();
            for k in 0..per_curve {
                let a = &table.samples[k];
                let reach = sections.max_at(c, k).max(sections.max_at(c, k + 1)) * scale_at(k).max(scale_at(k + 1));
                let mut cap = 0.0;
                if !table.closed {
                    if k == 0 {
                        cap += sections.caps[c][0];
                    }
                    if k + 1 == per_curve {
                        cap += sections.caps[c][1];
                    }
                }
                // The Hermite curve bows off its chord by at most ~h²κ/8: 10 % of the half chord
                // covers it for any sane sampling; 2 % on the reach covers scale overshoot
                // between samples, and 1e-7 of the scene its f32 twin.
                let half = 0.5 * a.chord.length();
                // The near band past the sections (`Sections::near`, scaled like them) too, for
                // the winding count: a vertex near another part must see that part's segments
                // (the thesis's test has no near band and keeps its own reach).
                let near = if allow_clean { sections.near * scale_at(k).max(scale_at(k + 1)) } else { 0.0 };
                let ball = 1.1 * half + 1.02 * reach + cap + 1e-7 * diag;
                spheres.push(Sphere {
                    centre: a.position + a.chord * 0.5,
                    radius: ball + 1.02 * near,
                    half_near: ball + 0.51 * near,
                    ball,
                    reach,
                });
            }
        }
        use rayon::prelude::*;
        // Each segment's monotone window first, so the pairs it drops are never listed.
        let windows: Vec<Option<Window>> = if allow_clean {
            let bends: Vec<SegmentBends> = tables.iter().map(|t| SegmentBends::new(t, per_curve)).collect();
            (0..spheres.len())
                .into_par_iter()
                .map(|g| {
                    let c = g / per_curve;
                    monotone_window(&tables[c], &bends[c], g % per_curve, spheres[g].reach, per_curve)
                })
                .collect()
        } else {
            vec![None; spheres.len()]
        };
        let keeps = |g: usize, other: usize| {
            windows[g].is_none_or(|w| other / per_curve != g / per_curve || !w.holds(other % per_curve, per_curve))
        };
        let mut lists = overlapping(&spheres, keeps);
        if allow_clean {
            lists.par_iter_mut().enumerate().for_each(|(g, list)| {
                drop_one_sided(tables, sections, &spheres[g], list, per_curve);
            });
        }
        let mut offsets = Vec::with_capacity(lists.len() + 1);
        let mut candidates = Vec::new();
        offsets.push(0);
        for list in &lists {
            candidates.extend(list.iter().map(|&g| g as u32));
            offsets.push(candidates.len() as u32);
        }
        let spheres = spheres.iter().map(|s| (s.centre, s.radius)).collect();
        Self { segments_per_curve: per_curve, offsets, candidates, spheres }
    }

    /// Candidates of segment `g`.
    #[must_use]
    pub fn of(&self, g: usize) -> &[u32] {
        &self.candidates[self.offsets[g] as usize..self.offsets[g + 1] as usize]
    }

    /// The segments that are not clean, ascending.
    pub fn busy(&self) -> impl Iterator<Item = u32> + '_ {
        (0..self.offsets.len().saturating_sub(1) as u32)
            .filter(|&g| self.offsets[g as usize + 1] > self.offsets[g as usize])
    }

    /// How many segments are not clean.
    #[must_use]
    pub fn busy_segments(&self) -> usize {
        self.busy().count()
    }
}

/// A length the slack is relative to: the extent of every posed curve plus its reach.
fn scene_size(tables: &[FrameTable], sections: &Sections) -> f64 {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for t in tables {
        for s in &t.samples {
            lo = lo.min(s.position);
            hi = hi.max(s.position);
        }
    }
    let reach = sections.max_radius.iter().copied().fold(0.0, f64::max);
    if lo.x.is_finite() { (hi - lo).length() + 2.0 * reach } else { 1.0 }
}

/// For every sphere, the sorted indices of the spheres that overlap it (itself included) and that
/// `keeps(it, other)`: sweep and prune along the axis the centres spread most on (curves are long
/// and thin, so few spheres share an interval there with any one).
fn overlapping(spheres: &[Sphere], keeps: impl Fn(usize, usize) -> bool) -> Vec<Vec<usize>> {
    let n = spheres.len();
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for s in spheres {
        lo = lo.min(s.centre);
        hi = hi.max(s.centre);
    }
    let extent = hi - lo;
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_unstable_by(|&a, &b| {
        (spheres[a].centre[axis] - spheres[a].half_near).total_cmp(&(spheres[b].centre[axis] - spheres[b].half_near))
    });
    let mut lists: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (a, &i) in order.iter().enumerate() {
        let si = &spheres[i];
        let end = si.centre[axis] + si.half_near;
        if keeps(i, i) {
            lists[i].push(i);
        }
        for &j in &order[a + 1..] {
            let sj = &spheres[j];
            if sj.centre[axis] - sj.half_near > end {
                break;
            }
            // The windows first: on a clean pose they drop nearly every pair, before a distance.
            let (ij, ji) = (keeps(i, j), keeps(j, i));
            if (ij || ji) && (si.centre - sj.centre).length_squared() <= (si.half_near + sj.half_near).powi(2) {
                if ij {
                    lists[i].push(j);
                }
                if ji {
                    lists[j].push(i);
                }
            }
        }
    }
    for list in &mut lists {
        list.sort_unstable();
    }
    lists
}

/// Drops the candidates whose two planes have the whole of `ball` (every vertex of the segment
/// the list belongs to: its sphere without the near band, which only widens the section a
/// crossing is judged against) strictly on one side: f = lz·(p − c) cannot change sign between
/// their samples for any such vertex, so they hold no crossing, and no nearness either. End
/// segments with a cap stay while the ball reaches past their end plane. Exact, so both backends see the same lists and the same
/// counts; on parallel legs it leaves the few segments whose planes cut the ball.
fn drop_one_sided(tables: &[FrameTable], sections: &Sections, ball: &Sphere, list: &mut Vec<usize>, per_curve: usize) {
    list.retain(|&g| {
        let (c, k) = (g / per_curve, g % per_curve);
        let table = &tables[c];
        let side = |m: usize| {
            let s = &table.samples[m];
            let f = s.frame.z.dot(ball.centre - s.position);
            if f - ball.ball > 0.0 {
                1
            } else if f + ball.ball < 0.0 {
                -1
            } else {
                0
            }
        };
        let (a, b) = (side(k), side(k + 1));
        if a == 0 || b == 0 || a != b {
            return true;
        }
        // A cap continues the curve past its end: keep the end segment while the ball reaches
        // beyond the end plane (f > 0 past t = 1, f < 0 before t = 0).
        !table.closed
            && ((k == 0 && sections.caps[c][0] > 0.0 && a < 0)
                || (k + 1 == per_curve && sections.caps[c][1] > 0.0 && b > 0))
    });
}

/// A run of segments lo..=hi of one curve (indices may run past the seam of a closed curve).
#[derive(Clone, Copy, Debug)]
struct Window {
    lo: isize,
    hi: isize,
}

impl Window {
    /// Whether segment m (of `per_curve`) is in the run: some lift m + j·n lies in [lo, hi].
    fn holds(&self, m: usize, per_curve: usize) -> bool {
        let (m, n) = (m as isize, per_curve as isize);
        if self.lo >= 0 && self.hi < n {
            return self.lo <= m && m <= self.hi;
        }
        let shift = (self.lo - m).div_euclid(n) + isize::from((self.lo - m).rem_euclid(n) != 0);
        m + shift * n <= self.hi
    }
}

/// Each segment's largest curvature (of its two samples), with a sparse table over them: the
/// largest over any run of segments in O(1), the run's indices possibly past a closed curve's
/// seam (in (−n, 2n)).
struct SegmentBends {
    /// `levels[j][m]`: the largest of segments m..m + 2^j.
    levels: Vec<Vec<f64>>,
}

impl SegmentBends {
    fn new(table: &FrameTable, per_curve: usize) -> Self {
        let first: Vec<f64> =
            (0..per_curve).map(|m| table.samples[m].curvature.max(table.samples[m + 1].curvature)).collect();
        let mut levels = vec![first];
        let mut width = 1;
        while 2 * width <= per_curve {
            let below = levels.last().expect("a level");
            let next: Vec<f64> = (0..=per_curve - 2 * width).map(|m| below[m].max(below[m + width])).collect();
            levels.push(next);
            width *= 2;
        }
        Self { levels }
    }

    /// The largest over segments a..=b, 0 ≤ a ≤ b < n.
    fn within(&self, a: usize, b: usize) -> f64 {
        let j = (usize::BITS - 1 - (b - a + 1).leading_zeros()) as usize;
        self.levels[j][a].max(self.levels[j][b + 1 - (1 << j)])
    }

    /// The largest over the run lo..=hi (−n < lo ≤ hi < 2n, fewer than n segments).
    fn over(&self, lo: isize, hi: isize, n: isize) -> f64 {
        let mut most = 0.0f64;
        for (from, to, shift) in [(lo, hi.min(-1), n), (lo.max(0), hi.min(n - 1), 0), (lo.max(n), hi, -n)] {
            if from <= to {
                most = most.max(self.within((from + shift) as usize, (to + shift) as usize));
            }
        }
        most
    }
}

/// Segment `m` of a run around a closed curve's seam, its indices in (−n, 2n): its index on the
/// curve and the laps it is away (−1, 0 or 1). One comparison each, no integer division: this
/// runs for every step of every segment's window.
fn lap(m: isize, n: isize) -> (usize, f64) {
    if m < 0 {
        ((m + n) as usize, -1.0)
    } else if m >= n {
        ((m - n) as usize, 1.0)
    } else {
        (m as usize, 0.0)
    }
}

/// Arc length of segments lo..=hi of a curve of `n` segments (indices may run past a closed
/// curve's seam).
fn run_length(table: &FrameTable, lo: isize, hi: isize, n: isize) -> f64 {
    let ((a, lap_a), (b, lap_b)) = (lap(lo, n), lap(hi, n));
    table.samples[b + 1].arc_length - table.samples[a].arc_length + (lap_b - lap_a) * table.length
}

/// Segment k's **monotone window** on its curve: the largest run of segments around k over which
/// κ_max·(R + W) < 1, W the farthest arc length from segment k to the run's ends and R the
/// segment's reach (None where not even k itself qualifies). For every vertex of segment k,
/// |p − c(t)| ≤ R + W over the run, so f(t) = lz·(p − c(t)) strictly decreases there and its only
/// zero is the vertex's own crossing, which the count adds without looking: the run's segments
/// leave k's list. What remains is what can cross; an empty list is clean.
///
/// The run grows a segment a side in turn (below, then above) while the condition holds. Growing
/// only raises κ_max and W, so a side that fails once fails for good: the run grows on both
/// sides to the largest r with [k − r, k + r] admissible, then on the one side that still can,
/// each found by bisection over the admissible test (O(1): arc lengths by subtraction, κ_max from
/// the sparse table) — the same run as growing it a segment at a time (tested), in O(log K)
/// instead of O(K) a segment.
fn monotone_window(table: &FrameTable, bends: &SegmentBends, k: usize, reach: f64, per_curve: usize) -> Option<Window> {
    let n = per_curve as isize;
    let length_of = |lo: isize, hi: isize| run_length(table, lo, hi, n);
    let k = k as isize;
    let reach_of = |lo: isize, hi: isize| length_of(k, hi).max(length_of(lo, k));
    let holds = |lo: isize, hi: isize| bends.over(lo, hi, n) * (reach + reach_of(lo, hi)) < 1.0;
    if !holds(k, k) {
        return None;
    }
    // A grown run stays on an open curve and holds fewer than n segments.
    let admissible = |lo: isize, hi: isize| (table.closed || (lo >= 0 && hi < n)) && hi - lo + 1 < n && holds(lo, hi);
    // The largest x in [0, limit] with ok(x), ok(0) given and ok monotone (true, then false).
    let largest = |limit: isize, ok: &dyn Fn(isize) -> bool| {
        let (mut good, mut bad) = (0isize, limit + 1);
        while bad - good > 1 {
            let mid = good + (bad - good) / 2;
            if ok(mid) { good = mid } else { bad = mid }
        }
        good
    };
    let r = largest(n, &|r| r == 0 || admissible(k - r, k + r));
    let (lo, hi) = (k - r, k + r);
    if admissible(lo - 1, hi) {
        // Below grew once more and above failed: below goes on alone.
        let more = largest(n, &|a| a == 0 || admissible(lo - a, hi));
        Some(Window { lo: lo - more, hi })
    } else if admissible(lo, hi + 1) {
        let more = largest(n, &|b| b == 0 || admissible(lo, hi + b));
        Some(Window { lo, hi: hi + more })
    } else {
        Some(Window { lo, hi })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The run grown a segment at a time, a side in turn (the definition the bisection
    /// computes).
    fn stepwise(table: &FrameTable, k: usize, reach: f64, per_curve: usize) -> Option<Window> {
        let kappa = |m: usize| table.samples[m].curvature.max(table.samples[m + 1].curvature);
        let n = per_curve as isize;
        let length_of = |lo: isize, hi: isize| run_length(table, lo, hi, n);
        let reach_of = |lo: isize, hi: isize| length_of(k as isize, hi).max(length_of(lo, k as isize));
        let (mut lo, mut hi) = (k as isize, k as isize);
        let mut bend = kappa(k);
        if bend * (reach + reach_of(lo, hi)) >= 1.0 {
            return None;
        }
        loop {
            let mut grew = false;
            for side in [-1isize, 1] {
                let (nlo, nhi) = if side < 0 { (lo - 1, hi) } else { (lo, hi + 1) };
                if !table.closed && (nlo < 0 || nhi >= n) {
                    continue;
                }
                if nhi - nlo + 1 >= n {
                    continue;
                }
                let m = lap(if side < 0 { nlo } else { nhi }, n).0;
                let b = bend.max(kappa(m));
                if b * (reach + reach_of(nlo, nhi)) < 1.0 {
                    (lo, hi, bend, grew) = (nlo, nhi, b, true);
                }
            }
            if !grew {
                break;
            }
        }
        Some(Window { lo, hi })
    }

    #[test]
    fn bisected_windows_are_the_stepwise_ones() {
        let rigs = [
            crate::scenes::bench_rig_json(3),
            r#"{"version":1,"samples_per_curve":200,"curves":[{"name":"loop","closed":true,
              "control_points":[[1,0,0],[0,1,0],[-1,0,0],[0,-1,0]],
              "pose":{"control_points":[[1.5,0,0],[0,0.4,0.2],[-1,0,0],[0,-0.2,0]]}}]}"#
                .to_owned(),
            r#"{"version":1,"samples_per_curve":97,"curves":[{"name":"hook","degree":2,
              "control_points":[[0,0,0],[1,0,0],[1.2,0.3,0],[1,0.5,0],[0.6,0.4,0]]}]}"#
                .to_owned(),
        ];
        let mut compared = 0;
        for json in rigs {
            let rig = crate::rig::parse_rig(std::path::Path::new("w.json"), &json).unwrap();
            let rest = crate::pose::hierarchy::rest_tables(&rig);
            let (_, posed) = crate::pose::hierarchy::pose(&rig, &rest).unwrap();
            for table in rest.iter().chain(&posed) {
                let per_curve = table.samples.len() - 1;
                let bends = SegmentBends::new(table, per_curve);
                for k in 0..per_curve {
                    for reach in [0.0, 0.05, 0.3, 0.9] {
                        let (a, b) =
                            (monotone_window(table, &bends, k, reach, per_curve), stepwise(table, k, reach, per_curve));
                        assert_eq!(a.map(|w| (w.lo, w.hi)), b.map(|w| (w.lo, w.hi)), "segment {k}, reach {reach}");
                        compared += 1;
                    }
                }
            }
        }
        assert!(compared > 1000);
    }
}
