//! Frame constructions (thesis §3.3–3.4, docs/design.md §2 "Frames"). `lz` is always the unit tangent and
//! every frame is right-handed: `lx × ly = lz`. Twin of the frame helpers in `wgsl/shared/lcf.wgsl`.

use glam::DVec3;
use serde::Serialize;

/// Below this relative size a projection counts as vanished (docs/design.md §2).
pub const VANISH: f64 = crate::constants::VANISH as f64;

/// Below this relative size |c' × c''| / (|c'|·max(|c'|, |c''|)) a curve counts as straight for
/// the Frenet frame and the principal normal. Looser than [`VANISH`] because the GPU computes the
/// same cross product in f32, whose rounding on a straight part is ~1e-7: both backends must
/// agree on where the Frenet frame is defined.
pub const STRAIGHT: f64 = crate::constants::STRAIGHT as f64;

/// Which frame construction a curve uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FrameMethod {
    /// Eq 9: `ly` is `up` projected onto the normal plane (default).
    NormalProjection,
    /// Eq 6, carrying the last defined frame across straight parts.
    Frenet,
    /// Double reflection (Wang, Jüttler, Zheng, Liu 2008) over the sample table.
    RotationMinimizing,
}

impl FrameMethod {
    /// The rig file's name for it.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::NormalProjection => "normal_projection",
            Self::Frenet => "frenet",
            Self::RotationMinimizing => "rotation_minimizing",
        }
    }

    /// The id the GPU header stores (kept in sync with `wgsl/shared/types.wgsl`).
    #[must_use]
    pub fn gpu_id(self) -> u32 {
        match self {
            Self::NormalProjection => crate::constants::METHOD_NORMAL_PROJECTION,
            Self::Frenet => crate::constants::METHOD_FRENET,
            Self::RotationMinimizing => crate::constants::METHOD_ROTATION_MINIMIZING,
        }
    }
}

/// Frame settings of one curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameSettings {
    /// How frames are built along the curve.
    pub method: FrameMethod,
    /// Projected onto the normal plane to give `ly` (default +Y).
    pub up: DVec3,
    /// Used instead of `up` where the tangent is parallel to it (default −X).
    pub fallback: DVec3,
}

impl Default for FrameSettings {
    fn default() -> Self {
        Self { method: FrameMethod::NormalProjection, up: DVec3::Y, fallback: DVec3::NEG_X }
    }
}

/// An orthonormal frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// lx.
    pub x: DVec3,
    /// ly.
    pub y: DVec3,
    /// lz, the unit tangent.
    pub z: DVec3,
}

impl Frame {
    /// The frame with `z` and `x` given (x is re-orthogonalized against z).
    #[must_use]
    pub fn from_zx(z: DVec3, x: DVec3) -> Self {
        let x = (x - z * x.dot(z)).normalize_or(z.any_orthonormal_vector());
        Self { x, y: z.cross(x), z }
    }

    /// Rotates (x, y) about z by θ: x' = cosθ·x + sinθ·y, y' = −sinθ·x + cosθ·y (docs/design.md §2).
    #[must_use]
    pub fn twisted(&self, theta: f64) -> Self {
        let (s, c) = theta.sin_cos();
        Self { x: self.x * c + self.y * s, y: self.y * c - self.x * s, z: self.z }
    }

    /// Columns (x, y, z) as a rotation matrix.
    #[must_use]
    pub fn matrix(&self) -> glam::DMat3 {
        glam::DMat3::from_cols(self.x, self.y, self.z)
    }
}

/// Eq 9: `ly = normalize(up − (up·lz)·lz)`, `lx = ly × lz`, with `fallback` where the projection
/// vanishes. Returns the frame and whether the fallback engaged.
#[must_use]
pub fn normal_projection(tangent: DVec3, up: DVec3, fallback: DVec3) -> (Frame, bool) {
    let z = tangent;
    let proj = up - z * up.dot(z);
    let (dir, used_fallback) =
        if proj.length() > VANISH * up.length() { (proj, false) } else { (fallback - z * fallback.dot(z), true) };
    // A fallback parallel to the tangent too leaves no direction: any perpendicular will do, chosen
    // deterministically from the tangent alone.
    let y = dir.normalize_or(z.any_orthonormal_vector());
    (Frame { x: y.cross(z), y, z }, used_fallback)
}

/// Eq 6 with lx = N, ly = B, lz = T; `None` on straight parts where c' × c'' vanishes.
#[must_use]
pub fn frenet(d1: DVec3, d2: DVec3) -> Option<Frame> {
    let speed = d1.length();
    let b = d1.cross(d2);
    if speed == 0.0 || b.length() <= STRAIGHT * speed * speed.max(d2.length()) {
        return None;
    }
    let z = d1 / speed;
    let y = b.normalize();
    Some(Frame { x: y.cross(z), y, z })
}

/// One double-reflection step: the frame `f0` carried along the chord `v1` = p1 − p0 to a point
/// with unit tangent t1. The chord is passed in, not the two points, so callers can form it
/// without cancellation (from the table's integrated chords): in f32 a difference of two nearby
/// positions has a direction error of ε·|p|/|v1|, which the reflections turn into a frame error
/// of the same size.
#[must_use]
pub fn double_reflection(v1: DVec3, f0: &Frame, t1: DVec3) -> Frame {
    let c1 = v1.dot(v1);
    if c1 == 0.0 {
        // No step: the first reflection is undefined and the second would reflect across the
        // ill-conditioned difference of two almost equal tangents. Projecting is the limit.
        return Frame::from_zx(t1, f0.x);
    }
    let r_l = f0.x - v1 * (2.0 / c1 * v1.dot(f0.x));
    let t_l = f0.z - v1 * (2.0 / c1 * v1.dot(f0.z));
    // For any real step t_L ≈ −t0, so v2 ≈ 2·t1 is well conditioned.
    let v2 = t1 - t_l;
    let c2 = v2.dot(v2);
    let r1 = if c2 > 0.0 { r_l - v2 * (2.0 / c2 * v2.dot(r_l)) } else { r_l };
    Frame::from_zx(t1, r1)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_orthonormal(f: &Frame) {
        for (a, b) in [(f.x, f.y), (f.y, f.z), (f.x, f.z)] {
            assert!(a.dot(b).abs() < 1e-12);
        }
        for v in [f.x, f.y, f.z] {
            assert!((v.length() - 1.0).abs() < 1e-12);
        }
        assert!((f.x.cross(f.y) - f.z).length() < 1e-12, "right-handed");
    }

    #[test]
    fn normal_projection_is_eq_9_and_falls_back_exactly_when_parallel() {
        let t = DVec3::new(1.0, 0.3, 0.2).normalize();
        let (f, fb) = normal_projection(t, DVec3::Y, DVec3::NEG_X);
        assert!(!fb);
        let want_y = (DVec3::Y - t * t.y).normalize();
        assert!((f.y - want_y).length() < 1e-14);
        assert!((f.x - want_y.cross(t)).length() < 1e-14);
        assert_orthonormal(&f);
        // Tangent exactly along up: the fallback (−1,0,0) engages.
        let (f, fb) = normal_projection(DVec3::Y, DVec3::Y, DVec3::NEG_X);
        assert!(fb);
        assert!((f.y - DVec3::NEG_X).length() < 1e-14);
        assert_orthonormal(&f);
        // Just off parallel, beyond the 1e-9 threshold: no fallback.
        let near = DVec3::new(1e-7, 1.0, 0.0).normalize();
        assert!(!normal_projection(near, DVec3::Y, DVec3::NEG_X).1);
        let nearer = DVec3::new(1e-10, 1.0, 0.0).normalize();
        assert!(normal_projection(nearer, DVec3::Y, DVec3::NEG_X).1);
        // Up of any length: the threshold is relative.
        assert!(normal_projection(DVec3::Y, DVec3::Y * 1e6, DVec3::NEG_X).1);
    }

    #[test]
    fn frenet_on_a_helix_matches_the_closed_form() {
        // c(s) = (cos s, sin s, s): N = (−cos s, −sin s, 0), B = (sin s, −cos s, 1)/√2.
        let s: f64 = 0.7;
        let d1 = DVec3::new(-s.sin(), s.cos(), 1.0);
        let d2 = DVec3::new(-s.cos(), -s.sin(), 0.0);
        let f = frenet(d1, d2).unwrap();
        assert!((f.x - DVec3::new(-s.cos(), -s.sin(), 0.0)).length() < 1e-12);
        assert!((f.y - DVec3::new(s.sin(), -s.cos(), 1.0) / 2f64.sqrt()).length() < 1e-12);
        assert_orthonormal(&f);
        assert!(frenet(DVec3::X, DVec3::X * 3.0).is_none(), "straight: undefined");
    }

    #[test]
    fn double_reflection_keeps_frames_orthonormal_and_is_identity_on_lines() {
        let f0 = Frame::from_zx(DVec3::Z, DVec3::X);
        let f1 = double_reflection(DVec3::Z, &f0, DVec3::Z);
        assert!((f1.x - f0.x).length() < 1e-14);
        // Along a circle in the XY plane the RMF has no rotation about the binormal axis: x stays
        // along the binormal (0,0,1) when it starts there.
        let mut f = Frame::from_zx(DVec3::Y, DVec3::Z);
        let n = 400;
        let mut p0 = DVec3::X;
        for i in 1..=n {
            let a = i as f64 / n as f64 * std::f64::consts::PI;
            let p1 = DVec3::new(a.cos(), a.sin(), 0.0);
            let t1 = DVec3::new(-a.sin(), a.cos(), 0.0);
            f = double_reflection(p1 - p0, &f, t1);
            p0 = p1;
            assert_orthonormal(&f);
        }
        assert!((f.x - DVec3::Z).length() < 1e-9);
    }

    #[test]
    fn twist_rotates_x_towards_y() {
        let f = Frame::from_zx(DVec3::Z, DVec3::X).twisted(std::f64::consts::FRAC_PI_2);
        assert!((f.x - DVec3::Y).length() < 1e-15);
        assert!((f.y + DVec3::X).length() < 1e-15);
    }
}
