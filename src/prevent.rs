//! Prevention: a pose that would make the surface run into itself stops at the contact (the
//! thesis's "algorithm to prevent self-intersection"; docs/design.md §2 "Prevention").
//!
//! Between the last clean pose A and the requested pose B, the pose at fraction s is a blend of
//! the two rig values ([`blend`]): twist and scale key values and handle targets linear in s
//! (the keyframe rule), directions linear then renormalized, `x` handles turned by the angle (as
//! the twist keys they become). Pose points blend by shape ([`bend_points`]): each joint of the
//! point polygon turns by the fraction s of the way from A's turn to B's and each edge's length
//! is linear in s. A linear blend of the points would not do: halfway from a straight rod to a
//! U, every point of the returning leg lands on one spot (no curve passes through them), where
//! the shape blend is a U of half the bend — the motion a pose that stops at the contact needs.
//!
//! Detection then says whether pose(s) is clean — no flagged vertex, new versus rest, every face
//! pair tested. Where B is not clean, bisection on s to 1/[`RESOLUTION`] finds the
//! largest s it reaches with pose(s) clean and pose(s + 1/256) not ([`bisect`]); the output is
//! pose(s). A clean B is the output itself, untouched (no blend is formed, so it is B bit for bit).
//!
//! The clean test runs on the backend that poses ([`Preventer`]): on the GPU each step is one
//! pose and the detection passes in one submission with two counters read back
//! ([`GpuEngine::read_intersection_count_of`]), the passes asked for the verdict alone
//! ([`GpuEngine::set_verdict_only`]: they stop at the first crossing); on the CPU it is the
//! reference detection's early-answering twin ([`Detector::is_clean_cpu`]).

use glam::DVec3;

use crate::detect::Detector;
use crate::error::Error;
use crate::frames::{FrameTable, Keys};
use crate::gpu::{GpuContext, GpuEngine};
use crate::rig::{CurvePoints, Handle, PointKind, Rig, Turn};
use crate::scene::BoundScene;

/// `--prevent` asked of the rig read from `rig_file`: refused, naming the flag and the file,
/// where the rig turns detection off.
pub fn check_flag(rig: &Rig, rig_file: &std::path::Path) -> Result<(), Error> {
    if rig.detect.can_prevent() {
        return Ok(());
    }
    Err(Error::Usage {
        place: "--prevent".into(),
        message: format!(
            "{}: the rig turns detection off (detect.local and detect.global are false): prevention stops at what detection finds",
            rig_file.display()
        ),
    })
}

/// Bisection stops when the bracket is 1/RESOLUTION wide: fractions are multiples of it.
pub const RESOLUTION: u32 = 256;

/// What prevention did to one requested pose (the report's `prevent`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[non_exhaustive]
pub struct Prevented {
    /// The requested pose was clean and is the output as it is.
    pub requested_clean: bool,
    /// The fraction of the way from the last clean pose to the requested one that the output
    /// stands at (1 where the requested pose was clean).
    pub fraction: f64,
    /// Poses posed and detected by the bisection (0 where the requested pose was clean).
    pub steps: u32,
}

impl Prevented {
    /// A requested pose that was clean.
    pub const CLEAN: Self = Self { requested_clean: true, fraction: 1.0, steps: 0 };
}

/// The rest of `rig` as a pose of the same shape as `rig`'s own, so that the two blend: the rest
/// points as pose points, every twist key at 0 and every scale key at 1 (the rest frames are
/// untwisted and unscaled), and each handle asking for what the rest curve already has at its t
/// (position, tangent, the rest lx for `x`, twist 0, scale 1) — which it meets with no change.
/// The animation is dropped: the result is one pose.
#[must_use]
pub fn rest_pose(rig: &Rig, rest_tables: &[FrameTable]) -> Rig {
    let mut out = rig.clone();
    out.animation = None;
    for (c, curve) in out.curves.iter_mut().enumerate() {
        curve.pose_points = curve.rest_points.clone();
        curve.pose = curve.rest.clone();
        curve.twist.keys.iter_mut().for_each(|k| k.1 = 0.0);
        curve.scale.keys.iter_mut().for_each(|k| k.1 = 1.0);
        for h in &mut curve.handles {
            let at = curve.rest.evaluate(h.t);
            h.position = h.position.map(|_| at.position);
            h.tangent = h.tangent.map(|_| at.d1);
            h.turn = h.turn.map(|turn| match turn {
                Turn::X(_) => Turn::X(rest_tables[c].lcf_at(h.t).frame.x),
                Turn::Twist(_) => Turn::Twist(0.0),
            });
            h.scale = h.scale.map(|_| 1.0);
        }
    }
    out
}

/// The pose at fraction `s` from `a` to `b` (two poses of one rig: the same curves, point counts,
/// key parameters and handles): pose points, key values, handle positions and scales linear in
/// s; tangents linear then renormalized; `x` handles turned about their common normal by the
/// fraction s of the angle between them. `b`'s settings and animation are kept. Poses that do
/// not pair, and blends that are no curve or whose direction passes through zero (opposite
/// tangents), are errors naming the place.
pub fn blend(a: &Rig, b: &Rig, s: f64) -> Result<Rig, Error> {
    let refuse = |place: String, message: String| Error::Pose { place, message: format!("cannot blend: {message}") };
    if a.curves.len() != b.curves.len() {
        return Err(refuse("curves".into(), format!("{} curves and {}", a.curves.len(), b.curves.len())));
    }
    let mut out = b.clone();
    for (ci, ((ca, cb), co)) in a.curves.iter().zip(&b.curves).zip(&mut out.curves).enumerate() {
        let place = |field: &str| format!("curves[{ci}].{field}");
        if ca.name != cb.name || ca.degree != cb.degree || ca.closed != cb.closed {
            return Err(refuse(place("name"), format!("curve `{}` and curve `{}` differ", ca.name, cb.name)));
        }
        // Points of one kind blend as given; else the two splines' own control points do.
        let bend = |p: &[DVec3], q: &[DVec3]| {
            bend_points(p, q, s, co.closed).ok_or_else(|| {
                refuse(place("pose"), format!("curve `{}`: a joint turns back on itself (no way to turn it)", co.name))
            })
        };
        let points = if ca.pose_points.kind == cb.pose_points.kind
            && ca.pose_points.points.len() == cb.pose_points.points.len()
        {
            CurvePoints { kind: cb.pose_points.kind, points: bend(&ca.pose_points.points, &cb.pose_points.points)? }
        } else if ca.pose.distinct_points().len() == cb.pose.distinct_points().len() {
            CurvePoints {
                kind: PointKind::Control,
                points: bend(ca.pose.distinct_points(), cb.pose.distinct_points())?,
            }
        } else {
            return Err(refuse(
                place("pose"),
                format!("{} control points and {}", ca.pose.distinct_points().len(), cb.pose.distinct_points().len()),
            ));
        };
        co.pose = points.spline(co.degree, co.closed).map_err(|e| {
            refuse(place("pose"), format!("curve `{}` at fraction {s}: the blend is no curve: {e}", co.name))
        })?;
        co.pose_points = points;
        co.twist = blend_keys(&ca.twist, &cb.twist, s)
            .ok_or_else(|| refuse(place("twist.keys"), "the keys' t differ".into()))?;
        co.scale = blend_keys(&ca.scale, &cb.scale, s)
            .ok_or_else(|| refuse(place("scale.keys"), "the keys' t differ".into()))?;
        if ca.handles.len() != cb.handles.len() {
            return Err(refuse(place("handles"), format!("{} handles and {}", ca.handles.len(), cb.handles.len())));
        }
        for (hi, ((ha, hb), ho)) in ca.handles.iter().zip(&cb.handles).zip(&mut co.handles).enumerate() {
            *ho = blend_handle(ha, hb, s)
                .map_err(|(field, why)| refuse(place(&format!("handles[{hi}].{field}")), why))?;
        }
    }
    out.validate()?;
    Ok(out)
}

/// The point polygon at fraction s from `a` to `b` (as many points each), blended by shape: the
/// first point linear in s, the first edge's direction turned by s of the angle from a's to b's,
/// every later edge turned from the one before by s of the way from a's turn at that joint to
/// b's (quaternion slerp of the two turns), every edge's length linear in s. s = 0 and s = 1 give
/// `a` and `b` (to rounding). A closed polygon's closing edge is one more edge, and what the
/// chain misses of closing is taken back evenly along it. `None` where a joint (or the first
/// edge) turns by half a turn — back on itself — in one of the poses: no rotation is the one.
#[must_use]
pub fn bend_points(a: &[DVec3], b: &[DVec3], s: f64, closed: bool) -> Option<Vec<DVec3>> {
    use glam::DQuat;
    let n = a.len();
    if n != b.len() || n == 0 {
        return None;
    }
    if a == b {
        // Unchanged points stay exactly as they are (a handle drag changes no pose point).
        return Some(a.to_vec());
    }
    let edges = |p: &[DVec3]| -> Vec<DVec3> {
        let mut e: Vec<DVec3> = p.windows(2).map(|w| w[1] - w[0]).collect();
        if closed {
            e.push(p[0] - p[n - 1]);
        }
        e
    };
    let (ea, eb) = (edges(a), edges(b));
    let first = a[0].lerp(b[0], s);
    if ea.is_empty() {
        return Some(vec![first]);
    }
    // The turn taking one direction to another (identity between equal ones; None when opposite
    // or either vanishes).
    let turn = |from: DVec3, to: DVec3| -> Option<DQuat> {
        let (f, t) = (from.normalize_or_zero(), to.normalize_or_zero());
        if f == DVec3::ZERO || t == DVec3::ZERO {
            return Some(DQuat::IDENTITY);
        }
        if f.dot(t) < -1.0 + 1e-12 {
            return None;
        }
        Some(DQuat::from_rotation_arc(f, t))
    };
    let mut direction = turn(ea[0], eb[0])?.slerp(DQuat::IDENTITY, 1.0 - s) * ea[0].normalize_or_zero();
    // Where a's first edge has no length, b's direction is the start.
    if direction == DVec3::ZERO {
        direction = eb[0].normalize_or_zero();
    }
    let mut out = Vec::with_capacity(n + 1);
    out.push(first);
    let mut at = first;
    for i in 0..ea.len() {
        if i > 0 {
            let (ta, tb) = (turn(ea[i - 1], ea[i])?, turn(eb[i - 1], eb[i])?);
            direction = (ta.slerp(tb, s) * direction).normalize_or_zero();
        }
        let length = ea[i].length() + (eb[i].length() - ea[i].length()) * s;
        at += direction * length;
        out.push(at);
    }
    if closed {
        // out[n] should be the first point again: spread the gap back along the chain.
        let gap = out[n] - first;
        out.truncate(n);
        for (i, p) in out.iter_mut().enumerate() {
            *p -= gap * (i as f64 / n as f64);
        }
    }
    Some(out)
}

/// Key values blended where both sets sit at the same parameters; `None` where they do not.
fn blend_keys(a: &Keys, b: &Keys, s: f64) -> Option<Keys> {
    if a.keys.len() != b.keys.len() || a.keys.iter().zip(&b.keys).any(|(p, q)| p.0 != q.0) {
        return None;
    }
    Some(Keys {
        interpolation: b.interpolation,
        keys: a.keys.iter().zip(&b.keys).map(|(p, q)| (q.0, p.1 + (q.1 - p.1) * s)).collect(),
    })
}

/// One handle at fraction s; `Err((field, why))` where the two do not pair or a direction
/// vanishes on the way.
fn blend_handle(a: &Handle, b: &Handle, s: f64) -> Result<Handle, (&'static str, String)> {
    if a.t != b.t || a.reach != b.reach {
        return Err(("t", format!("a handle at t = {} and one at t = {}", a.t, b.t)));
    }
    let pair = |field: &'static str, p: bool, q: bool| {
        if p == q { Ok(()) } else { Err((field, "one pose gives it and the other does not".to_owned())) }
    };
    pair("position", a.position.is_some(), b.position.is_some())?;
    pair("tangent", a.tangent.is_some(), b.tangent.is_some())?;
    pair("scale", a.scale.is_some(), b.scale.is_some())?;
    let tangent = match (a.tangent, b.tangent) {
        (Some(p), Some(q)) => {
            let d = p.normalize_or_zero().lerp(q.normalize_or_zero(), s);
            if d.length() < 1e-9 {
                return Err(("tangent", format!("the tangents are opposite: at fraction {s} there is no direction")));
            }
            Some(d.normalize())
        }
        _ => None,
    };
    let turn = match (a.turn, b.turn) {
        (None, None) => None,
        (Some(Turn::Twist(p)), Some(Turn::Twist(q))) => Some(Turn::Twist(p + (q - p) * s)),
        (Some(Turn::X(p)), Some(Turn::X(q))) => Some(Turn::X(turn_towards(p, q, s).ok_or_else(|| {
            ("x", format!("the x directions are opposite: at fraction {s} there is no way to turn"))
        })?)),
        _ => return Err(("x", "one pose gives x and the other twist_degrees (or neither)".into())),
    };
    Ok(Handle {
        t: b.t,
        reach: b.reach,
        position: a.position.zip(b.position).map(|(p, q)| p.lerp(q, s)),
        tangent,
        turn,
        scale: a.scale.zip(b.scale).map(|(p, q)| p + (q - p) * s),
    })
}

/// `p` turned towards `q` by the fraction s of the angle between them, about their common
/// normal (unit vectors out); `None` where they are opposite (no common normal).
fn turn_towards(p: DVec3, q: DVec3, s: f64) -> Option<DVec3> {
    let (p, q) = (p.normalize_or_zero(), q.normalize_or_zero());
    if p == DVec3::ZERO || q == DVec3::ZERO {
        return None;
    }
    let axis = p.cross(q);
    let angle = axis.length().atan2(p.dot(q));
    if axis.length() < 1e-12 {
        return if p.dot(q) > 0.0 { Some(p.lerp(q, s).normalize()) } else { None };
    }
    Some(glam::DQuat::from_axis_angle(axis.normalize(), angle * s) * p)
}

/// Bisection on s ∈ [0, 1] for a requested pose that is not clean (`clean(1)` is false): the
/// largest fraction it reaches, a multiple of 1/[`RESOLUTION`], with `clean(s)` true and
/// `clean(s + 1/RESOLUTION)` false — or 0 where even the first step is not clean (s = 0 is the
/// last clean pose, taken as clean untested). Returns (s, poses tested).
pub fn bisect(mut clean: impl FnMut(f64) -> Result<bool, Error>) -> Result<(f64, u32), Error> {
    // Integers: lo/RESOLUTION is clean (or the start), hi/RESOLUTION is not.
    let (mut lo, mut hi, mut steps) = (0u32, RESOLUTION, 0u32);
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        steps += 1;
        if clean(f64::from(mid) / f64::from(RESOLUTION))? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok((f64::from(lo) / f64::from(RESOLUTION), steps))
}

/// Whether poses of one bound scene are clean, on the backend that poses them: the GPU engine
/// with detection prepared (rest contacts built up front), or the CPU reference. Clean means
/// nothing flagged by the scene's own detection: with `detect.exact: "candidates"` (the default)
/// the exact pass tests the faces around the seeds, and the near seeds ([`crate::detect::FLAG_NEAR`]:
/// vertices near a fold or within the near band of another part's section) put the faces of a
/// first contact among them before any vertex is inside the other part — so a pose that stops
/// at the contact is clean for every face pair too (tested on the demo's scenes and the fold
/// sweep); `detect.exact: "all"` tests every pair for certainty, at ~100× the cost.
/// Built for one bound scene; every call takes that scene again (so an owner of the scene — the
/// viewer — can hold both).
pub struct Preventer {
    detector: Detector,
    gpu: Option<GpuEngine>,
}

impl Preventer {
    /// The CPU reference's clean test (an error where the faces name vertices past the scene's).
    pub fn cpu(scene: &BoundScene, triangles: &[[u32; 3]]) -> Result<Self, Error> {
        Ok(Self { detector: Detector::of_scene(scene, triangles)?, gpu: None })
    }

    /// The clean test on `ctx`: an engine of the scene with its faces and detection prepared
    /// (whole on the GPU; a face pass that does not fit the adapter is [`Error::Unsupported`],
    /// which falls back).
    pub fn gpu(ctx: &GpuContext, scene: &BoundScene, triangles: &[[u32; 3]]) -> Result<Self, Error> {
        let detector = Detector::of_scene(scene, triangles)?;
        let mut engine = GpuEngine::new(ctx, scene)?;
        engine.set_faces(triangles)?;
        engine.set_detection(true, &scene.rig);
        // The rest's contacts before the first pose: a step never waits to build them.
        let _ = detector.rest_contacts();
        engine.prepare_detection(&detector)?;
        // A step asks only whether the pose is clean: the passes stop at the first crossing.
        engine.set_verdict_only(true)?;
        Ok(Self { detector, gpu: Some(engine) })
    }

    /// `cpu` or `gpu`.
    #[must_use]
    pub fn backend(&self) -> &'static str {
        if self.gpu.is_some() { "gpu" } else { "cpu" }
    }

    /// Poses `rig` (a pose of `scene`'s rig, the scene this was built for) and detects: true
    /// where no vertex is flagged.
    pub fn is_clean(&mut self, scene: &BoundScene, rig: &Rig) -> Result<bool, Error> {
        let (posed, tables) = scene.pose(rig)?;
        if BoundScene::moves_along(&tables) {
            // Slide or keep length: vertices sit off the segments they were bound to, which the
            // GPU's per-vertex passes go by; the pose is judged on the CPU, whole.
            let positions = match &mut self.gpu {
                Some(engine) => {
                    engine.upload_pose(&posed)?;
                    engine.run(|e| {
                        engine.encode_frames(e);
                        engine.encode_deform(e);
                    })?;
                    engine.read_positions()?.iter().map(|p| glam::Vec3::from_array(*p).as_dvec3()).collect()
                }
                None => scene.deform_cpu(&tables),
            };
            return Ok(scene.detect_cpu(&self.detector, &tables, &positions, None).flagged.is_empty());
        }
        match &mut self.gpu {
            Some(engine) => {
                engine.upload_pose(&posed)?;
                let broad = self.detector.broad_phase(&tables);
                engine.upload_detection(&self.detector.sections, &broad)?;
                engine.run(|e| {
                    engine.encode_frames(e);
                    engine.encode_deform(e);
                    engine.encode_detect(e);
                })?;
                Ok(engine.read_intersection_count_of(&self.detector)? == 0)
            }
            None => {
                let positions = scene.deform_cpu(&tables);
                Ok(self.detector.is_clean_cpu(&scene.detection_bindings(Some(&tables)), &tables, &positions))
            }
        }
    }

    /// The pose the output stands at for a request `to` after the clean pose `from`: `to` itself
    /// where it is clean, else the blend at the fraction [`bisect`] finds.
    pub fn stop_at_contact(&mut self, scene: &BoundScene, from: &Rig, to: &Rig) -> Result<(Rig, Prevented), Error> {
        if self.is_clean(scene, to)? {
            return Ok((to.clone(), Prevented::CLEAN));
        }
        let (s, steps) = bisect(|s| {
            let pose = blend(from, to, s)?;
            self.is_clean(scene, &pose)
        })?;
        Ok((blend(from, to, s)?, Prevented { requested_clean: false, fraction: s, steps }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bisection_finds_the_last_clean_step_before_a_threshold() {
        for contact in [0.0, 0.001, 0.3, 0.5, 0.77, 0.999, 1.0 - 1e-9] {
            let mut tested = Vec::new();
            let (s, steps) = bisect(|s| {
                tested.push(s);
                Ok(s <= contact)
            })
            .unwrap();
            assert_eq!(steps, 8, "256 = 2⁸ steps to bracket");
            // s is the largest multiple of 1/256 at or below the contact (0 when none is above 0).
            let expect = (contact * 256.0).floor() / 256.0;
            assert_eq!(s, expect.min(255.0 / 256.0), "contact {contact}");
            assert!(tested.iter().all(|t| (t * 256.0).fract() == 0.0 && *t > 0.0 && *t < 1.0));
        }
    }

    #[test]
    fn bending_a_straight_polygon_into_a_half_circle_halves_every_turn() {
        // Straight along +X, and a half circle of 8 edges (each joint turns 22.5° about +Y).
        let n = 9;
        let straight: Vec<DVec3> = (0..n).map(|i| DVec3::new(i as f64, 0.0, 0.0)).collect();
        let step = std::f64::consts::PI / 8.0;
        let chord = 2.0 * (step / 2.0).sin() * (1.0 / step);
        let mut arc = vec![DVec3::ZERO];
        for i in 0..n - 1 {
            let a = step * (i as f64 + 0.5);
            let last = arc[i];
            arc.push(last + DVec3::new(a.cos(), 0.0, a.sin()) * chord);
        }
        let half = bend_points(&straight, &arc, 0.5, false).unwrap();
        for i in 1..n - 1 {
            let (e0, e1) = (half[i] - half[i - 1], half[i + 1] - half[i]);
            let turned = e0.angle_between(e1);
            assert!((turned - step / 2.0).abs() < 1e-12, "joint {i}: {turned}");
            assert!((e1.length() - (1.0 + chord) / 2.0).abs() < 1e-12);
        }
        // The first edge turns by half of the arc's first angle.
        let e0 = half[1] - half[0];
        assert!((e0.angle_between(DVec3::X) - step / 4.0).abs() < 1e-12);
        // A linear blend would have collapsed the returning side; a closed polygon stays closed.
        let square = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
        let diamond = [DVec3::ZERO, DVec3::new(1.0, 0.2, 0.0), DVec3::new(1.2, 1.2, 0.0), DVec3::new(0.2, 1.0, 0.0)];
        let mid = bend_points(&square, &diamond, 0.5, true).unwrap();
        assert_eq!(mid.len(), 4);
        assert!(mid.iter().all(|p| p.is_finite()));
        assert!(
            bend_points(&straight, &arc, 0.0, false)
                .unwrap()
                .iter()
                .zip(&straight)
                .all(|(p, q)| (*p - *q).length() < 1e-12)
        );
    }

    #[test]
    fn x_turns_by_the_fraction_of_the_angle() {
        let (p, q) = (DVec3::X, DVec3::new(0.0, 1.0, 0.0));
        for s in [0.0, 0.25, 0.5, 1.0] {
            let r = turn_towards(p, q, s).unwrap();
            let a = s * std::f64::consts::FRAC_PI_2;
            assert!((r - DVec3::new(a.cos(), a.sin(), 0.0)).length() < 1e-12, "{s}: {r}");
        }
        assert!(turn_towards(DVec3::X, -DVec3::X, 0.5).is_none(), "opposite: no common normal");
        assert_eq!(turn_towards(DVec3::Z, DVec3::Z * 2.0, 0.3), Some(DVec3::Z));
    }

    #[test]
    fn a_blend_runs_from_one_pose_to_the_other() {
        let json = r#"{"version":1,"curves":[{"name":"c","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]],
            "pose":{"control_points":[[0,0,0],[1,1,0],[2,1,0],[3,0,0]]},
            "twist":{"keys":[{"t":0,"degrees":0},{"t":1,"degrees":90}]},
            "handles":[{"t":0.5,"position":[1.5,1.2,0],"tangent":[1,0.5,0],"twist_degrees":30,"scale":0.5}]}]}"#;
        let b = crate::rig::parse_rig(std::path::Path::new("b.json"), json).unwrap();
        let rest = crate::pose::hierarchy::rest_tables(&b);
        let a = rest_pose(&b, &rest);
        // The rest pose is the rest: its handles ask for nothing the rest curve lacks.
        let c = &a.curves[0];
        assert_eq!(c.pose_points, c.rest_points);
        assert_eq!(c.twist.keys, vec![(0.0, 0.0), (1.0, 0.0)]);
        let h = &c.handles[0];
        assert!((h.position.unwrap() - DVec3::new(1.5, 0.0, 0.0)).length() < 1e-12);
        assert_eq!((h.turn, h.scale), (Some(Turn::Twist(0.0)), Some(1.0)));
        // Halfway: points, keys and targets halfway; the ends are the poses themselves.
        let m = blend(&a, &b, 0.5).unwrap();
        let mc = &m.curves[0];
        // The pose's first edge turns by 45°; halfway it turns by half of that, and its length is
        // halfway from 1 to √2.
        let e = mc.pose_points.points[1] - mc.pose_points.points[0];
        let half = std::f64::consts::FRAC_PI_8;
        assert!((e.normalize() - DVec3::new(half.cos(), half.sin(), 0.0)).length() < 1e-12, "{e}");
        assert!((e.length() - (1.0 + std::f64::consts::SQRT_2) / 2.0).abs() < 1e-12);
        assert!((mc.twist.keys[1].1 - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        let mh = &mc.handles[0];
        assert!((mh.position.unwrap() - DVec3::new(1.5, 0.6, 0.0)).length() < 1e-12);
        assert_eq!(mh.turn, Some(Turn::Twist(15f64.to_radians())));
        assert_eq!(mh.scale, Some(0.75));
        let close = |p: &[DVec3], q: &[DVec3]| p.iter().zip(q).all(|(x, y)| (*x - *y).length() < 1e-12);
        assert!(close(&blend(&a, &b, 1.0).unwrap().curves[0].pose_points.points, &b.curves[0].pose_points.points));
        assert!(close(&blend(&a, &b, 0.0).unwrap().curves[0].pose_points.points, &a.curves[0].pose_points.points));
        // Opposite tangents have no direction halfway: refused, naming the handle.
        let mut opposite = b.clone();
        opposite.curves[0].handles[0].tangent = Some(DVec3::NEG_X);
        let e = blend(&a, &opposite, 0.5).unwrap_err().to_string();
        assert!(e.starts_with("curves[0].handles[0].tangent: cannot blend"), "{e}");
        // Handles that do not pair are refused too.
        let mut fewer = b.clone();
        fewer.curves[0].handles.clear();
        assert!(blend(&a, &fewer, 0.5).unwrap_err().to_string().starts_with("curves[0].handles: cannot blend"));
    }
}
