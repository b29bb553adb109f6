//! Building a rig in code, without JSON (docs/design.md §8): [`RigBuilder`] and [`CurveBuilder`]
//! gather what a rig file says, and [`RigBuilder::build`] makes the splines, resolves parent
//! names and ends in [`Rig::validate`], so a built rig is one the parser would have given.
//!
//! ```
//! use axdeform::glam::DVec3;
//! use axdeform::rig::{CurveBuilder, Handle, RigBuilder};
//! let points: Vec<DVec3> = (0..5).map(|i| DVec3::new(i as f64, 0.0, 0.0)).collect();
//! let rig = RigBuilder::new()
//!     .curve(
//!         CurveBuilder::control_points("spine", &points)
//!             .twist_degrees(&[(0.0, 0.0), (1.0, 90.0)])
//!             .handle(Handle::at(0.5).position(DVec3::new(2.0, 0.5, 0.0)).reach(0.25, 0.75)),
//!     )
//!     .build()
//!     .unwrap();
//! assert_eq!(rig.curves[0].handles.len(), 1);
//! ```

use glam::DVec3;

use super::{
    BindSettings, CurvePoints, CurveRig, DEFAULT_SAMPLES, DetectSettings, EditSettings, Handle, Influence, LengthMode,
    ParentLink, PointKind, Rig, Solve,
};
use crate::error::Error;
use crate::frames::{FrameMethod, FrameSettings, Interpolation, Keys};

/// A rig being built: curves in order, then [`RigBuilder::build`].
#[derive(Clone, Debug)]
pub struct RigBuilder {
    samples_per_curve: usize,
    curves: Vec<CurveBuilder>,
    detect: DetectSettings,
    blend: f64,
}

/// One curve being built: its rest points (control or through), and what a rig file's curve
/// object may give.
#[derive(Clone, Debug)]
pub struct CurveBuilder {
    name: String,
    degree: usize,
    closed: bool,
    rest: CurvePoints,
    pose: Option<CurvePoints>,
    frames: FrameSettings,
    twist: Keys,
    scale: Keys,
    influence: Option<Influence>,
    parent: Option<(String, Option<f64>)>,
    handles: Vec<Handle>,
    edit: EditSettings,
    slide: f64,
    length: LengthMode,
}

impl Default for RigBuilder {
    fn default() -> Self {
        Self::new()
    }
}

impl RigBuilder {
    /// No curves yet, [`DEFAULT_SAMPLES`] samples a curve, default detection.
    #[must_use]
    pub fn new() -> Self {
        Self { samples_per_curve: DEFAULT_SAMPLES, curves: Vec::new(), detect: DetectSettings::default(), blend: 0.0 }
    }

    /// LCF samples a curve (16–65536).
    #[must_use]
    pub fn samples_per_curve(mut self, samples: usize) -> Self {
        self.samples_per_curve = samples;
        self
    }

    /// Adds a curve (parents may be added after their children: names resolve at `build`).
    #[must_use]
    pub fn curve(mut self, curve: CurveBuilder) -> Self {
        self.curves.push(curve);
        self
    }

    /// Detection settings (`detect`).
    #[must_use]
    pub fn detect(mut self, detect: DetectSettings) -> Self {
        self.detect = detect;
        self
    }

    /// Blends the curves within `distance` of each vertex's nearest (`bind.blend`).
    #[must_use]
    pub fn blend(mut self, distance: f64) -> Self {
        self.blend = distance;
        self
    }

    /// The rig: splines built from the points, parents resolved by name (a parent without `t`
    /// attaches at its point closest to the child's first rest point), then
    /// [`Rig::validate`]. Errors ([`Error::Invalid`]) name the JSON path a rig file would.
    pub fn build(self) -> Result<Rig, Error> {
        let invalid = |place: String, message: String| Error::Invalid { place, message };
        let mut curves = Vec::with_capacity(self.curves.len());
        for (i, c) in self.curves.iter().enumerate() {
            let what = |p: &CurvePoints| match p.kind {
                PointKind::Control => "control_points",
                PointKind::Through => "through_points",
            };
            let rest = c
                .rest
                .spline(c.degree, c.closed)
                .map_err(|e| invalid(format!("curves[{i}].{}", what(&c.rest)), e.to_string()))?;
            let pose_points = c.pose.clone().unwrap_or_else(|| c.rest.clone());
            let pose = pose_points
                .spline(c.degree, c.closed)
                .map_err(|e| invalid(format!("curves[{i}].pose.{}", what(&pose_points)), e.to_string()))?;
            curves.push(CurveRig {
                name: c.name.clone(),
                degree: c.degree,
                closed: c.closed,
                rest_points: c.rest.clone(),
                pose_points,
                rest,
                pose,
                frames: c.frames,
                twist: c.twist.clone(),
                scale: c.scale.clone(),
                influence: c.influence,
                parent: None,
                handles: c.handles.clone(),
                edit: c.edit,
                slide: c.slide,
                length: c.length,
            });
        }
        for (i, c) in self.curves.iter().enumerate() {
            if let Some((name, t)) = &c.parent {
                let Some(j) = curves.iter().position(|o| &o.name == name) else {
                    return Err(invalid(format!("curves[{i}].parent.curve"), format!("unknown parent curve `{name}`")));
                };
                let t = match t {
                    Some(t) => *t,
                    None => crate::curve::closest::closest_point_on(&curves[j].rest, curves[i].rest.position(0.0)).0,
                };
                curves[i].parent = Some(ParentLink { curve: j, t });
            }
        }
        let rig = Rig {
            samples_per_curve: self.samples_per_curve,
            curves,
            detect: self.detect,
            animation: None,
            bind: BindSettings { blend: self.blend },
        };
        rig.validate()?;
        Ok(rig)
    }
}

impl CurveBuilder {
    fn new(name: &str, rest: CurvePoints) -> Self {
        Self {
            name: name.to_owned(),
            degree: 3,
            closed: false,
            rest,
            pose: None,
            frames: FrameSettings::default(),
            twist: Keys::none(),
            scale: Keys::none(),
            influence: None,
            parent: None,
            handles: Vec::new(),
            edit: EditSettings::default(),
            slide: 0.0,
            length: LengthMode::Stretch,
        }
    }

    /// A curve on these control points (`control_points`).
    #[must_use]
    pub fn control_points(name: &str, points: &[DVec3]) -> Self {
        Self::new(name, CurvePoints { kind: PointKind::Control, points: points.to_vec() })
    }

    /// A curve through these points (`through_points`).
    #[must_use]
    pub fn through_points(name: &str, points: &[DVec3]) -> Self {
        Self::new(name, CurvePoints { kind: PointKind::Through, points: points.to_vec() })
    }

    /// Degree 1–5 (default 3).
    #[must_use]
    pub fn degree(mut self, degree: usize) -> Self {
        self.degree = degree;
        self
    }

    /// A closed (periodic) curve.
    #[must_use]
    pub fn closed(mut self, closed: bool) -> Self {
        self.closed = closed;
        self
    }

    /// The pose's control points (as many as the rest points).
    #[must_use]
    pub fn pose_control_points(mut self, points: &[DVec3]) -> Self {
        self.pose = Some(CurvePoints { kind: PointKind::Control, points: points.to_vec() });
        self
    }

    /// The pose's points to pass through (as many as the rest points).
    #[must_use]
    pub fn pose_through_points(mut self, points: &[DVec3]) -> Self {
        self.pose = Some(CurvePoints { kind: PointKind::Through, points: points.to_vec() });
        self
    }

    /// The frame method (`frames.method`).
    #[must_use]
    pub fn method(mut self, method: FrameMethod) -> Self {
        self.frames.method = method;
        self
    }

    /// `frames.up` (and `frames.fallback`).
    #[must_use]
    pub fn up(mut self, up: DVec3, fallback: Option<DVec3>) -> Self {
        self.frames.up = up;
        if let Some(f) = fallback {
            self.frames.fallback = f;
        }
        self
    }

    /// Twist keys (t, degrees), sorted by t, blended by `twist_interpolation` (default cosine).
    #[must_use]
    pub fn twist_degrees(mut self, keys: &[(f64, f64)]) -> Self {
        self.twist.keys = keys.iter().map(|&(t, d)| (t, d.to_radians())).collect();
        self
    }

    /// How twist keys blend.
    #[must_use]
    pub fn twist_interpolation(mut self, interpolation: Interpolation) -> Self {
        self.twist.interpolation = interpolation;
        self
    }

    /// Scale keys (t, value), sorted by t.
    #[must_use]
    pub fn scale(mut self, keys: &[(f64, f64)]) -> Self {
        self.scale.keys = keys.to_vec();
        self
    }

    /// How scale keys blend.
    #[must_use]
    pub fn scale_interpolation(mut self, interpolation: Interpolation) -> Self {
        self.scale.interpolation = interpolation;
        self
    }

    /// A Lazarus influence zone (`influence`).
    #[must_use]
    pub fn influence(mut self, r_min: f64, r_max: f64) -> Self {
        self.influence = Some(Influence { r_min, r_max });
        self
    }

    /// Hangs the curve on the curve named `parent` at `t` (`None`: the parent's point closest
    /// to this curve's first rest point).
    #[must_use]
    pub fn parent(mut self, parent: &str, t: Option<f64>) -> Self {
        self.parent = Some((parent.to_owned(), t));
        self
    }

    /// Adds an LCF handle.
    #[must_use]
    pub fn handle(mut self, handle: Handle) -> Self {
        self.handles.push(handle);
        self
    }

    /// The handle solve and its falloff (`edit`).
    #[must_use]
    pub fn edit(mut self, solve: Solve, falloff: f64) -> Self {
        self.edit = EditSettings { solve, falloff };
        self
    }

    /// Slides the mesh along the posed curve by `fraction` of its arc length (`slide`).
    #[must_use]
    pub fn slide(mut self, fraction: f64) -> Self {
        self.slide = fraction;
        self
    }

    /// Stretch with the posed curve, or keep the mesh's length (`length`).
    #[must_use]
    pub fn length(mut self, length: LengthMode) -> Self {
        self.length = length;
        self
    }
}
