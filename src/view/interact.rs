//! The pointer's part of the viewer, with no window in it: the camera, what the cursor is over,
//! and the gesture a held button drives (orbit, pan, a handle drag). `axdeform view` (winit) and
//! the web page (a canvas) feed it the same presses, moves and releases and draw what it says, so
//! a drag poses the same rig in both.
//!
//! A handle drag's pose is made from where the drag began to where the cursor is now
//! ([`Pointer::drag_pose`], once a frame), so a pose slower than a frame never leaves a queue of
//! moves behind it.

use glam::DVec3;

use super::camera::Camera;
use super::draw;
use super::edit::{DEGREES_PER_PIXEL, Edit, Part};
use super::gizmo;
use super::script::Button;
use crate::frames::Lcf;
use crate::render::Line;
use crate::rig::Rig;
use crate::scene::BoundScene;

/// How far (logical pixels) a press on a handle must move before it edits: less is a click,
/// which only selects.
pub const CLICK_SLOP_PIXELS: f64 = 3.0;

/// What a held button is doing.
#[derive(Clone, Debug)]
enum Gesture {
    Orbit {
        last: (f64, f64),
    },
    Pan {
        last: (f64, f64),
    },
    /// Editing handle (c, h) from `base` (the rig with it held; None while the press has not
    /// moved past the click slop), begun at pixel `start` with the handle's LCF `lcf`;
    /// `applied` is the cursor the current pose was made for.
    Handle {
        c: usize,
        h: usize,
        part: Part,
        base: Option<Box<Rig>>,
        lcf: Lcf,
        start: (f64, f64),
        applied: (f64, f64),
    },
}

/// How the pointer should look (each front end maps it to its own cursors).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Look {
    /// Nothing under it.
    Default,
    /// Over a handle's part: it can be grabbed.
    Grab,
    /// Dragging a handle.
    Grabbing,
}

/// The camera, the cursor and the gesture under way.
#[derive(Clone, Debug)]
pub struct Pointer {
    /// The orbit camera (its `view` is the 3D view's rectangle).
    pub camera: Camera,
    /// The gizmos' size in world units.
    pub gizmo_size: f64,
    /// Where the cursor is (physical pixels).
    pub cursor: (f64, f64),
    /// Physical pixels per logical pixel: pick radii, drag rates and line widths are logical.
    pub scale: f64,
    /// The handle part under the cursor (drawn highlighted).
    pub hover: Option<(usize, usize, Part)>,
    /// Whether Shift is held (Shift + right button pans).
    pub shift: bool,
    gesture: Option<Gesture>,
}

impl Pointer {
    /// A pointer over `camera`'s view, gizmos `gizmo_size` big, at `scale` physical pixels per
    /// logical pixel.
    #[must_use]
    pub fn new(camera: Camera, gizmo_size: f64, scale: f64) -> Self {
        Self { camera, gizmo_size, cursor: (0.0, 0.0), scale, hover: None, shift: false, gesture: None }
    }

    /// The cursor moved to `at`: an orbit or a pan follows at once (they cost nothing); a handle
    /// drag waits for [`Pointer::drag_pose`]; with no button held, the part under it is found.
    pub fn moved(&mut self, edit: &Edit, at: (f64, f64)) {
        match &mut self.gesture {
            Some(Gesture::Orbit { last }) => {
                // At the same rate per logical pixel on any screen.
                let (dx, dy) = ((at.0 - last.0) / self.scale, (at.1 - last.1) / self.scale);
                *last = at;
                self.camera.orbit(dx, dy);
            }
            Some(Gesture::Pan { last }) => {
                let from = *last;
                *last = at;
                self.camera.pan(from, at);
            }
            _ => {}
        }
        self.cursor = at;
        if self.gesture.is_none() {
            self.hover = gizmo::pick(edit, &self.camera, self.gizmo_size, at, self.scale);
        }
    }

    /// A press at `at`: the left button on a handle's part selects it and arms a drag (`grab`
    /// forces the part, as a scripted drag names it), elsewhere it clears the selection; the
    /// right button orbits, Shift + right or the middle button pans. Nothing is edited yet.
    pub fn pressed(&mut self, edit: &mut Edit, button: Button, at: (f64, f64), grab: Option<(usize, usize, Part)>) {
        self.cursor = at;
        if self.gesture.is_some() {
            return;
        }
        match button {
            Button::Left => match grab.or_else(|| gizmo::pick(edit, &self.camera, self.gizmo_size, at, self.scale)) {
                Some((c, h, part)) => {
                    edit.selected = Some((c, h));
                    let lcf = edit.lcf(c, h);
                    self.gesture = Some(Gesture::Handle { c, h, part, base: None, lcf, start: at, applied: at });
                }
                None => edit.selected = None,
            },
            Button::Right if !self.shift => self.gesture = Some(Gesture::Orbit { last: at }),
            Button::Right | Button::Middle => self.gesture = Some(Gesture::Pan { last: at }),
        }
    }

    /// Whether releasing `button` ends the gesture under way: then the caller makes the drag's
    /// last pose ([`Pointer::drag_pose`]) and calls [`Pointer::end`].
    #[must_use]
    pub fn release_ends(&self, button: Button) -> bool {
        matches!(
            (&self.gesture, button),
            (Some(Gesture::Handle { .. }), Button::Left)
                | (Some(Gesture::Orbit { .. }), Button::Right)
                | (Some(Gesture::Pan { .. }), Button::Right | Button::Middle)
        )
    }

    /// Ends the gesture under way.
    pub fn end(&mut self) {
        self.gesture = None;
    }

    /// A wheel turn of `lines` (positive: in).
    pub fn wheel(&mut self, lines: f64) {
        self.camera.zoom(lines);
    }

    /// Whether a button is held (a gesture is under way).
    #[must_use]
    pub fn busy(&self) -> bool {
        self.gesture.is_some()
    }

    /// Whether a handle is being dragged.
    #[must_use]
    pub fn dragging(&self) -> bool {
        matches!(self.gesture, Some(Gesture::Handle { .. }))
    }

    /// Whether a drag's cursor has moved since its pose was made (a frame is owed).
    #[must_use]
    pub fn drag_behind(&self) -> bool {
        matches!(&self.gesture, Some(Gesture::Handle { applied, .. }) if *applied != self.cursor)
    }

    /// The handle part being dragged, else the one under the cursor.
    #[must_use]
    pub fn active_part(&self) -> Option<(usize, usize, Part)> {
        match &self.gesture {
            Some(Gesture::Handle { c, h, part, .. }) => Some((*c, *h, *part)),
            Some(_) => None,
            None => self.hover,
        }
    }

    /// The pointer's look: a closed hand while dragging a handle, an open one over a part.
    #[must_use]
    pub fn look(&self) -> Look {
        match (&self.gesture, self.hover) {
            (Some(Gesture::Handle { .. }), _) => Look::Grabbing,
            (None, Some(_)) => Look::Grab,
            _ => Look::Default,
        }
    }

    /// The gizmos and curves to draw, each with its width in physical pixels: every handle thin,
    /// the part under the cursor (or being dragged) wide.
    #[must_use]
    pub fn lines(&self, edit: &Edit) -> Vec<(Line, f32)> {
        let (thin, wide) = (draw::LINE_PIXELS * self.scale as f32, draw::HOVER_LINE_PIXELS * self.scale as f32);
        let mut lines: Vec<_> = gizmo::scene_lines(edit, self.gizmo_size).into_iter().map(|l| (l, thin)).collect();
        if let Some(part) = self.active_part() {
            lines.extend(gizmo::hover_lines(edit, self.gizmo_size, part).into_iter().map(|l| (l, wide)));
        }
        lines
    }

    /// The rig a handle drag asks for with the cursor where it is now, posed from the drag's
    /// start; None when there is nothing new (no drag, the cursor where the last pose was made,
    /// still within the click slop). The first step past the slop holds the handle (and its
    /// neighbours, when local) and begins the drag's undo step, so a click is no edit and the
    /// slop loses no motion. The caller tries the rig ([`Edit::try_rig`]), stopped at the
    /// contact first where it prevents.
    pub fn drag_pose(&mut self, edit: &mut Edit, scene: &BoundScene) -> Option<Rig> {
        let Some(Gesture::Handle { c, h, part, base, lcf, start, applied }) = &mut self.gesture else { return None };
        if *applied == self.cursor {
            return None;
        }
        *applied = self.cursor;
        let (c, h) = (*c, *h);
        if base.is_none() {
            let moved = (self.cursor.0 - start.0).hypot(self.cursor.1 - start.1);
            if moved < CLICK_SLOP_PIXELS * self.scale {
                return None;
            }
            edit.checkpoint();
            let held = edit.held(scene, c, h);
            if !edit.try_rig(scene, held.clone()) {
                edit.drop_checkpoint_if_unchanged();
                self.gesture = None;
                return None;
            }
            edit.touch(c);
            *lcf = edit.lcf(c, h);
            *base = Some(Box::new(held));
        }
        let base = base.as_deref().expect("held above");
        Some(match part {
            Part::Origin => {
                let anchor = base.curves[c].handles[h].position.unwrap_or(lcf.origin);
                Edit::moved(base, c, h, self.camera.drag_in_plane(anchor, *start, self.cursor))
            }
            Part::Twist => Edit::turned(base, c, h, lcf, DEGREES_PER_PIXEL * (self.cursor.0 - start.0) / self.scale),
            Part::Tangent => {
                let tip = lcf.origin + lcf.frame.z * self.gizmo_size;
                let moved: DVec3 = tip + self.camera.drag_in_plane(tip, *start, self.cursor);
                let direction = moved - lcf.origin;
                if direction.length() < 1e-9 * self.gizmo_size {
                    return None;
                }
                Edit::tilted(base, c, h, direction)
            }
        })
    }

    /// The editing keys both front ends share, for `key` (lower case) with Ctrl and Shift as
    /// held: Ctrl+Z undo, Ctrl+Shift+Z / Ctrl+Y redo, F frame `bounds` and the posed curves, A
    /// add a handle where the cursor is on a curve, Delete / Backspace delete the selected
    /// handle, Escape clear the selection. Whether the key was one of them, and a line to show
    /// when it could not act.
    pub fn edit_key(
        &mut self,
        edit: &mut Edit,
        scene: &BoundScene,
        bounds: (DVec3, DVec3),
        (ctrl, shift, key): (bool, bool, &str),
    ) -> (bool, Option<String>) {
        match (ctrl, shift, key) {
            (true, false, "z") => edit.undo(scene),
            (true, true, "z") | (true, _, "y") => edit.redo(scene),
            (false, _, "f") => {
                let (lo, hi) = super::camera::framing_box([&bounds.0, &bounds.1], &edit.tables);
                self.camera.frame_all(lo, hi);
            }
            (false, _, "a") => match gizmo::curve_at(&edit.tables, &self.camera, self.cursor, self.scale) {
                Some((c, t)) => {
                    edit.add(scene, c, t);
                }
                None => {
                    return (true, Some("A adds a handle where the cursor is on a curve: no curve there".to_owned()));
                }
            },
            (false, _, "delete" | "backspace") => edit.delete_selected(scene),
            (false, _, "escape") => edit.selected = None,
            _ => return (false, None),
        }
        (true, None)
    }
}
