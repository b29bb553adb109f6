//! One sample interval of an LCF table as polynomials in the local parameter s ∈ [0, 1]: the CPU
//! twin of `wgsl/frames_spans.wgsl`, which writes one span per interval after the scan for the
//! deform pass (`span_lcf` in `wgsl/shared/span_lcf.wgsl`).
//!
//! Between samples a and b the table's LCF is built from cubic Hermite interpolants in t (see
//! `FrameTable::lcf_at`): position, twist θ, scale and arc length. A vertex's s never changes
//! (its t is fixed at bind time), so the GPU re-expresses each interpolant in the power basis
//! once per pose and per interval, c(s) = c₀ + s(c₁ + s(c₂ + s·c₃)), and every vertex then reads
//! one interval record instead of two whole samples and evaluates by Horner's rule. The position
//! polynomial is the Hermite interpolant exactly (from b − a, so spans meet at the samples); the
//! tangent, and the offset from sample a that the carried frames need, come from the integrated
//! chord instead (`Sample::chord`), whose f32 value keeps its own relative precision where b − a
//! of two f32 positions would not. θ, scale and arc length match `lcf_at` to rounding; arc length
//! is formed from the segment length, not a difference of two arc lengths.

use glam::DVec3;

use super::table::{KeyedSample, Sample};

/// Power-basis coefficients of one interval's interpolants (index = power of s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Span {
    /// c(s) = Σ origin\[i\]·sⁱ.
    pub origin: [DVec3; 4],
    /// dc/ds = tangent\[0\] + s(tangent\[1\] + s·tangent\[2\]), from the chord.
    pub tangent: [DVec3; 3],
    /// θ(s) = Σ theta\[i\]·sⁱ.
    pub theta: [f64; 4],
    /// scale(s) = Σ scale\[i\]·sⁱ.
    pub scale: [f64; 4],
    /// Arc length from t = 0, as a polynomial in s.
    pub arc_length: [f64; 4],
}

/// Power-basis coefficients of the cubic Hermite interpolant from value `v0` with derivative
/// `m0` (per unit s) to `v0 + delta` with derivative `m1`.
fn cubic<T>(v0: T, delta: T, m0: T, m1: T) -> [T; 4]
where
    T: Copy + std::ops::Add<Output = T> + std::ops::Sub<Output = T> + std::ops::Mul<f64, Output = T>,
{
    [v0, m0, delta * 3.0 - m0 * 2.0 - m1, delta * -2.0 + m0 + m1]
}

fn horner<T>(c: &[T; 4], s: f64) -> T
where
    T: Copy + std::ops::Add<Output = T> + std::ops::Mul<f64, Output = T>,
{
    c[0] + (c[1] + (c[2] + c[3] * s) * s) * s
}

impl Span {
    /// The span from sample `a` to the next sample `b`, `h` apart in t.
    #[must_use]
    pub fn between(a: &Sample, ka: &KeyedSample, b: &Sample, kb: &KeyedSample, h: f64) -> Self {
        let segment = b.arc_length - a.arc_length;
        let by_chord = cubic(a.position, a.chord, a.d1 * h, b.d1 * h);
        Self {
            origin: cubic(a.position, b.position - a.position, a.d1 * h, b.d1 * h),
            tangent: [by_chord[1], by_chord[2] * 2.0, by_chord[3] * 3.0],
            theta: cubic(ka.theta, kb.theta - ka.theta, ka.dtheta * h, kb.dtheta * h),
            scale: cubic(ka.scale, kb.scale - ka.scale, ka.dscale * h, kb.dscale * h),
            arc_length: cubic(a.arc_length, segment, a.d1.length() * h, b.d1.length() * h),
        }
    }

    /// c(s).
    #[must_use]
    pub fn origin_at(&self, s: f64) -> DVec3 {
        horner(&self.origin, s)
    }

    /// dc/ds (the tangent's direction).
    #[must_use]
    pub fn tangent_at(&self, s: f64) -> DVec3 {
        let d = &self.tangent;
        d[0] + (d[1] + d[2] * s) * s
    }

    /// c(s) − c(0), from the chord: the step the carried frames take from sample a.
    #[must_use]
    pub fn offset_at(&self, s: f64) -> DVec3 {
        let d = &self.tangent;
        (d[0] + (d[1] * 0.5 + d[2] * (s / 3.0)) * s) * s
    }

    /// θ(s), scale(s) and L(s).
    #[must_use]
    pub fn theta_scale_arc_at(&self, s: f64) -> (f64, f64, f64) {
        (horner(&self.theta, s), horner(&self.scale, s), horner(&self.arc_length, s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curve::BSpline;
    use crate::frames::keys::Interpolation;
    use crate::frames::{FrameSettings, FrameTable, Keys};

    fn helix_table() -> FrameTable {
        let pts: Vec<DVec3> = (0..24)
            .map(|i| {
                let a = f64::from(i) * 0.5;
                DVec3::new(3.0 * a.cos(), 3.0 * a.sin(), 0.4 * a)
            })
            .collect();
        let curve = BSpline::through_points(&pts, 3, false).unwrap();
        let twist = Keys { keys: vec![(0.0, 0.0), (0.37, 2.0), (1.0, -1.0)], interpolation: Interpolation::Cubic };
        let scale = Keys { keys: vec![(0.0, 1.0), (1.0, 1.6)], interpolation: Interpolation::Linear };
        FrameTable::build(&curve, 64, FrameSettings::default(), &twist, &scale)
    }

    /// The power basis is the Hermite interpolant of `lcf_at` rewritten: the same position, θ,
    /// scale and arc length at any s, and the tangent is its derivative.
    #[test]
    fn span_polynomials_are_the_tables_hermite_interpolants() {
        let table = helix_table();
        let n = table.samples.len();
        let h = 1.0 / (n - 1) as f64;
        let size = table.length;
        for k in 0..n - 1 {
            let span = Span::between(&table.samples[k], &table.keyed[k], &table.samples[k + 1], &table.keyed[k + 1], h);
            for s in [0.0, 0.13, 0.5, 0.77, 1.0] {
                let lcf = table.lcf_at((k as f64 + s) * h);
                assert!((span.origin_at(s) - lcf.origin).length() < 1e-12 * size, "k {k} s {s}");
                assert!(span.tangent_at(s).normalize().dot(lcf.frame.z) > 1.0 - 1e-12, "k {k} s {s}");
                // The chord is integrated (5-point Gauss–Legendre), so where an interval straddles
                // a knot it differs from b − a by the quadrature error (~2e-8 of the size at 64
                // samples on this helix).
                let offset = lcf.origin - table.samples[k].position;
                assert!((span.offset_at(s) - offset).length() < 1e-7 * size, "k {k} s {s}");
                let (theta, scale, arc) = span.theta_scale_arc_at(s);
                assert!((arc - lcf.arc_length).abs() < 1e-12 * size, "k {k} s {s}");
                if !table.keyed[k].exact {
                    assert!((theta - lcf.theta).abs() < 1e-12, "k {k} s {s}");
                    assert!((scale - lcf.scale).abs() < 1e-12, "k {k} s {s}");
                }
            }
            // Continuity: a span ends where the next sample starts.
            assert!((span.origin_at(1.0) - table.samples[k + 1].position).length() < 1e-12 * size);
            // The tangent is the offset's derivative (central difference).
            let e = 1e-6;
            let fd = (span.offset_at(0.5 + e) - span.offset_at(0.5 - e)) / (2.0 * e);
            assert!((fd - span.tangent_at(0.5)).length() < 1e-6 * span.tangent_at(0.5).length());
        }
    }
}
