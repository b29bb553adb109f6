//! The viewer's window: a winit application on one wgpu device shared by the engine, the 3D
//! view and egui.
//!
//! Input, real or scripted, becomes one [`Input`] and goes through `Model::on_input`. Pointer
//! motion only records the cursor: the gesture it drives (a handle drag, an orbit) is applied
//! once per frame from where it began to where the cursor is now, so a pose slower than a frame
//! never leaves a queue of moves behind it — the next frame simply jumps to the latest cursor.
//! At most one frame is in flight on the GPU. With detection on, each frame draws the flags the
//! GPU wrote for its pose, dilated by one face ring on the GPU; once the pose stands still its
//! flags and positions are read back (asynchronously) and the face passes finish it as `deform --detect` would, and the finished
//! colours replace the live ones.
//!
//! The types live here; each duty reads alone in its own file:
//!
//! - `session`: loading the mesh, rig and script before any window opens.
//! - `graphics`: the window, the surface, the engine, the renderers and the first model.
//! - `model`: input → gestures → the pose a drag asks for; keys.
//! - `contact_stops`: "stop at contact", each drag step weighed on a thread of its own.
//! - `side_panel`: the egui panel and the edits made in it.
//! - `script_run`: `--script` events, one frame's worth at a time.
//! - `frame`: one frame, from the gesture to present, timed per phase.
//! - `settle`: a still pose's detection, read back asynchronously.
//! - `session_log`: the JSON lines a scripted session prints.

use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use glam::DVec3;
use serde_json::json;
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{Window, WindowId};

use super::Options;
use super::draw::Renderer;
use super::edit::{Edit, Part};
use super::interact::Pointer;
use super::panel::PanelPainter;
use super::script::{Button, Chord, Event};
use crate::detect::{Detection, Detector};
use crate::error::Error;
use crate::gpu::{GpuContext, GpuEngine};
use crate::rig::Rig;
use crate::scene::BoundScene;

mod contact_stops;
mod frame;
mod graphics;
mod model;
mod script_run;
mod session;
mod session_log;
mod settle;
mod side_panel;

use graphics::view_rect;
use session_log::{log, median};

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
    /// The pose needs the rest's contacts left out, and their thread has not finished.
    Rest,
    Flags {
        flags: crate::gpu::engine::PendingRead<u32>,
        positions: crate::gpu::engine::PendingRead<[f32; 3]>,
    },
    /// The CPU's finish, on its thread.
    Finishing(std::sync::mpsc::Receiver<Detection>),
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
    /// Shared with the thread that weighs drag steps ("stop at contact").
    scene: Arc<BoundScene>,
    triangles: Arc<Vec<[u32; 3]>>,
    edit: Edit,
    script: Option<VecDeque<Event>>,
    /// The box to frame: rest mesh and posed curves.
    bounds: (DVec3, DVec3),
}

/// The session's state beside the graphics: what input changes and the panel shows.
struct Model {
    session: Session,
    /// The camera, the cursor, the part under it and the gesture under way (window-free, shared
    /// with the web page); its scale is the window's scale factor.
    pointer: Pointer,
    ctrl: bool,
    detector: Option<Arc<Detector>>,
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
    /// The thread weighing drag steps (started on the first prevented step, on the viewer's
    /// device).
    stops: Option<contact_stops::ContactStops>,
    /// Frames drawn while a drag step was being weighed (the session log's: the window is not
    /// held up by prevention).
    frames_while_weighing: usize,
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
    panel_painter: PanelPainter,
    /// The pose generation in the engine's buffers.
    uploaded: Option<u64>,
    in_flight: Option<wgpu::SubmissionIndex>,
    settling: Option<Settling>,
    /// Whether detection runs whole on the GPU (else its flags are finished on the CPU).
    whole_detection: bool,
    /// When egui asked for its next frame (None: only on input).
    egui_repaint_at: Option<Instant>,
}

/// How often a settling detection's reads are polled while nothing else happens.
const SETTLE_POLL: std::time::Duration = std::time::Duration::from_millis(4);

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
        let over_view = model.pointer.cursor.0 < model.pointer.camera.view.x + model.pointer.camera.view.width;
        let ours = model.pointer.busy() || (over_view && !response.consumed);
        let mut input = None;
        match &event {
            WindowEvent::CloseRequested => model.quit = true,
            WindowEvent::Resized(size) => {
                gfx.config.width = size.width.max(1);
                gfx.config.height = size.height.max(1);
                gfx.surface.configure(&gfx.ctx.device, &gfx.config);
                model.pointer.camera.view = view_rect(size.width, size.height, gfx.window.scale_factor());
            }
            WindowEvent::ScaleFactorChanged { scale_factor, .. } => {
                model.pointer.scale = *scale_factor;
                let size = gfx.window.inner_size();
                model.pointer.camera.view = view_rect(size.width, size.height, *scale_factor);
            }
            WindowEvent::ModifiersChanged(m) => {
                model.pointer.shift = m.state().shift_key();
                model.ctrl = m.state().control_key();
            }
            WindowEvent::CursorMoved { position, .. } => input = Some(Input::Move((position.x, position.y))),
            WindowEvent::MouseInput { state, button, .. } if ours || *state == ElementState::Released => {
                if let Some(button) = button_of(*button) {
                    let at = model.pointer.cursor;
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
                input = Some(Input::Wheel { lines, at: model.pointer.cursor });
            }
            WindowEvent::KeyboardInput { event, .. }
                if event.state == ElementState::Pressed && !gfx.egui_ctx.egui_wants_keyboard_input() =>
            {
                if let PhysicalKey::Code(code) = event.physical_key
                    && let Some(key) = key_name(code)
                {
                    input = Some(Input::Key(Chord {
                        ctrl: model.ctrl,
                        shift: model.pointer.shift,
                        alt: false,
                        key: key.into(),
                    }));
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
                    "frames_while_weighing": model.frames_while_weighing,
                    "drag_phases_ms": model.drag_phases.iter().map(|(k, v)| (k.to_string(), json!(median(v)))).collect::<serde_json::Map<_, _>>()}));
            }
            event_loop.exit();
            return;
        }
        if !matches!(event, WindowEvent::RedrawRequested) || self.needs_frames() {
            self.graphics.as_ref().expect("running").window.request_redraw();
        }
    }

    /// Between bursts of events: polls a settling detection (redrawing when it finished) and a
    /// drag step being weighed (redrawing when it landed), asks
    /// for a frame where one is owed, and otherwise sleeps until input, the next poll or egui's
    /// own repaint — an idle window draws nothing.
    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        let (Some(model), Some(gfx)) = (self.model.as_mut(), self.graphics.as_mut()) else { return };
        let now = Instant::now();
        let mut redraw = false;
        if gfx.settling.is_some() {
            let before = model.settled.as_ref().map(|s| s.generation);
            if let Err(e) = settle::settle(gfx, model) {
                self.fail(event_loop, e);
                return;
            }
            redraw |= model.settled.as_ref().map(|s| s.generation) != before;
        }
        // A weighed drag step lands between frames too.
        redraw |= model.take_stop();
        if gfx.egui_repaint_at.is_some_and(|at| at <= now) {
            gfx.egui_repaint_at = None;
            redraw = true;
        }
        let polling = (gfx.settling.is_some() || model.weighing()).then(|| now + SETTLE_POLL);
        let wake = [polling, gfx.egui_repaint_at].into_iter().flatten().min();
        if redraw || self.needs_frames() {
            self.graphics.as_ref().expect("running").window.request_redraw();
        }
        event_loop.set_control_flow(match wake {
            Some(at) => winit::event_loop::ControlFlow::WaitUntil(at),
            None => winit::event_loop::ControlFlow::Wait,
        });
    }
}

impl App {
    /// Whether a frame is owed without new input: a script running, a pose not drawn yet, a drag
    /// whose cursor moved since its pose was made. A button held still draws nothing.
    fn needs_frames(&self) -> bool {
        let (Some(model), Some(gfx)) = (self.model.as_ref(), self.graphics.as_ref()) else { return false };
        let drag_behind = model.pointer.drag_behind();
        self.script.as_ref().is_some_and(|s| !s.is_empty())
            || !self.script_inputs.is_empty()
            || self.wait_frames > 0
            || drag_behind
            || gfx.uploaded != Some(model.session.edit.generation)
    }
}
