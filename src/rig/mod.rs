//! The rig file, version 1 (docs/design.md §3, a contract): curves, their poses, frames, keys,
//! influence zones, hierarchy, detection settings and animation keyframes.

mod builder;
mod handle;
pub mod json;
mod parse;
mod validate;
mod write;

pub use builder::{CurveBuilder, RigBuilder};
pub use handle::{Handle, Turn, check as check_handles, reach_contains};
pub use validate::SAMPLES;
pub use write::handle_json;

use glam::DVec3;

use crate::curve::BSpline;
use crate::frames::{FrameSettings, Keys};

pub use parse::{load_rig, parse_rig};

/// Default number of LCF samples per curve.
pub const DEFAULT_SAMPLES: usize = 1024;

/// How the user gave a curve's points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PointKind {
    /// The B-spline's control points.
    Control,
    /// Points the curve passes through (global interpolation).
    Through,
}

/// A curve's geometry as given: the points and how to read them.
#[derive(Clone, Debug, PartialEq)]
pub struct CurvePoints {
    /// Control points or points to pass through.
    pub kind: PointKind,
    /// The points.
    pub points: Vec<DVec3>,
}

/// The Lazarus influence zone of a curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Influence {
    /// Full influence within this distance of the rest curve.
    pub r_min: f64,
    /// No influence beyond this distance.
    pub r_max: f64,
}

impl Influence {
    /// Weight at rest distance d: 1 inside r_min, 0 beyond r_max, smoothstep between.
    #[must_use]
    pub fn weight(&self, d: f64) -> f64 {
        if d <= self.r_min {
            1.0
        } else if d >= self.r_max {
            0.0
        } else {
            let x = (d - self.r_min) / (self.r_max - self.r_min);
            1.0 - x * x * (3.0 - 2.0 * x)
        }
    }
}

/// Where a child curve hangs on its parent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParentLink {
    /// Index of the parent in `Rig::curves`.
    pub curve: usize,
    /// Attachment parameter on the parent (resolved at load: default is the parent point closest
    /// to the child's first rest point).
    pub t: f64,
}

/// One axial curve of the rig.
#[derive(Clone, Debug, PartialEq)]
pub struct CurveRig {
    /// The curve's name (unique in the rig).
    pub name: String,
    /// B-spline degree (1–5).
    pub degree: usize,
    /// Whether the curve is closed.
    pub closed: bool,
    /// Rest geometry as given.
    pub rest_points: CurvePoints,
    /// Pose points (the rest points when the rig gives no pose).
    pub pose_points: CurvePoints,
    /// The rest spline.
    pub rest: BSpline,
    /// The pose spline, before handles.
    pub pose: BSpline,
    /// Frame method, up and fallback.
    pub frames: FrameSettings,
    /// Twist keys, values in radians.
    pub twist: Keys,
    /// Scale keys.
    pub scale: Keys,
    /// The influence zone, if any.
    pub influence: Option<Influence>,
    /// The parent curve and where it hangs from, if any.
    pub parent: Option<ParentLink>,
    /// LCF handles (docs/design.md §2), solved into the pose and the key sets when the pose is
    /// resolved (`pose::hierarchy`); set them on a rig value to move a frame without JSON.
    pub handles: Vec<Handle>,
    /// How the handles change the control points (`edit`).
    pub edit: EditSettings,
    /// How far the mesh slides along the posed curve, a fraction of its arc length
    /// (`curves[].slide`, keyframe-animatable; 0: where it was bound). docs/design.md §2.
    pub slide: f64,
    /// Whether the mesh stretches with the posed curve's length or keeps its own
    /// (`curves[].length`).
    pub length: LengthMode,
}

/// How a curve carries its vertices along its length (`curves[].length`, docs/design.md §2).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LengthMode {
    /// A vertex bound at t sits at posed arc length L(t) (plus the slide): the mesh stretches
    /// with the curve (the thesis's mapping by t).
    #[default]
    Stretch,
    /// A vertex bound at rest arc length ℓ sits at posed arc length ℓ (plus the slide): the mesh
    /// keeps its length along the curve, whatever the posed curve's.
    Keep,
}

impl LengthMode {
    /// The rig file's name for it.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Stretch => "stretch",
            Self::Keep => "keep",
        }
    }
}

/// How vertices are bound to the curves (`bind`, docs/design.md §2 "Blended curves").
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BindSettings {
    /// A vertex follows every curve within `blend` (model units) of its nearest curve's
    /// distance, at most [`crate::bind::MAX_BLEND`], with weights that fall smoothly to 0 at that
    /// distance; 0 (the default): the nearest curve alone.
    pub blend: f64,
}

/// How a curve's handles change its control points (`curves[].edit`, `docs/editing.md`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct EditSettings {
    /// Least change or smooth.
    pub solve: Solve,
    /// Parameter length over which a handle's change fades with the smooth solve (the radius of
    /// a DCC's proportional editing).
    pub falloff: f64,
}

/// The rule a handle solve minimizes (`edit.solve`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Solve {
    /// Σ|ΔPⱼ|²: the least change of the control points (a narrow bump under each handle).
    LeastChange,
    /// Σ|ΔPⱼ|² + λ·Σ|second differences of ΔP|², λ = (falloff·m/2)⁴: the change fades
    /// smoothly over `falloff`, one bump per lift.
    Smooth,
}

/// `edit.falloff` when the rig gives none.
pub const DEFAULT_FALLOFF: f64 = 0.25;

impl Solve {
    /// The rig file's name for it.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::LeastChange => "least_change",
            Self::Smooth => "smooth",
        }
    }
}

impl Default for EditSettings {
    /// The smooth solve: on the bar of docs/rig.md the least change bends the curve into an S
    /// between handles (peak κ 3.9) where the smooth one lifts it in one bend (κ 1.1), and on
    /// the fish it curls the free head less; `least_change` stays for the thesis's own rule.
    fn default() -> Self {
        Self { solve: Solve::Smooth, falloff: DEFAULT_FALLOFF }
    }
}

impl EditSettings {
    /// The metric of the handle solve on a curve of `m` distinct control points.
    #[must_use]
    pub fn metric(&self, m: usize, closed: bool) -> crate::curve::constrained::Metric {
        match self.solve {
            Solve::LeastChange => crate::curve::constrained::Metric::LeastChange,
            Solve::Smooth => {
                crate::curve::constrained::Metric::Smooth { lambda: (self.falloff * m as f64 / 2.0).powi(4), closed }
            }
        }
    }
}

/// Which local fold criterion to use (docs/design.md §2 "Fold test").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LocalCriterion {
    /// κ·(o·N) ≥ 1: exact for the axial map.
    PrincipalNormal,
    /// κ·|o| ≥ 1: the thesis's conservative form (eq 31–32).
    Conservative,
}

/// Detection settings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct DetectSettings {
    /// Whether the fold test runs.
    pub local: bool,
    /// Whether the overlap test runs.
    pub global: bool,
    /// Which fold test.
    pub local_criterion: LocalCriterion,
    /// Which overlap test.
    pub global_criterion: GlobalCriterion,
    /// Which faces the exact triangle–triangle pass tests (`detect.exact`).
    pub exact: ExactMode,
    /// Stop a pose that would run into itself at the contact (`detect.prevent`,
    /// [`crate::prevent`]); needs `local` or `global`.
    pub prevent: bool,
}

/// The faces the exact face pass tests against each other (`detect.exact`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ExactMode {
    /// The faces within two rings of the vertices the per-vertex passes flagged (overlap or
    /// fold): cheap, and blind to crossings no per-vertex test hints at.
    #[default]
    Candidates,
    /// Every face pair, through a bounding-volume hierarchy over all faces: finds small
    /// crossings of freeform meshes that no per-vertex test sees.
    All,
}

impl ExactMode {
    /// The rig file's name for it.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Candidates => "candidates",
            Self::All => "all",
        }
    }
}

/// Which global (overlap) test runs (`detect.global_criterion`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum GlobalCriterion {
    /// The axial winding count (`src/detect/winding.rs`), on both backends.
    #[default]
    Winding,
    /// The thesis's plane-pair line-through-circles test (`src/detect/thesis.rs`), on both
    /// backends.
    Thesis,
}

impl GlobalCriterion {
    /// The id the detect pass reads (`GLOBAL_*` in `src/constants.rs`).
    #[must_use]
    pub fn gpu_id(self) -> u32 {
        match self {
            Self::Winding => crate::constants::GLOBAL_WINDING,
            Self::Thesis => crate::constants::GLOBAL_THESIS,
        }
    }

    /// The rig file's name for it.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Winding => "winding",
            Self::Thesis => "thesis",
        }
    }
}

impl LocalCriterion {
    /// The rig file's name for it.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::PrincipalNormal => "principal_normal",
            Self::Conservative => "conservative",
        }
    }

    /// The id the detect pass reads (`CRITERION_*` in `wgsl/shared/types.wgsl`).
    #[must_use]
    pub fn gpu_id(self) -> u32 {
        match self {
            Self::PrincipalNormal => crate::constants::CRITERION_PRINCIPAL_NORMAL,
            Self::Conservative => crate::constants::CRITERION_CONSERVATIVE,
        }
    }
}

/// Why a rig cannot prevent with its detection turned off (`detect.prevent`'s rule).
pub const PREVENT_NEEDS_DETECTION: &str =
    "prevention stops at what detection finds: turn detect.local or detect.global on";

impl DetectSettings {
    /// Whether a test prevention can stop at runs (the fold or the overlap test).
    #[must_use]
    pub fn can_prevent(&self) -> bool {
        self.local || self.global
    }
}

impl Default for DetectSettings {
    fn default() -> Self {
        Self {
            local: true,
            global: true,
            local_criterion: LocalCriterion::PrincipalNormal,
            global_criterion: GlobalCriterion::Winding,
            exact: ExactMode::Candidates,
            prevent: false,
        }
    }
}

/// What one keyframe sets for one curve.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct CurveKey {
    /// The pose points at this keyframe.
    pub pose: Option<CurvePoints>,
    /// The twist keys at this keyframe.
    pub twist: Option<Keys>,
    /// The scale keys at this keyframe.
    pub scale: Option<Keys>,
    /// The curve's handles at this keyframe: as many as the curve's own, at the same t, giving
    /// the same constraints (checked at load).
    pub handles: Option<Vec<Handle>>,
    /// The slide at this keyframe.
    pub slide: Option<f64>,
}

/// One animation keyframe.
#[derive(Clone, Debug, PartialEq)]
pub struct Keyframe {
    /// Seconds from the start.
    pub time: f64,
    /// (curve index, what it sets).
    pub curves: Vec<(usize, CurveKey)>,
}

/// The rig's animation.
#[derive(Clone, Debug, PartialEq)]
pub struct Animation {
    /// Frames per second played.
    pub fps: f64,
    /// Keyframes in time order.
    pub keyframes: Vec<Keyframe>,
}

/// A whole rig.
#[derive(Clone, Debug, PartialEq)]
pub struct Rig {
    /// LCF table samples per curve (K).
    pub samples_per_curve: usize,
    /// The curves.
    pub curves: Vec<CurveRig>,
    /// What detection does.
    pub detect: DetectSettings,
    /// The keyframe animation, if any.
    pub animation: Option<Animation>,
    /// How vertices are bound (`bind`).
    pub bind: BindSettings,
}

impl CurveRig {
    /// Sets the pose from its points (control or through points, as many as the rest's), the
    /// spline rebuilt from them: the one way to change a pose in code that keeps the points and
    /// the spline one ([`Rig::validate`] refuses a rig where they differ).
    pub fn set_pose(&mut self, points: CurvePoints) -> Result<(), crate::Error> {
        self.pose = self.spline_of(&points, "pose")?;
        self.pose_points = points;
        Ok(())
    }

    /// Sets the rest geometry from its points, the spline rebuilt from them (the scene binds to
    /// the rest: rebind after).
    pub fn set_rest(&mut self, points: CurvePoints) -> Result<(), crate::Error> {
        self.rest = self.spline_of(&points, "rest")?;
        self.rest_points = points;
        Ok(())
    }

    /// This curve's spline on `points` (its degree and closure), an error naming `what` where
    /// they make none.
    fn spline_of(&self, points: &CurvePoints, what: &str) -> Result<BSpline, crate::Error> {
        points.spline(self.degree, self.closed).map_err(|e| crate::Error::Invalid {
            place: format!("curve `{}`: {what}", self.name),
            message: e.to_string(),
        })
    }
}

impl CurvePoints {
    /// Builds the B-spline these points describe.
    pub fn spline(&self, degree: usize, closed: bool) -> Result<BSpline, crate::curve::CurveDefectKind> {
        match self.kind {
            PointKind::Control => BSpline::from_control_points(&self.points, degree, closed),
            PointKind::Through => BSpline::through_points(&self.points, degree, closed),
        }
    }
}

impl Rig {
    /// Curve indices ordered so every parent comes before its children. A rig with a parent
    /// cycle or a parent index out of range ([`Rig::validate`] refuses both) gets the curves it
    /// cannot place appended in index order, so this never loops.
    #[must_use]
    pub fn topological_order(&self) -> Vec<usize> {
        let n = self.curves.len();
        let mut order = Vec::with_capacity(n);
        let mut placed = vec![false; n];
        while order.len() < n {
            let before = order.len();
            for (i, c) in self.curves.iter().enumerate() {
                if !placed[i] && c.parent.is_none_or(|p| placed.get(p.curve).copied().unwrap_or(false)) {
                    placed[i] = true;
                    order.push(i);
                }
            }
            if order.len() == before {
                order.extend((0..n).filter(|&i| !placed[i]));
                break;
            }
        }
        order
    }

    /// A copy of the rig posed as its animation stands at `time` (seconds): keyframe values
    /// interpolated linearly in time, held before the first and after the last keyframe. The
    /// loader guarantees that what blends matches (point kinds and counts, key and handle `t`s);
    /// a blend of valid poses that is itself no curve (every point in one place, say) is an
    /// error naming the curve and the keyframes, never a silently kept base pose.
    pub fn at_time(&self, time: f64) -> Result<Rig, crate::Error> {
        self.validate()?;
        if !time.is_finite() {
            return Err(crate::Error::Invalid {
                place: "Rig::at_time".into(),
                message: format!("time {time} is not finite"),
            });
        }
        let mut out = self.clone();
        let Some(anim) = &self.animation else { return Ok(out) };
        if anim.keyframes.is_empty() {
            return Ok(out);
        }
        let frames = &anim.keyframes;
        let b = frames.partition_point(|k| k.time <= time);
        let (ia, ib, x) = if b == 0 {
            (0, 0, 0.0)
        } else if b == frames.len() {
            (b - 1, b - 1, 0.0)
        } else {
            (b - 1, b, (time - frames[b - 1].time) / (frames[b].time - frames[b - 1].time))
        };
        let (ka, kb) = (&frames[ia], &frames[ib]);
        for (ci, curve) in out.curves.iter_mut().enumerate() {
            let get = |k: &'_ Keyframe| k.curves.iter().find(|(i, _)| *i == ci).map(|(_, c)| c.clone());
            let (a, bk) = (get(ka).unwrap_or_default(), get(kb).unwrap_or_default());
            let base = self.curves[ci].clone();
            let pa = a.pose.unwrap_or_else(|| base.pose_points.clone());
            let pb = bk.pose.unwrap_or_else(|| base.pose_points.clone());
            debug_assert!(pa.kind == pb.kind && pa.points.len() == pb.points.len(), "checked at load");
            let pts = pa.points.iter().zip(&pb.points).map(|(p, q)| p.lerp(*q, x)).collect();
            let posed = CurvePoints { kind: pa.kind, points: pts };
            curve.pose = posed.spline(curve.degree, curve.closed).map_err(|e| crate::Error::Pose {
                place: format!("curves[{ci}].pose"),
                message: format!(
                    "curve `{}`: the blend of keyframes {ia} and {ib} at time {time} is no curve: {e}",
                    curve.name
                ),
            })?;
            curve.pose_points = posed;
            curve.twist =
                lerp_keys(a.twist.as_ref().unwrap_or(&base.twist), bk.twist.as_ref().unwrap_or(&base.twist), x);
            curve.scale =
                lerp_keys(a.scale.as_ref().unwrap_or(&base.scale), bk.scale.as_ref().unwrap_or(&base.scale), x);
            let (ha, hb) = (a.handles.as_ref().unwrap_or(&base.handles), bk.handles.as_ref().unwrap_or(&base.handles));
            curve.handles = ha.iter().zip(hb).map(|(p, q)| lerp_handle(p, q, x)).collect();
            let (sa, sb) = (a.slide.unwrap_or(base.slide), bk.slide.unwrap_or(base.slide));
            curve.slide = sa + (sb - sa) * x;
        }
        Ok(out)
    }

    /// Index of the curve named `name`.
    #[must_use]
    pub fn curve_index(&self, name: &str) -> Option<usize> {
        self.curves.iter().position(|c| c.name == name)
    }

    /// Duration of the animation in seconds (0 without one).
    #[must_use]
    pub fn duration(&self) -> f64 {
        self.animation.as_ref().and_then(|a| a.keyframes.last()).map_or(0.0, |k| k.time)
    }
}

/// Blends two keyframes' versions of one handle (same t and constraints, checked at load):
/// positions, twist and scale linearly, directions linearly then renormalized (docs/design.md §3).
/// A blend of opposite directions passes through zero; the solve then refuses it, naming the
/// handle, rather than inventing a direction.
fn lerp_handle(a: &Handle, b: &Handle, x: f64) -> Handle {
    let direction = |p: DVec3, q: DVec3| {
        let (p, q) = (p.normalize_or_zero(), q.normalize_or_zero());
        p.lerp(q, x).normalize_or_zero()
    };
    let both = |p: Option<DVec3>, q: Option<DVec3>, f: &dyn Fn(DVec3, DVec3) -> DVec3| match (p, q) {
        (Some(p), Some(q)) => Some(f(p, q)),
        (p, q) => p.or(q),
    };
    let turn = match (a.turn, b.turn) {
        (Some(Turn::X(p)), Some(Turn::X(q))) => Some(Turn::X(direction(p, q))),
        (Some(Turn::Twist(p)), Some(Turn::Twist(q))) => Some(Turn::Twist(p + (q - p) * x)),
        (p, q) => p.or(q),
    };
    Handle {
        t: a.t,
        reach: a.reach,
        position: both(a.position, b.position, &|p, q| p.lerp(q, x)),
        tangent: both(a.tangent, b.tangent, &direction),
        turn,
        scale: match (a.scale, b.scale) {
            (Some(p), Some(q)) => Some(p + (q - p) * x),
            (p, q) => p.or(q),
        },
    }
}

/// Blends two key sets value by value (the loader makes every keyframe's set sit at the curve's
/// own key parameters, so they pair up).
fn lerp_keys(a: &Keys, b: &Keys, x: f64) -> Keys {
    debug_assert!(a.keys.len() == b.keys.len() && a.keys.iter().zip(&b.keys).all(|(p, q)| p.0 == q.0));
    Keys {
        interpolation: a.interpolation,
        keys: a.keys.iter().zip(&b.keys).map(|(p, q)| (p.0, p.1 + (q.1 - p.1) * x)).collect(),
    }
}
