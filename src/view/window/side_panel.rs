//! The side panel (egui): the adapter and frame time, the selected handle's fields, each
//! curve's settings, the detection and "stop at contact" toggles, undo / redo / save. Edits made
//! here go through the same `Edit` as drags (one undo step per dragged number).

use glam::DVec3;

use super::Model;
use super::session_log::median;
use crate::frames::{FrameMethod, Interpolation};
use crate::rig::{Solve, Turn};
use crate::view::script::Chord;

impl Model {
    /// The side panel (egui).
    pub(super) fn panel(&mut self, ui: &mut egui::Ui, adapter: &str) {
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
        if self.weighing() {
            ui.label("contact: weighing the step…");
        } else if let (true, Some(p)) = (self.prevent_on, &self.prevented) {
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

    pub(super) fn selected_panel(&mut self, ui: &mut egui::Ui) {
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

    pub(super) fn panel_edit(
        &mut self,
        c: usize,
        h: usize,
        what: u8,
        t: f64,
        position: DVec3,
        tangent: DVec3,
        twist: f64,
    ) {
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

    pub(super) fn curves_panel(&mut self, ui: &mut egui::Ui) {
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
