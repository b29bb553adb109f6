//! What the user edits in the viewer, without a window: the rig with the handles shown, the
//! last pose that solved, the selection, and undo / redo. Every gesture (drag an origin, turn a
//! ring, tilt an arrow, add, delete, a number typed in the panel) builds a candidate rig from
//! the state at the gesture's start and is kept only if its pose solves (docs/design.md §9): an
//! over-constrained drag keeps the last good pose and says why.
//!
//! A handle grabbed for the first time is *held*: its position and tangent become constraints
//! at their current values and its lx becomes an `x` (its twist where an `x` would wrap onto
//! another turn), so it keeps its place and frame while others are dragged — the thesis's
//! interpolation between user-defined LCFs.

use glam::DVec3;

use crate::error::Error;
use crate::frames::{FrameTable, Lcf};
use crate::pose::hierarchy::PosedCurve;
use crate::rig::{Handle, Rig, Turn};
use crate::scene::BoundScene;

/// The part of a handle's gizmo a drag grabs (the script's `part`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    /// The origin: moves in the screen-parallel plane through it.
    Origin,
    /// The twist ring: turns the LCF about lz, [`DEGREES_PER_PIXEL`] of horizontal motion.
    Twist,
    /// The lz arrow's tip: tilts the tangent.
    Tangent,
}

/// Twist per pixel of horizontal drag on a ring (docs/design.md §9).
pub const DEGREES_PER_PIXEL: f64 = 0.5;

/// One undoable state: the rig as edited and which curves' handles a saved rig writes.
#[derive(Clone, Debug, PartialEq)]
struct State {
    rig: Rig,
    explicit: Vec<bool>,
}

/// The editing state of a viewer session.
pub struct Edit {
    /// The rig as edited: every curve's shown handles are in `curves[c].handles` (unconstrained
    /// defaults included: they constrain nothing, so the pose is the file's).
    pub rig: Rig,
    /// Curves whose handles a saved rig writes: those the file gave handles, and those edited.
    pub explicit: Vec<bool>,
    /// The last pose that solved: effective curves (what the engine is given) and LCF tables.
    pub posed: Vec<PosedCurve>,
    /// See `posed`.
    pub tables: Vec<FrameTable>,
    /// Why the last gesture's pose did not solve (shown in the panel), if it did not.
    pub message: Option<String>,
    /// The selected handle: (curve, handle).
    pub selected: Option<(usize, usize)>,
    /// Bumped whenever the pose changes (what the draw and detection key on).
    pub generation: u64,
    /// Local editing (the default): a grabbed handle's reach is the span between its
    /// neighbours, which are held ([`Edit::held`]); off ("whole curve"), a grab lets the
    /// handle change the whole curve.
    pub local: bool,
    undo: Vec<State>,
    redo: Vec<State>,
}

/// Where a curve without handles shows unconstrained ones: at its twist and scale keys' t, else
/// at 0, 0.5 and 1 (0, 1/3 and 2/3 on a closed curve, where 1 is 0).
#[must_use]
pub fn default_ts(curve: &crate::rig::CurveRig) -> Vec<f64> {
    let mut ts: Vec<f64> = curve.twist.keys.iter().chain(&curve.scale.keys).map(|k| k.0).collect();
    ts.sort_by(f64::total_cmp);
    ts.dedup();
    if ts.is_empty() {
        ts = if curve.closed { vec![0.0, 1.0 / 3.0, 2.0 / 3.0] } else { vec![0.0, 0.5, 1.0] };
    }
    ts
}

/// The handles before and after handle `h` on its curve (by t; cyclic on a closed curve, where
/// a lone other handle is both).
#[must_use]
pub fn neighbours(curve: &crate::rig::CurveRig, h: usize) -> (Option<usize>, Option<usize>) {
    let t = curve.handles[h].t;
    let others: Vec<(usize, f64)> =
        curve.handles.iter().enumerate().filter(|(i, _)| *i != h).map(|(i, o)| (i, o.t)).collect();
    let before = others.iter().filter(|o| o.1 < t).max_by(|a, b| a.1.total_cmp(&b.1)).map(|o| o.0);
    let after = others.iter().filter(|o| o.1 > t).min_by(|a, b| a.1.total_cmp(&b.1)).map(|o| o.0);
    if !curve.closed {
        return (before, after);
    }
    let last = || others.iter().max_by(|a, b| a.1.total_cmp(&b.1)).map(|o| o.0);
    let first = || others.iter().min_by(|a, b| a.1.total_cmp(&b.1)).map(|o| o.0);
    (before.or_else(last), after.or_else(first))
}

/// The reach local editing gives handle `h`: from its neighbour before to its neighbour after
/// (the curve's ends where it has none). On a closed curve with no other handle, or one other
/// (both neighbours), the whole curve but for the point opposite, or but for the other handle.
#[must_use]
pub fn neighbour_reach(curve: &crate::rig::CurveRig, h: usize) -> Option<(f64, f64)> {
    let t = curve.handles[h].t;
    let (before, after) = neighbours(curve, h);
    if !curve.closed {
        return Some((before.map_or(0.0, |i| curve.handles[i].t), after.map_or(1.0, |i| curve.handles[i].t)));
    }
    let gap = 1e-3;
    let (a, b) = match (before, after) {
        (Some(i), Some(j)) if i != j => (curve.handles[i].t, curve.handles[j].t),
        (Some(i), _) | (_, Some(i)) => (curve.handles[i].t + gap, curve.handles[i].t - gap),
        (None, None) => (t + 0.5 + gap, t + 0.5 - gap),
    };
    Some((a.rem_euclid(1.0), b.rem_euclid(1.0)))
}

/// Whether the rig's animation keyframes give curve `c`'s handles.
#[must_use]
pub fn animated_handles(rig: &Rig, c: usize) -> bool {
    rig.animation
        .as_ref()
        .is_some_and(|a| a.keyframes.iter().any(|k| k.curves.iter().any(|(i, key)| *i == c && key.handles.is_some())))
}

impl Edit {
    /// The session's start: the scene's rig with default handles shown on curves without any.
    pub fn new(scene: &BoundScene) -> Result<Self, Error> {
        let mut rig = scene.rig.clone();
        let explicit = rig.curves.iter().map(|c| !c.handles.is_empty()).collect();
        for c in &mut rig.curves {
            if c.handles.is_empty() {
                c.handles = default_ts(c).into_iter().map(Handle::at).collect();
            }
        }
        let (posed, tables) = scene.pose(&rig)?;
        Ok(Self {
            rig,
            explicit,
            posed,
            tables,
            message: None,
            selected: None,
            generation: 0,
            local: true,
            undo: Vec::new(),
            redo: Vec::new(),
        })
    }

    /// The posed LCF of handle `h` of curve `c`.
    #[must_use]
    pub fn lcf(&self, c: usize, h: usize) -> Lcf {
        self.tables[c].lcf_at(self.rig.curves[c].handles[h].t)
    }

    /// Every shown handle, (curve, handle).
    pub fn handles(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.rig.curves.iter().enumerate().flat_map(|(c, curve)| (0..curve.handles.len()).map(move |h| (c, h)))
    }

    /// Tries a candidate rig: kept (and the pose with it) when it solves; else the last good
    /// pose stays and `message` says why. Returns whether it was kept.
    pub fn try_rig(&mut self, scene: &BoundScene, candidate: Rig) -> bool {
        match scene.pose(&candidate) {
            Ok((posed, tables)) => {
                self.rig = candidate;
                self.posed = posed;
                self.tables = tables;
                self.message = None;
                self.generation += 1;
                true
            }
            Err(e) => {
                self.message = Some(format!("kept the last pose: {e}"));
                false
            }
        }
    }

    /// Records the current state for undo (before a gesture changes it); clears redo.
    pub fn checkpoint(&mut self) {
        self.undo.push(State { rig: self.rig.clone(), explicit: self.explicit.clone() });
        self.redo.clear();
    }

    /// Drops the last checkpoint when the gesture it was taken for changed nothing.
    pub fn drop_checkpoint_if_unchanged(&mut self) {
        if self.undo.last().is_some_and(|s| s.rig == self.rig && s.explicit == self.explicit) {
            self.undo.pop();
        }
    }

    /// Whether a step can be undone.
    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    /// Whether an undone step can be redone.
    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }

    /// Ctrl+Z: back to the state before the last gesture.
    pub fn undo(&mut self, scene: &BoundScene) {
        if let Some(state) = self.undo.pop() {
            let now = State { rig: self.rig.clone(), explicit: self.explicit.clone() };
            self.restore(scene, state);
            self.redo.push(now);
        }
    }

    /// Ctrl+Shift+Z: forward again.
    pub fn redo(&mut self, scene: &BoundScene) {
        if let Some(state) = self.redo.pop() {
            let now = State { rig: self.rig.clone(), explicit: self.explicit.clone() };
            self.restore(scene, state);
            self.undo.push(now);
        }
    }

    fn restore(&mut self, scene: &BoundScene, state: State) {
        // Every state on the stacks once solved; it solves again.
        self.explicit = state.explicit;
        self.try_rig(scene, state.rig);
        self.fix_selection();
    }

    fn fix_selection(&mut self) {
        if let Some((c, h)) = self.selected
            && h >= self.rig.curves[c].handles.len()
        {
            self.selected = None;
        }
    }

    /// The rig with handle (c, h) held at its current place and frame (unchanged if it already
    /// holds all three). Where the curve has its own twist key at the handle's t, that key
    /// holds the twist (and a turn of the ring changes it: one twist key per t, and the rig's
    /// animation keeps pairing its keys); else the handle's lx becomes an `x`, or its twist
    /// where an `x` would wrap onto another turn than the one shown.
    ///
    /// Local editing (`self.local`, the default): the handle's reach becomes the span between
    /// its neighbours on the curve (the curve's ends where it has none), and those neighbours
    /// are held too, each with the reach of its own neighbours if it had none: a drag then
    /// changes the curve, its frames and the mesh only between them (`docs/editing.md`).
    ///
    /// Handles the rig's animation keyframes give (they must give the same constraints as the
    /// curve's own) are not held: a drag adds only what it moves, and a save that would break
    /// the pairing says so instead of writing.
    #[must_use]
    pub fn held(&self, scene: &BoundScene, c: usize, h: usize) -> Rig {
        let mut rig = self.rig.clone();
        if animated_handles(&rig, c) {
            return rig;
        }
        let neighbours = if self.local { neighbours(&rig.curves[c], h) } else { (None, None) };
        for i in [Some(h), neighbours.0, neighbours.1].into_iter().flatten() {
            self.hold_one(scene, &mut rig, c, i);
            if self.local && (i == h || rig.curves[c].handles[i].reach.is_none()) {
                rig.curves[c].handles[i].reach = neighbour_reach(&rig.curves[c], i);
            } else if !self.local && i == h {
                rig.curves[c].handles[i].reach = None;
            }
        }
        rig
    }

    /// Holds handle (c, i) of `rig` at its LCF in the current pose (see [`Self::held`]).
    fn hold_one(&self, scene: &BoundScene, rig: &mut Rig, c: usize, i: usize) {
        let handle = rig.curves[c].handles[i];
        let at = self.posed[c].spline.evaluate(handle.t);
        let lcf = self.tables[c].lcf_at(handle.t);
        let table = &self.tables[c];
        let theta = table.twist_at_arc(table.arc_length_at(handle.t));
        let curve = &mut rig.curves[c];
        let own_key = curve.twist.keys.iter().any(|k| k.0 == handle.t);
        let mut held = handle;
        held.position.get_or_insert(at.position);
        held.tangent.get_or_insert(at.d1);
        let needs_turn = held.turn.is_none() && !own_key;
        if needs_turn {
            held.turn = Some(Turn::X(lcf.frame.x));
        }
        curve.handles[i] = held;
        if needs_turn {
            // Where the x key would wrap onto another turn than the twist shown, hold the twist.
            let x_ok = scene
                .pose(rig)
                .ok()
                .is_some_and(|(_, tables)| (tables[c].lcf_at(handle.t).theta - lcf.theta).abs() < 1e-6);
            if !x_ok {
                rig.curves[c].handles[i].turn = Some(Turn::Twist(theta));
            }
        }
    }

    /// `base` with handle (c, h)'s position moved by `delta` (base holds the handle).
    #[must_use]
    pub fn moved(base: &Rig, c: usize, h: usize, delta: DVec3) -> Rig {
        let mut rig = base.clone();
        let handle = &mut rig.curves[c].handles[h];
        handle.position = Some(handle.position.unwrap_or_default() + delta);
        rig
    }

    /// `base` with handle (c, h) turned by `degrees` about lz: its `x` turned in the frame
    /// `lcf` (the handle's LCF when the drag began), or its twist (or the curve's own twist key
    /// at its t) increased.
    #[must_use]
    pub fn turned(base: &Rig, c: usize, h: usize, lcf: &Lcf, degrees: f64) -> Rig {
        let mut rig = base.clone();
        let curve = &mut rig.curves[c];
        let handle = &mut curve.handles[h];
        if handle.turn.is_none()
            && let Some(key) = curve.twist.keys.iter_mut().find(|k| k.0 == handle.t)
        {
            key.1 += degrees.to_radians();
            return rig;
        }
        let (s, co) = degrees.to_radians().sin_cos();
        handle.turn = Some(match handle.turn {
            Some(Turn::Twist(a)) => Turn::Twist(a + degrees.to_radians()),
            _ => Turn::X(lcf.frame.x * co + lcf.frame.y * s),
        });
        rig
    }

    /// `base` with handle (c, h)'s tangent along `direction`.
    #[must_use]
    pub fn tilted(base: &Rig, c: usize, h: usize, direction: DVec3) -> Rig {
        let mut rig = base.clone();
        rig.curves[c].handles[h].tangent = Some(direction);
        rig
    }

    /// Adds an unconstrained handle on curve `c` at `t` (A), keeping the list sorted by t; it
    /// becomes the selection. `None` when a handle already sits there.
    pub fn add(&mut self, scene: &BoundScene, c: usize, t: f64) -> Option<usize> {
        let closed = self.rig.curves[c].closed;
        let t = if closed { t.rem_euclid(1.0) } else { t.clamp(0.0, 1.0) };
        let list = &self.rig.curves[c].handles;
        if list.iter().any(|h| (h.t - t).abs() < 1e-9) {
            self.message = Some(format!("a handle already sits at t = {t:.4}"));
            return None;
        }
        let at = list.partition_point(|h| h.t < t);
        if !self.edit_handles(scene, c, |handles| handles.insert(at, Handle::at(t))) {
            return None;
        }
        self.selected = Some((c, at));
        Some(at)
    }

    /// Deletes the selected handle (Delete). Its keys go with it.
    pub fn delete_selected(&mut self, scene: &BoundScene) {
        let Some((c, h)) = self.selected else { return };
        if self.edit_handles(scene, c, |handles| {
            handles.remove(h);
        }) {
            self.selected = None;
        }
    }

    /// One undoable change of curve `c`'s handle list: kept, with an undo step, and the curve's
    /// handles then the user's, when its pose solves; else nothing changes.
    fn edit_handles(&mut self, scene: &BoundScene, c: usize, change: impl FnOnce(&mut Vec<Handle>)) -> bool {
        let before = State { rig: self.rig.clone(), explicit: self.explicit.clone() };
        let mut rig = self.rig.clone();
        change(&mut rig.curves[c].handles);
        if !self.try_rig(scene, rig) {
            return false;
        }
        self.undo.push(before);
        self.redo.clear();
        self.explicit[c] = true;
        true
    }

    /// Marks curve `c`'s handles as the user's (a saved rig writes them).
    pub fn touch(&mut self, c: usize) {
        self.explicit[c] = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pose::parse_rig;

    fn scene() -> BoundScene {
        let rig = parse_rig(
            std::path::Path::new("t.json"),
            r#"{"version":1,"curves":[{"name":"rod","control_points":[[0,0,0],[0.5,0,0],[1,0,0],[1.5,0,0],[2,0,0],[2.5,0,0],[3,0,0],[3.5,0,0],[4,0,0],[4.5,0,0],[5,0,0]],
                "frames":{"method":"rotation_minimizing"},
                "twist":{"keys":[{"t":0.5,"degrees":30},{"t":1,"degrees":400}]}}]}"#,
        )
        .unwrap();
        let mesh = crate::shapes::tube(0.0, 5.0, 0.2, 50, 8);
        BoundScene::bind(rig, mesh.positions).unwrap()
    }

    #[test]
    fn defaults_sit_at_the_keys_and_holding_keeps_place_frame_and_turns() {
        let s = scene();
        let mut e = Edit::new(&s).unwrap();
        let ts: Vec<f64> = e.rig.curves[0].handles.iter().map(|h| h.t).collect();
        assert_eq!(ts, vec![0.5, 1.0]);
        for h in 0..2 {
            let before = e.lcf(0, h);
            let rig = e.held(&s, 0, h);
            assert!(e.try_rig(&s, rig));
            let after = e.lcf(0, h);
            assert!((after.origin - before.origin).length() < 1e-9);
            assert!((after.frame.x - before.frame.x).length() < 1e-9, "{h}: {:?} {:?}", after.frame, before.frame);
            assert!((after.theta - before.theta).abs() < 1e-9, "{h}: {} {}", after.theta, before.theta);
        }
        // The curve's own keys hold the twist at their t's: kept, and no turn on the handles.
        assert_eq!(e.rig.curves[0].twist.keys.len(), 2);
        assert!(e.rig.curves[0].handles.iter().all(|h| h.turn.is_none()));
        // A handle between keys holds lx as an x; one where an x would wrap onto another turn
        // than the twist there (past 180° of the own keys' θ₀) holds the twist itself.
        let a = e.add(&s, 0, 0.25).unwrap();
        let rig = e.held(&s, 0, a);
        assert!(matches!(rig.curves[0].handles[a].turn, Some(Turn::X(_))), "{:?}", rig.curves[0].handles[a]);
        let before = e.lcf(0, a);
        assert!(e.try_rig(&s, rig));
        assert!((e.lcf(0, a).frame.x - before.frame.x).length() < 1e-9);
        // A handle's own 300° twist (no curve keys: θ₀ = 0): a held neighbour in its constant
        // stretch would wrap an x to −60°, so it holds 300° itself.
        let mut rig = s.rig.clone();
        rig.curves[0].twist.keys.clear();
        rig.curves[0].handles = vec![Handle::at(0.5).twist_degrees(300.0), Handle::at(0.6)];
        let s2 = BoundScene::bind(rig, s.rest_positions.clone()).unwrap();
        let e2 = Edit::new(&s2).unwrap();
        let held = e2.held(&s2, 0, 1);
        match held.curves[0].handles[1].turn {
            Some(Turn::Twist(a)) => assert!((a.to_degrees() - 300.0).abs() < 1e-6, "{a}"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_held_handle_stays_while_another_moves_and_undo_redo_walk_the_states() {
        let s = scene();
        let mut e = Edit::new(&s).unwrap();
        e.checkpoint();
        let rig = e.held(&s, 0, 0);
        assert!(e.try_rig(&s, rig));
        let held = e.lcf(0, 0);
        e.checkpoint();
        let base = e.held(&s, 0, 1);
        assert!(e.try_rig(&s, Edit::moved(&base, 0, 1, DVec3::new(0.0, 0.8, 0.3))));
        let now = e.lcf(0, 0);
        assert!((now.origin - held.origin).length() < 1e-9);
        assert!((now.frame.x - held.frame.x).length() < 1e-9 && (now.frame.z - held.frame.z).length() < 1e-9);
        let tip = e.lcf(0, 1).origin;
        e.undo(&s);
        assert!((e.lcf(0, 1).origin - tip).length() > 0.5);
        e.redo(&s);
        assert!((e.lcf(0, 1).origin - tip).length() < 1e-12);
    }

    #[test]
    fn turning_by_degrees_turns_lx_by_that_angle_about_lz() {
        let s = scene();
        let mut e = Edit::new(&s).unwrap();
        // Handles 0 and 2 sit on the curve's own keys (the key turns), 1 between (its x turns).
        e.add(&s, 0, 0.7).unwrap();
        for h in 0..3 {
            let base = e.held(&s, 0, h);
            assert!(e.try_rig(&s, base.clone()), "{h}: {:?}", e.message);
            let before = e.lcf(0, h);
            assert!(e.try_rig(&s, Edit::turned(&base, 0, h, &before, 30.0)));
            let after = e.lcf(0, h);
            let angle = after.frame.x.dot(before.frame.y).atan2(after.frame.x.dot(before.frame.x)).to_degrees();
            assert!((angle - 30.0).abs() < 1e-6, "handle {h}: {angle}");
        }
    }

    #[test]
    fn an_impossible_gesture_keeps_the_last_pose_and_says_why() {
        let s = scene();
        let mut e = Edit::new(&s).unwrap();
        assert_eq!(e.add(&s, 0, 0.5), None);
        assert!(e.message.as_deref().unwrap().contains("already"));
        let at = e.add(&s, 0, 0.5 + 1e-7).unwrap();
        // Local editing: the handle reaches only to its neighbour 1e-7 away, too narrow for its
        // position and tangent, and says so.
        assert!(!e.try_rig(&s, e.held(&s, 0, at)));
        assert!(e.message.as_deref().unwrap().contains("too narrow"), "{:?}", e.message);
        // The whole curve: held, but then no drag can pull the two apart.
        e.local = false;
        let base = e.held(&s, 0, at);
        assert!(e.try_rig(&s, base));
        let base = e.held(&s, 0, 0);
        let generation = e.generation;
        // Two position handles 1e-7 apart asked to be far apart: no curve meets both.
        assert!(!e.try_rig(&s, Edit::moved(&base, 0, 0, DVec3::new(0.0, 2.0, 0.0))));
        assert_eq!(e.generation, generation);
        assert!(e.message.as_deref().unwrap().contains("cannot all be met"), "{:?}", e.message);
    }
}
