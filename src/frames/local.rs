//! Frames that stay where a reach leaves them (docs/editing.md).
//!
//! Where every handle of a curve has a `reach`, the curve outside their union is the pre-handle
//! curve to the bit, but its frames would still change there: twist and scale interpolate over
//! the *posed* arc length, which the reaches lengthen or shorten, and carried frames (RMF, and
//! Frenet across straight parts) turn differently through a reach. Both backends undo that with
//! three per-curve additions to the LCF table, built on the CPU per pose ([`LocalKeys`], from
//! `crate::pose::local`):
//!
//! - **A key measure μ** instead of the posed arc length L for placing and interpolating keys:
//!   μ = L shifted back to the pre-handle arc length in the gaps between reaches (so keys there
//!   interpolate exactly as before), and inside each reach L rescaled linearly onto the
//!   pre-handle length of that reach. It is given as records (t, μ) at the ends of every piece
//!   of the reaches' union; the table finds L at those t itself.
//! - **Corrections** Δθ and Δs added to the curve's own twist and scale, keyed over μ and held
//!   constant outside the reaches (never wrapping): in each gap Δθ is the angle between the pre-
//!   handle and the posed carried frame there (zero for normal projection), so the LCFs of the
//!   gap come out as before; inside a reach it blends from the gap before, through the handles'
//!   own twist and scale, to the gap after.
//! - **The pre-handle closing angle** of carried frames on closed curves, spread over μ.

use super::keys::Keys;

/// What a curve whose handles all have reaches adds to its LCF table (see the module doc).
#[derive(Clone, Debug, PartialEq)]
pub struct LocalKeys {
    /// (t, μ) at both ends of every piece of the reaches' union (a piece that crosses a closed
    /// curve's seam is cut there), ascending in t, two records a piece.
    pub measure: Vec<(f64, f64)>,
    /// Δθ in radians over μ, held before its first key and after its last.
    pub twist: Keys,
    /// Δs over μ, held likewise.
    pub scale: Keys,
    /// The closing angle spread over μ: the pre-handle curve's (radians).
    pub closing: f64,
}

/// The key measure of one posed table: records (posed arc length s, μ) in pairs, one pair a
/// piece (twin of `key_measure` in `wgsl/shared/keys.wgsl`). Empty: μ = L.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Measure {
    /// (s, μ) records, two a piece.
    pub records: Vec<(f64, f64)>,
}

impl Measure {
    /// μ at posed arc length `arc`, and dμ/dL there: inside a piece the linear map between its
    /// ends, elsewhere L shifted by the nearest piece end before it (the first piece's start
    /// before the first piece).
    #[must_use]
    pub fn at(&self, arc: f64) -> (f64, f64) {
        let r = &self.records;
        if r.is_empty() {
            return (arc, 1.0);
        }
        let mut i = 0;
        while i + 1 < r.len() {
            let ((s0, m0), (s1, m1)) = (r[i], r[i + 1]);
            if arc < s0 {
                let (s, m) = if i == 0 { (s0, m0) } else { r[i - 1] };
                return (arc - s + m, 1.0);
            }
            if arc <= s1 {
                let slope = if s1 > s0 { (m1 - m0) / (s1 - s0) } else { 1.0 };
                return (m0 + (arc - s0) * slope, slope);
            }
            i += 2;
        }
        let (s, m) = r[r.len() - 1];
        (arc - s + m, 1.0)
    }

    /// Whether a record sits in the arc-length interval [lo, hi] (μ kinks there).
    #[must_use]
    pub fn record_within(&self, lo: f64, hi: f64) -> bool {
        self.records.iter().any(|&(s, _)| s >= lo && s <= hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_measure_is_shifted_arc_length_outside_pieces_and_linear_inside() {
        // One piece from L = 2 to 5 whose pre-handle length was 2 (μ 2 → 4).
        let m = Measure { records: vec![(2.0, 2.0), (5.0, 4.0)] };
        assert_eq!(m.at(1.0), (1.0, 1.0));
        assert_eq!(m.at(3.5), (3.0, 2.0 / 3.0));
        assert_eq!(m.at(6.0), (5.0, 1.0));
        assert!(Measure::default().at(3.25) == (3.25, 1.0));
        assert!(m.record_within(4.9, 5.1) && !m.record_within(2.1, 4.9));
    }
}
