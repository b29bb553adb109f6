//! The viewer's window: a winit application on one wgpu device shared by the engine, the 3D
//! view and egui.
//!
//! Input, real or scripted, becomes one [`Input`] and goes through `Model::on_input`. Pointer
//! motion only records the cursor: the gesture it drives (a handle drag, an orbit) is applied
//! once per frame from where it began to where the cursor is now, so a pose slower than a frame
//! never leaves a queue of moves behind it — the next frame simply jumps to the latest cursor.
//! At most one frame is in flight on the GPU. With detection on, each frame draws the flags the
//! GPU wrote for its pose, dilated by one face ring on the GPU; once the pose stands still its flags and positions are read back
//! (asynchronously) and the face passes finish it as `deform --detect` would, and the finished
//! colours replace the live ones.

use std::collections::VecDeque;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use glam::DVec3;
use serde_json::json;
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{Window, WindowId};

use super::camera::{Camera, Rect};
use super::draw::{self, Colours, Renderer};
use super::edit::{DEGREES_PER_PIXEL, Edit, Part};
use super::gizmo;
use super::script::{self, Button, Chord, Event, Mouse};
use super::{Options, save};
use crate::detect::{Detection, Detector};
use crate::error::Error;
use crate::frames::{FrameMethod, Interpolation, Lcf};
use crate::gpu::{GpuContext, GpuEngine};
use crate::rig::{Rig, Solve, Turn};
use crate::scene::BoundScene;

/// The side panel's width in points.
const PANEL_POINTS: f32 = 300.0;

/// One input event, from winit or from the script.
#[derive(Clone, Debug, PartialEq)]
pub enum Input {
    /// A press; `grab` forces the handle part a scripted drag names.
    Press {
        /// Which button.
        button: Button,
        /// Where (physical pixels).
        at: (f64, f64),
        /// The handle part to grab, if forced.
        grab: Option<(usize, usize, Part)>,
    },
    /// The pointer moved to here.
    Move((f64, f64)),
    /// A release.
    Release {
        /// Which button.
        button: Button,
        /// Where.
        at: (f64, f64),
    },
    /// A wheel turn.
    Wheel {
        /// Lines turned (positive: zoom in).
        lines: f64,
        /// Where the pointer is.
        at: (f64, f64),
    },
    /// A key chord.
    Key(Chord),
}

/// What a held button is doing.
#[derive(Clone, Debug)]
enum Gesture {
    Orbit {
        last: (f64, f64),
    },
    Pan {
        last: (f64, f64),
    },
    /// Editing handle (c, h) from `base` (the rig with it held), begun at pixel `start` with
    /// the handle's LCF `lcf`; `applied` is the cursor the current pose was made for.
    Handle {
        c: usize,
        h: usize,
        part: Part,
        base: Box<Rig>,
        lcf: Lcf,
        start: (f64, f64),
        applied: (f64, f64),
    },
}

/// The finished detection of the pose on screen.
struct Settled {
    generation: u64,
    detection: Detection,
}

/// Reads in flight for a settling pose.
struct Settling {
    generation: u64,
    reads: Reads,
}

/// What a still pose's detection is read from: the engine's own result (detection whole on the
/// GPU), or the flags and positions for the CPU's finish (a mesh too large for the face passes).
enum Reads {
    Whole(crate::gpu::engine::PendingDetection),
    Flags { flags: crate::gpu::engine::PendingRead<u32>, positions: crate::gpu::engine::PendingRead<[f32; 3]> },
}

/// Prepares the engine's detection: true when it runs whole on the GPU.
fn prepare_detection(engine: &mut GpuEngine, detector: &Detector) -> Result<bool, Error> {
    Ok(crate::posing::prepare_detection(engine, detector)?.is_none())
}

/// What a script step asks of the frame it runs in.
enum Capture {
    /// The frame as presented, to a PNG.
    Screenshot(PathBuf),
    /// The posed mesh as drawn.
    Mesh(PathBuf),
}

/// Everything loaded and bound before a window opens.
pub struct Session {
    options: Options,
    original: serde_json::Value,
    opened: Rig,
    scene: BoundScene,
    triangles: Vec<[u32; 3]>,
    edit: Edit,
    script: Option<VecDeque<Event>>,
    /// The box to frame: rest mesh and posed curves.
    bounds: (DVec3, DVec3),
}

impl Session {
    /// Reads the mesh, the rig and the script and binds (all errors exit 2, before a window).
    pub fn load(options: &Options) -> Result<Self, Error> {
        crate::commands::require_file(&options.mesh)?;
        crate::commands::require_file(&options.rig)?;
        let mesh = crate::mesh::read_mesh(&options.mesh)?;
        let text = std::fs::read_to_string(&options.rig).map_err(|e| Error::io(&options.rig, e))?;
        let rig = crate::pose::parse_rig(&options.rig, &text)?;
        let original: serde_json::Value = serde_json::from_str(&text).map_err(|e| Error::Rig {
            file: options.rig.clone(),
            place: format!("line {} column {}", e.line(), e.column()),
            message: e.to_string(),
        })?;
        let script = match &options.script {
            Some(p) => Some(script::load(p)?.into()),
            None => None,
        };
        if let Some(p) = &options.save_rig {
            let parent = p.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
            if !parent.is_dir() {
                return Err(Error::Usage {
                    place: format!("--save-rig {}", p.display()),
                    message: format!("folder {} does not exist", parent.display()),
                });
            }
        }
        let scene = BoundScene::bind(rig.clone(), mesh.positions.clone())?;
        let edit = Edit::new(&scene)?;
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for p in mesh.positions.iter().chain(edit.tables.iter().flat_map(|t| t.samples.iter().map(|s| &s.position))) {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        if !lo.is_finite() {
            (lo, hi) = (DVec3::splat(-1.0), DVec3::splat(1.0));
        }
        Ok(Self {
            options: options.clone(),
            original,
            opened: rig,
            scene,
            triangles: mesh.triangles,
            edit,
            script,
            bounds: (lo, hi),
        })
    }
}

/// The session's state beside the graphics: what input changes and the panel shows.
struct Model {
    session: Session,
    camera: Camera,
    gizmo_size: f64,
    cursor: (f64, f64),
    shift: bool,
    ctrl: bool,
    gesture: Option<Gesture>,
    detector: Option<Detector>,
    detect_on: bool,
    /// Asks the graphics side to turn detection on or off in the engine.
    detect_changed: bool,
    settled: Option<Settled>,
    /// A line for the panel (saved, or why something was refused).
    note: Option<String>,
    quit: bool,
    /// The stats of frames drawn while a handle was being dragged.
    drag_frame_ms: Vec<f64>,
    /// Where drag frames spend their time, per phase (the session log's `drag_phases_ms`).
    drag_phases: std::collections::BTreeMap<&'static str, Vec<f64>>,
    frame_ms: Vec<f64>,
    last_frame: Option<Instant>,
    /// Whether a panel edit is under way (one undo step for a whole drag of a number).
    panel_editing: bool,
    /// "Stop at contact": each drag step stops where the mesh would run into itself.
    prevent_on: bool,
    /// The clean test of the steps (built on the first prevented step, on the viewer's device).
    preventer: Option<crate::prevent::Preventer>,
    /// What the last drag step's prevention did, for the panel.
    prevented: Option<crate::prevent::Prevented>,
    /// The device, for the preventer's engine.
    ctx: GpuContext,
}

fn button_of(b: MouseButton) -> Option<Button> {
    match b {
        MouseButton::Left => Some(Button::Left),
        MouseButton::Right => Some(Button::Right),
        MouseButton::Middle => Some(Button::Middle),
        _ => None,
    }
}

fn key_name(code: KeyCode) -> Option<&'static str> {
    Some(match code {
        KeyCode::KeyA => "a",
        KeyCode::KeyF => "f",
        KeyCode::KeyS => "s",
        KeyCode::KeyQ => "q",
        KeyCode::KeyZ => "z",
        KeyCode::KeyY => "y",
        KeyCode::Delete => "delete",
        KeyCode::Backspace => "backspace",
        KeyCode::Escape => "escape",
        _ => return None,
    })
}

fn camera_json(c: &Camera) -> serde_json::Value {
    json!({
        "target": [c.target.x, c.target.y, c.target.z],
        "distance": c.distance, "yaw": c.yaw, "pitch": c.pitch, "fov_y": c.fov_y,
        "view": [c.view.x, c.view.y, c.view.width, c.view.height],
    })
}

/// Prints one line of the session log (script runs: what the tests read).
fn log(value: serde_json::Value) {
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{value}");
    let _ = out.flush();
}

fn median(values: &[f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

impl Model {
    /// Handles one input. Pointer motion only moves the cursor (and orbits / pans, which cost
    /// nothing); a handle drag is applied once per frame by [`Model::apply_gesture`].
    fn on_input(&mut self, input: Input) -> Result<(), Error> {
        match input {
            Input::Move(at) => {
                match &mut self.gesture {
                    Some(Gesture::Orbit { last }) => {
                        let (dx, dy) = (at.0 - last.0, at.1 - last.1);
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
            }
            Input::Press { button, at, grab } => {
                self.cursor = at;
                if self.gesture.is_some() {
                    return Ok(());
                }
                match button {
                    Button::Left => {
                        let hit = grab.or_else(|| gizmo::pick(&self.session.edit, &self.camera, self.gizmo_size, at));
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

    fn begin_handle(&mut self, c: usize, h: usize, part: Part, at: (f64, f64)) {
        let edit = &mut self.session.edit;
        edit.selected = Some((c, h));
        edit.checkpoint();
        let base = edit.held(&self.session.scene, c, h);
        if edit.try_rig(&self.session.scene, base.clone()) {
            edit.touch(c);
            let lcf = edit.lcf(c, h);
            self.gesture = Some(Gesture::Handle { c, h, part, base: Box::new(base), lcf, start: at, applied: at });
        } else {
            edit.drop_checkpoint_if_unchanged();
        }
    }

    /// The handle drag's pose for the cursor now (once a frame, from the drag's start).
    fn apply_gesture(&mut self) {
        let Some(Gesture::Handle { c, h, part, base, lcf, start, applied }) = &mut self.gesture else { return };
        if *applied == self.cursor {
            return;
        }
        *applied = self.cursor;
        let (c, h) = (*c, *h);
        let candidate = match part {
            Part::Origin => {
                let anchor = base.curves[c].handles[h].position.unwrap_or(lcf.origin);
                Edit::moved(base, c, h, self.camera.drag_in_plane(anchor, *start, self.cursor))
            }
            Part::Twist => Edit::turned(base, c, h, lcf, DEGREES_PER_PIXEL * (self.cursor.0 - start.0)),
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
    fn stop_at_contact(&mut self, candidate: Rig) -> Rig {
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

    fn on_key(&mut self, chord: &Chord) -> Result<(), Error> {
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
            (false, _, "a") => match gizmo::curve_at(&edit.tables, &self.camera, self.cursor) {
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
    fn framing(&self) -> (DVec3, DVec3) {
        let (mut lo, mut hi) = self.session.bounds;
        for t in &self.session.edit.tables {
            for s in &t.samples {
                lo = lo.min(s.position);
                hi = hi.max(s.position);
            }
        }
        (lo, hi)
    }

    fn save(&self, path: &Path) -> Result<(), Error> {
        save::save(path, &self.session.original, &self.session.opened, &self.session.edit)
    }

    /// The side panel (egui).
    fn panel(&mut self, ui: &mut egui::Ui, adapter: &str) {
        ui.heading("axdeform view");
        ui.label(format!("adapter: {adapter}"));
        ui.label(format!("vertices: {}", self.session.scene.rest_positions.len()));
        if let Some(ms) = median(&self.frame_ms[self.frame_ms.len().saturating_sub(30)..]) {
            ui.label(format!("frame: {ms:.1} ms"));
        }
        ui.separator();
        self.selected_panel(ui);
        ui.separator();
        self.curves_panel(ui);
        ui.separator();
        let mut on = self.detect_on;
        if ui.checkbox(&mut on, "detect self-intersection").changed() {
            self.detect_on = on;
            self.detect_changed = true;
        }
        ui.checkbox(&mut self.prevent_on, "stop at contact")
            .on_hover_text("a drag that would make the mesh run into itself stops where it touches");
        if let (true, Some(p)) = (self.prevent_on, &self.prevented) {
            if p.requested_clean {
                ui.label("contact: none on the last step");
            } else {
                ui.colored_label(
                    egui::Color32::from_rgb(200, 90, 0),
                    format!("stopped at the contact: {:.0} % of the last step ({} tests)", p.fraction * 100.0, p.steps),
                );
            }
        }
        if self.detect_on {
            match &self.settled {
                Some(s) if s.generation == self.session.edit.generation => {
                    ui.label(format!(
                        "flagged: {}   folds: {}   crossing faces: {}",
                        s.detection.flagged.len(),
                        s.detection.folds.len(),
                        s.detection.crossing_faces
                    ));
                }
                _ => {
                    ui.label("flagged: … (live per-vertex flags; finished when the pose stands still)");
                }
            }
        }
        ui.separator();
        ui.horizontal(|ui| {
            if ui.add_enabled(self.session.edit.can_undo(), egui::Button::new("undo")).clicked() {
                self.session.edit.undo(&self.session.scene);
            }
            if ui.add_enabled(self.session.edit.can_redo(), egui::Button::new("redo")).clicked() {
                self.session.edit.redo(&self.session.scene);
            }
            if ui.button("save rig").clicked() {
                let _ = self.on_key(&Chord { ctrl: true, shift: false, alt: false, key: "s".into() });
            }
        });
        if let Some(m) = &self.session.edit.message {
            ui.colored_label(egui::Color32::from_rgb(200, 30, 30), m);
        }
        if let Some(n) = &self.note {
            ui.label(n);
        }
        ui.separator();
        ui.label(
            "drag a handle's square: move it · its ring: twist · its blue arrow: tilt\n\
             right drag: orbit · middle or shift+right drag: pan · wheel: zoom · F: frame all\n\
             A: add a handle on the curve under the cursor · Delete: delete the selected one\n\
             Ctrl+Z / Ctrl+Shift+Z: undo / redo · Ctrl+S: save the rig · Ctrl+Q: quit",
        );
    }

    fn selected_panel(&mut self, ui: &mut egui::Ui) {
        let Some((c, h)) = self.session.edit.selected else {
            ui.label("no handle selected (click a handle's square, ring or arrow)");
            return;
        };
        let edit = &self.session.edit;
        let handle = edit.rig.curves[c].handles[h];
        let lcf = edit.lcf(c, h);
        ui.label(format!("curve {} · handle {h}", edit.rig.curves[c].name));
        let mut t = handle.t;
        let mut position = handle.position.unwrap_or(lcf.origin).to_array();
        let mut tangent = handle.tangent.unwrap_or(lcf.frame.z).to_array();
        let mut twist = lcf.theta.to_degrees();
        let speed = 0.002 * (self.session.bounds.1 - self.session.bounds.0).length().max(1e-9);
        let mut changed = None;
        let mut active = false;
        let mut track = |r: egui::Response, what: u8, changed: &mut Option<u8>| {
            active |= r.dragged() || r.has_focus();
            if r.changed() {
                *changed = Some(what);
            }
        };
        egui::Grid::new("selected").num_columns(4).show(ui, |ui| {
            ui.label("t");
            track(ui.add(egui::DragValue::new(&mut t).speed(0.001).range(0.0..=1.0).max_decimals(5)), 0, &mut changed);
            ui.end_row();
            ui.label("position");
            for v in &mut position {
                track(ui.add(egui::DragValue::new(v).speed(speed).max_decimals(4)), 1, &mut changed);
            }
            ui.end_row();
            ui.label("tangent");
            for v in &mut tangent {
                track(ui.add(egui::DragValue::new(v).speed(0.01).max_decimals(4)), 2, &mut changed);
            }
            ui.end_row();
            ui.label("twist °");
            track(ui.add(egui::DragValue::new(&mut twist).speed(0.5).max_decimals(3)), 3, &mut changed);
            ui.end_row();
        });
        // The reach: where this handle may change the curve (none: the whole curve).
        let closed = edit.rig.curves[c].closed;
        let mut has_reach = handle.reach.is_some();
        let (mut a, mut b) = handle.reach.unwrap_or((0.0, if closed { 1.0 - 1e-6 } else { 1.0 }));
        ui.horizontal(|ui| {
            track(ui.checkbox(&mut has_reach, "reach"), 4, &mut changed);
            let top = if closed { 1.0 - 1e-6 } else { 1.0 };
            ui.add_enabled_ui(has_reach, |ui| {
                track(
                    ui.add(egui::DragValue::new(&mut a).speed(0.002).range(0.0..=top).max_decimals(4)),
                    4,
                    &mut changed,
                );
                track(
                    ui.add(egui::DragValue::new(&mut b).speed(0.002).range(0.0..=top).max_decimals(4)),
                    4,
                    &mut changed,
                );
            });
        });
        if changed == Some(4) {
            let reach = has_reach.then_some((a, b));
            if reach.is_some_and(|r| !crate::rig::reach_contains(r, handle.t, closed)) {
                self.session.edit.message = Some(format!("a reach must hold the handle's t = {:.4}", handle.t));
                changed = None;
            } else {
                let mut rig = self.session.edit.held(&self.session.scene, c, h);
                rig.curves[c].handles[h].reach = reach;
                self.session.edit.checkpoint();
                self.session.edit.touch(c);
                if !self.session.edit.try_rig(&self.session.scene, rig) {
                    self.session.edit.drop_checkpoint_if_unchanged();
                }
                return;
            }
        }
        if let Some(what) = changed {
            if !self.panel_editing {
                self.session.edit.checkpoint();
                self.panel_editing = true;
            }
            self.panel_edit(c, h, what, t, DVec3::from_array(position), DVec3::from_array(tangent), twist);
        }
        if !active {
            if self.panel_editing {
                self.session.edit.drop_checkpoint_if_unchanged();
            }
            self.panel_editing = false;
        }
    }

    fn panel_edit(&mut self, c: usize, h: usize, what: u8, t: f64, position: DVec3, tangent: DVec3, twist: f64) {
        let scene = &self.session.scene;
        let edit = &mut self.session.edit;
        edit.touch(c);
        let mut rig = edit.rig.clone();
        if what == 0 {
            let closed = rig.curves[c].closed;
            let t = if closed { t.min(1.0 - 1e-9) } else { t };
            if rig.curves[c].handles.iter().enumerate().any(|(i, o)| i != h && (o.t - t).abs() < 1e-9) {
                edit.message = Some(format!("another handle sits at t = {t}"));
                return;
            }
            rig.curves[c].handles[h].t = t;
            edit.try_rig(scene, rig);
            return;
        }
        let mut held = edit.held(scene, c, h);
        let handle = &mut held.curves[c].handles[h];
        match what {
            1 => handle.position = Some(position),
            2 if tangent.length() > 1e-12 => handle.tangent = Some(tangent),
            3 => handle.turn = Some(Turn::Twist(twist.to_radians())),
            _ => return,
        }
        rig = held;
        edit.try_rig(scene, rig);
    }

    fn curves_panel(&mut self, ui: &mut egui::Ui) {
        let mut whole = !self.session.edit.local;
        ui.checkbox(&mut whole, "whole curve (a grab lets the handle change all of its curve)")
            .on_hover_text("off: a grabbed handle reaches only to its neighbours, which are held");
        self.session.edit.local = !whole;
        let count = self.session.edit.rig.curves.len();
        for c in 0..count {
            let curve = &self.session.edit.rig.curves[c];
            let (mut method, mut interpolation) = (curve.frames.method, curve.twist.interpolation);
            ui.label(format!("curve {} ({} handles)", curve.name, curve.handles.len()));
            ui.horizontal(|ui| {
                egui::ComboBox::from_id_salt(("method", c)).selected_text(method.name()).show_ui(ui, |ui| {
                    for m in [FrameMethod::NormalProjection, FrameMethod::Frenet, FrameMethod::RotationMinimizing] {
                        ui.selectable_value(&mut method, m, m.name());
                    }
                });
                let name = |i: Interpolation| match i {
                    Interpolation::Linear => "linear",
                    Interpolation::Cosine => "cosine",
                    Interpolation::Cubic => "cubic",
                };
                egui::ComboBox::from_id_salt(("interp", c)).selected_text(name(interpolation)).show_ui(ui, |ui| {
                    for i in [Interpolation::Linear, Interpolation::Cosine, Interpolation::Cubic] {
                        ui.selectable_value(&mut interpolation, i, name(i));
                    }
                });
            });
            let mut edit_settings = curve.edit;
            ui.horizontal(|ui| {
                ui.label("solve");
                egui::ComboBox::from_id_salt(("solve", c)).selected_text(edit_settings.solve.name()).show_ui(
                    ui,
                    |ui| {
                        for s in [Solve::LeastChange, Solve::Smooth] {
                            ui.selectable_value(&mut edit_settings.solve, s, s.name());
                        }
                    },
                );
                ui.label("falloff");
                ui.add_enabled(
                    edit_settings.solve == Solve::Smooth,
                    egui::DragValue::new(&mut edit_settings.falloff).speed(0.005).range(0.01..=4.0).max_decimals(3),
                );
            });
            if method != curve.frames.method
                || interpolation != curve.twist.interpolation
                || edit_settings != curve.edit
            {
                let mut rig = self.session.edit.rig.clone();
                rig.curves[c].frames.method = method;
                rig.curves[c].twist.interpolation = interpolation;
                rig.curves[c].edit = edit_settings;
                self.session.edit.checkpoint();
                if !self.session.edit.try_rig(&self.session.scene, rig) {
                    self.session.edit.drop_checkpoint_if_unchanged();
                }
            }
        }
    }
}

/// The window and everything on the GPU.
struct Graphics {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    /// Whether frames can be copied straight out of the surface texture (else a screenshot
    /// frame is drawn a second time into an offscreen texture).
    surface_copies: bool,
    ctx: GpuContext,
    engine: GpuEngine,
    renderer: Renderer,
    egui_ctx: egui::Context,
    egui_state: egui_winit::State,
    egui_renderer: egui_wgpu::Renderer,
    /// The pose generation in the engine's buffers.
    uploaded: Option<u64>,
    in_flight: Option<wgpu::SubmissionIndex>,
    settling: Option<Settling>,
    /// Whether detection runs whole on the GPU (else its flags are finished on the CPU).
    whole_detection: bool,
}

struct App {
    model: Option<Model>,
    session: Option<Session>,
    graphics: Option<Graphics>,
    /// Script events not yet run, and the inputs a scripted drag expanded into (one a frame).
    script: Option<VecDeque<Event>>,
    script_inputs: VecDeque<Input>,
    wait_frames: u64,
    outcome: Result<(), Error>,
}

/// Opens the window and runs the session until it quits.
pub fn open(session: Session) -> Result<(), Error> {
    let event_loop = EventLoop::new().map_err(|e| {
        Error::NoWindow(format!("{e} (the viewer needs a display: set DISPLAY, or run it under xvfb-run)"))
    })?;
    let script = session.script.clone();
    let mut app = App {
        model: None,
        session: Some(session),
        graphics: None,
        script,
        script_inputs: VecDeque::new(),
        wait_frames: 0,
        outcome: Ok(()),
    };
    event_loop.run_app(&mut app).map_err(|e| Error::NoWindow(e.to_string()))?;
    app.outcome
}

impl App {
    fn fail(&mut self, event_loop: &ActiveEventLoop, e: Error) {
        if self.outcome.is_ok() {
            self.outcome = Err(e);
        }
        event_loop.exit();
    }

    fn start(&mut self, event_loop: &ActiveEventLoop) -> Result<(), Error> {
        let session = self.session.take().expect("started once");
        let (w, h) = session.options.size;
        let attributes = Window::default_attributes()
            .with_title("axdeform view")
            .with_inner_size(winit::dpi::PhysicalSize::new(w, h));
        let window = Arc::new(event_loop.create_window(attributes).map_err(|e| Error::NoWindow(e.to_string()))?);
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle_from_env(Box::new(
            event_loop.owned_display_handle(),
        )));
        let surface = instance.create_surface(window.clone()).map_err(|e| Error::NoWindow(e.to_string()))?;
        let adapters: Vec<wgpu::Adapter> = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()))
            .into_iter()
            .filter(|a| a.is_surface_supported(&surface))
            .collect();
        let ctx = GpuContext::on_adapter(crate::gpu::context::choose_adapter(adapters).map_err(|e| match e {
            Error::NoAdapter(m) => Error::NoAdapter(format!("{m} (none can present to this window)")),
            e => e,
        })?)?;
        let caps = surface.get_capabilities(ctx.adapter.as_ref().expect("opened on an adapter"));
        let format = egui_wgpu::preferred_framebuffer_format(&caps.formats)
            .ok()
            .or_else(|| caps.formats.first().copied())
            .ok_or_else(|| Error::NoWindow("the surface offers no format".into()))?;
        let surface_copies = caps.usages.contains(wgpu::TextureUsages::COPY_SRC);
        // Mailbox where offered: no tearing, and a frame never waits for the display's refresh
        // behind a slow pose; else the always-available FIFO.
        let present_mode = if caps.present_modes.contains(&wgpu::PresentMode::Mailbox) {
            wgpu::PresentMode::Mailbox
        } else {
            wgpu::PresentMode::Fifo
        };
        if session.script.is_some() {
            log(json!({"present_modes": format!("{:?}", caps.present_modes), "chosen": format!("{present_mode:?}")}));
        }
        let size = window.inner_size();
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | if surface_copies { wgpu::TextureUsages::COPY_SRC } else { wgpu::TextureUsages::empty() },
            format,
            color_space: wgpu::SurfaceColorSpace::Auto,
            width: size.width.max(1),
            height: size.height.max(1),
            present_mode,
            desired_maximum_frame_latency: 1,
            alpha_mode: caps.alpha_modes.first().copied().unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: vec![],
        };
        surface.configure(&ctx.device, &config);
        let scene = &session.scene;
        let mut engine = GpuEngine::new(&ctx, scene)?;
        // A mesh too large for the normals pass (one storage binding) is drawn flat-shaded.
        match engine.set_faces(&session.triangles) {
            Ok(()) | Err(Error::Unsupported { .. }) => {}
            Err(e) => return Err(e),
        }
        let vertex_count = scene.rest_positions.len();
        let renderer = Renderer::new(&ctx, format, vertex_count, &session.triangles);
        let egui_ctx = egui::Context::default();
        egui_ctx.set_fonts(panel_fonts());
        let egui_state = egui_winit::State::new(
            egui_ctx.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            Some(ctx.limits.max_texture_dimension_2d as usize),
        );
        let egui_renderer = egui_wgpu::Renderer::new(&ctx.device, format, egui_wgpu::RendererOptions::default());
        let view = view_rect(size.width, size.height, window.scale_factor());
        let camera = Camera::framing(session.bounds.0, session.bounds.1, view);
        let gizmo_size = draw::gizmo_size((session.bounds.1 - session.bounds.0).length());
        let detector = session.options.detect.then(|| Detector::of_scene(&session.scene, &session.triangles));
        let mut whole_detection = false;
        if let Some(d) = &detector {
            engine.set_detection(true, &session.scene.rig);
            whole_detection = prepare_detection(&mut engine, d)?;
        }
        if session.script.is_some() {
            log(
                json!({"window": [size.width, size.height], "adapter": ctx.adapter_name(), "camera": camera_json(&camera)}),
            );
        }
        self.model = Some(Model {
            camera,
            gizmo_size,
            cursor: (0.0, 0.0),
            shift: false,
            ctrl: false,
            gesture: None,
            detect_on: detector.is_some(),
            detector,
            detect_changed: false,
            settled: None,
            note: None,
            quit: false,
            drag_frame_ms: Vec::new(),
            drag_phases: Default::default(),
            frame_ms: Vec::new(),
            last_frame: None,
            panel_editing: false,
            prevent_on: session.options.prevent || session.scene.rig.detect.prevent,
            preventer: None,
            prevented: None,
            ctx: ctx.clone(),
            session,
        });
        self.graphics = Some(Graphics {
            window,
            surface,
            config,
            surface_copies,
            ctx,
            engine,
            renderer,
            egui_ctx,
            egui_state,
            egui_renderer,
            uploaded: None,
            in_flight: None,
            settling: None,
            whole_detection,
        });
        Ok(())
    }

    /// Runs the script up to the next event that needs a frame of its own.
    fn step_script(&mut self) -> Result<Option<Capture>, Error> {
        let model = self.model.as_mut().expect("running");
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
                    let at = gizmo::part_pixel(edit, &model.camera, model.gizmo_size, c, handle, part)
                        .ok_or_else(|| Error::Usage { place, message: "that part is not on screen".into() })?;
                    log(
                        json!({"drag_handle": {"curve": curve, "handle": handle, "part": format!("{part:?}").to_lowercase(),
                        "pressed_at": [at.0, at.1], "by_pixels": [by_pixels.0, by_pixels.1], "camera": camera_json(&model.camera)}}),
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

    /// One frame: the script's next step, the gesture at the cursor now, the pose (if it
    /// changed), the 3D view and the panel, present; detection settles when the pose is still.
    fn frame(&mut self) -> Result<(), Error> {
        let capture = self.step_script()?;
        let screenshot = match &capture {
            Some(Capture::Screenshot(p)) => Some(p.clone()),
            _ => None,
        };
        let model = self.model.as_mut().expect("running");
        let gfx = self.graphics.as_mut().expect("running");
        let clock = Instant::now();
        if let Some(last) = model.last_frame.replace(clock) {
            let ms = last.elapsed().as_secs_f64() * 1e3;
            model.frame_ms.push(ms);
            if matches!(model.gesture, Some(Gesture::Handle { .. })) {
                model.drag_frame_ms.push(ms);
            }
        }
        let dragging = matches!(model.gesture, Some(Gesture::Handle { .. }));
        let mut laps = Laps { last: clock, taken: Vec::new() };
        model.apply_gesture();
        laps.lap("solve");
        // At most one frame in flight: the GPU never runs behind the input by more than that.
        if let Some(index) = gfx.in_flight.take() {
            let _ = gfx.ctx.device.poll(wgpu::PollType::Wait { submission_index: Some(index), timeout: None });
        }
        laps.lap("gpu_wait");
        if model.detect_changed {
            model.detect_changed = false;
            if model.detect_on && model.detector.is_none() {
                let d = Detector::of_scene(&model.session.scene, &model.session.triangles);
                gfx.whole_detection = prepare_detection(&mut gfx.engine, &d)?;
                model.detector = Some(d);
            }
            let rig = model.session.scene.rig.clone();
            gfx.engine.set_detection(model.detect_on, &rig);
            gfx.uploaded = None;
            gfx.settling = None;
        }
        let edit = &model.session.edit;
        let mut encoder =
            gfx.ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("axdeform.view") });
        if gfx.uploaded != Some(edit.generation) {
            gfx.engine.encode_pose(&mut encoder, &edit.posed)?;
            if let (true, Some(d)) = (model.detect_on, &model.detector) {
                let broad = d.broad_phase(&edit.tables);
                gfx.engine.upload_detection(&d.sections, &broad)?;
                // The live colours: the region, whole on the GPU.
                gfx.engine.encode_detect(&mut encoder);
            }
            gfx.uploaded = Some(edit.generation);
        }
        let colours = match (&model.settled, model.detect_on) {
            (_, false) => Colours::Plain,
            (Some(s), true) if s.generation == edit.generation => Colours::Settled,
            _ => Colours::Live,
        };
        let lines = gizmo::scene_lines(edit, model.gizmo_size);
        gfx.renderer.prepare(&model.camera, &lines);
        // egui: the panel, laid out against the model.
        let raw = gfx.egui_state.take_egui_input(&gfx.window);
        let adapter = gfx.ctx.adapter_name();
        let egui_ctx = gfx.egui_ctx.clone();
        let output = egui_ctx.run_ui(raw, |ui| {
            egui::Panel::right("panel").exact_size(PANEL_POINTS).resizable(false).show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| model.panel(ui, &adapter));
            });
        });
        gfx.egui_state.handle_platform_output(&gfx.window, output.platform_output);
        let jobs = egui_ctx.tessellate(output.shapes, output.pixels_per_point);
        for (id, deltas) in &output.textures_delta.set {
            for delta in deltas {
                gfx.egui_renderer.update_texture(&gfx.ctx.device, &gfx.ctx.queue, *id, delta);
            }
        }
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [gfx.config.width, gfx.config.height],
            pixels_per_point: output.pixels_per_point,
        };
        let extra = gfx.egui_renderer.update_buffers(&gfx.ctx.device, &gfx.ctx.queue, &mut encoder, &jobs, &screen);
        laps.lap("encode");
        let frame = match gfx.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f) | wgpu::CurrentSurfaceTexture::Suboptimal(f) => Some(f),
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                gfx.surface.configure(&gfx.ctx.device, &gfx.config);
                None
            }
            _ => None,
        };
        laps.lap("acquire");
        let size = (gfx.config.width, gfx.config.height);
        let normals = gfx.engine.normals().cloned();
        let mut offscreen = None;
        if let Some(frame) = &frame {
            let target = frame.texture.create_view(&Default::default());
            draw_frame(gfx, &mut encoder, &target, size, model, normals.as_ref(), colours, &jobs, &screen);
        }
        if screenshot.is_some() && (frame.is_none() || !gfx.surface_copies) {
            // The same frame drawn once more where it can be copied from.
            let texture = gfx.ctx.device.create_texture(&wgpu::TextureDescriptor {
                label: Some("axdeform.view.screenshot"),
                size: wgpu::Extent3d { width: size.0, height: size.1, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: gfx.renderer.format(),
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            });
            let target = texture.create_view(&Default::default());
            draw_frame(gfx, &mut encoder, &target, size, model, normals.as_ref(), colours, &jobs, &screen);
            offscreen = Some(texture);
        }
        let mut buffers = extra;
        buffers.push(encoder.finish());
        let index = gfx.ctx.queue.submit(buffers);
        gfx.in_flight = Some(index);
        laps.lap("submit");
        if let Some(path) = &screenshot {
            let texture = offscreen.as_ref().or(frame.as_ref().map(|f| &f.texture)).expect("one of them drawn");
            draw::write_png(&gfx.ctx, texture, path)?;
            log(
                json!({"screenshot": path, "generation": model.session.edit.generation, "camera": camera_json(&model.camera)}),
            );
        }
        if let Some(Capture::Mesh(path)) = &capture {
            let positions = gfx.engine.read_positions()?;
            let mesh = crate::mesh::Mesh {
                positions: positions
                    .iter()
                    .map(|p| DVec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2])))
                    .collect(),
                triangles: model.session.triangles.clone(),
            };
            crate::mesh::check_output_path(path)?;
            crate::mesh::write_mesh(path, &mesh, None)?;
            log(json!({"saved_mesh": path, "generation": model.session.edit.generation}));
        }
        if let Some(frame) = frame {
            gfx.ctx.queue.present(frame);
        }
        laps.lap("present");
        for id in &output.textures_delta.free {
            gfx.egui_renderer.free_texture(id);
        }
        settle(gfx, model)?;
        laps.lap("settle");
        if dragging {
            for (name, ms) in laps.taken {
                model.drag_phases.entry(name).or_default().push(ms);
            }
        }
        if gfx.ctx.is_lost() {
            return Err(Error::Gpu(format!("device lost on {}", gfx.ctx.adapter_name())));
        }
        Ok(())
    }
}

/// Time per phase of a frame.
struct Laps {
    last: Instant,
    taken: Vec<(&'static str, f64)>,
}

impl Laps {
    fn lap(&mut self, name: &'static str) {
        let now = Instant::now();
        self.taken.push((name, (now - self.last).as_secs_f64() * 1e3));
        self.last = now;
    }
}

/// The panel's fonts: egui 0.38's bundled fonts crate (0.38) is not on the registry here, so the
/// same typefaces come from its 0.37 release, installed by hand as egui would.
fn panel_fonts() -> egui::FontDefinitions {
    let mut fonts = egui::FontDefinitions::empty();
    for (name, bytes) in [("ubuntu", epaint_default_fonts::UBUNTU_LIGHT), ("hack", epaint_default_fonts::HACK_REGULAR)]
    {
        fonts.font_data.insert(name.to_owned(), Arc::new(egui::FontData::from_static(bytes)));
    }
    fonts.families.insert(egui::FontFamily::Proportional, vec!["ubuntu".to_owned(), "hack".to_owned()]);
    fonts.families.insert(egui::FontFamily::Monospace, vec!["hack".to_owned(), "ubuntu".to_owned()]);
    fonts
}

/// The 3D view's rectangle: the window left of the panel.
fn view_rect(width: u32, height: u32, scale: f64) -> Rect {
    let panel = f64::from(PANEL_POINTS) * scale;
    Rect { x: 0.0, y: 0.0, width: (f64::from(width) - panel).max(16.0), height: f64::from(height).max(16.0) }
}

fn draw_frame(
    gfx: &mut Graphics,
    encoder: &mut wgpu::CommandEncoder,
    target: &wgpu::TextureView,
    size: (u32, u32),
    model: &Model,
    normals: Option<&wgpu::Buffer>,
    colours: Colours,
    jobs: &[egui::ClippedPrimitive],
    screen: &egui_wgpu::ScreenDescriptor,
) {
    gfx.renderer.encode(
        encoder,
        target,
        size,
        &model.camera,
        gfx.engine.positions(),
        normals,
        gfx.engine.region().unwrap_or(gfx.engine.flags()),
        colours,
    );
    let pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("axdeform.view.egui"),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: target,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Store },
        })],
        depth_stencil_attachment: None,
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    gfx.egui_renderer.render(&mut pass.forget_lifetime(), jobs, screen);
}

/// Detection of a still pose: start the reads once, finish when both arrived (only if the pose
/// is still the one read).
fn settle(gfx: &mut Graphics, model: &mut Model) -> Result<(), Error> {
    let generation = model.session.edit.generation;
    let Some(d) = model.detector.as_ref().filter(|_| model.detect_on) else { return Ok(()) };
    let still = model.gesture.is_none();
    let done = model.settled.as_ref().is_some_and(|s| s.generation == generation);
    if gfx.settling.as_ref().is_some_and(|s| s.generation != generation) {
        gfx.settling = None;
    }
    if still && !done && gfx.settling.is_none() {
        let reads = if gfx.whole_detection {
            Reads::Whole(gfx.engine.read_detection_async()?)
        } else {
            Reads::Flags { flags: gfx.engine.read_flags_async(), positions: gfx.engine.read_positions_async() }
        };
        gfx.settling = Some(Settling { generation, reads });
        return Ok(());
    }
    let Some(s) = &gfx.settling else { return Ok(()) };
    let detection = match &s.reads {
        Reads::Whole(pending) => {
            let Some(found) = pending.poll(&gfx.engine) else { return Ok(()) };
            let found = found?;
            if found.rest_crossing_faces.is_some() && !gfx.engine.rest_zone_ready() {
                // The first pose with something to judge: the rest's contacts, once (blocking).
                gfx.engine.read_detection_of(d)?
            } else {
                found
            }
        }
        Reads::Flags { flags, positions } => {
            let (Some(flags), Some(positions)) = (flags.poll(), positions.poll()) else { return Ok(()) };
            let positions: Vec<DVec3> =
                positions?.iter().map(|p| DVec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))).collect();
            d.finish(&flags?, &positions)
        }
    };
    gfx.settling = None;
    gfx.renderer.set_settled(model.session.scene.rest_positions.len(), &detection.flagged, &detection.folds);
    if model.session.script.is_some() {
        log(
            json!({"detection": {"generation": generation, "flagged": detection.flagged.len(), "folds": detection.folds.len()}}),
        );
    }
    model.settled = Some(Settled { generation, detection });
    Ok(())
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.session.is_some()
            && let Err(e) = self.start(event_loop)
        {
            self.fail(event_loop, e);
            return;
        }
        if let Some(g) = &self.graphics {
            g.window.request_redraw();
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let (Some(model), Some(gfx)) = (self.model.as_mut(), self.graphics.as_mut()) else { return };
        let response = gfx.egui_state.on_window_event(&gfx.window, &event);
        let over_view = model.cursor.0 < model.camera.view.x + model.camera.view.width;
        let ours = model.gesture.is_some() || (over_view && !response.consumed);
        let mut input = None;
        match &event {
            WindowEvent::CloseRequested => model.quit = true,
            WindowEvent::Resized(size) => {
                gfx.config.width = size.width.max(1);
                gfx.config.height = size.height.max(1);
                gfx.surface.configure(&gfx.ctx.device, &gfx.config);
                model.camera.view = view_rect(size.width, size.height, gfx.window.scale_factor());
            }
            WindowEvent::ModifiersChanged(m) => {
                model.shift = m.state().shift_key();
                model.ctrl = m.state().control_key();
            }
            WindowEvent::CursorMoved { position, .. } => input = Some(Input::Move((position.x, position.y))),
            WindowEvent::MouseInput { state, button, .. } if ours || *state == ElementState::Released => {
                if let Some(button) = button_of(*button) {
                    let at = model.cursor;
                    input = Some(match state {
                        ElementState::Pressed => Input::Press { button, at, grab: None },
                        ElementState::Released => Input::Release { button, at },
                    });
                }
            }
            WindowEvent::MouseWheel { delta, .. } if ours => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => f64::from(*y),
                    MouseScrollDelta::PixelDelta(p) => p.y / 40.0,
                };
                input = Some(Input::Wheel { lines, at: model.cursor });
            }
            WindowEvent::KeyboardInput { event, .. }
                if event.state == ElementState::Pressed && !gfx.egui_ctx.egui_wants_keyboard_input() =>
            {
                if let PhysicalKey::Code(code) = event.physical_key
                    && let Some(key) = key_name(code)
                {
                    input =
                        Some(Input::Key(Chord { ctrl: model.ctrl, shift: model.shift, alt: false, key: key.into() }));
                }
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.frame() {
                    self.fail(event_loop, e);
                    return;
                }
            }
            _ => {}
        }
        let model = self.model.as_mut().expect("running");
        if let Some(input) = input
            && let Err(e) = model.on_input(input)
        {
            self.fail(event_loop, e);
            return;
        }
        if model.quit {
            if model.session.script.is_some() {
                log(json!({"frames": model.frame_ms.len() + 1, "drag_frames": model.drag_frame_ms.len(),
                    "median_frame_ms": median(&model.frame_ms), "median_drag_frame_ms": median(&model.drag_frame_ms),
                    "drag_phases_ms": model.drag_phases.iter().map(|(k, v)| (k.to_string(), json!(median(v)))).collect::<serde_json::Map<_, _>>()}));
            }
            event_loop.exit();
            return;
        }
        if !matches!(event, WindowEvent::RedrawRequested) || self.needs_frames() {
            self.graphics.as_ref().expect("running").window.request_redraw();
        }
    }

    fn about_to_wait(&mut self, _event_loop: &ActiveEventLoop) {
        if self.needs_frames()
            && let Some(g) = &self.graphics
        {
            g.window.request_redraw();
        }
    }
}

impl App {
    /// Whether frames must keep coming without input: a script running, a drag, a detection
    /// settling, a pose not drawn yet.
    fn needs_frames(&self) -> bool {
        let (Some(model), Some(gfx)) = (self.model.as_ref(), self.graphics.as_ref()) else { return false };
        let unsettled =
            model.detect_on && model.settled.as_ref().is_none_or(|s| s.generation != model.session.edit.generation);
        self.script.as_ref().is_some_and(|s| !s.is_empty())
            || !self.script_inputs.is_empty()
            || self.wait_frames > 0
            || model.gesture.is_some()
            || unsettled
            || gfx.uploaded != Some(model.session.edit.generation)
    }
}
