//! The input model: every input, real or scripted, as one [`Input`] through
//! `Model::on_input`: the pointer's part goes to the window-free [`Pointer`] (gestures, the
//! drag's pose, shared with the web page), the keys are handled here. A handle drag's pose is
//! made once a frame from where the drag began to the cursor now (`Model::apply_gesture`).

use std::path::Path;

use super::{Input, Model, contact_stops};
use crate::error::Error;
use crate::view::interact::Look;
use crate::view::save;
use crate::view::script::Chord;

impl Model {
    /// Handles one input. Pointer motion only moves the cursor (and orbits / pans, which cost
    /// nothing); a handle drag is applied once per frame by [`Model::apply_gesture`].
    pub(super) fn on_input(&mut self, input: Input) -> Result<(), Error> {
        let edit = &mut self.session.edit;
        match input {
            Input::Move(at) => self.pointer.moved(edit, at),
            Input::Press { button, at, grab } => self.pointer.pressed(edit, button, at, grab),
            Input::Release { button, at } => {
                self.pointer.cursor = at;
                if self.pointer.release_ends(button) {
                    self.apply_gesture();
                    self.pointer.end();
                }
            }
            Input::Wheel { lines, .. } => self.pointer.wheel(lines),
            Input::Key(chord) => self.on_key(&chord)?,
        }
        Ok(())
    }

    /// The pointer's look: a closed hand while dragging a handle, an open one over a part.
    pub(super) fn cursor_icon(&self) -> winit::window::CursorIcon {
        match self.pointer.look() {
            Look::Grabbing => winit::window::CursorIcon::Grabbing,
            Look::Grab => winit::window::CursorIcon::Grab,
            Look::Default => winit::window::CursorIcon::Default,
        }
    }

    /// The handle drag's pose for the cursor now (once a frame, from the drag's start;
    /// [`Pointer::drag_pose`]); with "stop at contact" on, the step towards it is handed to the
    /// thread that weighs steps and lands when weighed ([`Model::take_stop`]).
    pub(super) fn apply_gesture(&mut self) {
        let Some(candidate) = self.pointer.drag_pose(&mut self.session.edit, &self.session.scene) else { return };
        if !self.prevent_on {
            self.session.edit.try_rig(&self.session.scene, candidate);
            return;
        }
        let session = &self.session;
        let stops = self.stops.get_or_insert_with(|| {
            contact_stops::ContactStops::start(self.ctx.clone(), session.scene.clone(), session.triangles.clone())
        });
        stops.ask(&session.edit.rig, candidate, session.edit.generation);
    }

    /// Takes a weighed drag step where one is in ([`contact_stops`]): its stopped pose goes on
    /// screen if the pose it started from still is there; a step that could not be weighed (its
    /// pose does not solve, or the GPU failed) goes on unprevented, said in the panel. Then the
    /// step kept meanwhile starts, from the pose now on screen (or, with "stop at contact" turned
    /// off meanwhile, goes on screen as it is). True where the pose changed.
    pub(super) fn take_stop(&mut self) -> bool {
        let Some(stops) = self.stops.as_mut() else { return false };
        let Some(answer) = stops.answer() else { return false };
        let edit = &mut self.session.edit;
        let mut changed = false;
        if answer.generation == edit.generation {
            let pose = match answer.stopped {
                Ok((pose, done)) => {
                    self.drag_phases.entry("prevent").or_default().push(answer.ms);
                    self.prevented = Some(done);
                    pose
                }
                Err(e) => {
                    self.note = Some(format!("stop at contact: this step was not weighed ({e})"));
                    answer.to
                }
            };
            changed = edit.try_rig(&self.session.scene, pose);
        }
        if let Some(next) = stops.take_waiting() {
            // Turned off meanwhile: the drag's newest pose goes on as it is.
            if self.prevent_on {
                stops.ask(&edit.rig, next, edit.generation);
            } else {
                changed |= edit.try_rig(&self.session.scene, next);
            }
        }
        changed
    }

    /// Whether a drag step is being weighed or waits to be (a script waits for it).
    pub(super) fn weighing(&self) -> bool {
        self.stops.as_ref().is_some_and(contact_stops::ContactStops::busy)
    }

    pub(super) fn on_key(&mut self, chord: &Chord) -> Result<(), Error> {
        let (scene, edit) = (&self.session.scene, &mut self.session.edit);
        let (done, note) =
            self.pointer.edit_key(edit, scene, self.session.bounds, (chord.ctrl, chord.shift, chord.key.as_str()));
        if done {
            if note.is_some() {
                self.note = note;
            }
            return Ok(());
        }
        match (chord.ctrl, chord.key.as_str()) {
            (true, "s") => match self.session.options.save_rig.clone() {
                Some(path) => {
                    self.note = Some(match self.save(&path) {
                        Ok(()) => format!("saved the rig to {}", path.display()),
                        Err(e) => format!("not saved: {e}"),
                    });
                }
                None => self.note = Some("Ctrl+S writes the rig to --save-rig: none was given".to_owned()),
            },
            (true, "q") => self.quit = true,
            _ => {}
        }
        Ok(())
    }

    pub(super) fn save(&self, path: &Path) -> Result<(), Error> {
        save::save(path, &self.session.original, &self.session.opened, &self.session.edit)
    }
}
