//! One frame: the script's next step, the gesture at the cursor, the pose (if it changed) and
//! the live detection recorded, the 3D view and the panel drawn, present; per-phase timings for
//! the session log.

use std::time::Instant;

use glam::DVec3;
use serde_json::json;

use super::session_log::{camera_json, log};
use super::settle::{new_detector, prepare_detection, settle};
use super::{App, Capture, Graphics, Model, PANEL_POINTS};
use crate::error::Error;
use crate::view::draw::{self, Colours};

impl App {
    /// One frame: the script's next step, the gesture at the cursor now, the pose (if it
    /// changed), the 3D view and the panel, present; detection settles when the pose is still.
    pub(super) fn frame(&mut self) -> Result<(), Error> {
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
            if model.pointer.dragging() {
                model.drag_frame_ms.push(ms);
            }
        }
        let dragging = model.pointer.dragging();
        if model.weighing() {
            model.frames_while_weighing += 1;
        }
        let mut laps = Laps { last: clock, taken: Vec::new() };
        model.take_stop();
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
                let d = new_detector(&model.session.scene, &model.session.triangles)?;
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
        let colours = Colours::of(model.detect_on, model.settled.as_ref().map(|s| s.generation), edit.generation);
        gfx.renderer.prepare(&model.pointer.camera, &model.pointer.lines(edit));
        // egui: the panel, laid out against the model.
        let raw = gfx.egui_state.take_egui_input(&gfx.window);
        let adapter = gfx.ctx.adapter_name();
        let egui_ctx = gfx.egui_ctx.clone();
        let output = egui_ctx.run_ui(raw, |ui| {
            egui::Panel::right("panel").exact_size(PANEL_POINTS).resizable(false).show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| model.panel(ui, &adapter));
            });
        });
        // When egui wants its next frame by itself (an animation, a tooltip's delay).
        gfx.egui_repaint_at = output
            .viewport_output
            .get(&egui::ViewportId::ROOT)
            .and_then(|v| Instant::now().checked_add(v.repaint_delay));
        gfx.egui_state.handle_platform_output(&gfx.window, output.platform_output);
        // egui sets the pointer's look over its panel; over the 3D view it is ours (every input
        // that could change it draws a frame).
        if model.pointer.cursor.0 < model.pointer.camera.view.x + model.pointer.camera.view.width {
            gfx.window.set_cursor(model.cursor_icon());
        }
        let jobs = egui_ctx.tessellate(output.shapes, output.pixels_per_point);
        for (id, deltas) in &output.textures_delta.set {
            for delta in deltas {
                gfx.panel_painter.set_texture(*id, delta);
            }
        }
        gfx.panel_painter.prepare(&jobs, [gfx.config.width, gfx.config.height], output.pixels_per_point);
        laps.lap("encode");
        let frame = draw::acquire(&gfx.surface, &gfx.ctx.device, &gfx.config);
        laps.lap("acquire");
        let size = (gfx.config.width, gfx.config.height);
        let normals = gfx.engine.normals().cloned();
        let mut offscreen = None;
        if let Some(frame) = &frame {
            let target = frame.texture.create_view(&Default::default());
            draw_frame(gfx, &mut encoder, &target, size, model, normals.as_ref(), colours);
        }
        if screenshot.is_some() && (frame.is_none() || !gfx.surface_copies) {
            // The same frame drawn once more where it can be copied from.
            let texture = draw::copyable_target(&gfx.ctx, "axdeform.view.screenshot", gfx.renderer.format(), size);
            let target = texture.create_view(&Default::default());
            draw_frame(gfx, &mut encoder, &target, size, model, normals.as_ref(), colours);
            offscreen = Some(texture);
        }
        let index = gfx.ctx.queue.submit([encoder.finish()]);
        gfx.in_flight = Some(index);
        laps.lap("submit");
        if let Some(path) = &screenshot {
            let texture = offscreen.as_ref().or(frame.as_ref().map(|f| &f.texture)).expect("one of them drawn");
            draw::write_png(&gfx.ctx, texture, path)?;
            log(
                json!({"screenshot": path, "generation": model.session.edit.generation, "camera": camera_json(&model.pointer.camera)}),
            );
        }
        if let Some(Capture::Mesh(path)) = &capture {
            let positions = gfx.engine.read_positions()?;
            let mesh = crate::mesh::Mesh {
                positions: positions
                    .iter()
                    .map(|p| DVec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2])))
                    .collect(),
                triangles: model.session.triangles.to_vec(),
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
            gfx.panel_painter.free_texture(*id);
        }
        settle(gfx, model)?;
        laps.lap("settle");
        if dragging {
            for (name, ms) in laps.taken {
                model.drag_phases.entry(name).or_default().push(ms);
            }
        }
        gfx.ctx.alive()?;
        Ok(())
    }
}

/// Time per phase of a frame.
struct Laps {
    last: Instant,
    taken: Vec<(&'static str, f64)>,
}

impl Laps {
    pub(super) fn lap(&mut self, name: &'static str) {
        let now = Instant::now();
        self.taken.push((name, (now - self.last).as_secs_f64() * 1e3));
        self.last = now;
    }
}
pub(super) fn draw_frame(
    gfx: &mut Graphics,
    encoder: &mut wgpu::CommandEncoder,
    target: &wgpu::TextureView,
    size: (u32, u32),
    model: &Model,
    normals: Option<&wgpu::Buffer>,
    colours: Colours,
) {
    let mut pass = gfx.renderer.encode(
        encoder,
        target,
        size,
        &model.pointer.camera,
        gfx.engine.positions(),
        normals,
        gfx.engine.region().unwrap_or(gfx.engine.flags()),
        colours,
    );
    pass.set_viewport(0.0, 0.0, size.0 as f32, size.1 as f32, 0.0, 1.0);
    gfx.panel_painter.encode(&mut pass);
}
