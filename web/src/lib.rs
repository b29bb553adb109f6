//! axdeform in a web page: the engine, compiled for wasm32, on the browser's WebGPU, with the
//! viewer's interaction on a canvas. Nothing here is geometry or a shader: the scene is bound,
//! posed, deformed, detected and drawn by the `axdeform` crate itself (its `view::interact`,
//! `view::edit`, `view::gizmo`, `view::camera` and `view::draw` are the viewer's own modules),
//! so the page and `axdeform view` give the same pose for the same drag.
//!
//! The page's script (`web/main.js`) owns the DOM; this crate owns one [`Page`]: input goes in
//! through its methods, [`Page::frame`] draws when something changed, and the reads the JS API
//! offers (`positions`, `flagged`, the posed GLB) are promises that never block the tab.

use std::cell::RefCell;
use std::collections::VecDeque;
use std::rc::Rc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use axdeform::detect::{Detection, Detector};
use axdeform::error::Error;
use axdeform::gpu::GpuContext;
use axdeform::gpu::engine::{PendingDetection, PendingRead};
use axdeform::view::camera::Rect;
use axdeform::view::draw::{self, Colours};
use axdeform::view::edit::Part;
use axdeform::view::interact::Look;
use axdeform::view::script::Button;
use axdeform::wgpu;
use glam::DVec3;
use wasm_bindgen::prelude::*;

mod load;

use load::Loaded;

/// Drawn-frame intervals kept for [`Page::frame_ms`].
const FRAMES_KEPT: usize = 60;

/// The page's engine, canvas and scene, as its script drives them.
#[wasm_bindgen]
pub struct Page {
    state: Rc<RefCell<State>>,
}

struct State {
    ctx: GpuContext,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    /// The canvas in physical pixels, and physical pixels per CSS pixel.
    view: Rect,
    scale: f64,
    loaded: Option<Loaded>,
    detect_on: bool,
    /// The pose generation in the engine's buffers.
    uploaded: Option<u64>,
    /// Something to draw besides a new pose (the camera moved, colours settled).
    dirty: bool,
    /// A drawn frame's work not yet done on the GPU: at most one in flight.
    in_flight: Arc<AtomicBool>,
    settled: Option<(u64, Detection)>,
    settling: Option<(u64, Settling)>,
    /// Intervals between drawn frames drawn back to back, and each frame's submit-to-done time.
    frame_intervals: VecDeque<f64>,
    gpu_times: Arc<Mutex<VecDeque<f64>>>,
    last_drawn: Option<f64>,
    /// A line for the page: why an edit was refused.
    note: Option<String>,
}

/// What a still pose's detection is read from.
enum Settling {
    Whole(PendingDetection),
    /// The flags and positions, for the CPU's finish (a mesh too large for the face passes).
    Flags(PendingRead<u32>, PendingRead<[f32; 3]>),
}

fn js(e: Error) -> JsError {
    JsError::new(&e.to_string())
}

fn now() -> f64 {
    web_sys::window().and_then(|w| w.performance()).map_or(0.0, |p| p.now())
}

/// Opens WebGPU on `canvas` (its size: physical pixels) and resolves to the page.
#[wasm_bindgen(js_name = openPage)]
pub async fn open_page(canvas: web_sys::HtmlCanvasElement, scale: f64) -> Result<Page, JsError> {
    let mut descriptor = wgpu::InstanceDescriptor::new_without_display_handle();
    descriptor.backends = wgpu::Backends::BROWSER_WEBGPU;
    let instance = wgpu::Instance::new(descriptor);
    let (width, height) = (canvas.width().max(1), canvas.height().max(1));
    let surface = instance
        .create_surface(wgpu::SurfaceTarget::Canvas(canvas))
        .map_err(|e| JsError::new(&format!("the canvas offers no WebGPU context: {e}")))?;
    let adapter = instance
        .request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            compatible_surface: Some(&surface),
            ..Default::default()
        })
        .await
        .map_err(|e| JsError::new(&format!("this browser offers no WebGPU adapter: {e}")))?;
    let caps = surface.get_capabilities(&adapter);
    let ctx = GpuContext::on_adapter_async(adapter).await.map_err(js)?;
    ctx.check_limits().map_err(js)?;
    // The browser's preferred canvas format comes first (wgpu asks for it): another costs a
    // conversion, and Chromium's headless compositor cannot share some at all.
    let format = caps.formats.first().copied().ok_or_else(|| JsError::new("the canvas offers no format"))?;
    web_sys::console::log_1(&format!("axdeform: canvas formats {:?}, drawing in {format:?}", caps.formats).into());
    let config = wgpu::SurfaceConfiguration {
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        format,
        color_space: wgpu::SurfaceColorSpace::Auto,
        width,
        height,
        present_mode: wgpu::PresentMode::Fifo,
        desired_maximum_frame_latency: 1,
        alpha_mode: caps.alpha_modes.first().copied().unwrap_or(wgpu::CompositeAlphaMode::Auto),
        view_formats: vec![],
    };
    surface.configure(&ctx.device, &config);
    let state = State {
        ctx,
        surface,
        config,
        view: Rect { x: 0.0, y: 0.0, width: f64::from(width), height: f64::from(height) },
        scale,
        loaded: None,
        detect_on: true,
        uploaded: None,
        dirty: true,
        in_flight: Arc::new(AtomicBool::new(false)),
        settled: None,
        settling: None,
        frame_intervals: VecDeque::new(),
        gpu_times: Arc::new(Mutex::new(VecDeque::new())),
        last_drawn: None,
        note: None,
    };
    Ok(Page { state: Rc::new(RefCell::new(state)) })
}

/// The embedded scenes' names.
#[wasm_bindgen]
pub fn scenes() -> Vec<String> {
    load::SCENES.iter().map(|s| (*s).to_owned()).collect()
}

fn button(code: u8) -> Option<Button> {
    // DOM MouseEvent.button: 0 left, 1 middle, 2 right.
    match code {
        0 => Some(Button::Left),
        1 => Some(Button::Middle),
        2 => Some(Button::Right),
        _ => None,
    }
}

fn part_named(name: &str) -> Option<Part> {
    match name {
        "origin" => Some(Part::Origin),
        "twist" => Some(Part::Twist),
        "tangent" => Some(Part::Tangent),
        _ => None,
    }
}

fn summary(l: &Loaded) -> JsValue {
    let text = serde_json::json!({
        "vertices": l.scene.rest_positions.len(),
        "faces": l.triangles.len(),
        "curves": l.scene.rig.curves.len(),
        "title": l.title,
    });
    js_sys::JSON::parse(&text.to_string()).unwrap_or(JsValue::NULL)
}

#[wasm_bindgen]
impl Page {
    /// Shows one of the embedded scenes; resolves to `{vertices, faces, curves, title}`.
    #[wasm_bindgen(js_name = showScene)]
    pub fn show_scene(&self, name: &str) -> Result<JsValue, JsError> {
        let mut s = self.state.borrow_mut();
        let loaded = load::embedded(&s.ctx, s.config.format, name, s.view, s.scale).map_err(js)?;
        Ok(s.replace(loaded))
    }

    /// Shows the bench's rod with about `vertices` vertices (`axdeform bench`'s scene), for
    /// measuring the page's frame time.
    #[wasm_bindgen(js_name = showTube)]
    pub fn show_tube(&self, vertices: usize) -> Result<JsValue, JsError> {
        let mut s = self.state.borrow_mut();
        let loaded = load::tube(&s.ctx, s.config.format, vertices, s.view, s.scale).map_err(js)?;
        Ok(s.replace(loaded))
    }

    /// Shows the user's mesh (OBJ, PLY or GLB by `mesh_name`'s extension) with the rig JSON.
    /// A bad file is one error line naming it and the place; the scene shown stays.
    pub fn load(&self, mesh_name: &str, mesh: &[u8], rig_name: &str, rig: &str) -> Result<JsValue, JsError> {
        let mut s = self.state.borrow_mut();
        let loaded =
            load::from_files(&s.ctx, s.config.format, mesh_name, mesh, rig_name, rig, s.view, s.scale).map_err(js)?;
        Ok(s.replace(loaded))
    }

    /// The canvas was resized to `width` × `height` physical pixels, `scale` per CSS pixel.
    pub fn resize(&self, width: u32, height: u32, scale: f64) {
        let mut s = self.state.borrow_mut();
        s.config.width = width.max(1);
        s.config.height = height.max(1);
        s.surface.configure(&s.ctx.device, &s.config);
        s.view = Rect { x: 0.0, y: 0.0, width: f64::from(s.config.width), height: f64::from(s.config.height) };
        s.scale = scale;
        let view = s.view;
        if let Some(l) = &mut s.loaded {
            l.pointer.camera.view = view;
            l.pointer.scale = scale;
        }
        s.dirty = true;
    }

    /// A button (DOM code) pressed at (x, y) physical pixels, with Shift as held.
    #[wasm_bindgen(js_name = pointerDown)]
    pub fn pointer_down(&self, x: f64, y: f64, code: u8, shift: bool) {
        let mut s = self.state.borrow_mut();
        s.dirty = true;
        if let (Some(l), Some(b)) = (&mut s.loaded, button(code)) {
            l.pointer.shift = shift;
            l.pointer.pressed(&mut l.edit, b, (x, y), None);
        }
    }

    /// The pointer moved to (x, y).
    #[wasm_bindgen(js_name = pointerMove)]
    pub fn pointer_move(&self, x: f64, y: f64) {
        let mut s = self.state.borrow_mut();
        if let Some(l) = &mut s.loaded {
            let before = (l.pointer.hover, l.pointer.camera);
            l.pointer.moved(&l.edit, (x, y));
            let changed = before != (l.pointer.hover, l.pointer.camera);
            s.dirty |= changed;
        }
    }

    /// A button released at (x, y): a handle drag's last pose is made first.
    #[wasm_bindgen(js_name = pointerUp)]
    pub fn pointer_up(&self, x: f64, y: f64, code: u8) {
        let mut s = self.state.borrow_mut();
        s.dirty = true;
        if let (Some(l), Some(b)) = (&mut s.loaded, button(code)) {
            l.pointer.cursor = (x, y);
            if l.pointer.release_ends(b) {
                if let Some(rig) = l.pointer.drag_pose(&mut l.edit, &l.scene) {
                    l.edit.try_rig(&l.scene, rig);
                }
                l.pointer.end();
            }
        }
    }

    /// A wheel turn of `lines` (positive: zoom in).
    pub fn wheel(&self, lines: f64) {
        let mut s = self.state.borrow_mut();
        s.dirty = true;
        if let Some(l) = &mut s.loaded {
            l.pointer.wheel(lines);
        }
    }

    /// A key (lower case, as the viewer names them: "z", "f", "delete", ...) with Ctrl and Shift.
    pub fn key(&self, key: &str, ctrl: bool, shift: bool) -> bool {
        let mut s = self.state.borrow_mut();
        let Some(l) = &mut s.loaded else { return false };
        let (done, note) = l.pointer.edit_key(&mut l.edit, &l.scene, l.bounds, (ctrl, shift, key));
        if done {
            s.note = note;
            s.dirty = true;
        }
        done
    }

    /// Turns the live detection colours on or off.
    #[wasm_bindgen(js_name = setDetect)]
    pub fn set_detect(&self, on: bool) -> Result<(), JsError> {
        self.state.borrow_mut().set_detect(on).map_err(js)
    }

    /// Local editing (the default: a grabbed handle's reach is the span between its
    /// neighbours) or whole curve.
    #[wasm_bindgen(js_name = setLocal)]
    pub fn set_local(&self, on: bool) {
        if let Some(l) = &mut self.state.borrow_mut().loaded {
            l.edit.local = on;
        }
    }

    /// Undoes the last edit.
    pub fn undo(&self) {
        self.key("z", true, false);
    }

    /// Redoes the last undone edit.
    pub fn redo(&self) {
        self.key("z", true, true);
    }

    /// One animation frame at `now` (ms): the drag's pose for the cursor now, the still pose's
    /// detection moved on, and a draw when something changed. Whether it drew.
    pub fn frame(&self, now: f64) -> Result<bool, JsError> {
        self.state.borrow_mut().frame(now).map_err(js)
    }

    /// The pointer's CSS cursor.
    pub fn cursor(&self) -> String {
        let s = self.state.borrow();
        let look = s.loaded.as_ref().map_or(Look::Default, |l| l.pointer.look());
        match look {
            Look::Default => "default",
            Look::Grab => "grab",
            Look::Grabbing => "grabbing",
        }
        .to_owned()
    }

    /// One line on the scene: vertices, the detection as far as it has got, why an edit was
    /// refused.
    pub fn status(&self) -> String {
        let s = self.state.borrow();
        let Some(l) = &s.loaded else { return "no scene".to_owned() };
        let generation = l.edit.generation;
        let detection = match (&s.settled, s.detect_on) {
            (_, false) => "detection off".to_owned(),
            (Some((g, d)), true) if *g == generation => {
                format!("{} flagged, {} folding", d.flagged.len(), d.folds.len())
            }
            _ => "detecting…".to_owned(),
        };
        let mut line = format!("{}: {} vertices, {detection}", l.title, l.scene.rest_positions.len());
        if let Some(m) = l.edit.message.as_ref().or(s.note.as_ref()) {
            line.push_str(" — ");
            line.push_str(m);
        }
        line
    }

    /// The edited rig, as the file it was opened from with the session's changes (what `axdeform
    /// deform` reproduces the page's pose with).
    pub fn rig(&self) -> Result<String, JsError> {
        let s = self.state.borrow();
        let l = s.loaded.as_ref().ok_or_else(|| JsError::new("no scene"))?;
        let doc = axdeform::view::save::saved_document(&l.original, &l.opened, &l.edit);
        serde_json::to_string_pretty(&doc).map_err(|e| JsError::new(&e.to_string()))
    }

    /// Where handle `h` of curve `c`'s part ("origin", "twist", "tangent") is on the canvas
    /// (physical pixels), if on screen: what a test presses to drag it.
    #[wasm_bindgen(js_name = handlePixel)]
    pub fn handle_pixel(&self, c: usize, h: usize, part: &str) -> Option<Vec<f64>> {
        let s = self.state.borrow();
        let l = s.loaded.as_ref()?;
        let part = part_named(part)?;
        if l.edit.rig.curves.get(c).is_none_or(|curve| h >= curve.handles.len()) {
            return None;
        }
        let p = &l.pointer;
        axdeform::view::gizmo::part_pixel(&l.edit, &p.camera, p.gizmo_size, c, h, part, p.scale)
            .map(|(x, y)| vec![x, y])
    }

    /// The posed positions read back from the GPU (x y z a vertex, mesh order).
    pub fn positions(&self) -> js_sys::Promise {
        let state = Rc::clone(&self.state);
        wasm_bindgen_futures::future_to_promise(async move {
            let pending = state.borrow_mut().read_positions().map_err(js)?;
            let values = pending.values().await.map_err(js)?;
            let flat: Vec<f32> = values.iter().flatten().copied().collect();
            Ok(js_sys::Float32Array::from(flat.as_slice()).into())
        })
    }

    /// The sorted flagged vertex ids of the pose shown, once its detection has finished
    /// (detection is turned on if it was off).
    pub fn flagged(&self) -> js_sys::Promise {
        let state = Rc::clone(&self.state);
        wasm_bindgen_futures::future_to_promise(async move {
            state.borrow_mut().submit_pose().map_err(js)?;
            loop {
                {
                    let mut s = state.borrow_mut();
                    s.settle().map_err(js)?;
                    let generation = s.loaded.as_ref().map(|l| l.edit.generation);
                    if let Some((g, d)) = &s.settled
                        && Some(*g) == generation
                    {
                        return Ok(js_sys::Uint32Array::from(d.flagged.as_slice()).into());
                    }
                }
                sleep(4).await;
            }
        })
    }

    /// The posed mesh as a GLB (a GLB that was opened keeps its document: nodes, materials,
    /// UVs; only positions and normals are the posed ones).
    #[wasm_bindgen(js_name = posedGlb)]
    pub fn posed_glb(&self) -> js_sys::Promise {
        let state = Rc::clone(&self.state);
        wasm_bindgen_futures::future_to_promise(async move {
            let pending = state.borrow_mut().read_positions().map_err(js)?;
            let values = pending.values().await.map_err(js)?;
            let s = state.borrow();
            let l = s.loaded.as_ref().ok_or_else(|| JsError::new("no scene"))?;
            let mesh = axdeform::mesh::Mesh {
                positions: values
                    .iter()
                    .map(|p| DVec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2])))
                    .collect(),
                triangles: l.triangles.clone(),
            };
            let normals = mesh.vertex_normals();
            let mut bytes = Vec::new();
            match &l.source {
                Some(source) => {
                    axdeform::mesh::gltf::write_glb_like(&mut bytes, source, &mesh.positions, &normals, None)
                }
                None => axdeform::mesh::gltf::write_glb(&mut bytes, &mesh, &normals, None),
            }
            .map_err(|e| JsError::new(&format!("writing the GLB: {e}")))?;
            Ok(js_sys::Uint8Array::from(bytes.as_slice()).into())
        })
    }

    /// Where a pose's time goes on this GPU: the pose shown run again stage by stage — the
    /// frames stage's three dispatches, deform, normals, detection (when on) and a draw into an
    /// offscreen target of the canvas's size — each submitted alone and awaited; resolves to
    /// `{stage: median ms}` over `rounds` rounds (a submit's own latency included in each).
    pub fn profile(&self, rounds: u32) -> js_sys::Promise {
        let state = Rc::clone(&self.state);
        wasm_bindgen_futures::future_to_promise(async move {
            let mut times: std::collections::BTreeMap<&'static str, Vec<f64>> = Default::default();
            for _ in 0..rounds.max(1) {
                for stage in
                    ["frames", "frames_scan", "frames_theta", "frames_spans", "deform", "normals", "detect", "draw"]
                {
                    let queue = {
                        let mut s = state.borrow_mut();
                        let detect_on = s.detect_on;
                        let (w, h) = (s.config.width, s.config.height);
                        let format = s.config.format;
                        let ctx = s.ctx.clone();
                        let l = s.loaded().map_err(js)?;
                        let mut encoder = ctx.device.create_command_encoder(&Default::default());
                        match stage {
                            "frames" => {
                                l.engine.upload_pose(&l.edit.posed).map_err(js)?;
                                l.engine.encode_frames_passes(&mut encoder, &[0]);
                            }
                            "frames_scan" => l.engine.encode_frames_passes(&mut encoder, &[1]),
                            "frames_theta" => l.engine.encode_frames_passes(&mut encoder, &[2]),
                            "frames_spans" => l.engine.encode_frames_passes(&mut encoder, &[3]),
                            "deform" => l.engine.encode_deform(&mut encoder),
                            "normals" => l.engine.encode_normals(&mut encoder),
                            "detect" if detect_on => {
                                if let Some(d) = &l.detector {
                                    let broad = d.broad_phase(&l.edit.tables);
                                    l.engine.upload_detection(&d.sections, &broad).map_err(js)?;
                                    l.engine.encode_detect(&mut encoder);
                                }
                            }
                            "detect" => continue,
                            _ => {
                                let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
                                    label: Some("axdeform.page.profile"),
                                    size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
                                    mip_level_count: 1,
                                    sample_count: 1,
                                    dimension: wgpu::TextureDimension::D2,
                                    format,
                                    usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                                    view_formats: &[],
                                });
                                let target = texture.create_view(&Default::default());
                                let flags = l.engine.region().unwrap_or(l.engine.flags());
                                drop(l.renderer.encode(
                                    &mut encoder,
                                    &target,
                                    (w, h),
                                    &l.pointer.camera,
                                    l.engine.positions(),
                                    l.engine.normals(),
                                    flags,
                                    Colours::Live,
                                ));
                            }
                        }
                        let started = now();
                        ctx.queue.submit([encoder.finish()]);
                        (ctx, started)
                    };
                    let (ctx, started) = queue;
                    work_done(&ctx.queue).await;
                    times.entry(stage).or_default().push(now() - started);
                }
            }
            state.borrow_mut().dirty = true;
            let medians: serde_json::Map<String, serde_json::Value> =
                times.into_iter().map(|(k, v)| (k.to_owned(), serde_json::json!(median(v.into_iter())))).collect();
            Ok(js_sys::JSON::parse(&serde_json::Value::Object(medians).to_string()).unwrap_or(JsValue::NULL))
        })
    }

    /// The median interval (ms) between frames drawn back to back, over the last 60.
    #[wasm_bindgen(js_name = frameMs)]
    pub fn frame_ms(&self) -> f64 {
        median(self.state.borrow().frame_intervals.iter().copied())
    }

    /// The median time (ms) from a drawn frame's submit to its work being done, over the last 60.
    #[wasm_bindgen(js_name = gpuMs)]
    pub fn gpu_ms(&self) -> f64 {
        median(self.state.borrow().gpu_times.lock().expect("frame times").iter().copied())
    }

    /// Forgets the frame times (a measurement starts).
    #[wasm_bindgen(js_name = resetTimes)]
    pub fn reset_times(&self) {
        let mut s = self.state.borrow_mut();
        s.gpu_times.lock().expect("frame times").clear();
        s.frame_intervals.clear();
        s.last_drawn = None;
    }

    /// The adapter: `name (backend, device type)`.
    pub fn adapter(&self) -> String {
        self.state.borrow().ctx.adapter_name()
    }
}

fn median(values: impl Iterator<Item = f64>) -> f64 {
    let mut v: Vec<f64> = values.collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Resolves when the queue's work submitted so far is done.
async fn work_done(queue: &wgpu::Queue) {
    let done: Arc<Mutex<(bool, Option<std::task::Waker>)>> = Arc::default();
    let signal = Arc::clone(&done);
    queue.on_submitted_work_done(move || {
        let mut d = signal.lock().expect("work done");
        d.0 = true;
        if let Some(w) = d.1.take() {
            w.wake();
        }
    });
    std::future::poll_fn(|cx| {
        let mut d = done.lock().expect("work done");
        if d.0 {
            return std::task::Poll::Ready(());
        }
        d.1 = Some(cx.waker().clone());
        std::task::Poll::Pending
    })
    .await;
}

/// Resolves after `ms` milliseconds (the browser's timer: the tab keeps running meanwhile).
async fn sleep(ms: i32) {
    let promise = js_sys::Promise::new(&mut |resolve, _| {
        if let Some(w) = web_sys::window() {
            let _ = w.set_timeout_with_callback_and_timeout_and_arguments_0(&resolve, ms);
        }
    });
    let _ = wasm_bindgen_futures::JsFuture::from(promise).await;
}

impl State {
    fn loaded(&mut self) -> Result<&mut Loaded, Error> {
        self.loaded.as_mut().ok_or_else(|| Error::Usage { place: "the page".into(), message: "no scene shown".into() })
    }

    /// Shows `loaded` (with the detection state carried over); its summary.
    fn replace(&mut self, loaded: Loaded) -> JsValue {
        let out = summary(&loaded);
        self.loaded = Some(loaded);
        self.settled = None;
        self.settling = None;
        self.uploaded = None;
        self.note = None;
        self.dirty = true;
        if let Err(e) = self.set_detect(self.detect_on) {
            self.note = Some(format!("detection is off: {e}"));
            self.detect_on = false;
        }
        out
    }

    fn set_detect(&mut self, on: bool) -> Result<(), Error> {
        self.detect_on = on;
        self.uploaded = None;
        self.settling = None;
        self.dirty = true;
        let Some(l) = &mut self.loaded else { return Ok(()) };
        if on && l.detector.is_none() {
            let d = Detector::of_scene(&l.scene, &l.triangles)?;
            l.whole_detection = axdeform::posing::prepare_detection(&mut l.engine, &d)?.is_none();
            l.detector = Some(d);
        }
        l.engine.set_detection(on, &l.scene.rig);
        Ok(())
    }

    /// Records the pose shown (and its live detection) where the engine does not have it yet.
    fn record_pose(&mut self, encoder: &mut wgpu::CommandEncoder) -> Result<(), Error> {
        let detect_on = self.detect_on;
        let Some(l) = &mut self.loaded else { return Ok(()) };
        if self.uploaded == Some(l.edit.generation) {
            return Ok(());
        }
        l.engine.encode_pose(encoder, &l.edit.posed)?;
        if let (true, Some(d)) = (detect_on, &l.detector) {
            let broad = d.broad_phase(&l.edit.tables);
            l.engine.upload_detection(&d.sections, &broad)?;
            l.engine.encode_detect(encoder);
        }
        self.uploaded = Some(l.edit.generation);
        Ok(())
    }

    /// Submits the pose shown if the engine does not have it yet (no draw).
    fn submit_pose(&mut self) -> Result<(), Error> {
        let mut encoder = self.ctx.device.create_command_encoder(&Default::default());
        self.record_pose(&mut encoder)?;
        self.ctx.queue.submit([encoder.finish()]);
        Ok(())
    }

    fn read_positions(&mut self) -> Result<PendingRead<[f32; 3]>, Error> {
        self.submit_pose()?;
        Ok(self.loaded()?.engine.read_positions_async())
    }

    fn frame(&mut self, now: f64) -> Result<bool, Error> {
        self.ctx.alive()?;
        if self.in_flight.load(Ordering::Relaxed) {
            return Ok(false);
        }
        let Some(l) = &mut self.loaded else { return Ok(false) };
        if let Some(rig) = l.pointer.drag_pose(&mut l.edit, &l.scene) {
            l.edit.try_rig(&l.scene, rig);
        }
        let generation = l.edit.generation;
        self.settle()?;
        if !self.dirty && self.uploaded == Some(generation) {
            self.last_drawn = None;
            return Ok(false);
        }
        let mut encoder =
            self.ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("axdeform.page") });
        self.record_pose(&mut encoder)?;
        let colours = Colours::of(self.detect_on, self.settled.as_ref().map(|(g, _)| *g), generation);
        let frame = draw::acquire(&self.surface, &self.ctx.device, &self.config);
        let size = (self.config.width, self.config.height);
        let l = self.loaded.as_mut().expect("checked above");
        let lines = l.pointer.lines(&l.edit);
        l.renderer.prepare(&l.pointer.camera, &lines);
        if let Some(frame) = &frame {
            let target = frame.texture.create_view(&Default::default());
            let flags = l.engine.region().unwrap_or(l.engine.flags());
            let pass = l.renderer.encode(
                &mut encoder,
                &target,
                size,
                &l.pointer.camera,
                l.engine.positions(),
                l.engine.normals(),
                flags,
                colours,
            );
            drop(pass);
        }
        self.ctx.queue.submit([encoder.finish()]);
        let (flag, times, submitted) = (Arc::clone(&self.in_flight), Arc::clone(&self.gpu_times), now);
        flag.store(true, Ordering::Relaxed);
        // Callbacks must be Send for wgpu; on the page they run on this thread.
        self.ctx.queue.on_submitted_work_done(move || {
            flag.store(false, Ordering::Relaxed);
            let mut t = times.lock().expect("frame times");
            t.push_back(self::now() - submitted);
            if t.len() > FRAMES_KEPT {
                t.pop_front();
            }
        });
        if let Some(frame) = frame {
            self.ctx.queue.present(frame);
        }
        if let Some(last) = self.last_drawn {
            self.frame_intervals.push_back(now - last);
            if self.frame_intervals.len() > FRAMES_KEPT {
                self.frame_intervals.pop_front();
            }
        }
        self.last_drawn = Some(now);
        self.dirty = false;
        Ok(true)
    }

    /// Moves a still pose's detection on: starts its reads once the pose shown is in the
    /// engine, polls them, and keeps the finished detection (the colours then change).
    fn settle(&mut self) -> Result<(), Error> {
        if !self.detect_on {
            return Ok(());
        }
        let uploaded = self.uploaded;
        let Some(l) = &mut self.loaded else { return Ok(()) };
        let Some(d) = &l.detector else { return Ok(()) };
        let generation = l.edit.generation;
        if self.settled.as_ref().is_some_and(|(g, _)| *g == generation) {
            return Ok(());
        }
        if self.settling.as_ref().is_some_and(|(g, _)| *g != generation) {
            self.settling = None;
        }
        let Some((g, reads)) = self.settling.take() else {
            if !l.pointer.busy() && uploaded == Some(generation) {
                let reads = if l.whole_detection {
                    Settling::Whole(l.engine.read_detection_async()?)
                } else {
                    Settling::Flags(l.engine.read_flags_async(), l.engine.read_positions_async())
                };
                self.settling = Some((generation, reads));
            }
            return Ok(());
        };
        let detection = match reads {
            Settling::Whole(pending) => {
                let Some(found) = pending.poll(&l.engine) else {
                    self.settling = Some((g, Settling::Whole(pending)));
                    return Ok(());
                };
                let found = found?;
                if found.rest_crossing_faces.is_some() && !l.engine.rest_zone_ready() {
                    // The first pose with something to judge needs the rest's contacts left
                    // out: built here (no threads on the page), and the pose judged again.
                    l.engine.set_rest_contacts(d.rest_contacts())?;
                    self.uploaded = None;
                    self.dirty = true;
                    return Ok(());
                }
                found
            }
            Settling::Flags(flags, positions) => {
                // Both first: a read's values can be taken once.
                if !(flags.is_ready() && positions.is_ready()) {
                    self.settling = Some((g, Settling::Flags(flags, positions)));
                    return Ok(());
                }
                let (Some(f), Some(p)) = (flags.poll(), positions.poll()) else {
                    return Err(Error::Gpu("a detection read-back said ready and had nothing".into()));
                };
                let positions: Vec<DVec3> =
                    p?.iter().map(|p| DVec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))).collect();
                d.finish(&f?, &positions)
            }
        };
        l.renderer.set_settled(l.scene.rest_positions.len(), &detection.flagged, &detection.folds);
        self.settled = Some((g, detection));
        self.dirty = true;
        Ok(())
    }
}
