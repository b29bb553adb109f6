//! The viewer's orbit camera, in f64: what a pixel of the 3D view sees and where a world point
//! lands on screen. Picking, handle drags and the script's pixel drags all go through
//! [`Camera::project`] and [`Camera::ray`], so what the tests compute from the printed camera is
//! what the viewer did.

use glam::{DMat4, DVec3, DVec4};

use crate::frames::FrameTable;

/// The box a view frames: `points` (the rest mesh, or a box's two corners) and every posed
/// curve's samples; ±1 about the origin when there is nothing.
#[must_use]
pub fn framing_box<'a>(points: impl IntoIterator<Item = &'a DVec3>, tables: &'a [FrameTable]) -> (DVec3, DVec3) {
    let samples = tables.iter().flat_map(|t| t.samples.iter().map(|s| &s.position));
    crate::mesh::bbox(points.into_iter().chain(samples)).unwrap_or((DVec3::splat(-1.0), DVec3::splat(1.0)))
}

/// A rectangle of the window in physical pixels (origin top-left, y down).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// Left edge.
    pub x: f64,
    /// Top edge.
    pub y: f64,
    /// Width.
    pub width: f64,
    /// Height.
    pub height: f64,
}

/// Orbit camera: looks at `target` from `distance` along the direction given by `yaw` (about +Y)
/// and `pitch` (above the XZ plane), +Y up on screen, perspective with vertical field `fov_y`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// The point looked at.
    pub target: DVec3,
    /// Distance from the target to the eye.
    pub distance: f64,
    /// Angle about +Y (radians).
    pub yaw: f64,
    /// Angle above the XZ plane (radians).
    pub pitch: f64,
    /// Vertical field of view (radians).
    pub fov_y: f64,
    /// The part of the window the 3D view fills.
    pub view: Rect,
}

/// Radians of orbit per pixel of right drag.
pub const ORBIT_PER_PIXEL: f64 = 0.008;
/// Distance factor per wheel line (zoom in for positive lines).
pub const ZOOM_PER_LINE: f64 = 0.9;

impl Camera {
    /// A camera framing the box (lo, hi) in `view`, seen from the front-right and a little above.
    #[must_use]
    pub fn framing(lo: DVec3, hi: DVec3, view: Rect) -> Self {
        let mut c = Self { target: DVec3::ZERO, distance: 1.0, yaw: 0.35, pitch: 0.3, fov_y: 40f64.to_radians(), view };
        c.frame_all(lo, hi);
        c
    }

    /// Keeps the direction, and centres and fits the box (lo, hi) in the view (key F).
    pub fn frame_all(&mut self, lo: DVec3, hi: DVec3) {
        self.target = (lo + hi) * 0.5;
        let radius = ((hi - lo).length() * 0.5).max(1e-9);
        let aspect = self.aspect();
        let half_fov = (self.fov_y * 0.5).min((aspect * (self.fov_y * 0.5).tan()).atan());
        self.distance = 1.1 * radius / half_fov.sin();
    }

    #[must_use]
    /// Width over height of the view.
    pub fn aspect(&self) -> f64 {
        self.view.width.max(1.0) / self.view.height.max(1.0)
    }

    /// Unit vector from the target towards the eye.
    #[must_use]
    pub fn back(&self) -> DVec3 {
        DVec3::new(self.pitch.cos() * self.yaw.sin(), self.pitch.sin(), self.pitch.cos() * self.yaw.cos())
    }

    #[must_use]
    /// The eye's position.
    pub fn eye(&self) -> DVec3 {
        self.target + self.back() * self.distance
    }

    /// Screen right and screen up as world directions (unit, orthogonal to the view direction).
    #[must_use]
    pub fn right_up(&self) -> (DVec3, DVec3) {
        let right = DVec3::Y.cross(self.back()).normalize();
        (right, self.back().cross(right))
    }

    /// Near and far planes around the target, wide enough for anything near the framed box.
    #[must_use]
    pub fn near_far(&self) -> (f64, f64) {
        (self.distance * 0.01, self.distance * 100.0)
    }

    /// Clip from world: right-handed, depth 0..1 (wgpu's convention), in f64 (glam's camera
    /// helpers are f32 only).
    #[must_use]
    pub fn view_proj(&self) -> DMat4 {
        let (near, far) = self.near_far();
        let (s, u) = self.right_up();
        let f = -self.back();
        let eye = self.eye();
        let view = DMat4::from_cols(
            DVec4::new(s.x, u.x, -f.x, 0.0),
            DVec4::new(s.y, u.y, -f.y, 0.0),
            DVec4::new(s.z, u.z, -f.z, 0.0),
            DVec4::new(-s.dot(eye), -u.dot(eye), f.dot(eye), 1.0),
        );
        let focal = 1.0 / (self.fov_y * 0.5).tan();
        let proj = DMat4::from_cols(
            DVec4::new(focal / self.aspect(), 0.0, 0.0, 0.0),
            DVec4::new(0.0, focal, 0.0, 0.0),
            DVec4::new(0.0, 0.0, far / (near - far), -1.0),
            DVec4::new(0.0, 0.0, near * far / (near - far), 0.0),
        );
        proj * view
    }

    /// Window pixel (x, y) and depth (0 at the near plane, 1 at the far) of a world point, or
    /// `None` behind the eye.
    #[must_use]
    pub fn project(&self, p: DVec3) -> Option<(f64, f64, f64)> {
        let clip = self.view_proj() * DVec4::new(p.x, p.y, p.z, 1.0);
        if clip.w <= 0.0 {
            return None;
        }
        let ndc = clip.truncate() / clip.w;
        Some((
            self.view.x + (ndc.x + 1.0) * 0.5 * self.view.width,
            self.view.y + (1.0 - ndc.y) * 0.5 * self.view.height,
            ndc.z,
        ))
    }

    /// The ray from the eye through window pixel (x, y): origin and unit direction.
    #[must_use]
    pub fn ray(&self, x: f64, y: f64) -> (DVec3, DVec3) {
        let ndc_x = (x - self.view.x) / self.view.width * 2.0 - 1.0;
        let ndc_y = 1.0 - (y - self.view.y) / self.view.height * 2.0;
        let (right, up) = self.right_up();
        let tan = (self.fov_y * 0.5).tan();
        let dir = (-self.back() + right * (ndc_x * tan * self.aspect()) + up * (ndc_y * tan)).normalize();
        (self.eye(), dir)
    }

    /// Where the ray through pixel (x, y) meets the screen-parallel plane through `anchor`.
    #[must_use]
    pub fn on_plane_through(&self, anchor: DVec3, x: f64, y: f64) -> DVec3 {
        let (origin, dir) = self.ray(x, y);
        let normal = self.back();
        let denom = dir.dot(normal);
        // The plane faces the eye, so every ray through the view meets it (denom < 0).
        let s = (anchor - origin).dot(normal) / denom.min(-1e-12);
        origin + dir * s
    }

    /// The world motion of a point at `anchor` dragged on screen from pixel `from` to `to`, in
    /// the screen-parallel plane through it (docs/design.md §9).
    #[must_use]
    pub fn drag_in_plane(&self, anchor: DVec3, from: (f64, f64), to: (f64, f64)) -> DVec3 {
        self.on_plane_through(anchor, to.0, to.1) - self.on_plane_through(anchor, from.0, from.1)
    }

    /// Orbit by a right drag of (dx, dy) pixels (pitch kept off the poles).
    pub fn orbit(&mut self, dx: f64, dy: f64) {
        self.yaw -= dx * ORBIT_PER_PIXEL;
        self.pitch = (self.pitch + dy * ORBIT_PER_PIXEL).clamp(-1.55, 1.55);
    }

    /// Pan by a middle (or shift + right) drag: the target moves so the point under the cursor
    /// stays under it.
    pub fn pan(&mut self, from: (f64, f64), to: (f64, f64)) {
        self.target -= self.drag_in_plane(self.target, from, to);
    }

    /// Zoom by wheel lines (positive: closer).
    pub fn zoom(&mut self, lines: f64) {
        self.distance = (self.distance * ZOOM_PER_LINE.powf(lines)).max(1e-9);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam() -> Camera {
        let view = Rect { x: 0.0, y: 0.0, width: 800.0, height: 600.0 };
        Camera::framing(DVec3::new(-1.0, -0.5, -0.2), DVec3::new(3.0, 0.5, 0.2), view)
    }

    #[test]
    fn the_target_projects_to_the_view_centre_and_rays_come_back_to_points() {
        let c = cam();
        let (x, y, _) = c.project(c.target).unwrap();
        assert!((x - 400.0).abs() < 1e-9 && (y - 300.0).abs() < 1e-9, "{x} {y}");
        let p = DVec3::new(2.5, 0.3, -0.1);
        let (px, py, _) = c.project(p).unwrap();
        let (o, d) = c.ray(px, py);
        let off = (p - o) - d * (p - o).dot(d);
        assert!(off.length() < 1e-9, "{off:?}");
    }

    #[test]
    fn a_plane_drag_moves_the_projection_by_the_pixels_and_stays_at_depth() {
        let c = cam();
        let p = DVec3::new(1.0, 0.2, 0.1);
        let (x, y, _) = c.project(p).unwrap();
        let moved = p + c.drag_in_plane(p, (x, y), (x + 120.0, y - 60.0));
        let (mx, my, _) = c.project(moved).unwrap();
        assert!((mx - x - 120.0).abs() < 1e-6 && (my - y + 60.0).abs() < 1e-6, "{mx} {my}");
        assert!((moved - p).dot(c.back()).abs() < 1e-12);
        // A pixel at the point's depth is 2·d·tan(fov/2)/height of world.
        let depth = (p - c.eye()).dot(-c.back());
        let per_pixel = 2.0 * depth * (c.fov_y * 0.5).tan() / 600.0;
        assert!(((moved - p).length() - per_pixel * (120f64.hypot(60.0))).abs() < 1e-9);
    }

    #[test]
    fn frame_all_fits_the_box_corners_in_the_view() {
        let c = cam();
        for i in 0..8 {
            let corner = DVec3::new(
                if i & 1 == 0 { -1.0 } else { 3.0 },
                if i & 2 == 0 { -0.5 } else { 0.5 },
                if i & 4 == 0 { -0.2 } else { 0.2 },
            );
            let (x, y, _) = c.project(corner).unwrap();
            assert!((0.0..=800.0).contains(&x) && (0.0..=600.0).contains(&y), "{corner:?} at {x} {y}");
        }
    }
}
