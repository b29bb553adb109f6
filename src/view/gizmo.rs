//! Handles as the window shows them — an LCF gizmo each (lx, ly, lz arrows, a twist ring in the
//! normal plane, a square at the origin; `render::handle_lines`) — and what a pixel grabs:
//! the origin, the lz arrow's tip, or the ring, within a few logical pixels, the handle in
//! front first.

use glam::DVec3;

use super::camera::Camera;
use super::edit::{Edit, Part};
use crate::frames::FrameTable;
use crate::render::Line;

/// How near (logical pixels) the cursor must be to an origin or arrow tip to grab it.
pub const GRAB_POINT_PIXELS: f64 = 10.0;
/// How near (logical pixels) the cursor must be to a ring to grab it.
pub const GRAB_RING_PIXELS: f64 = 6.0;
/// How near (logical pixels) the cursor must be to a curve for A to add a handle there.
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

/// The gizmo part under pixel `at` (physical pixels; `scale` physical pixels to a logical one,
/// the window's scale factor). A part is within reach when it lies within [`GRAB_POINT_PIXELS`]
/// (origins, tips) or [`GRAB_RING_PIXELS`] (rings) logical pixels of `at`. Of the parts within
/// reach, those nearest the eye win — every part within half a gizmo of the front-most one along
/// the view, so a handle in front beats one behind it wherever they overlap on screen, while
/// handles side by side are told apart by the cursor — and among those, points outrank rings,
/// then the nearest on screen (the selected handle winning ties).
#[must_use]
pub fn pick(edit: &Edit, camera: &Camera, size: f64, at: (f64, f64), scale: f64) -> Option<(usize, usize, Part)> {
    struct Candidate {
        depth: f64,
        rank: f64,
        pixels: f64,
        hit: (usize, usize, Part),
    }
    let eye = camera.eye();
    let forward = -camera.back();
    let mut within = Vec::new();
    // A handle's parts all stand at its origin's depth: its ring never hides its own origin.
    let mut consider = |origin: DVec3, pixels: f64, limit: f64, rank: f64, hit: (usize, usize, Part)| {
        if pixels <= limit * scale {
            within.push(Candidate { depth: (origin - eye).dot(forward), rank, pixels, hit });
        }
    };
    for (c, h) in edit.handles() {
        let g = Gizmo::of(edit, c, h, size);
        // In logical pixels from here on, less a half-pixel edge for the selected handle.
        let bonus = if edit.selected == Some((c, h)) { -0.5 * scale } else { 0.0 };
        if let Some(o) = screen(camera, g.origin) {
            consider(g.origin, point_distance(at, o) + bonus, GRAB_POINT_PIXELS, 0.0, (c, h, Part::Origin));
        }
        if let Some(t) = screen(camera, g.tip()) {
            consider(g.origin, point_distance(at, t) + bonus, GRAB_POINT_PIXELS, 0.0, (c, h, Part::Tangent));
        }
        // A ring's nearest segment on screen stands for it.
        let ring = (0..RING)
            .filter_map(|i| {
                Some(segment_distance(at, screen(camera, g.ring_point(i))?, screen(camera, g.ring_point(i + 1))?))
            })
            .reduce(f64::min);
        if let Some(d) = ring {
            consider(g.origin, d + bonus, GRAB_RING_PIXELS, 1.0, (c, h, Part::Twist));
        }
    }
    let front = within.iter().map(|k| k.depth).reduce(f64::min)?;
    within
        .into_iter()
        .filter(|k| k.depth <= front + 0.5 * size)
        .min_by(|a, b| (a.rank, a.pixels).partial_cmp(&(b.rank, b.pixels)).unwrap_or(std::cmp::Ordering::Equal))
        .map(|k| k.hit)
}

/// Where a script presses to grab a part (docs/design.md §9: "at the part's current screen
/// position"): the origin, the arrow's tip, or the ring point that picks as this ring and lies
/// farthest on screen from the origin and the tip.
#[must_use]
pub fn part_pixel(
    edit: &Edit,
    camera: &Camera,
    size: f64,
    c: usize,
    h: usize,
    part: Part,
    scale: f64,
) -> Option<(f64, f64)> {
    let g = Gizmo::of(edit, c, h, size);
    match part {
        Part::Origin => screen(camera, g.origin),
        Part::Tangent => screen(camera, g.tip()),
        Part::Twist => {
            let (o, t) = (screen(camera, g.origin)?, screen(camera, g.tip())?);
            (0..RING)
                .filter_map(|i| screen(camera, g.ring_point(i)))
                .map(|p| (point_distance(p, o).min(point_distance(p, t)), p))
                .filter(|(_, p)| pick(edit, camera, size, *p, scale) == Some((c, h, Part::Twist)))
                .max_by(|a, b| a.0.total_cmp(&b.0))
                .map(|(_, p)| p)
        }
    }
}

/// The point of a curve under pixel `at` (within [`CURVE_PIXELS`] logical pixels, `scale`
/// physical pixels each): (curve, t), t refined on the nearest sample segment on screen.
#[must_use]
pub fn curve_at(tables: &[FrameTable], camera: &Camera, at: (f64, f64), scale: f64) -> Option<(usize, f64)> {
    let mut best: Option<(f64, usize, f64)> = None;
    for (c, table) in tables.iter().enumerate() {
        let n = table.samples.len();
        let points: Vec<Option<(f64, f64)>> = table.samples.iter().map(|s| screen(camera, s.position)).collect();
        for k in 0..n - 1 {
            let (Some(a), Some(b)) = (points[k], points[k + 1]) else { continue };
            let d = segment_distance(at, a, b);
            if d <= CURVE_PIXELS * scale && best.is_none_or(|x| d < x.0) {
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

/// The lines that mark the part under the cursor (drawn wider, over the gizmos): the origin's
/// square, the lz arrow, or the whole ring.
#[must_use]
pub fn hover_lines(edit: &Edit, size: f64, (c, h, part): (usize, usize, Part)) -> Vec<Line> {
    const HOVER: [f32; 3] = [0.0, 0.75, 1.0];
    let g = Gizmo::of(edit, c, h, size);
    match part {
        Part::Origin => crate::render::square_lines(g.origin, g.x, g.y, 0.12 * size, HOVER),
        Part::Tangent => vec![Line { a: g.origin, b: g.tip(), color: HOVER }],
        Part::Twist => (0..RING).map(|i| Line { a: g.ring_point(i), b: g.ring_point(i + 1), color: HOVER }).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::BoundScene;
    use crate::view::camera::Rect;

    /// A straight rod along x with default handles at t = 0.5 and 1 (origins x = 2.5 and 5).
    fn rod() -> (BoundScene, Edit) {
        let rig = crate::pose::parse_rig(
            std::path::Path::new("t.json"),
            r#"{"version":1,"curves":[{"name":"rod","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0],[5,0,0]],
                "twist":{"keys":[{"t":0.5,"degrees":0},{"t":1,"degrees":0}]}}]}"#,
        )
        .unwrap();
        let scene = BoundScene::bind(rig, crate::shapes::tube(0.0, 5.0, 0.2, 40, 8).positions).unwrap();
        let edit = Edit::new(&scene).unwrap();
        (scene, edit)
    }

    fn camera(yaw: f64, pitch: f64) -> Camera {
        let view = Rect { x: 0.0, y: 0.0, width: 800.0, height: 600.0 };
        let mut c = Camera::framing(DVec3::new(0.0, -0.3, -0.3), DVec3::new(5.0, 0.3, 0.3), view);
        (c.yaw, c.pitch, c.target) = (yaw, pitch, DVec3::new(2.5, 0.0, 0.0));
        c
    }

    fn origin_pixel(edit: &Edit, camera: &Camera, h: usize) -> (f64, f64) {
        screen(camera, edit.lcf(0, h).origin).unwrap()
    }

    #[test]
    fn the_handle_in_front_wins_where_two_overlap_on_screen() {
        let (_, edit) = rod();
        let ts: Vec<f64> = edit.rig.curves[0].handles.iter().map(|h| h.t).collect();
        assert_eq!(ts, vec![0.5, 1.0]);
        // Looking down the rod from beyond its end: handle 1 (x = 5) is in front of handle 0.
        let cam = camera(std::f64::consts::FRAC_PI_2, 0.012);
        let (back, front) = (origin_pixel(&edit, &cam, 0), origin_pixel(&edit, &cam, 1));
        let apart = point_distance(back, front);
        assert!(apart > 2.0 && apart < 0.8 * GRAB_POINT_PIXELS, "the origins are {apart} px apart");
        // The cursor right on the one behind still grabs the one in front, from either side.
        assert_eq!(pick(&edit, &cam, 0.5, back, 1.0), Some((0, 1, Part::Origin)));
        assert_eq!(pick(&edit, &cam, 0.5, front, 1.0), Some((0, 1, Part::Origin)));
        // Turned round (looking from before the rod's start), handle 0 is in front: the cursor
        // on handle 1's origin grabs a part of handle 0 (its origin or, pointing away along the
        // view, its arrow's tip).
        let cam = camera(-std::f64::consts::FRAC_PI_2, 0.012);
        let behind = origin_pixel(&edit, &cam, 1);
        assert!(
            matches!(pick(&edit, &cam, 0.5, behind, 1.0), Some((0, 0, _))),
            "{:?}",
            pick(&edit, &cam, 0.5, behind, 1.0)
        );
    }

    #[test]
    fn handles_side_by_side_are_told_apart_by_the_cursor_and_reach_is_in_logical_pixels() {
        let (_, edit) = rod();
        // From the side both handles stand at one depth: the one nearer the cursor wins.
        let cam = camera(0.0, 0.0);
        for h in 0..2 {
            let (x, y) = origin_pixel(&edit, &cam, h);
            assert_eq!(pick(&edit, &cam, 0.5, (x + 3.0, y), 1.0), Some((0, h, Part::Origin)));
        }
        // 15 px off an origin (and off its ring, which from the side is a vertical stroke
        // through it): out of reach at scale 1, within reach at scale 2 (7.5 logical px).
        let (x, y) = origin_pixel(&edit, &cam, 0);
        let at = (x + 15.0, y);
        assert_eq!(pick(&edit, &cam, 0.5, at, 1.0), None);
        assert_eq!(pick(&edit, &cam, 0.5, at, 2.0), Some((0, 0, Part::Origin)));
        // A curve under the cursor for A: 20 px off the rod is out of reach at 1, within at 2.
        let below = (x + 40.0, y + 20.0);
        assert!(curve_at(&edit.tables, &cam, below, 1.0).is_none());
        assert!(curve_at(&edit.tables, &cam, below, 2.0).is_some());
    }
}
