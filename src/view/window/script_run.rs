//! Running `--script`: each event up to the next one that needs a frame of its own; a drag
//! expands into one move a frame, so scripted drags go through the same per-frame pose as real
//! ones.

use serde_json::json;

use super::session_log::{camera_json, log};
use super::{App, Capture, Input};
use crate::error::Error;
use crate::view::gizmo;
use crate::view::script::{self, Button, Event, Mouse};

impl App {
    /// Runs the script up to the next event that needs a frame of its own.
    pub(super) fn step_script(&mut self) -> Result<Option<Capture>, Error> {
        let model = self.model.as_mut().expect("running");
        // A scripted drag goes step by step as the synchronous one would: each move waits for
        // the last step's contact to be weighed and on screen.
        if model.weighing() {
            return Ok(None);
        }
        if let Some(input) = self.script_inputs.pop_front() {
            model.on_input(input)?;
            return Ok(None);
        }
        let Some(script) = self.script.as_mut() else { return Ok(None) };
        if self.wait_frames > 0 {
            self.wait_frames -= 1;
            return Ok(None);
        }
        while let Some(event) = script.front().cloned() {
            match event {
                Event::WaitFrames(n) => {
                    self.wait_frames = n;
                    script.pop_front();
                    return Ok(None);
                }
                Event::Screenshot(path) => {
                    // The frame as presented, once the pose on screen is finished (its
                    // detection settled), so the picture shows what `deform --detect` reports.
                    let settled = !model.detect_on
                        || model.settled.as_ref().is_some_and(|s| s.generation == model.session.edit.generation);
                    if !settled {
                        return Ok(None);
                    }
                    script.pop_front();
                    return Ok(Some(Capture::Screenshot(path)));
                }
                Event::DragHandle { curve, handle, part, by_pixels } => {
                    script.pop_front();
                    let edit = &model.session.edit;
                    let place = format!("script: drag_handle of curve `{curve}` handle {handle}");
                    let c = edit.rig.curve_index(&curve).ok_or_else(|| Error::Usage {
                        place: place.clone(),
                        message: "no curve of that name in the rig".into(),
                    })?;
                    if handle >= edit.rig.curves[c].handles.len() {
                        return Err(Error::Usage {
                            place,
                            message: format!("the curve shows {} handles", edit.rig.curves[c].handles.len()),
                        });
                    }
                    let at = gizmo::part_pixel(
                        edit,
                        &model.pointer.camera,
                        model.pointer.gizmo_size,
                        c,
                        handle,
                        part,
                        model.pointer.scale,
                    )
                    .ok_or_else(|| Error::Usage { place, message: "that part is not on screen".into() })?;
                    log(
                        json!({"drag_handle": {"curve": curve, "handle": handle, "part": format!("{part:?}").to_lowercase(),
                        "pressed_at": [at.0, at.1], "by_pixels": [by_pixels.0, by_pixels.1], "camera": camera_json(&model.pointer.camera)}}),
                    );
                    model.on_input(Input::Press { button: Button::Left, at, grab: Some((c, handle, part)) })?;
                    for k in 1..=script::DRAG_STEPS {
                        let f = k as f64 / script::DRAG_STEPS as f64;
                        self.script_inputs.push_back(Input::Move((at.0 + by_pixels.0 * f, at.1 + by_pixels.1 * f)));
                    }
                    let end = (at.0 + by_pixels.0, at.1 + by_pixels.1);
                    self.script_inputs.push_back(Input::Release { button: Button::Left, at: end });
                    return Ok(None);
                }
                Event::Mouse(m) => {
                    script.pop_front();
                    model.on_input(match m {
                        Mouse::Press(button, at) => Input::Press { button, at, grab: None },
                        Mouse::Move(at) => Input::Move(at),
                        Mouse::Release(button, at) => Input::Release { button, at },
                        Mouse::Wheel(lines, at) => Input::Wheel { lines, at },
                    })?;
                    return Ok(None);
                }
                Event::Key(chord) => {
                    script.pop_front();
                    model.on_input(Input::Key(chord))?;
                    return Ok(None);
                }
                Event::SaveRig(path) => {
                    script.pop_front();
                    model.save(&path)?;
                    log(json!({"saved_rig": path}));
                }
                Event::SaveMesh(path) => {
                    script.pop_front();
                    return Ok(Some(Capture::Mesh(path)));
                }
                Event::Quit => {
                    script.pop_front();
                    model.quit = true;
                    return Ok(None);
                }
            }
        }
        // The script ran out: the session ends as with Ctrl+Q.
        model.quit = true;
        Ok(None)
    }
}
