//! The per-vertex overlap test, the **axial winding count**: CPU twin of
//! `wgsl/detect_overlap.wgsl`.
//!
//! The axial map sends (t, u, v) to c(t) + s(t)·(u·lx + v·ly). A deformed point p is covered once
//! for every t at which it lies in the normal plane Π(t) — f(t) = lz(t)·(p − c(t)) = 0, the
//! thesis's normal planes — *and* inside the section there (the thesis's circle, made a
//! per-direction polygon, [`super::sections`]). Each such crossing is signed by the way the plane
//! sweeps past p: f decreasing (the normal case) counts +1, increasing (inverted material, a fold)
//! −1. The sum over every curve is the degree of the axial map at p; the surface overlaps itself
//! where a vertex is covered twice or more. That is:
//!
//! - the vertex's own plane, at its own t: +1, or −1 where the fold condition holds (its
//!   f′(t) = |c′|·(κ·(o·N) − 1) is positive); always counted, whatever the section's margin says;
//! - every other sign change of f between samples k and k+1 of a candidate segment (the broad
//!   phase's list, skipping segments whose bounding sphere does not hold p): the crossing t* by linear interpolation of f, the LCF there, p's angle and
//!   radius in it against the section at t*, shrunk by [`INSIDE_MARGIN`];
//! - past an open end with a cap, +1 where p is beyond the end plane and inside the cap.
//!
//! Flag where the count is ≥ 2. Parallel and near-parallel planes (a U's legs, a ring's ends) need
//! no special rule: the other leg's planes sweep past p like any others. A vertex's arc-length
//! neighbourhood can never flag it by itself: its own crossing is excluded (the nearest crossing
//! on its own curve within 1.5 sample spacings of its t), and for the rest a fold's swallowtail
//! counts 1 + 1 − 1. A closed curve's seam is one more sample boundary (sample K−1 repeats
//! sample 0). Vertices with influence weight below 1 are not on the axial map and are not tested.

use glam::DVec3;

use super::broad::BroadPhase;
use super::sections::Sections;
use crate::bind::Binding;
use crate::frames::FrameTable;

/// Sections are shrunk by this fraction for the inside test: material bound to a child curve
/// near its joint sinks slightly into the parent's idealised tube and must not count
/// (1–2 % was enough on the thesis's scenes).
pub const INSIDE_MARGIN: f64 = crate::constants::INSIDE_MARGIN as f64;
/// Relative distance to a decision (inside test, or the sign of f at a sample) within which the
/// f32 GPU pass and this f64 reference may decide differently.
pub const DECISION_MARGIN: f64 = 1e-4;

/// The count at one vertex and whether any decision in it was within [`DECISION_MARGIN`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Winding {
    /// The signed count: the degree of the axial map at the vertex.
    pub count: i32,
    /// Crossings counted without sign (own included): how many sheets of material cover p.
    pub sheets: i32,
    /// Whether a decision in it was within the margin.
    pub uncertain: bool,
    /// Whether a crossing other than its own found it inside a section grown by the near band
    /// ([`Sections::near`]): close to another part, so its faces are tested exactly.
    pub near: bool,
}

impl Winding {
    /// Overlap: covered twice or more (count ≥ 2), or inside a fold's swallowtail, where three
    /// sheets — two forward, one inverted — cover the point (count 1, sheets ≥ 3).
    #[must_use]
    pub fn overlaps(&self) -> bool {
        self.count >= 2 || self.sheets >= 3
    }
}

/// What the per-vertex test reads.
pub struct OverlapInput<'a> {
    /// Every vertex's binding.
    pub bindings: &'a [Binding],
    /// The posed positions.
    pub positions: &'a [DVec3],
    /// The posed curves' LCF tables.
    pub tables: &'a [FrameTable],
    /// The rest sections.
    pub sections: &'a Sections,
    /// The pose's broad phase.
    pub broad: &'a BroadPhase,
}

/// Winding count of vertex `i`.
#[must_use]
pub fn winding(input: &OverlapInput<'_>, i: usize) -> Winding {
    let b = &input.bindings[i];
    let mut out = Winding { count: 1, sheets: 1, uncertain: false, near: false };
    if b.weight < 1.0 {
        return out;
    }
    let own = b.curve as usize;
    let own_table = &input.tables[own];
    let per_curve = input.broad.segments_per_curve;
    let (t_own, k_own, _) = own_table.interval(b.t);
    let candidates = input.broad.of(own * per_curve + k_own);
    if candidates.is_empty() {
        return out;
    }
    let p = input.positions[i];
    let h = 1.0 / per_curve as f64;
    let own_cap_end = super::sections::cap_end(b, own_table.closed);
    // The vertex's own crossing: the nearest one on its own curve near its t, excluded below.
    // (distance in t, value, whether it was within the near band).
    let mut own_crossing: Option<(f64, i32, bool)> = None;
    let (mut count, mut sheets, mut near) = (0i32, 0i32, 0i32);
    for &g in candidates {
        let (centre, radius) = input.broad.spheres[g as usize];
        if (p - centre).length_squared() > radius * radius {
            continue;
        }
        let (c, k) = (g as usize / per_curve, g as usize % per_curve);
        let table = &input.tables[c];
        let (a, bs) = (&table.samples[k], &table.samples[k + 1]);
        let fa = a.frame.z.dot(p - a.position);
        let fb = bs.frame.z.dot(p - bs.position);
        // Which side of a sample's plane p is on decides crossings; near the vertex's own t it
        // only decides which segment holds the own crossing, which is excluded either way.
        let near_own = c == own && {
            let mut d = ((k as f64 + 0.5) * h - t_own).abs();
            if table.closed {
                d = d.min(1.0 - d);
            }
            d < 3.0 * h
        };
        let size = a.chord.length() + input.sections.max_at(c, k).max(1e-12);
        if !near_own && fa.abs().min(fb.abs()) < DECISION_MARGIN * size {
            out.uncertain = true;
        }
        if (fa >= 0.0) != (fb >= 0.0) {
            let s = fa / (fa - fb);
            let t = (k as f64 + s) * h;
            let sweep = if fa > fb { 1 } else { -1 };
            let at = inside_section(input, c, k, s, t, p);
            out.uncertain |= at.close && !near_own;
            let value = if at.inside { sweep } else { 0 };
            count += value;
            sheets += value.abs();
            near += i32::from(at.near);
            if c == own {
                let mut d = (t - t_own).abs();
                if table.closed {
                    d = d.min(1.0 - d);
                }
                if d < 1.5 * h && own_crossing.is_none_or(|(best, _, _)| d < best) {
                    own_crossing = Some((d, value, at.near));
                }
            }
        }
        if !table.closed && input.sections.caps[c].iter().any(|&w| w > 0.0) {
            for end in 0..2 {
                let at_end = if end == 0 { k == 0 } else { k + 1 == per_curve };
                // A vertex of this very cap is covered by its own +1.
                let own_cap = c == own && own_cap_end == Some(end);
                if at_end && !own_cap {
                    let at = inside_cap(input, c, end, p);
                    out.uncertain |= at.close;
                    count += i32::from(at.inside);
                    sheets += i32::from(at.inside);
                    near += i32::from(at.near);
                }
            }
        }
    }
    if let Some((_, value, own_near)) = own_crossing {
        count -= value;
        sheets -= value.abs();
        near -= i32::from(own_near);
    }
    out.near = near > 0;
    let folded = super::fold_measure(b, input.tables, crate::rig::LocalCriterion::PrincipalNormal) >= 1.0;
    out.count = count + if folded { -1 } else { 1 };
    out.sheets = sheets + 1;
    out
}

/// Where a point lies against one section (or cap).
#[derive(Clone, Copy, Debug, Default)]
struct Against {
    /// Inside it (shrunk by [`INSIDE_MARGIN`]).
    inside: bool,
    /// That answer, or the near band's, within the decision margin.
    close: bool,
    /// Inside it grown by the near band ([`Sections::near`]).
    near: bool,
}

/// Is p inside the section of curve `c` at t (between samples k and k+1, fraction s), is the
/// answer within the decision margin, and is p within the near band of it?
fn inside_section(input: &OverlapInput<'_>, c: usize, k: usize, s: f64, t: f64, p: DVec3) -> Against {
    let lcf = input.tables[c].lcf_at(t);
    if lcf.scale.abs() < 1e-12 {
        return Against::default();
    }
    let o = p - lcf.origin;
    let (x, y) = (o.dot(lcf.frame.x) / lcf.scale, o.dot(lcf.frame.y) / lcf.scale);
    let radius = input.sections.radius_at(c, k, s, y.atan2(x));
    let limit = radius * (1.0 - INSIDE_MARGIN);
    let r = x.hypot(y);
    let grown = radius + input.sections.near;
    let margin = DECISION_MARGIN * input.sections.max_at(c, k).max(1e-12);
    Against { inside: r < limit, close: (r - limit).abs() < margin || (r - grown).abs() < margin, near: r < grown }
}

/// Is p inside the cap past end `end` (0: t = 0, 1: t = 1) of open curve `c`?
fn inside_cap(input: &OverlapInput<'_>, c: usize, end: usize, p: DVec3) -> Against {
    let height = input.sections.caps[c][end];
    if height <= 0.0 {
        return Against::default();
    }
    let t = end as f64;
    let lcf = input.tables[c].lcf_at(t);
    if lcf.scale.abs() < 1e-12 {
        return Against::default();
    }
    let o = p - lcf.origin;
    let along = o.dot(lcf.frame.z) * if end == 1 { 1.0 } else { -1.0 };
    if along <= 0.0 {
        return Against { close: along.abs() < DECISION_MARGIN * height, ..Against::default() };
    }
    let (x, y) = (o.dot(lcf.frame.x) / lcf.scale, o.dot(lcf.frame.y) / lcf.scale);
    let k = if end == 1 { input.sections.samples_per_curve - 2 } else { 0 };
    let radius = input.sections.radius_at(c, k, end as f64, y.atan2(x));
    let base = radius * (1.0 - INSIDE_MARGIN);
    if base <= 0.0 {
        return Against::default();
    }
    // Half-ellipsoid: (r/base)² + (along/height)² < 1; the near band grows both axes.
    let r = x.hypot(y);
    let q = (r / base).powi(2) + (along / (height * (1.0 - INSIDE_MARGIN))).powi(2);
    let grown = input.sections.near;
    let q_near = (r / (radius + grown)).powi(2) + (along / (height + grown)).powi(2);
    Against {
        inside: q < 1.0,
        close: (q - 1.0).abs() < DECISION_MARGIN || (q_near - 1.0).abs() < DECISION_MARGIN,
        near: q_near < 1.0,
    }
}
