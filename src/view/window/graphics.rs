//! Opening the window and everything on the GPU: the adapter that can present to it, the
//! surface (format, present mode), the engine, the 3D renderer, egui and its painter, and the
//! model the session starts with.

use std::sync::Arc;

use serde_json::json;
use winit::event_loop::ActiveEventLoop;
use winit::window::Window;

use super::session_log::{camera_json, log};
use super::settle::{new_detector, prepare_detection};
use super::{App, Graphics, Model, PANEL_POINTS};
use crate::error::Error;
use crate::gpu::GpuContext;
use crate::view::camera::{Camera, Rect};
use crate::view::draw;
use crate::view::interact::Pointer;
use crate::view::panel::{self, PanelPainter};

impl App {
    pub(super) fn start(&mut self, event_loop: &ActiveEventLoop) -> Result<(), Error> {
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
        let format = panel::surface_format(&caps.formats)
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
        let (mut engine, renderer) = draw::engine_and_renderer(&ctx, format, scene, &session.triangles)?;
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
        let panel_painter = PanelPainter::new(&ctx, format);
        let view = view_rect(size.width, size.height, window.scale_factor());
        let camera = Camera::framing(session.bounds.0, session.bounds.1, view);
        let gizmo_size = draw::gizmo_size((session.bounds.1 - session.bounds.0).length());
        let detector = session.options.detect.then(|| new_detector(&session.scene, &session.triangles)).transpose()?;
        let mut whole_detection = false;
        if let Some(d) = &detector {
            engine.set_detection(true, &session.scene.rig);
            whole_detection = prepare_detection(&mut engine, d)?;
        }
        if session.script.is_some() {
            log(
                json!({"window": [size.width, size.height], "scale": window.scale_factor(), "adapter": ctx.adapter_name(), "camera": camera_json(&camera)}),
            );
        }
        self.model = Some(Model {
            pointer: Pointer::new(camera, gizmo_size, window.scale_factor()),
            ctrl: false,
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
            stops: None,
            frames_while_weighing: 0,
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
            panel_painter,
            uploaded: None,
            in_flight: None,
            settling: None,
            whole_detection,
            egui_repaint_at: None,
        });
        Ok(())
    }
}

/// The panel's fonts: egui 0.38's bundled fonts crate (0.38) is not on the registry here, so the
/// same typefaces come from its 0.37 release, installed by hand as egui would.
pub(super) fn panel_fonts() -> egui::FontDefinitions {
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
pub(super) fn view_rect(width: u32, height: u32, scale: f64) -> Rect {
    let panel = f64::from(PANEL_POINTS) * scale;
    Rect { x: 0.0, y: 0.0, width: (f64::from(width) - panel).max(16.0), height: f64::from(height).max(16.0) }
}
