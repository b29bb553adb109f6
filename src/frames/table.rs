//! The LCF table of one curve and the LCF at any t: the CPU twin of `wgsl/frames.wgsl` (per-sample
//! evaluation, [`sample_curve`]), `wgsl/frames_scan.wgsl` (the serial walk along each curve and
//! θ / scale per sample, [`scan_curve`]) and `lcf_at` in `wgsl/shared/lcf.wgsl` ([`FrameTable::lcf_at`]).
//!
//! The table holds `K = samples_per_curve` samples at t_k = k/(K−1) (on closed curves the last one
//! repeats t = 0 one period on). Between samples the LCF at t is rebuilt the same way on both
//! backends: position and arc length by cubic Hermite interpolation from the samples' values and
//! derivatives (error O(h⁴), ~1e-12 of the curve size at K = 1024), the tangent from the Hermite
//! derivative, then the frame: normal projection exactly at t; Frenet and rotation-minimizing frames
//! by one more double-reflection step from the sample below t (docs/design.md §2). Twist and scale are
//! evaluated from the keys at the arc length L(t) in the intervals that hold a key (where they may
//! kink), and elsewhere by cubic Hermite in t from their values and t-derivatives at the samples
//! (exact for linear keys, O(h⁴) for cosine and cubic ones): the same on both backends, and it
//! spares the GPU a key search per vertex. Binding uses this same evaluator for the
//! rest curve, so the rest pose reproduces every vertex to rounding. The GPU's deform pass reads
//! the same interpolants in the power basis, one record per interval (`super::spans`).

use glam::DVec3;

use super::keys::{KeyCurve, Keys};
use super::local::{LocalKeys, Measure};
use super::methods::{Frame, FrameMethod, FrameSettings, STRAIGHT, double_reflection, frenet, normal_projection};
use crate::curve::BSpline;

/// One table sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// The sample's parameter.
    pub t: f64,
    /// c(t).
    pub position: DVec3,
    /// dc/dt.
    pub d1: DVec3,
    /// c(t_k+1) − c(t_k), integrated from c' (zero on the last sample).
    pub chord: DVec3,
    /// Arc length from t = 0.
    pub arc_length: f64,
    /// Frame before twist (lz = unit tangent).
    pub frame: Frame,
    /// Curvature κ.
    pub curvature: f64,
    /// Principal normal N (zero where κ = 0).
    pub normal: DVec3,
}

/// What [`sample_curve`] computes per sample, before the serial walk.
#[derive(Clone, Copy, Debug)]
pub struct RawSample {
    /// The sample's parameter.
    pub t: f64,
    /// c(t).
    pub position: DVec3,
    /// c′(t).
    pub d1: DVec3,
    /// c″(t).
    pub d2: DVec3,
    /// Unit tangent (the chord's direction where c′ vanishes).
    pub tangent: DVec3,
    /// Arc length of [t_k, t_{k+1}] (0 on the last sample).
    pub segment_length: f64,
    /// ∫ c' over [t_k, t_{k+1}] = c(t_k+1) − c(t_k), without cancellation (0 on the last sample).
    pub chord: DVec3,
    /// The frame this curve's method starts from here: normal projection for normal projection
    /// and rotation-minimizing frames, the Frenet frame (None where undefined) for Frenet.
    pub initial: Option<Frame>,
    /// Curvature κ.
    pub curvature: f64,
    /// Principal normal (zero where the curve is straight).
    pub normal: DVec3,
}

/// The LCF at one parameter: everything the deform and detect passes need.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lcf {
    /// c(t).
    pub origin: DVec3,
    /// The frame with twist applied.
    pub frame: Frame,
    /// Twist angle θ(t) in radians (including the RMF closing correction).
    pub theta: f64,
    /// Scale s(t) of the radial offset.
    pub scale: f64,
    /// Arc length from t = 0.
    pub arc_length: f64,
    /// Curvature κ(t).
    pub curvature: f64,
    /// Principal normal N(t) (zero where κ = 0).
    pub normal: DVec3,
}

/// The sampled LCFs of one (rest or posed) curve.
#[derive(Clone, Debug)]
pub struct FrameTable {
    /// Whether the curve is closed.
    pub closed: bool,
    /// The curve's frame method, up and fallback.
    pub settings: FrameSettings,
    /// The samples, t = k/(K − 1).
    pub samples: Vec<Sample>,
    /// Total arc length.
    pub length: f64,
    /// The curve's own twist in radians over the key measure μ (the arc length unless the
    /// handles have reaches, `super::local`).
    pub twist: KeyCurve,
    /// The curve's own scale over μ.
    pub scale: KeyCurve,
    /// Closing angle φ of carried frames on closed curves (radians), spread as −φ·μ/μ(L); 0 for
    /// normal projection and open curves.
    pub closing: f64,
    /// Where handles have reaches: the key measure and the corrections of the twist and scale
    /// (`super::local`); `None`: μ is the arc length and nothing is added.
    pub local: Option<LocalTable>,
    /// μ at the curve's end: the period keys wrap with and the closing angle is spread over
    /// (the arc length `length` without reaches).
    pub key_length: f64,
    /// θ and scale at every sample with their t-derivatives, for the Hermite shortcut of
    /// [`FrameTable::lcf_at`].
    pub keyed: Vec<KeyedSample>,
    /// Where on this (posed) curve vertices take their frames: slide and length
    /// (`crate::deform::along`); none on rest tables.
    pub along: Along,
}

/// How a posed curve carries its vertices along it (docs/design.md §2 "Slide and length"): the
/// curve's `slide` at this pose and its `length` mode. The default moves nothing: a vertex bound
/// at t takes its frame at t.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Along {
    /// Fraction of the posed arc length the mesh is moved along the curve.
    pub slide: f64,
    /// A vertex keeps its rest arc length (else it sits at the posed arc length of its t).
    pub keep: bool,
}

impl Along {
    /// Whether any vertex takes its frame elsewhere than at its bound t.
    #[must_use]
    pub fn moves(&self) -> bool {
        self.slide != 0.0 || self.keep
    }
}

/// The local additions of a posed table (`super::local`): the key measure with its records at
/// this table's arc lengths, and the twist and scale corrections resolved over it.
#[derive(Clone, Debug)]
pub struct LocalTable {
    /// The key measure μ as records at this table's arc lengths.
    pub measure: Measure,
    /// The twist correction over μ.
    pub twist: KeyCurve,
    /// The scale correction over μ.
    pub scale: KeyCurve,
}

/// Twist (closing angle included) and scale at one sample, with d/dt; `exact` marks the interval
/// from this sample to the next as holding a key, where they are evaluated from the keys.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct KeyedSample {
    /// θ at the sample (radians).
    pub theta: f64,
    /// dθ/dt.
    pub dtheta: f64,
    /// Scale at the sample.
    pub scale: f64,
    /// d(scale)/dt.
    pub dscale: f64,
    /// Whether the interval to the next sample holds a key.
    pub exact: bool,
}

/// 5-point Gauss–Legendre nodes and weights on [−1, 1], for segment arc lengths.
const GAUSS5: [(f64, f64); 5] = [
    (0.0, 0.568_888_888_888_888_9),
    (-0.538_469_310_105_683_1, 0.478_628_670_499_366_47),
    (0.538_469_310_105_683_1, 0.478_628_670_499_366_47),
    (-0.906_179_845_938_664, 0.236_926_885_056_189_08),
    (0.906_179_845_938_664, 0.236_926_885_056_189_08),
];

/// Per-sample evaluation (twin of `wgsl/frames.wgsl`): every sample is independent.
#[must_use]
pub fn sample_curve(curve: &BSpline, count: usize, settings: FrameSettings) -> Vec<RawSample> {
    let step = 1.0 / (count - 1) as f64;
    let mut raw: Vec<RawSample> = (0..count)
        .map(|k| {
            let t = k as f64 * step;
            // On closed curves the last sample is t = 1 ≡ 0: evaluate at 0 so it repeats exactly.
            let eval_t = if curve.closed() && k == count - 1 { 0.0 } else { t };
            let cp = curve.evaluate(eval_t);
            let (mut segment_length, mut chord) = (0.0, DVec3::ZERO);
            if k + 1 < count {
                let (mid, half) = (t + 0.5 * step, 0.5 * step);
                for &(x, w) in &GAUSS5 {
                    let d = curve.evaluate(mid + x * half).d1;
                    segment_length += w * half * d.length();
                    chord += d * (w * half);
                }
            }
            let speed = cp.d1.length();
            let b = cp.d1.cross(cp.d2);
            let normal = if speed > 0.0 && b.length() > STRAIGHT * speed * speed.max(cp.d2.length()) {
                b.normalize().cross(cp.d1 / speed)
            } else {
                DVec3::ZERO
            };
            RawSample {
                t,
                position: cp.position,
                d1: cp.d1,
                d2: cp.d2,
                tangent: if speed > 0.0 { cp.d1 / speed } else { DVec3::ZERO },
                segment_length,
                chord,
                curvature: cp.curvature(),
                normal,
                initial: None,
            }
        })
        .collect();
    for k in 0..count {
        // A vanishing derivative (coincident control points) leaves no tangent: take the chord to
        // the neighbouring sample, which is the limit direction of the curve there.
        if raw[k].tangent == DVec3::ZERO {
            let chord = if k + 1 < count {
                raw[k + 1].position - raw[k].position
            } else {
                raw[k].position - raw[k - 1].position
            };
            raw[k].tangent = chord.normalize_or(DVec3::Z);
        }
        raw[k].initial = match settings.method {
            FrameMethod::Frenet => frenet(raw[k].d1, raw[k].d2),
            _ => Some(normal_projection(raw[k].tangent, settings.up, settings.fallback).0),
        };
    }
    raw
}

/// The serial walk along one curve (twin of `wgsl/frames_scan.wgsl`): arc-length prefix sums,
/// frames that depend on their predecessor, the closing angle, and the keys placed by arc length.
#[must_use]
pub fn scan_curve(
    raw: &[RawSample],
    closed: bool,
    settings: FrameSettings,
    twist_radians: &Keys,
    scale: &Keys,
    local: Option<&LocalKeys>,
) -> FrameTable {
    let n = raw.len();
    let mut arc = vec![0.0; n];
    for k in 1..n {
        arc[k] = arc[k - 1] + raw[k - 1].segment_length;
    }
    // Carry a frame to the next sample (forwards) or the previous one (backwards) along the
    // integrated chord.
    let forward = |from: usize, f: &Frame| double_reflection(raw[from].chord, f, raw[from + 1].tangent);
    let backward = |from: usize, f: &Frame| double_reflection(-raw[from - 1].chord, f, raw[from - 1].tangent);
    let start = normal_projection(raw[0].tangent, settings.up, settings.fallback).0;
    let mut frames = vec![start; n];
    match settings.method {
        FrameMethod::NormalProjection => {
            for k in 0..n {
                frames[k] = raw[k].initial.unwrap_or(start);
            }
        }
        FrameMethod::RotationMinimizing => {
            for k in 1..n {
                frames[k] = forward(k - 1, &frames[k - 1]);
            }
        }
        FrameMethod::Frenet => match raw.iter().position(|r| r.initial.is_some()) {
            None => {
                for k in 1..n {
                    frames[k] = forward(k - 1, &frames[k - 1]);
                }
            }
            Some(first) => {
                frames[first] = raw[first].initial.unwrap_or(start);
                for k in (0..first).rev() {
                    frames[k] = backward(k + 1, &frames[k + 1]);
                }
                for k in first + 1..n {
                    frames[k] = raw[k].initial.unwrap_or_else(|| forward(k - 1, &frames[k - 1]));
                }
            }
        },
    }
    // Carried frames (RMF everywhere, Frenet across straight parts) need not meet themselves at
    // a closed curve's seam: the mismatch is spread by arc length so the frame is continuous.
    let closing = if closed && settings.method != FrameMethod::NormalProjection {
        let (end, first) = (frames[n - 1].x, frames[0]);
        end.dot(first.y).atan2(end.dot(first.x))
    } else {
        0.0
    };
    let samples: Vec<Sample> = (0..n)
        .map(|k| Sample {
            t: raw[k].t,
            position: raw[k].position,
            d1: raw[k].d1,
            chord: raw[k].chord,
            arc_length: arc[k],
            frame: frames[k],
            curvature: raw[k].curvature,
            normal: raw[k].normal,
        })
        .collect();
    let length = arc[n - 1];
    let mut table = FrameTable {
        closed,
        settings,
        samples,
        length,
        twist: KeyCurve::resolve(&Keys::none(), Vec::new(), length, closed, 0.0),
        scale: KeyCurve::resolve(&Keys::none(), Vec::new(), length, closed, 1.0),
        closing: local.map_or(closing, |l| l.closing),
        local: None,
        key_length: length,
        keyed: Vec::new(),
        along: Along::default(),
    };
    if let Some(l) = local {
        // t = 1 is the curve's end here, also on closed curves (a correction cut at the seam).
        let arc_at = |t: f64| if t >= 1.0 { length } else { table.arc_length_at(t) };
        let measure = Measure { records: l.measure.iter().map(|&(t, mu)| (arc_at(t), mu)).collect() };
        let key_length = measure.at(length).0;
        let place = |keys: &Keys| keys.keys.iter().map(|k| measure.at(arc_at(k.0)).0).collect();
        let (twist_s, scale_s) = (place(&l.twist), place(&l.scale));
        // Corrections never wrap: they are held constant outside the reaches.
        let twist = KeyCurve::resolve(&l.twist, twist_s, key_length, false, 0.0);
        let scale = KeyCurve::resolve(&l.scale, scale_s, key_length, false, 0.0);
        table.key_length = key_length;
        table.local = Some(LocalTable { measure, twist, scale });
    }
    let place = |keys: &Keys| keys.keys.iter().map(|k| table.measure_at(table.arc_length_at(k.0)).0).collect();
    let (twist_s, scale_s) = (place(twist_radians), place(scale));
    table.twist = KeyCurve::resolve(twist_radians, twist_s, table.key_length, closed, 0.0);
    table.scale = KeyCurve::resolve(scale, scale_s, table.key_length, closed, 1.0);
    table.keyed = (0..n)
        .map(|k| {
            let (arc_k, speed) = (table.samples[k].arc_length, table.samples[k].d1.length());
            let next = if k + 1 < n { table.samples[k + 1].arc_length } else { arc_k };
            let (mu, slope) = table.measure_at(arc_k);
            let (theta, dtheta, scale, dscale) = table.theta_and_scale_at(mu);
            KeyedSample {
                theta,
                dtheta: dtheta * slope * speed,
                scale,
                dscale: dscale * slope * speed,
                exact: table.keys_within(arc_k, next),
            }
        })
        .collect();
    table
}

/// Newton steps [`FrameTable::t_at_arc_length`] takes within an interval: from the chord's
/// guess the Hermite arc length is within O(h²) of linear, and each step squares the error, so
/// four reach f64 rounding (the GPU takes the same four in f32; `src/constants.rs`).
pub const ARC_NEWTON_STEPS: usize = crate::constants::ARC_NEWTON_STEPS as usize;

/// Hermite basis at s ∈ [0, 1]: (h00, h10, h01, h11) and their derivatives.
fn hermite(s: f64) -> ([f64; 4], [f64; 4]) {
    let (s2, s3) = (s * s, s * s * s);
    (
        [2.0 * s3 - 3.0 * s2 + 1.0, s3 - 2.0 * s2 + s, -2.0 * s3 + 3.0 * s2, s3 - s2],
        [6.0 * s2 - 6.0 * s, 3.0 * s2 - 4.0 * s + 1.0, -6.0 * s2 + 6.0 * s, 3.0 * s2 - 2.0 * s],
    )
}

/// Arc length between samples a and b at Hermite weights `w` (their speeds are L′).
fn hermite_arc(a: &Sample, b: &Sample, h: f64, w: &[f64; 4]) -> f64 {
    w[0] * a.arc_length + w[1] * h * a.d1.length() + w[2] * b.arc_length + w[3] * h * b.d1.length()
}

impl FrameTable {
    /// Samples the curve and walks it: the whole frames stage for one curve.
    #[must_use]
    pub fn build(curve: &BSpline, count: usize, settings: FrameSettings, twist_radians: &Keys, scale: &Keys) -> Self {
        scan_curve(&sample_curve(curve, count, settings), curve.closed(), settings, twist_radians, scale, None)
    }

    /// [`Self::build`] with the additions of a curve whose handles all have reaches
    /// (`super::local`).
    #[must_use]
    pub fn build_local(
        curve: &BSpline,
        count: usize,
        settings: FrameSettings,
        twist_radians: &Keys,
        scale: &Keys,
        local: Option<&LocalKeys>,
    ) -> Self {
        scan_curve(&sample_curve(curve, count, settings), curve.closed(), settings, twist_radians, scale, local)
    }

    /// The key measure μ at posed arc length `arc`, and dμ/dL (μ = L without reaches).
    #[must_use]
    pub fn measure_at(&self, arc: f64) -> (f64, f64) {
        match &self.local {
            Some(l) => l.measure.at(arc),
            None => (arc, 1.0),
        }
    }

    /// θ (closing spread included) and scale at key measure μ, with their μ-derivatives: the
    /// curve's own keys, plus the corrections where handles have reaches.
    #[must_use]
    pub fn theta_and_scale_at(&self, mu: f64) -> (f64, f64, f64, f64) {
        let spread = if self.key_length > 0.0 { -self.closing / self.key_length } else { 0.0 };
        let (mut theta, mut dtheta) = self.twist.value_and_slope(mu);
        let (mut scale, mut dscale) = self.scale.value_and_slope(mu);
        if let Some(l) = &self.local {
            let (t, dt) = l.twist.value_and_slope(mu);
            let (s, ds) = l.scale.value_and_slope(mu);
            (theta, dtheta, scale, dscale) = (theta + t, dtheta + dt, scale + s, dscale + ds);
        }
        (theta + spread * mu, dtheta + spread, scale, dscale)
    }

    /// The twist the keys give at arc length `arc` (without the closing spread), in radians.
    #[must_use]
    pub fn twist_at_arc(&self, arc: f64) -> f64 {
        let mu = self.measure_at(arc).0;
        self.twist.value(mu) + self.local.as_ref().map_or(0.0, |l| l.twist.value(mu))
    }

    /// The radial scale at arc length `arc`.
    #[must_use]
    pub fn scale_at_arc(&self, arc: f64) -> f64 {
        let mu = self.measure_at(arc).0;
        self.scale.value(mu) + self.local.as_ref().map_or(0.0, |l| l.scale.value(mu))
    }

    /// Whether a key, a correction key or a measure record sits between arc lengths lo and hi:
    /// θ or scale may kink there, so the table marks the interval to be evaluated exactly.
    fn keys_within(&self, lo: f64, hi: f64) -> bool {
        let (a, b) = (self.measure_at(lo).0, self.measure_at(hi).0);
        self.twist.key_within(a, b)
            || self.scale.key_within(a, b)
            || self.local.as_ref().is_some_and(|l| {
                l.measure.record_within(lo, hi) || l.twist.key_within(a, b) || l.scale.key_within(a, b)
            })
    }

    /// The rest table: frames only, no twist or scale.
    #[must_use]
    pub fn rest(curve: &BSpline, count: usize, settings: FrameSettings) -> Self {
        Self::build(curve, count, settings, &Keys::none(), &Keys::none())
    }

    /// Clamps (open) or wraps (closed) t, then finds the sample interval k and the local s ∈ \[0, 1\].
    #[must_use]
    pub fn interval(&self, t: f64) -> (f64, usize, f64) {
        let t = if self.closed { t - t.floor() } else { t.clamp(0.0, 1.0) };
        let x = t * (self.samples.len() - 1) as f64;
        let k = (x.floor() as usize).min(self.samples.len() - 2);
        (t, k, x - k as f64)
    }

    /// Arc length L(t) (cubic Hermite between samples, from the speeds there).
    #[must_use]
    pub fn arc_length_at(&self, t: f64) -> f64 {
        let (_, k, s) = self.interval(t);
        let (a, b) = (&self.samples[k], &self.samples[k + 1]);
        let h = 1.0 / (self.samples.len() - 1) as f64;
        hermite_arc(a, b, h, &hermite(s).0)
    }

    /// The parameter t at which the arc length is `arc` (in [0, L]; clamped), the inverse of
    /// [`FrameTable::arc_length_at`]: the sample interval by bisection over the samples' arc
    /// lengths, then Newton on the interval's Hermite arc length from its chord's guess (twin of
    /// `t_at_arc` in `wgsl/shared/along.wgsl`, which takes the same steps in f32).
    #[must_use]
    pub fn t_at_arc_length(&self, arc: f64) -> f64 {
        let n = self.samples.len();
        let arc = arc.clamp(0.0, self.length);
        // The last sample k with arc_length ≤ arc, below the last one.
        let k = self.samples[..n - 1].partition_point(|s| s.arc_length <= arc).saturating_sub(1);
        let (a, b) = (&self.samples[k], &self.samples[k + 1]);
        let h = 1.0 / (n - 1) as f64;
        let span = b.arc_length - a.arc_length;
        let mut s = if span > 0.0 { ((arc - a.arc_length) / span).clamp(0.0, 1.0) } else { 0.0 };
        for _ in 0..ARC_NEWTON_STEPS {
            let (w, dw) = hermite(s);
            let f = hermite_arc(a, b, h, &w) - arc;
            let df = hermite_arc(a, b, h, &dw);
            if df <= 0.0 {
                break;
            }
            s = (s - f / df).clamp(0.0, 1.0);
        }
        (k as f64 + s) * h
    }

    /// The LCF at t (twin of `lcf_at` in `wgsl/shared/lcf.wgsl`).
    #[must_use]
    pub fn lcf_at(&self, t: f64) -> Lcf {
        let (_, k, s) = self.interval(t);
        let (a, b) = (&self.samples[k], &self.samples[k + 1]);
        let h = 1.0 / (self.samples.len() - 1) as f64;
        let (w, dw) = hermite(s);
        let origin = a.position * w[0] + a.d1 * (h * w[1]) + b.position * w[2] + b.d1 * (h * w[3]);
        // The derivative's weights on the two positions cancel (dh00 = −dh01): written with the
        // integrated chord instead of b − a, so f32 keeps the tangent to ε instead of ε·|c|/|chord|.
        let dcds = a.chord * dw[2] + (a.d1 * dw[1] + b.d1 * dw[3]) * h;
        let z = dcds.normalize_or(a.frame.z);
        let arc_length = hermite_arc(a, b, h, &w);
        let base = match self.settings.method {
            FrameMethod::NormalProjection => normal_projection(z, self.settings.up, self.settings.fallback).0,
            FrameMethod::Frenet | FrameMethod::RotationMinimizing => {
                // origin − a.position without cancellation: the Hermite weights sum to one.
                let v1 = a.chord * w[2] + (a.d1 * w[1] + b.d1 * w[3]) * h;
                double_reflection(v1, &a.frame, z)
            }
        };
        let (ka, kb) = (&self.keyed[k], &self.keyed[k + 1]);
        let (theta, scale) = if ka.exact {
            // A key inside the interval: θ or scale may kink there, so from the keys.
            let (theta, _, scale, _) = self.theta_and_scale_at(self.measure_at(arc_length).0);
            (theta, scale)
        } else {
            // Smooth across the interval: cubic Hermite in t from the samples' values and
            // t-derivatives (exact for linear keys, O(h⁴) otherwise, ~1e-12 at K = 1024).
            (
                w[0] * ka.theta + w[1] * h * ka.dtheta + w[2] * kb.theta + w[3] * h * kb.dtheta,
                w[0] * ka.scale + w[1] * h * ka.dscale + w[2] * kb.scale + w[3] * h * kb.dscale,
            )
        };
        let normal = (a.normal * (1.0 - s) + b.normal * s).normalize_or_zero();
        Lcf {
            origin,
            frame: base.twisted(theta),
            theta,
            scale,
            arc_length,
            curvature: a.curvature * (1.0 - s) + b.curvature * s,
            normal,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frames::keys::Interpolation;
    use std::f64::consts::PI;

    fn circle(radius: f64, degree: usize) -> BSpline {
        // Interpolate many points on a circle: the curve is a circle to ~1e-10.
        let n = 64;
        let pts: Vec<DVec3> = (0..n)
            .map(|i| {
                let a = 2.0 * PI * i as f64 / n as f64;
                DVec3::new(radius * a.cos(), 0.0, radius * a.sin())
            })
            .collect();
        BSpline::through_points(&pts, degree, true).unwrap()
    }

    fn helix() -> BSpline {
        let pts: Vec<DVec3> = (0..40)
            .map(|i| {
                let a = i as f64 * 0.3;
                DVec3::new(a.cos(), a * 0.2, a.sin())
            })
            .collect();
        BSpline::through_points(&pts, 3, false).unwrap()
    }

    #[test]
    fn hermite_twist_and_scale_between_samples_match_the_keys() {
        // Away from keys θ and scale come from the samples; they must equal the keys' own values
        // at L(t) (exactly for linear keys, O(h⁴) otherwise), and kinks stay exact.
        for interpolation in [Interpolation::Linear, Interpolation::Cosine, Interpolation::Cubic] {
            for closed in [false, true] {
                let curve = if closed { circle(1.5, 3) } else { helix() };
                let twist = Keys { interpolation, keys: vec![(0.05, 0.3), (0.4, 4.0), (0.77, -2.0)] };
                let scale = Keys { interpolation, keys: vec![(0.2, 1.0), (0.6, 2.5)] };
                let settings = FrameSettings { method: FrameMethod::RotationMinimizing, ..FrameSettings::default() };
                let table = FrameTable::build(&curve, 512, settings, &twist, &scale);
                assert!(table.keyed.iter().filter(|k| k.exact).count() <= 10, "only intervals with keys");
                for i in 0..=2000 {
                    let t = i as f64 / 2000.0 * 0.999;
                    let l = table.lcf_at(t);
                    let arc = table.arc_length_at(t);
                    let closing = -table.closing * arc / table.length;
                    let (theta, sc) = (table.twist.value(arc) + closing, table.scale.value(arc));
                    assert!((table.theta_and_scale_at(arc).0 - theta).abs() < 1e-12, "one evaluator");
                    assert!(
                        (l.theta - theta).abs() < 1e-9,
                        "{interpolation:?} closed={closed} t={t}: {}",
                        l.theta - theta
                    );
                    assert!((l.scale - sc).abs() < 1e-9, "{interpolation:?} closed={closed} t={t}");
                }
            }
        }
    }

    #[test]
    fn arc_length_of_a_circle_is_its_circumference() {
        let t = FrameTable::rest(&circle(2.0, 3), 1024, FrameSettings::default());
        // The interpolant is a circle to ~1e-7 of its radius.
        assert!((t.length - 4.0 * PI).abs() < 1e-5, "{}", t.length);
        // A straight line with uneven speed: arc length is exactly the distance travelled.
        let pts: Vec<DVec3> = [0.0, 0.1, 0.5, 2.0, 2.2].iter().map(|&x| DVec3::new(x, 2.0 * x, 0.0)).collect();
        let line =
            FrameTable::rest(&BSpline::from_control_points(&pts, 3, false).unwrap(), 256, FrameSettings::default());
        assert!((line.length - 2.2 * 5f64.sqrt()).abs() < 1e-12);
        for i in 0..=20 {
            let t = i as f64 / 20.0;
            let want = line.lcf_at(t).origin.length();
            assert!((line.arc_length_at(t) - want).abs() < 1e-9, "t={t}");
        }
        // Hermite arc length between samples agrees with Gauss–Legendre on the exact curve.
        assert!((t.arc_length_at(0.5) - t.length / 2.0).abs() < 1e-3);
    }

    #[test]
    fn every_frame_method_gives_orthonormal_right_handed_frames_with_lz_the_tangent() {
        let curve = helix();
        for method in [FrameMethod::NormalProjection, FrameMethod::Frenet, FrameMethod::RotationMinimizing] {
            let settings = FrameSettings { method, ..FrameSettings::default() };
            let twist = Keys { interpolation: Interpolation::Cubic, keys: vec![(0.0, 0.0), (0.5, 3.0), (1.0, -1.0)] };
            let table = FrameTable::build(&curve, 1024, settings, &twist, &Keys::none());
            for i in 0..=97 {
                let t = i as f64 / 97.0;
                let l = table.lcf_at(t);
                let f = l.frame;
                assert!((f.x.cross(f.y) - f.z).length() < 1e-9, "{method:?} t={t}");
                assert!(f.x.dot(f.z).abs() < 1e-9 && (f.x.length() - 1.0).abs() < 1e-9);
                let tangent = curve.evaluate(t).d1.normalize();
                // Hermite tangents are O(h^2) where a sample interval straddles a knot (c''' jumps).
                assert!((f.z - tangent).length() < 2e-6, "{method:?} t={t}: {}", (f.z - tangent).length());
                assert!((l.origin - curve.position(t)).length() < 1e-7);
            }
        }
    }

    #[test]
    fn frenet_table_matches_eq_6_where_defined() {
        let curve = helix();
        let settings = FrameSettings { method: FrameMethod::Frenet, ..FrameSettings::default() };
        let table = FrameTable::rest(&curve, 512, settings);
        for s in &table.samples[10..500] {
            let cp = curve.evaluate(s.t);
            let f = frenet(cp.d1, cp.d2).unwrap();
            assert!((s.frame.x - f.x).length() < 1e-9);
        }
    }

    #[test]
    fn rmf_closing_angle_is_spread_so_closed_frames_meet_at_the_seam() {
        // A closed curve with torsion: its RMF does not close by itself.
        // A trefoil knot.
        let pts: Vec<DVec3> = (0..48)
            .map(|i| {
                let a = 2.0 * PI * i as f64 / 48.0;
                DVec3::new(a.sin() + 2.0 * (2.0 * a).sin(), a.cos() - 2.0 * (2.0 * a).cos(), -(3.0 * a).sin())
            })
            .collect();
        let curve = BSpline::through_points(&pts, 3, true).unwrap();
        let settings = FrameSettings { method: FrameMethod::RotationMinimizing, ..FrameSettings::default() };
        let table = FrameTable::rest(&curve, 1024, settings);
        assert!(table.closing.abs() > 1e-3, "this curve has a non-trivial closing angle");
        let (a, b) = (table.lcf_at(0.0), table.lcf_at(1.0 - 1e-11));
        assert!((a.frame.x - b.frame.x).length() < 1e-6);
        assert!((a.origin - b.origin).length() < 1e-8);
    }

    #[test]
    fn closed_curves_are_continuous_across_the_seam_with_twist() {
        for method in [FrameMethod::NormalProjection, FrameMethod::Frenet, FrameMethod::RotationMinimizing] {
            let settings = FrameSettings { method, ..FrameSettings::default() };
            let twist = Keys { interpolation: Interpolation::Cubic, keys: vec![(0.1, 0.0), (0.6, 2.0), (0.9, -1.0)] };
            let scale = Keys { interpolation: Interpolation::Cosine, keys: vec![(0.2, 1.0), (0.7, 2.0)] };
            let table = FrameTable::build(&circle(1.5, 3), 512, settings, &twist, &scale);
            let (a, b) = (table.lcf_at(1e-10), table.lcf_at(1.0 - 1e-10));
            assert!((a.origin - b.origin).length() < 1e-8, "{method:?}");
            assert!((a.frame.x - b.frame.x).length() < 1e-6, "{method:?}");
            assert!((a.theta - b.theta).abs() < 1e-6 || method == FrameMethod::RotationMinimizing);
            assert!((a.scale - b.scale).abs() < 1e-8);
        }
    }
}
