//! Handles as the window shows them — an LCF gizmo each (lx, ly, lz arrows, a twist ring in the
//! normal plane, a square at the origin; `render::handle_lines`) — and what a pixel grabs:
//! the origin, the lz arrow's tip, or the ring, within a few pixels, nearest first.

use glam::DVec3;

use super::camera::Camera;
use super::edit::{Edit, Part};
use crate::frames::FrameTable;
use crate::render::Line;

/// How near (pixels) the cursor must be to an origin or arrow tip to grab it.
pub const GRAB_POINT_PIXELS: f64 = 10.0;
/// How near (pixels) the cursor must be to a ring to grab it.
pub const GRAB_RING_PIXELS: f64 = 6.0;
/// How near (pixels) the cursor must be to a curve for A to add a handle there.
pub const CURVE_PIXELS: f64 = 12.0;
/// Ring points drawn and tested.
const RING: usize = 48;
/// The ring's radius and the square's half side, in gizmo sizes (as `render::handle_lines`).
pub const RING_RADIUS: f64 = 0.6;

/// A handle's gizmo in world space.
#[derive(Clone, Copy, Debug)]
pub struct Gizmo {
    /// The handle's origin c(t).
    pub origin: DVec3,
    /// lx.
    pub x: DVec3,
    /// ly.
    pub y: DVec3,
    /// lz.
    pub z: DVec3,
    /// Arrow length (world).
    pub size: f64,
}

impl Gizmo {
    #[must_use]
    /// The gizmo of curve `c`'s handle `h` with arrows `size` long.
    pub fn of(edit: &Edit, c: usize, h: usize, size: f64) -> Self {
        let l = edit.lcf(c, h);
        Self { origin: l.origin, x: l.frame.x, y: l.frame.y, z: l.frame.z, size }
    }

    /// The tip of the lz arrow (what a tangent drag grabs).
    #[must_use]
    pub fn tip(&self) -> DVec3 {
        self.origin + self.z * self.size
    }

    #[must_use]
    /// Point `i` of the twist ring's polyline.
    pub fn ring_point(&self, i: usize) -> DVec3 {
        let a = std::f64::consts::TAU * i as f64 / RING as f64;
        self.origin + (self.x * a.cos() + self.y * a.sin()) * (RING_RADIUS * self.size)
    }
}

fn point_distance(a: (f64, f64), b: (f64, f64)) -> f64 {
    (a.0 - b.0).hypot(a.1 - b.1)
}

fn segment_distance(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let s = if len2 > 0.0 { (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
    point_distance(p, (a.0 + s * dx, a.1 + s * dy))
}

fn screen(camera: &Camera, p: DVec3) -> Option<(f64, f64)> {
    camera.project(p).map(|(x, y, _)| (x, y))
}

/// The gizmo part under pixel `at`: origins and tips first (within [`GRAB_POINT_PIXELS`]), then
/// rings (within [`GRAB_RING_PIXELS`]), nearest first; the selected handle wins ties.
#[must_use]
pub fn pick(edit: &Edit, camera: &Camera, size: f64, at: (f64, f64)) -> Option<(usize, usize, Part)> {
    let mut best: Option<(f64, (usize, usize, Part))> = None;
    let mut consider = |d: f64, limit: f64, rank: f64, hit: (usize, usize, Part)| {
        if d <= limit {
            // Points outrank rings: a ring hit only counts where no point is near.
            let score = rank * 1000.0 + d;
            if best.is_none_or(|b| score < b.0) {
                best = Some((score, hit));
            }
        }
    };
    for (c, h) in edit.handles() {
        let g = Gizmo::of(edit, c, h, size);
        let bonus = if edit.selected == Some((c, h)) { -0.5 } else { 0.0 };
        if let Some(o) = screen(camera, g.origin) {
            consider(point_distance(at, o) + bonus, GRAB_POINT_PIXELS, 0.0, (c, h, Part::Origin));
        }
        if let Some(t) = screen(camera, g.tip()) {
            consider(point_distance(at, t) + bonus, GRAB_POINT_PIXELS, 0.0, (c, h, Part::Tangent));
        }
        for i in 0..RING {
            if let (Some(a), Some(b)) = (screen(camera, g.ring_point(i)), screen(camera, g.ring_point(i + 1))) {
                consider(segment_distance(at, a, b) + bonus, GRAB_RING_PIXELS, 1.0, (c, h, Part::Twist));
            }
        }
    }
    best.map(|b| b.1)
}

/// Where a script presses to grab a part (docs/design.md §9: "at the part's current screen
/// position"): the origin, the arrow's tip, or the ring point that picks as this ring and lies
/// farthest on screen from the origin and the tip.
#[must_use]
pub fn part_pixel(edit: &Edit, camera: &Camera, size: f64, c: usize, h: usize, part: Part) -> Option<(f64, f64)> {
    let g = Gizmo::of(edit, c, h, size);
    match part {
        Part::Origin => screen(camera, g.origin),
        Part::Tangent => screen(camera, g.tip()),
        Part::Twist => {
            let (o, t) = (screen(camera, g.origin)?, screen(camera, g.tip())?);
            (0..RING)
                .filter_map(|i| screen(camera, g.ring_point(i)))
                .map(|p| (point_distance(p, o).min(point_distance(p, t)), p))
                .filter(|(_, p)| pick(edit, camera, size, *p) == Some((c, h, Part::Twist)))
                .max_by(|a, b| a.0.total_cmp(&b.0))
                .map(|(_, p)| p)
        }
    }
}

/// The point of a curve under pixel `at` (within [`CURVE_PIXELS`]): (curve, t), t refined on
/// the nearest sample segment on screen.
#[must_use]
pub fn curve_at(tables: &[FrameTable], camera: &Camera, at: (f64, f64)) -> Option<(usize, f64)> {
    let mut best: Option<(f64, usize, f64)> = None;
    for (c, table) in tables.iter().enumerate() {
        let n = table.samples.len();
        let points: Vec<Option<(f64, f64)>> = table.samples.iter().map(|s| screen(camera, s.position)).collect();
        for k in 0..n - 1 {
            let (Some(a), Some(b)) = (points[k], points[k + 1]) else { continue };
            let d = segment_distance(at, a, b);
            if d <= CURVE_PIXELS && best.is_none_or(|x| d < x.0) {
                let (dx, dy) = (b.0 - a.0, b.1 - a.1);
                let len2 = dx * dx + dy * dy;
                let s = if len2 > 0.0 { (((at.0 - a.0) * dx + (at.1 - a.1) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
                best = Some((d, c, (k as f64 + s) / (n - 1) as f64));
            }
        }
    }
    best.map(|b| (b.1, b.2))
}

/// The lines of every curve (dark polyline) and every handle's gizmo, the selected one marked.
#[must_use]
pub fn scene_lines(edit: &Edit, size: f64) -> Vec<Line> {
    let mut lines = Vec::new();
    for table in &edit.tables {
        for w in table.samples.windows(2) {
            lines.push(Line { a: w[0].position, b: w[1].position, color: [0.1, 0.1, 0.1] });
        }
    }
    for (c, h) in edit.handles() {
        let t = edit.rig.curves[c].handles[h].t;
        lines.extend(crate::render::handle_lines(&edit.tables[c], t, size));
        if edit.selected == Some((c, h)) {
            let g = Gizmo::of(edit, c, h, size);
            lines.extend(super::draw::highlight(g.origin, g.x, g.y, size));
        }
    }
    lines
}
