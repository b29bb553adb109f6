//! The cross-sections the overlap test measures against: for every curve sample, how far the
//! bound surface reaches from the curve in each of [`KNOTS`] directions of the LCF, in rest
//! (unscaled) units. Built once per rest state from the bindings; the GPU gets the same numbers.
//!
//! Why not one radius per sample: a single maximum turns a ribbon into a disc and fills every
//! concavity, so the far side of a flat part would count as "inside". So the
//! section is a star-shaped polygon: radius `r_j` at angle `2πj/KNOTS` of the (twisted) LCF, the
//! radius in between linear in the angle. Because twist is part of the posed frame and scale
//! multiplies the offset, a vertex's angle and unscaled radius in the posed LCF are its rest
//! (u, v): the table never changes with the pose.
//!
//! - Each vertex (influence weight 1, w = 0) marks the knot nearest its angle at its nearest
//!   sample; each sample then takes the largest radius over the samples within one mean edge
//!   length of arc, so a coarse mesh's rings fill the samples between them.
//! - A knot no vertex reached is filled from its nearest reached neighbours by the chord between
//!   them (the mesh polygon's edge), so a ribbon's two edges give a sliver, not a disc.
//! - Past an open end, vertices with w ≠ 0 form a cap: modelled as the half-ellipsoid with the end
//!   section as its base and the largest |w| there as its height.

use crate::bind::Binding;
use crate::frames::FrameTable;

/// Directions per section (16 were enough on the thesis's scenes).
pub const KNOTS: usize = crate::constants::KNOTS as usize;

/// All sections of all curves.
#[derive(Clone, Debug)]
pub struct Sections {
    /// Samples per curve (K).
    pub samples_per_curve: usize,
    /// `radii[(curve·K + k)·KNOTS + j]`: reach of the surface at sample k in direction j.
    pub radii: Vec<f64>,
    /// Largest radius of each sample over its knots, `[curve·K + k]`.
    pub max_radius: Vec<f64>,
    /// Cap height past t = 0 and past t = 1 of each curve (0 on closed curves and flat ends).
    pub caps: Vec<[f64; 2]>,
    /// How far past a section (rest units, [`NEAR_EDGES`] mean edges) a vertex is near it: the
    /// anticipation that seeds the exact pass before a contact has a vertex inside
    /// ([`super::FLAG_NEAR`]).
    pub near: f64,
}

/// [`Sections::near`] in mean edges (`src/constants.rs`).
pub const NEAR_EDGES: f64 = crate::constants::NEAR_EDGES as f64;

/// Which end's cap a vertex belongs to (0: past t = 0, 1: past t = 1), if any: bound to an end
/// of an open curve with an offset along the tangent beyond rounding (interior vertices carry a
/// w of ~1e-7 of their radius from the Hermite tangent, see `src/frames/table.rs`).
#[must_use]
pub fn cap_end(b: &Binding, closed: bool) -> Option<usize> {
    if closed || b.w.abs() <= 1e-6 * b.u.hypot(b.v) + 1e-12 {
        return None;
    }
    match (b.t <= 0.0, b.t >= 1.0) {
        (true, _) if b.w < 0.0 => Some(0),
        (_, true) if b.w > 0.0 => Some(1),
        _ => None,
    }
}

/// Direction index and fraction of an angle between knots.
#[must_use]
pub fn knot_position(angle: f64) -> (usize, f64) {
    let x = angle.rem_euclid(std::f64::consts::TAU) / std::f64::consts::TAU * KNOTS as f64;
    let j = (x.floor() as usize).min(KNOTS - 1);
    (j, x - j as f64)
}

impl Sections {
    /// Builds the sections from the bound rest mesh. `edge` is the mean edge length (the pooling
    /// window); `tables` the rest tables (arc length per sample).
    #[must_use]
    pub fn build(bindings: &[Binding], tables: &[FrameTable], edge: f64) -> Self {
        let count = tables.first().map_or(2, |t| t.samples.len());
        let curves = tables.len();
        let mut raw = vec![-1.0f64; curves * count * KNOTS];
        let mut caps = vec![[0.0f64; 2]; curves];
        for b in bindings.iter().filter(|b| b.weight >= 1.0) {
            let c = b.curve as usize;
            let r = b.u.hypot(b.v);
            if let Some(end) = cap_end(b, tables[c].closed) {
                caps[c][end] = caps[c][end].max(b.w.abs());
                continue;
            }
            let (_, k, s) = tables[c].interval(b.t);
            let k = if s >= 0.5 { k + 1 } else { k };
            let (j, f) = knot_position(b.v.atan2(b.u));
            let j = if f >= 0.5 { (j + 1) % KNOTS } else { j };
            let slot = &mut raw[(c * count + k) * KNOTS + j];
            *slot = slot.max(r);
        }
        let mut radii = vec![0.0f64; curves * count * KNOTS];
        for (c, table) in tables.iter().enumerate() {
            let arc: Vec<f64> = table.samples.iter().map(|s| s.arc_length).collect();
            // Sliding window over arc length: samples are in arc order, so two pointers do it.
            let (mut lo, mut hi) = (0usize, 0usize);
            for k in 0..count {
                while arc[k] - arc[lo] > edge {
                    lo += 1;
                }
                while hi + 1 < count && arc[hi + 1] - arc[k] <= edge {
                    hi += 1;
                }
                let mut pooled = [-1.0f64; KNOTS];
                let window = |m: usize| &raw[(c * count + m) * KNOTS..(c * count + m + 1) * KNOTS];
                for m in lo..=hi {
                    for (p, &r) in pooled.iter_mut().zip(window(m)) {
                        *p = p.max(r);
                    }
                }
                let length = table.length;
                if table.closed && (arc[k] <= edge || length - arc[k] <= edge) {
                    // The window wraps past the seam (sample K−1 repeats sample 0).
                    for m in 0..count {
                        let d = (arc[m] - arc[k]).abs();
                        if (length - d).abs() <= edge && d > edge {
                            for (p, &r) in pooled.iter_mut().zip(window(m)) {
                                *p = p.max(r);
                            }
                        }
                    }
                }
                fill_gaps(&mut pooled);
                radii[(c * count + k) * KNOTS..(c * count + k + 1) * KNOTS].copy_from_slice(&pooled);
            }
        }
        let max_radius = radii.chunks(KNOTS).map(|r| r.iter().copied().fold(0.0, f64::max)).collect();
        Self { samples_per_curve: count, radii, max_radius, caps, near: NEAR_EDGES * edge }
    }

    /// Reach of the surface of `curve` between samples k and k+1 (fraction `s`) at `angle`.
    #[must_use]
    pub fn radius_at(&self, curve: usize, k: usize, s: f64, angle: f64) -> f64 {
        let (j, f) = knot_position(angle);
        let j1 = (j + 1) % KNOTS;
        let at = |m: usize| {
            let r = &self.radii[(curve * self.samples_per_curve + m) * KNOTS..];
            r[j] * (1.0 - f) + r[j1] * f
        };
        at(k) * (1.0 - s) + at(k + 1) * s
    }

    /// Largest radius of sample k of `curve`.
    #[must_use]
    pub fn max_at(&self, curve: usize, k: usize) -> f64 {
        self.max_radius[curve * self.samples_per_curve + k]
    }
}

/// Fills knots no vertex reached (negative) by the chord between the nearest reached knots on
/// either side; a section nothing reached is empty (radius 0 everywhere).
fn fill_gaps(r: &mut [f64; KNOTS]) {
    let reached: Vec<usize> = (0..KNOTS).filter(|&j| r[j] >= 0.0).collect();
    if reached.is_empty() {
        *r = [0.0; KNOTS];
        return;
    }
    let step = std::f64::consts::TAU / KNOTS as f64;
    let original = *r;
    for j in 0..KNOTS {
        if original[j] >= 0.0 {
            continue;
        }
        // Nearest reached knots before and after j, going round.
        let before = (1..=KNOTS).map(|d| (j + KNOTS - d % KNOTS) % KNOTS).find(|&m| original[m] >= 0.0).unwrap();
        let after = (1..=KNOTS).map(|d| (j + d) % KNOTS).find(|&m| original[m] >= 0.0).unwrap();
        let a1 = -(((j + KNOTS - before) % KNOTS).max(1) as f64) * step;
        let a2 = (((after + KNOTS - j) % KNOTS).max(1) as f64) * step;
        let (r1, r2) = (original[before], original[after]);
        // Distance from the centre, at angle 0, to the line through (r1 at a1) and (r2 at a2).
        let den = r1 * (-a1).sin() + r2 * a2.sin();
        let span = (a2 - a1).sin();
        r[j] = if before == after || span <= 1e-12 || den <= 0.0 {
            // One reached knot, or the two are π or more apart: the chord passes the centre.
            0.0
        } else {
            (r1 * r2 * span / den).max(0.0)
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_between_two_points_of_a_circle_follow_the_chord() {
        // Reached at 0 and 90°: the knots between lie on the chord, r = R·cos(45°)/cos(a − 45°).
        let mut r = [-1.0; KNOTS];
        r[0] = 1.0;
        r[4] = 1.0;
        fill_gaps(&mut r);
        let step = std::f64::consts::TAU / KNOTS as f64;
        for (j, &rj) in r.iter().enumerate().take(4).skip(1) {
            let a = j as f64 * step;
            let want = (std::f64::consts::FRAC_PI_4).cos() / (a - std::f64::consts::FRAC_PI_4).cos();
            assert!((rj - want).abs() < 1e-12, "knot {j}: {rj} vs {want}");
        }
        // The far side (more than π between reached knots going that way) is empty.
        assert!(r[10] == 0.0);
    }

    #[test]
    fn a_ribbon_section_is_a_sliver_not_a_disc() {
        let mut r = [-1.0; KNOTS];
        r[0] = 0.5;
        r[KNOTS / 2] = 0.5;
        fill_gaps(&mut r);
        for (j, &rj) in r.iter().enumerate() {
            if j % (KNOTS / 2) != 0 {
                assert_eq!(rj, 0.0, "knot {j}");
            }
        }
    }

    #[test]
    fn knot_position_wraps_angles() {
        assert_eq!(knot_position(0.0), (0, 0.0));
        let (j, f) = knot_position(-1e-9);
        assert_eq!(j, KNOTS - 1);
        assert!(f > 0.999);
        let (j, f) = knot_position(std::f64::consts::PI);
        assert_eq!((j, f), (KNOTS / 2, 0.0));
    }
}
