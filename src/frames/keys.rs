//! Twist and scale keys interpolated by arc length (thesis eq 14, 16; docs/design.md §2 "Twist and scale keys").
//!
//! A key sits at a curve parameter t but is interpolated over the *posed* arc length: the rig's key
//! positions are turned into arc lengths `s_i = L(t_i)` once per pose ([`KeyCurve::resolve`]), then
//! any arc length maps to a value ([`KeyCurve::value`]). Twin of `twist_value` in
//! `wgsl/shared/lcf.wgsl` and the key pass in `wgsl/frames_scan.wgsl`.

use serde::Serialize;

/// How values between keys are blended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Interpolation {
    /// Eq 14: straight blend by arc length.
    Linear,
    /// Eq 16: σ₂ = (1 − cos πσ)/2, zero slope at every key (the default).
    Cosine,
    /// A C2 cubic spline of the value over arc length through all keys (natural at open ends,
    /// periodic on closed curves): the smoothness eq 15 is after.
    Cubic,
}

impl Interpolation {
    /// The id the GPU header stores (kept in sync with `wgsl/shared/types.wgsl`).
    #[must_use]
    pub fn gpu_id(self) -> u32 {
        match self {
            Self::Linear => crate::constants::INTERP_LINEAR,
            Self::Cosine => crate::constants::INTERP_COSINE,
            Self::Cubic => crate::constants::INTERP_CUBIC,
        }
    }
}

/// Keys as the rig gives them: sorted, distinct parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Keys {
    /// How values blend between keys.
    pub interpolation: Interpolation,
    /// (t, value) pairs, t strictly increasing in [0, 1] ([0, 1) on closed curves).
    pub keys: Vec<(f64, f64)>,
}

impl Keys {
    /// No keys: the function is `default` everywhere.
    #[must_use]
    pub fn none() -> Self {
        Self { interpolation: Interpolation::Cosine, keys: Vec::new() }
    }
}

/// Keys resolved on one posed curve: arc-length positions and, for cubics, second derivatives.
#[derive(Clone, Debug, PartialEq)]
pub struct KeyCurve {
    /// How values blend between keys.
    pub interpolation: Interpolation,
    /// Whether the curve is closed (keys wrap).
    pub closed: bool,
    /// Total arc length of the curve (the period on closed curves).
    pub length: f64,
    /// Arc length of each key.
    pub s: Vec<f64>,
    /// Value of each key.
    pub value: Vec<f64>,
    /// Spline second derivative at each key (zero unless cubic).
    pub m: Vec<f64>,
    /// Value where there are no keys.
    pub default: f64,
}

impl KeyCurve {
    /// Places the keys at arc lengths `s_i` and solves the cubic spline if asked.
    #[must_use]
    pub fn resolve(keys: &Keys, s: Vec<f64>, length: f64, closed: bool, default: f64) -> Self {
        let value: Vec<f64> = keys.keys.iter().map(|k| k.1).collect();
        let m = if keys.interpolation == Interpolation::Cubic {
            spline_second_derivatives(&s, &value, length, closed)
        } else {
            vec![0.0; value.len()]
        };
        Self { interpolation: keys.interpolation, closed, length, s, value, m, default }
    }

    /// Value at arc length `arc`.
    #[must_use]
    pub fn value(&self, arc: f64) -> f64 {
        self.value_and_slope(arc).0
    }

    /// Value and derivative by arc length at `arc` (the derivative inside the key interval
    /// holding `arc`; zero where the value is held constant).
    #[must_use]
    pub fn value_and_slope(&self, arc: f64) -> (f64, f64) {
        let n = self.s.len();
        if n == 0 {
            return (self.default, 0.0);
        }
        if n == 1 {
            return (self.value[0], 0.0);
        }
        // Find the interval [a, b] holding `arc`, and its local coordinate.
        let (a, b, s_a, s_b, x) = if self.closed {
            // Keys wrap: the interval from the last key to the first crosses the seam.
            let mut x = arc;
            if x < self.s[0] {
                x += self.length;
            }
            let a = upper_index(&self.s, x).saturating_sub(1);
            let b = (a + 1) % n;
            let s_b = if b == 0 { self.s[0] + self.length } else { self.s[b] };
            (a, b, self.s[a], s_b, x)
        } else {
            if arc <= self.s[0] {
                return (self.value[0], 0.0);
            }
            if arc >= self.s[n - 1] {
                return (self.value[n - 1], 0.0);
            }
            let a = upper_index(&self.s, arc) - 1;
            (a, a + 1, self.s[a], self.s[a + 1], arc)
        };
        let h = s_b - s_a;
        if h <= 0.0 {
            return (self.value[a], 0.0);
        }
        let sigma = ((x - s_a) / h).clamp(0.0, 1.0);
        let (va, vb) = (self.value[a], self.value[b]);
        let pi = std::f64::consts::PI;
        match self.interpolation {
            Interpolation::Linear => ((1.0 - sigma) * va + sigma * vb, (vb - va) / h),
            Interpolation::Cosine => {
                let s2 = (1.0 - (sigma * pi).cos()) * 0.5;
                ((1.0 - s2) * va + s2 * vb, (vb - va) * 0.5 * pi * (sigma * pi).sin() / h)
            }
            Interpolation::Cubic => {
                let (ca, cb) = (1.0 - sigma, sigma);
                let (ma, mb) = (self.m[a], self.m[b]);
                let value = ca * va + cb * vb + ((ca * ca * ca - ca) * ma + (cb * cb * cb - cb) * mb) * h * h / 6.0;
                let slope = (vb - va) / h + (-(3.0 * ca * ca - 1.0) * ma + (3.0 * cb * cb - 1.0) * mb) * h / 6.0;
                (value, slope)
            }
        }
    }

    /// Whether a key sits in the closed arc-length interval [lo, hi] (where the value's
    /// derivative may jump, so a smooth interpolant across the interval would be wrong).
    #[must_use]
    pub fn key_within(&self, lo: f64, hi: f64) -> bool {
        // On closed curves a key also sits one period on (a key at t = 0 ends the last interval).
        let within = |s: f64| (s >= lo && s <= hi) || (self.closed && s + self.length >= lo && s + self.length <= hi);
        self.s.len() > 1 && self.s.iter().any(|&s| within(s))
    }
}

/// Index of the first element greater than `x` (binary search; elements sorted ascending).
fn upper_index(s: &[f64], x: f64) -> usize {
    s.partition_point(|&v| v <= x)
}

/// Second derivatives of the C2 cubic spline through (s_i, y_i): natural (M = 0 at both ends) when
/// open, periodic with period `length` when closed. Mirrors the solver in `wgsl/frames_scan.wgsl`:
/// Thomas elimination, and Sherman–Morrison for the cyclic corner terms.
#[must_use]
pub fn spline_second_derivatives(s: &[f64], y: &[f64], length: f64, closed: bool) -> Vec<f64> {
    let n = s.len();
    if n < 3 && !closed || n < 2 {
        return vec![0.0; n];
    }
    // h[i] = s[i+1] - s[i]; on closed curves h[n-1] wraps to the first key.
    let h = |i: usize| -> f64 { if i + 1 < n { s[i + 1] - s[i] } else { s[0] + length - s[n - 1] } };
    let slope = |i: usize| -> f64 {
        let j = (i + 1) % n;
        (y[j] - y[i]) / h(i)
    };
    if !closed {
        // Unknowns M_1..M_{n-2}; rows i = 1..n-2.
        let k = n - 2;
        let mut diag = vec![0.0; k];
        let mut upper = vec![0.0; k];
        let mut lower = vec![0.0; k];
        let mut rhs = vec![0.0; k];
        for r in 0..k {
            let i = r + 1;
            lower[r] = h(i - 1);
            diag[r] = 2.0 * (h(i - 1) + h(i));
            upper[r] = h(i);
            rhs[r] = 6.0 * (slope(i) - slope(i - 1));
        }
        let inner = thomas(&lower, &diag, &upper, &rhs);
        let mut m = vec![0.0; n];
        m[1..n - 1].copy_from_slice(&inner);
        return m;
    }
    if n == 2 {
        // Both rows couple M0 and M1 through both intervals: a 2×2 system.
        let (h0, h1) = (h(0), h(1));
        let (r0, r1) = (6.0 * (slope(0) - slope(1)), 6.0 * (slope(1) - slope(0)));
        let (a, b) = (2.0 * (h0 + h1), h0 + h1);
        let det = a * a - b * b;
        return vec![(r0 * a - b * r1) / det, (a * r1 - b * r0) / det];
    }
    // Cyclic tridiagonal: row i couples M_{i-1} (h_{i-1}), M_i (2(h_{i-1}+h_i)), M_{i+1} (h_i).
    let mut lower = vec![0.0; n];
    let mut diag = vec![0.0; n];
    let mut upper = vec![0.0; n];
    let mut rhs = vec![0.0; n];
    for i in 0..n {
        let prev = (i + n - 1) % n;
        lower[i] = h(prev);
        diag[i] = 2.0 * (h(prev) + h(i));
        upper[i] = h(i);
        rhs[i] = 6.0 * (slope(i) - slope(prev));
    }
    cyclic_thomas(&lower, &diag, &upper, &rhs)
}

/// Solves a tridiagonal system (lower[0] and upper[last] unused).
fn thomas(lower: &[f64], diag: &[f64], upper: &[f64], rhs: &[f64]) -> Vec<f64> {
    let n = diag.len();
    let mut c = vec![0.0; n];
    let mut d = vec![0.0; n];
    c[0] = upper[0] / diag[0];
    d[0] = rhs[0] / diag[0];
    for i in 1..n {
        let den = diag[i] - lower[i] * c[i - 1];
        c[i] = upper[i] / den;
        d[i] = (rhs[i] - lower[i] * d[i - 1]) / den;
    }
    let mut x = vec![0.0; n];
    x[n - 1] = d[n - 1];
    for i in (0..n - 1).rev() {
        x[i] = d[i] - c[i] * x[i + 1];
    }
    x
}

/// Solves a cyclic tridiagonal system (lower[0] couples to x[n-1], upper[n-1] to x[0]) by
/// Sherman–Morrison on top of [`thomas`].
fn cyclic_thomas(lower: &[f64], diag: &[f64], upper: &[f64], rhs: &[f64]) -> Vec<f64> {
    let n = diag.len();
    let alpha = upper[n - 1];
    let beta = lower[0];
    let gamma = -diag[0];
    let mut d2 = diag.to_vec();
    d2[0] -= gamma;
    d2[n - 1] -= alpha * beta / gamma;
    let x = thomas(lower, &d2, upper, rhs);
    let mut u = vec![0.0; n];
    u[0] = gamma;
    u[n - 1] = alpha;
    let z = thomas(lower, &d2, upper, &u);
    let fact = (x[0] + beta * x[n - 1] / gamma) / (1.0 + z[0] + beta * z[n - 1] / gamma);
    x.iter().zip(&z).map(|(xi, zi)| xi - fact * zi).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve(interp: Interpolation, keys: &[(f64, f64)], closed: bool) -> KeyCurve {
        // Arc length proportional to t with total length 2 (a straight curve of length 2).
        let k = Keys { interpolation: interp, keys: keys.to_vec() };
        let s = keys.iter().map(|k| 2.0 * k.0).collect();
        KeyCurve::resolve(&k, s, 2.0, closed, 0.0)
    }

    #[test]
    fn linear_and_cosine_match_eq_14_and_16() {
        let keys = [(0.0, 10.0), (0.5, 50.0), (1.0, -30.0)];
        let lin = curve(Interpolation::Linear, &keys, false);
        let cos = curve(Interpolation::Cosine, &keys, false);
        for i in 0..=100 {
            let t = i as f64 / 100.0;
            let (a, b, ta, tb) = if t <= 0.5 { (10.0, 50.0, 0.0, 0.5) } else { (50.0, -30.0, 0.5, 1.0) };
            let sigma = (t - ta) / (tb - ta);
            assert!((lin.value(2.0 * t) - ((1.0 - sigma) * a + sigma * b)).abs() < 1e-12);
            let s2 = (1.0 - (sigma * std::f64::consts::PI).cos()) / 2.0;
            assert!((cos.value(2.0 * t) - ((1.0 - s2) * a + s2 * b)).abs() < 1e-12);
        }
    }

    #[test]
    fn constant_outside_keys_on_open_curves() {
        let c = curve(Interpolation::Cubic, &[(0.2, 5.0), (0.4, 7.0), (0.8, 1.0)], false);
        assert_eq!(c.value(0.0), 5.0);
        assert_eq!(c.value(2.0), 1.0);
        let none = curve(Interpolation::Cosine, &[], false);
        assert_eq!(none.value(1.0), 0.0);
    }

    /// One-sided second-order differences on both sides of `at` must agree in slope and curvature.
    fn check_c2(c: &KeyCurve, at: f64) {
        let h = 1e-5;
        let f = |x: f64| c.value(x.rem_euclid(c.length));
        let d1l = (3.0 * f(at) - 4.0 * f(at - h) + f(at - 2.0 * h)) / (2.0 * h);
        let d1r = (-3.0 * f(at) + 4.0 * f(at + h) - f(at + 2.0 * h)) / (2.0 * h);
        assert!((d1l - d1r).abs() < 1e-3 * (1.0 + d1l.abs()), "C1 at {at}: {d1l} vs {d1r}");
        let d2l = (2.0 * f(at) - 5.0 * f(at - h) + 4.0 * f(at - 2.0 * h) - f(at - 3.0 * h)) / (h * h);
        let d2r = (2.0 * f(at) - 5.0 * f(at + h) + 4.0 * f(at + 2.0 * h) - f(at + 3.0 * h)) / (h * h);
        assert!((d2l - d2r).abs() < 2e-2 * (1.0 + d2l.abs()), "C2 at {at}: {d2l} vs {d2r}");
    }

    #[test]
    fn cosine_is_only_c1_so_the_c2_check_can_fail() {
        let c = curve(Interpolation::Cosine, &[(0.0, 0.0), (0.5, 90.0), (1.0, 180.0)], false);
        let r = std::panic::catch_unwind(|| check_c2(&c, 1.0));
        assert!(r.is_err(), "cosine has a curvature jump at its middle key");
    }

    #[test]
    fn cubic_passes_through_keys_and_is_c2_there() {
        let keys = [(0.0, 0.0), (0.3, 90.0), (0.5, -20.0), (0.7, 400.0), (1.0, 30.0)];
        let c = curve(Interpolation::Cubic, &keys, false);
        for k in keys {
            assert!((c.value(2.0 * k.0) - k.1).abs() < 1e-9);
        }
        for k in &keys[1..4] {
            check_c2(&c, 2.0 * k.0);
        }
        // Natural ends: the second derivative vanishes at the first and last key.
        assert_eq!(c.m[0], 0.0);
        assert_eq!(c.m[4], 0.0);
    }

    #[test]
    fn closed_keys_wrap_and_periodic_cubic_is_c2_at_every_key_and_the_seam() {
        let keys = [(0.1, 0.0), (0.35, 90.0), (0.6, -20.0), (0.8, 45.0)];
        for interp in [Interpolation::Linear, Interpolation::Cosine, Interpolation::Cubic] {
            let c = curve(interp, &keys, true);
            // Continuous across the seam at arc length 0 == length.
            assert!((c.value(0.0) - c.value(2.0 - 1e-12)).abs() < 1e-6, "{interp:?}");
            for k in keys {
                assert!((c.value(2.0 * k.0) - k.1).abs() < 1e-9);
            }
        }
        let c = curve(Interpolation::Cubic, &keys, true);
        for k in keys {
            check_c2(&c, 2.0 * k.0);
        }
        check_c2(&c, 1e-3);
        // Two keys on a closed curve: periodic cubic still C2 at both.
        let two = curve(Interpolation::Cubic, &[(0.2, 0.0), (0.7, 100.0)], true);
        check_c2(&two, 0.4);
        check_c2(&two, 1.4);
    }

    #[test]
    fn thomas_solvers_agree_with_direct_solution() {
        let (lower, diag, upper) = ([3.0, 1.0, 2.0, 1.5], [9.0, 7.0, 8.0, 6.0], [1.0, 2.0, 0.5, 2.5]);
        let x_true = [1.0, -2.0, 3.0, 0.5];
        let mut rhs = [0.0; 4];
        for i in 0..4 {
            rhs[i] = diag[i] * x_true[i] + lower[i] * x_true[(i + 3) % 4] + upper[i] * x_true[(i + 1) % 4];
        }
        let x = cyclic_thomas(&lower, &diag, &upper, &rhs);
        for i in 0..4 {
            assert!((x[i] - x_true[i]).abs() < 1e-12);
        }
    }
}
