//! The input model: every input, real or scripted, as one [`Input`] through
//! `Model::on_input`; gestures (orbit, pan, a handle drag) and the keys. A handle drag's pose is
//! made once a frame from where the drag began to the cursor now (`Model::apply_gesture`).

use std::path::Path;
use std::time::Instant;

use glam::DVec3;

use super::{Gesture, Input, Model};
use crate::error::Error;
use crate::rig::Rig;
use crate::view::edit::{DEGREES_PER_PIXEL, Edit, Part};
use crate::view::gizmo;
use crate::view::save;
use crate::view::script::{Button, Chord};

/// How far (logical pixels) a press on a handle must move before it edits: less is a click,
/// which only selects.
pub(super) const CLICK_SLOP_PIXELS: f64 = 3.0;

impl Model {
    /// Handles one input. Pointer motion only moves the cursor (and orbits / pans, which cost
    /// nothing); a handle drag is applied once per frame by [`Model::apply_gesture`].
    pub(super) fn on_input(&mut self, input: Input) -> Result<(), Error> {
        match input {
            Input::Move(at) => {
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
                    self.hover = gizmo::pick(&self.session.edit, &self.camera, self.gizmo_size, at, self.scale);
                }
            }
            Input::Press { button, at, grab } => {
                self.cursor = at;
                if self.gesture.is_some() {
                    return Ok(());
                }
                match button {
                    Button::Left => {
                        let hit = grab
                            .or_else(|| gizmo::pick(&self.session.edit, &self.camera, self.gizmo_size, at, self.scale));
                        match hit {
                            Some((c, h, part)) => self.begin_handle(c, h, part, at),
                            None => self.session.edit.selected = None,
                        }
                    }
                    Button::Right if !self.shift => self.gesture = Some(Gesture::Orbit { last: at }),
                    Button::Right | Button::Middle => self.gesture = Some(Gesture::Pan { last: at }),
                }
            }
            Input::Release { button, at } => {
                self.cursor = at;
                let ends = matches!(
                    (&self.gesture, button),
                    (Some(Gesture::Handle { .. }), Button::Left)
                        | (Some(Gesture::Orbit { .. }), Button::Right)
                        | (Some(Gesture::Pan { .. }), Button::Right | Button::Middle)
                );
                if ends {
                    self.apply_gesture();
                    self.gesture = None;
                }
            }
            Input::Wheel { lines, .. } => self.camera.zoom(lines),
            Input::Key(chord) => self.on_key(&chord)?,
        }
        Ok(())
    }

    /// The handle part being dragged, else the one under the cursor.
    pub(super) fn active_part(&self) -> Option<(usize, usize, Part)> {
        match &self.gesture {
            Some(Gesture::Handle { c, h, part, .. }) => Some((*c, *h, *part)),
            Some(_) => None,
            None => self.hover,
        }
    }

    /// The pointer's look: a closed hand while dragging a handle, an open one over a part.
    pub(super) fn cursor_icon(&self) -> winit::window::CursorIcon {
        match (&self.gesture, self.hover) {
            (Some(Gesture::Handle { .. }), _) => winit::window::CursorIcon::Grabbing,
            (None, Some(_)) => winit::window::CursorIcon::Grab,
            _ => winit::window::CursorIcon::Default,
        }
    }

    /// A press on a handle's part selects it and arms a drag; nothing is edited (no hold, no
    /// undo step, no new pose) until the cursor has moved [`CLICK_SLOP_PIXELS`] logical pixels.
    pub(super) fn begin_handle(&mut self, c: usize, h: usize, part: Part, at: (f64, f64)) {
        let edit = &mut self.session.edit;
        edit.selected = Some((c, h));
        let lcf = edit.lcf(c, h);
        self.gesture = Some(Gesture::Handle { c, h, part, base: None, lcf, start: at, applied: at });
    }

    /// The handle drag's pose for the cursor now (once a frame, from the drag's start). The
    /// first step past the click slop holds the handle (and its neighbours, when local) and
    /// begins the drag's undo step; every step poses from the press, so the slop loses no motion.
    pub(super) fn apply_gesture(&mut self) {
        let Some(Gesture::Handle { c, h, part, base, lcf, start, applied }) = &mut self.gesture else { return };
        if *applied == self.cursor {
            return;
        }
        *applied = self.cursor;
        let (c, h) = (*c, *h);
        if base.is_none() {
            let moved = (self.cursor.0 - start.0).hypot(self.cursor.1 - start.1);
            if moved < CLICK_SLOP_PIXELS * self.scale {
                return;
            }
            let edit = &mut self.session.edit;
            edit.checkpoint();
            let held = edit.held(&self.session.scene, c, h);
            if !edit.try_rig(&self.session.scene, held.clone()) {
                edit.drop_checkpoint_if_unchanged();
                self.gesture = None;
                return;
            }
            edit.touch(c);
            *lcf = edit.lcf(c, h);
            *base = Some(Box::new(held));
        }
        let base = base.as_deref().expect("held above");
        let candidate = match part {
            Part::Origin => {
                let anchor = base.curves[c].handles[h].position.unwrap_or(lcf.origin);
                Edit::moved(base, c, h, self.camera.drag_in_plane(anchor, *start, self.cursor))
            }
            Part::Twist => Edit::turned(base, c, h, lcf, DEGREES_PER_PIXEL * (self.cursor.0 - start.0) / self.scale),
            Part::Tangent => {
                let tip = lcf.origin + lcf.frame.z * self.gizmo_size;
                let moved = tip + self.camera.drag_in_plane(tip, *start, self.cursor);
                let direction = moved - lcf.origin;
                if direction.length() < 1e-9 * self.gizmo_size {
                    return;
                }
                Edit::tilted(base, c, h, direction)
            }
        };
        let candidate = if self.prevent_on { self.stop_at_contact(candidate) } else { candidate };
        self.session.edit.try_rig(&self.session.scene, candidate);
    }

    /// The drag step's pose stopped at the contact: from the pose on screen (the last step's)
    /// towards `candidate`, on the viewer's device ([`crate::prevent`]). A step that cannot be
    /// weighed (its pose does not solve, or the GPU fails) goes on unprevented, said in the panel.
    pub(super) fn stop_at_contact(&mut self, candidate: Rig) -> Rig {
        let scene = &self.session.scene;
        let triangles = &self.session.triangles;
        // On the viewer's device; where its face pass does not fit, the CPU reference.
        let p = self.preventer.get_or_insert_with(|| {
            crate::prevent::Preventer::gpu(&self.ctx, scene, triangles)
                .unwrap_or_else(|_| crate::prevent::Preventer::cpu(scene, triangles))
        });
        let clock = Instant::now();
        match p.stop_at_contact(scene, &self.session.edit.rig, &candidate) {
            Ok((pose, done)) => {
                self.drag_phases.entry("prevent").or_default().push(clock.elapsed().as_secs_f64() * 1e3);
                self.prevented = Some(done);
                pose
            }
            Err(e) => {
                self.note = Some(format!("stop at contact: this step was not weighed ({e})"));
                candidate
            }
        }
    }

    pub(super) fn on_key(&mut self, chord: &Chord) -> Result<(), Error> {
        let scene = &self.session.scene;
        let edit = &mut self.session.edit;
        match (chord.ctrl, chord.shift, chord.key.as_str()) {
            (true, false, "z") => edit.undo(scene),
            (true, true, "z") | (true, _, "y") => edit.redo(scene),
            (true, _, "s") => match self.session.options.save_rig.clone() {
                Some(path) => {
                    self.note = Some(match self.save(&path) {
                        Ok(()) => format!("saved the rig to {}", path.display()),
                        Err(e) => format!("not saved: {e}"),
                    });
                }
                None => self.note = Some("Ctrl+S writes the rig to --save-rig: none was given".to_owned()),
            },
            (true, _, "q") => self.quit = true,
            (false, _, "f") => {
                let (lo, hi) = self.framing();
                self.camera.frame_all(lo, hi);
            }
            (false, _, "a") => match gizmo::curve_at(&edit.tables, &self.camera, self.cursor, self.scale) {
                Some((c, t)) => {
                    edit.add(scene, c, t);
                }
                None => self.note = Some("A adds a handle where the cursor is on a curve: no curve there".to_owned()),
            },
            (false, _, "delete" | "backspace") => edit.delete_selected(scene),
            (false, _, "escape") => edit.selected = None,
            _ => {}
        }
        Ok(())
    }

    /// The box F frames: the rest mesh and the posed curves now.
    pub(super) fn framing(&self) -> (DVec3, DVec3) {
        let (mut lo, mut hi) = self.session.bounds;
        for t in &self.session.edit.tables {
            for s in &t.samples {
                lo = lo.min(s.position);
                hi = hi.max(s.position);
            }
        }
        (lo, hi)
    }

    pub(super) fn save(&self, path: &Path) -> Result<(), Error> {
        save::save(path, &self.session.original, &self.session.opened, &self.session.edit)
    }
}
