//! An LCF handle as the rig holds it (docs/design.md §2 "LCF handles", §3): a parameter of a curve
//! and what the frame there must become. The solve that meets it is `crate::pose::handles`.

use glam::DVec3;

/// How a handle turns its LCF about lz.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Turn {
    /// lx(t) is this vector projected onto the normal plane, normalized (rig: `x`).
    X(DVec3),
    /// θ(t) in radians, multi-turn allowed (rig: `twist_degrees`).
    Twist(f64),
}

/// One LCF handle. With only `t` it constrains nothing: a place to show (and later grab) an LCF.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Handle {
    /// Curve parameter, in [0, 1] ([0, 1) on closed curves).
    pub t: f64,
    /// c(t) must be here (world space, also on child curves).
    pub position: Option<DVec3>,
    /// lz(t) must point along this (not necessarily unit) direction.
    pub tangent: Option<DVec3>,
    /// lx at t (`x`) or the twist there (`twist_degrees`).
    pub turn: Option<Turn>,
    /// s(t), the radial scale there.
    pub scale: Option<f64>,
    /// `reach: [a, b]` (docs/editing.md): the part of the
    /// curve this handle may change. Only control points whose basis support lies inside it move
    /// for the handle, and where every handle of a curve has a reach the curve, its frames and
    /// the vertices bound outside their union stay as they were. On a closed curve `a > b`
    /// wraps across the seam. `None`: the whole curve.
    pub reach: Option<(f64, f64)>,
}

impl Handle {
    /// A handle at t that constrains nothing yet.
    #[must_use]
    pub fn at(t: f64) -> Self {
        Self { t, ..Self::default() }
    }
    #[must_use]
    /// Moves c(t) to `p`.
    pub fn position(self, p: DVec3) -> Self {
        Self { position: Some(p), ..self }
    }
    #[must_use]
    /// Turns lz(t) along `d`.
    pub fn tangent(self, d: DVec3) -> Self {
        Self { tangent: Some(d), ..self }
    }
    #[must_use]
    /// Turns lx(t) towards `x`.
    pub fn x(self, x: DVec3) -> Self {
        Self { turn: Some(Turn::X(x)), ..self }
    }
    #[must_use]
    /// Sets the twist θ(t), in degrees.
    pub fn twist_degrees(self, degrees: f64) -> Self {
        Self { turn: Some(Turn::Twist(degrees.to_radians())), ..self }
    }
    #[must_use]
    /// Sets the radial scale at t.
    pub fn scale(self, s: f64) -> Self {
        Self { scale: Some(s), ..self }
    }
    /// Confines the handle's change to t ∈ [a, b] (wrapping across the seam when a > b on a
    /// closed curve).
    #[must_use]
    pub fn reach(self, a: f64, b: f64) -> Self {
        Self { reach: Some((a, b)), ..self }
    }

    /// Whether the handle changes the curve's shape (not only its keys).
    #[must_use]
    pub fn moves_curve(&self) -> bool {
        self.position.is_some() || self.tangent.is_some()
    }
}

/// Whether `t` lies in `reach` = [a, b] (on a closed curve a > b wraps across the seam; on an
/// open one it contains nothing).
#[must_use]
pub fn reach_contains((a, b): (f64, f64), t: f64, closed: bool) -> bool {
    if a <= b { a <= t && t <= b } else { closed && (t >= a || t <= b) }
}

fn bad(i: usize, field: &'static str, message: impl Into<String>) -> (usize, &'static str, String) {
    (i, field, message.into())
}

/// Checks what can be checked of handles without solving: t in range, finite numbers, non-zero
/// directions, scale not negative, reaches in range that hold t. The failing handle's index,
/// field and why.
pub fn check(handles: &[Handle], closed: bool) -> Result<(), (usize, &'static str, String)> {
    for (i, h) in handles.iter().enumerate() {
        if !h.t.is_finite() || !(0.0..=1.0).contains(&h.t) {
            return Err(bad(i, "t", format!("t = {} is outside [0, 1]", h.t)));
        }
        if closed && h.t >= 1.0 {
            return Err(bad(i, "t", "on a closed curve t must be below 1 (t = 1 is t = 0)"));
        }
        if h.position.is_some_and(|p| !p.is_finite()) {
            return Err(bad(i, "position", "position is not finite"));
        }
        if let Some(d) = h.tangent {
            if !d.is_finite() {
                return Err(bad(i, "tangent", "tangent is not finite"));
            }
            if d.length() < 1e-12 {
                return Err(bad(i, "tangent", "tangent must not be the zero vector"));
            }
        }
        match h.turn {
            Some(Turn::X(x)) if !x.is_finite() => return Err(bad(i, "x", "x is not finite")),
            Some(Turn::X(x)) if x.length() < 1e-12 => {
                return Err(bad(i, "x", "x must not be the zero vector"));
            }
            Some(Turn::Twist(a)) if !a.is_finite() => {
                return Err(bad(i, "twist_degrees", "twist_degrees is not finite"));
            }
            _ => {}
        }
        if let Some(s) = h.scale
            && !(s.is_finite() && s >= 0.0)
        {
            return Err(bad(i, "scale", "scale must be finite and not negative"));
        }
        if let Some((a, b)) = h.reach {
            let inside = |x: f64| x.is_finite() && (0.0..=1.0).contains(&x) && !(closed && x >= 1.0);
            if !inside(a) || !inside(b) {
                return Err(bad(i, "reach", format!("reach [{a}, {b}] must lie in [0, 1] ([0, 1) on a closed curve)")));
            }
            if !reach_contains((a, b), h.t, closed) {
                return Err(bad(
                    i,
                    "reach",
                    if !closed && a > b {
                        format!("reach [{a}, {b}] runs backwards (a must not exceed b; only closed curves wrap)")
                    } else {
                        format!("reach [{a}, {b}] does not contain the handle's t = {}", h.t)
                    },
                ));
            }
        }
    }
    Ok(())
}
