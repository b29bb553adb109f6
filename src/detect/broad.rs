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
//! A segment is **clean** — its list left empty, its vertices skipped — when every candidate is
//! on its own curve and the curve cannot fold back over that window: with W the arc length from
//! the segment to its farthest candidate, R its reach and κ_max the largest curvature there,
//! κ_max·(R + W) < 1 makes T(t)·(p − c(t)) strictly decreasing over the window for every vertex
//! of the segment, so the vertex's own plane is the only one through it (winding count 1).

use std::collections::HashMap;

use glam::DVec3;

use super::sections::Sections;
use crate::frames::FrameTable;

/// Candidate lists of every segment, CSR: segment g = curve·(K−1) + k lists
/// `candidates[offsets[g]..offsets[g+1]]` (global segment indices, sorted); empty = clean.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct BroadPhase {
    pub segments_per_curve: usize,
    pub offsets: Vec<u32>,
    pub candidates: Vec<u32>,
}

/// Bounding sphere of one posed segment.
#[derive(Clone, Copy, Debug)]
struct Sphere {
    centre: DVec3,
    radius: f64,
    /// Reach of the sections (scaled), without the chord or the cap.
    reach: f64,
}

impl BroadPhase {
    /// Candidate lists for a pose; `allow_clean` empties the lists of clean segments (the
    /// winding count; the thesis's test has no such shortcut).
    #[must_use]
    pub fn build(tables: &[FrameTable], sections: &Sections, allow_clean: bool) -> Self {
        let k_count = sections.samples_per_curve;
        let per_curve = k_count - 1;
        let mut spheres = Vec::with_capacity(tables.len() * per_curve);
        let diag = scene_size(tables, sections);
        for (c, table) in tables.iter().enumerate() {
            let scale_at = |k: usize| table.scale.value(table.samples[k].arc_length).abs();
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
                spheres.push(Sphere {
                    centre: a.position + a.chord * 0.5,
                    radius: 1.1 * half + 1.02 * reach + cap + 1e-7 * diag,
                    reach,
                });
            }
        }
        let mut lists = overlapping(&spheres);
        for (g, list) in lists.iter_mut().enumerate() {
            let (c, k) = (g / per_curve, g % per_curve);
            if allow_clean && is_clean(&tables[c], k, spheres[g].reach, list, c, per_curve) {
                list.clear();
            }
        }
        let mut offsets = Vec::with_capacity(lists.len() + 1);
        let mut candidates = Vec::new();
        offsets.push(0);
        for list in &lists {
            candidates.extend(list.iter().map(|&g| g as u32));
            offsets.push(candidates.len() as u32);
        }
        Self { segments_per_curve: per_curve, offsets, candidates }
    }

    /// Candidates of segment `g`.
    #[must_use]
    pub fn of(&self, g: usize) -> &[u32] {
        &self.candidates[self.offsets[g] as usize..self.offsets[g + 1] as usize]
    }

    /// Segments that are not clean.
    #[must_use]
    pub fn busy_segments(&self) -> usize {
        self.offsets.windows(2).filter(|w| w[1] > w[0]).count()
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

/// For every sphere, the sorted indices of the spheres that overlap it (itself included): a
/// uniform grid of cells twice the mean radius, each sphere entered in the cells its box covers.
fn overlapping(spheres: &[Sphere]) -> Vec<Vec<usize>> {
    let n = spheres.len();
    let mean = spheres.iter().map(|s| s.radius).sum::<f64>() / n.max(1) as f64;
    let cell = (2.0 * mean).max(1e-12);
    let key = |p: DVec3| (p / cell).floor().as_ivec3();
    let mut grid: HashMap<glam::IVec3, Vec<usize>> = HashMap::new();
    for (i, s) in spheres.iter().enumerate() {
        let (lo, hi) = (key(s.centre - s.radius), key(s.centre + s.radius));
        for x in lo.x..=hi.x {
            for y in lo.y..=hi.y {
                for z in lo.z..=hi.z {
                    grid.entry(glam::IVec3::new(x, y, z)).or_default().push(i);
                }
            }
        }
    }
    let mut lists: Vec<Vec<usize>> = vec![Vec::new(); n];
    for members in grid.values() {
        for (a, &i) in members.iter().enumerate() {
            for &j in &members[a..] {
                let (si, sj) = (&spheres[i], &spheres[j]);
                if (si.centre - sj.centre).length_squared() <= (si.radius + sj.radius).powi(2) {
                    lists[i].push(j);
                    if i != j {
                        lists[j].push(i);
                    }
                }
            }
        }
    }
    for list in &mut lists {
        list.sort_unstable();
        list.dedup();
    }
    lists
}

/// The clean test of the module docs for segment k of curve `c`.
fn is_clean(table: &FrameTable, k: usize, reach: f64, list: &[usize], c: usize, per_curve: usize) -> bool {
    let mid = |m: usize| 0.5 * (table.samples[m].arc_length + table.samples[m + 1].arc_length);
    let half = |m: usize| 0.5 * (table.samples[m + 1].arc_length - table.samples[m].arc_length);
    let (own_mid, own_half) = (mid(k), half(k));
    // The argument needs κ over the whole arc between the segment and its farthest candidate:
    // only a contiguous run of segments (cyclic on closed curves) has no unseen part between.
    if list.iter().any(|&g| g / per_curve != c) {
        return false;
    }
    let wrap = |m: usize| if table.closed { (m + 1) % per_curve } else { m + 1 };
    let ends = list.iter().filter(|&&g| list.binary_search(&(c * per_curve + wrap(g % per_curve))).is_err()).count();
    if ends > 1 {
        return false;
    }
    let mut window = 0.0f64;
    let mut kappa = 0.0f64;
    for &g in list {
        let m = g % per_curve;
        let mut d = (mid(m) - own_mid).abs();
        if table.closed {
            d = d.min(table.length - d);
        }
        window = window.max(d + half(m) + own_half);
        kappa = kappa.max(table.samples[m].curvature).max(table.samples[m + 1].curvature);
    }
    kappa * (reach + window) < 1.0
}
