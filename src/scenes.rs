//! The embedded scenes: the thesis's deformations (§3.7, [`demo_scenes`]) and its
//! self-intersection experiments (§4.6, [`detection_scenes`]), used by `axdeform demo`, the web
//! page's scene list, and scored against the exact oracle by the test suite.
//!
//! Every pose lies in the XZ plane, so the default normal projection (up +Y) is never singular.

use glam::DVec3;

use crate::mesh::Mesh;
use crate::shapes;

/// One scene: a rest mesh, a rig, and whether its pose truly intersects.
pub struct Scene {
    /// The scene's name.
    pub name: &'static str,
    /// The thesis figure it recreates.
    pub figure: &'static str,
    /// The rest mesh.
    pub mesh: Mesh,
    /// Its rig, as JSON.
    pub rig_json: String,
    /// True when the posed surface runs into itself (the oracle must agree).
    pub intersecting: bool,
}

/// `n` points of the path `f` over arc length [0, length], as a JSON array.
fn path(n: usize, length: f64, f: impl Fn(f64) -> DVec3) -> String {
    let pts: Vec<String> = (0..n)
        .map(|i| {
            let p = f(length * i as f64 / (n - 1) as f64);
            format!("[{:.6},{:.6},{:.6}]", p.x, p.y, p.z)
        })
        .collect();
    format!("[{}]", pts.join(","))
}

/// A curve entry: straight rest axis from `from` along +X, posed through `pose`.
fn curve(name: &str, from: DVec3, length: f64, n: usize, pose: impl Fn(f64) -> DVec3, extra: &str) -> String {
    format!(
        r#"{{"name":"{name}","through_points":{},"pose":{{"through_points":{}}}{extra}}}"#,
        path(n, length, |s| from + DVec3::X * s),
        path(n, length, pose),
    )
}

fn rig(curves: &[String]) -> String {
    format!(r#"{{"version":1,"curves":[{}]}}"#, curves.join(","))
}

/// A U in the XZ plane: a leg along +X, a half circle of `bend` radius, a leg back; the point at
/// arc length s of a path `length` long.
pub fn u_path(length: f64, bend: f64) -> impl Fn(f64) -> DVec3 {
    let leg = 0.5 * (length - std::f64::consts::PI * bend);
    move |s| {
        if s <= leg {
            DVec3::new(s, 0.0, 0.0)
        } else if s <= leg + std::f64::consts::PI * bend {
            let a = (s - leg) / bend;
            DVec3::new(leg + bend * a.sin(), 0.0, bend * (1.0 - a.cos()))
        } else {
            DVec3::new(leg - (s - leg - std::f64::consts::PI * bend), 0.0, 2.0 * bend)
        }
    }
}

/// The detection scenes.
#[must_use]
pub fn detection_scenes() -> Vec<Scene> {
    let rod = |length: f64, radius: f64| shapes::tube(0.0, length, radius, (length * 30.0) as usize, 20);
    // Ring: a rod 1.1 turns long wound on a slowly widening circle, so its ends overlap.
    let (ring_radius, turns) = (1.0, 1.1);
    let ring_length = std::f64::consts::TAU * ring_radius * turns;
    let ring_pose = move |s: f64| {
        let a = s / ring_radius;
        let r = ring_radius + 0.12 * s / ring_length;
        DVec3::new(r * a.sin(), 0.0, ring_radius - r * a.cos())
    };
    // Two fingers side by side; the second bends down so its tip enters the first.
    let mut fingers = shapes::tube(0.0, 3.0, 0.3, 90, 20);
    fingers.append(&shapes::tube(0.0, 3.0, 0.3, 90, 20), |p| p + DVec3::new(0.0, 0.0, 1.0));
    let finger_bend = |s: f64| {
        // Straight to x = 1.2, then curving down towards the first finger.
        if s <= 1.2 {
            DVec3::new(s, 0.0, 1.0)
        } else {
            let a = (s - 1.2) / 1.8;
            DVec3::new(1.2 + 1.8 * (a * 0.9).sin() / 0.9, 0.0, 1.0 - 0.75 * a * a)
        }
    };
    let (hand, hand_rig) = hand();
    vec![
        Scene {
            name: "u_rod_tight",
            figure: "Fig 28",
            mesh: rod(6.0, 0.3),
            rig_json: rig(&[curve("axis", DVec3::ZERO, 6.0, 25, u_path(6.0, 0.22), "")]),
            intersecting: true,
        },
        Scene {
            name: "u_rod_gentle",
            figure: "Fig 28",
            mesh: rod(6.0, 0.3),
            rig_json: rig(&[curve("axis", DVec3::ZERO, 6.0, 25, u_path(6.0, 1.0), "")]),
            intersecting: false,
        },
        Scene {
            name: "s_rod_fold",
            figure: "Fig 29",
            mesh: shapes::tube(0.0, 4.0, 0.45, 120, 24),
            rig_json: r#"{"version":1,"curves":[{"name":"axis",
  "through_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0]],
  "pose":{"through_points":[[0,0,0],[1.2,0,0],[1.55,0,0.5],[1.2,0,1.0],[2.4,0,1.1]]}}]}"#
                .to_owned(),
            intersecting: true,
        },
        Scene {
            name: "ring_ends",
            figure: "Fig 31",
            mesh: rod(ring_length, 0.25),
            rig_json: rig(&[curve("axis", DVec3::ZERO, ring_length, 40, ring_pose, "")]),
            intersecting: true,
        },
        Scene {
            name: "twisted_ribbon",
            figure: "Fig 9",
            mesh: shapes::ribbon(0.0, 4.0, 0.6, 160, 9),
            rig_json: r#"{"version":1,"curves":[{"name":"axis",
  "control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0]],
  "twist":{"interpolation":"cosine","keys":[{"t":0,"degrees":0},{"t":0.5,"degrees":180},{"t":1,"degrees":0}]}}]}"#
                .to_owned(),
            intersecting: false,
        },
        Scene {
            name: "finger_rods",
            figure: "Fig 30",
            mesh: fingers,
            rig_json: rig(&[
                curve("finger0", DVec3::ZERO, 3.0, 7, |s| DVec3::new(s, 0.0, 0.0), ""),
                curve("finger1", DVec3::new(0.0, 0.0, 1.0), 3.0, 13, finger_bend, ""),
            ]),
            intersecting: true,
        },
        Scene {
            name: "clean_ring",
            figure: "§3.6.2",
            mesh: shapes::torus(2.0, 0.35, 192, 16),
            rig_json: r#"{"version":1,"curves":[{"name":"ring","closed":true,
  "through_points":[[2,0,0],[1.414,0,1.414],[0,0,2],[-1.414,0,1.414],[-2,0,0],[-1.414,0,-1.414],[0,0,-2],[1.414,0,-1.414]],
  "pose":{"through_points":[[2.2,0,0],[1.414,0.5,1.414],[0,0,1.8],[-1.414,-0.5,1.414],[-2.2,0,0],[-1.414,0.5,-1.414],[0,0,-1.8],[1.414,-0.5,-1.414]]},
  "twist":{"interpolation":"cubic","keys":[{"t":0,"degrees":0},{"t":0.5,"degrees":180}]}}]}"#
                .to_owned(),
            intersecting: false,
        },
        Scene { name: "hand", figure: "Fig 30", mesh: hand, rig_json: hand_rig, intersecting: true },
    ]
}

/// A hand-like scene: a palm across Z with four fingers along +X, each finger a child curve of
/// the palm; the third finger bends sideways into the fourth. The finger curves start a little
/// past the finger meshes' roots so the palm's rim binds to the palm, not to a finger.
fn hand() -> (Mesh, String) {
    // The palm: a tube along X turned to lie along Z (a rotation, so faces stay outward).
    let palm = shapes::tube(0.0, 1.6, 0.3, 48, 24);
    let mut mesh = Mesh {
        positions: palm.positions.iter().map(|p| DVec3::new(-p.z, p.y, p.x - 0.8)).collect(),
        triangles: palm.triangles,
    };
    let mut curves =
        vec![format!(r#"{{"name":"palm","through_points":{}}}"#, path(5, 1.6, |s| DVec3::new(0.0, 0.0, s - 0.8)))];
    for i in 0..4 {
        let z = -0.6 + 0.4 * i as f64;
        mesh.append(&shapes::tube(0.45, 2.0, 0.14, 62, 16), |p| p + DVec3::new(0.0, 0.0, z));
        let bend = if i == 2 { 0.4 } else { 0.0 };
        let pose = move |s: f64| {
            let a = s / 1.4;
            DVec3::new(0.6 + s - 0.1 * bend * a * a, 0.0, z + bend * a * a)
        };
        curves.push(curve(
            &format!("finger{i}"),
            DVec3::new(0.6, 0.0, z),
            1.4,
            6,
            pose,
            r#","parent":{"curve":"palm"}"#,
        ));
    }
    (mesh, rig(&curves))
}

/// A stadium in the XZ plane (two legs 2·`bend` apart joined by half circles of `bend` radius),
/// `length` around, starting at its rightmost point heading +Z like the rest circle of
/// [`shapes::torus`].
fn stadium_path(length: f64, bend: f64) -> impl Fn(f64) -> DVec3 {
    use std::f64::consts::{FRAC_PI_2, PI};
    let leg = 0.5 * (length - 2.0 * PI * bend);
    let arc = move |centre_x: f64, phi: f64| DVec3::new(centre_x + bend * phi.cos(), 0.0, bend * phi.sin());
    move |s| {
        let quarter = FRAC_PI_2 * bend;
        if s <= quarter {
            arc(0.5 * leg, s / bend)
        } else if s <= quarter + leg {
            DVec3::new(0.5 * leg - (s - quarter), 0.0, bend)
        } else if s <= 3.0 * quarter + leg {
            arc(-0.5 * leg, FRAC_PI_2 + (s - quarter - leg) / bend)
        } else if s <= 3.0 * quarter + 2.0 * leg {
            DVec3::new(-0.5 * leg + (s - 3.0 * quarter - leg), 0.0, -bend)
        } else {
            arc(0.5 * leg, 1.5 * PI + (s - 3.0 * quarter - 2.0 * leg) / bend)
        }
    }
}

/// An elbow in the XZ plane: a leg along +X, a quarter circle of `bend` radius, a leg along +Z.
fn elbow_path(length: f64, bend: f64) -> impl Fn(f64) -> DVec3 {
    let leg = 0.5 * (length - std::f64::consts::FRAC_PI_2 * bend);
    move |s| {
        if s <= leg {
            DVec3::new(s, 0.0, 0.0)
        } else if s <= leg + std::f64::consts::FRAC_PI_2 * bend {
            let a = (s - leg) / bend;
            DVec3::new(leg + bend * a.sin(), 0.0, bend * (1.0 - a.cos()))
        } else {
            DVec3::new(leg + bend, 0.0, bend + (s - leg - std::f64::consts::FRAC_PI_2 * bend))
        }
    }
}

/// An S in the XZ plane: a leg along +X, a quarter circle of `bend` radius turning to +Z, a leg
/// of `middle` along +Z, a quarter circle turning back to +X, a leg along +X (two opposite turns,
/// each folding its own inner side).
fn s_path(length: f64, bend: f64, middle: f64) -> impl Fn(f64) -> DVec3 {
    use std::f64::consts::FRAC_PI_2;
    let arc = FRAC_PI_2 * bend;
    let leg = 0.5 * (length - middle - 2.0 * arc);
    move |s| {
        if s <= leg {
            DVec3::new(s, 0.0, 0.0)
        } else if s <= leg + arc {
            let a = (s - leg) / bend;
            DVec3::new(leg + bend * a.sin(), 0.0, bend * (1.0 - a.cos()))
        } else if s <= leg + arc + middle {
            DVec3::new(leg + bend, 0.0, bend + (s - leg - arc))
        } else if s <= leg + 2.0 * arc + middle {
            let a = (s - leg - arc - middle) / bend;
            DVec3::new(leg + 2.0 * bend - bend * a.cos(), 0.0, bend + middle + bend * a.sin())
        } else {
            DVec3::new(leg + 2.0 * bend + (s - leg - 2.0 * arc - middle), 0.0, 2.0 * bend + middle)
        }
    }
}

/// One scene of the fold sweep, with what it varies.
pub struct SweepScene {
    /// `shape  bend/r  density  method`.
    pub label: String,
    /// The scene.
    pub scene: Scene,
}

/// The sweep's rod radius r.
pub const SWEEP_RADIUS: f64 = 0.3;

/// The fold sweep's mesh densities: (name, rings per unit length, segments around).
const SWEEP_DENSITIES: [(&str, f64, usize); 3] = [("coarse", 10.0, 12), ("medium", 18.0, 16), ("fine", 28.0, 24)];

/// The fold sweep (issue: flags that hug the truth): a rod of radius r = 0.3 bent into a hairpin
/// (open curve, a U), bent into an elbow (open, a quarter turn: only the inner side folds, no
/// other part is reached), bent into an S (open, two opposite quarter turns) or pinched into a
/// stadium (closed curve, a torus), the bend radius from well under r to just over it (0.4, 0.6,
/// 0.8, 0.95, 1.15 r: below r the inner side folds and a U's or stadium's legs run into each
/// other; above, clean), three mesh densities, rotation-minimizing and normal-projection frames.
#[must_use]
pub fn fold_sweep() -> Vec<SweepScene> {
    sweep(&[0.4, 0.6, 0.8, 0.95, 1.15], &SWEEP_DENSITIES)
}

/// The tight-fold tube's radius (`tight_folds`).
pub const TIGHT_RADIUS: f64 = 0.1;

/// Tight folds at high density (issue: detection on tight folds, round two): a closed (capped)
/// tube of radius r = 0.1, 64 segments around, 1.2 long, bent into an S (two opposite quarter
/// turns, 0.3 of straight between them) or a U (a half turn) whose turn radius is 0.5, 0.6 or
/// 0.8 r — below the tube's radius, so the inside of each turn folds through itself, many rings
/// deep — with rings 0.05, 0.1 or 0.2 r apart (3.9 k to 15.4 k vertices), on both frame
/// methods. Labels: `shape  turn/r  spacing/r  method`.
#[must_use]
pub fn tight_folds() -> Vec<SweepScene> {
    let r = TIGHT_RADIUS;
    let length = 1.2;
    let mut out = Vec::new();
    for shape in ["s", "u"] {
        for factor in [0.5, 0.6, 0.8] {
            for spacing in [0.05, 0.1, 0.2] {
                for method in ["rotation_minimizing", "normal_projection"] {
                    let bend = factor * r;
                    let rings = (length / (spacing * r)).round() as usize + 1;
                    let mesh = shapes::tube(0.0, length, r, rings, 64);
                    let pose: Box<dyn Fn(f64) -> DVec3> = match shape {
                        "s" => Box::new(s_path(length, bend, 0.3)),
                        // The U's path is laid out for a rod 0.2 longer, so the second leg
                        // stops 0.1 short of the first's end: no two caps in one plane.
                        _ => Box::new(u_path(length + 0.2, bend)),
                    };
                    // Through points 0.01 apart: the turns keep their radius.
                    let extra = format!(r#","frames":{{"method":"{method}"}}"#);
                    let rig_json = format!(
                        r#"{{"version":1,"samples_per_curve":1024,"curves":[{}]}}"#,
                        curve("axis", DVec3::ZERO, length, 121, pose, &extra)
                    );
                    out.push(SweepScene {
                        label: format!("{shape} {factor:.1}r {spacing:.2}r {method}"),
                        scene: Scene { name: "tight_folds", figure: "tight", mesh, rig_json, intersecting: true },
                    });
                }
            }
        }
    }
    out
}

/// The fine end of the sweep: the folding bends (0.4, 0.6, 0.8 r) of every shape with 3× and 5×
/// the finest density's rings along the rod (rings 0.04 r and 0.024 r apart, where the sweep's
/// are 0.12–0.33 r: the density at which a fold's or a dilation's extra ring of flags would be a
/// large share of a small truth).
#[must_use]
pub fn dense_sweep() -> Vec<SweepScene> {
    let (_, rings, segments) = SWEEP_DENSITIES[2];
    sweep(&[0.4, 0.6, 0.8], &[("3x fine", 3.0 * rings, segments), ("5x fine", 5.0 * rings, segments)])
}

/// Every shape of the sweep at each bend factor and density, both frame methods.
fn sweep(factors: &[f64], densities: &[(&str, f64, usize)]) -> Vec<SweepScene> {
    let r = SWEEP_RADIUS;
    let mut out = Vec::new();
    for shape in ["u", "elbow", "s", "stadium"] {
        let closed = shape == "stadium";
        for &factor in factors {
            for &(density, per_unit, segments) in densities {
                for method in ["rotation_minimizing", "normal_projection"] {
                    let bend = factor * r;
                    let extra = format!(r#","frames":{{"method":"{method}"}}"#);
                    let (mesh, rig_json) = if closed {
                        let length = 8.0;
                        let major = length / std::f64::consts::TAU;
                        let rest = |s: f64| {
                            let a = s / major;
                            DVec3::new(major * a.cos(), 0.0, major * a.sin())
                        };
                        // A closed curve's through points: the last one is not the first again.
                        let n = 48;
                        let points = |f: &dyn Fn(f64) -> DVec3| {
                            path(n + 1, length, f)
                                .rsplit_once(",[")
                                .map_or_else(String::new, |(head, _)| format!("{head}]"))
                        };
                        let rig_json = format!(
                            r#"{{"version":1,"curves":[{{"name":"loop","closed":true,"through_points":{},"pose":{{"through_points":{}}}{extra}}}]}}"#,
                            points(&rest),
                            points(&stadium_path(length, bend)),
                        );
                        (shapes::torus(major, r, (length * per_unit) as usize, segments), rig_json)
                    } else {
                        let length = 6.0;
                        let mesh = shapes::tube(0.0, length, r, (length * per_unit) as usize, segments);
                        let pose: Box<dyn Fn(f64) -> DVec3> = match shape {
                            "u" => Box::new(u_path(length, bend)),
                            "s" => Box::new(s_path(length, bend, 1.0)),
                            _ => Box::new(elbow_path(length, bend)),
                        };
                        (mesh, rig(&[curve("axis", DVec3::ZERO, length, 25, pose, &extra)]))
                    };
                    out.push(SweepScene {
                        label: format!("{shape} {factor:.2}r {density} {method}"),
                        scene: Scene {
                            name: "fold_sweep",
                            figure: "sweep",
                            mesh,
                            rig_json,
                            intersecting: factor < 1.0,
                        },
                    });
                }
            }
        }
    }
    out
}

/// The embedded scenes: the thesis's deformations (§3.7), then its self-intersection
/// experiments (§4.6) from [`crate::scenes`].
#[must_use]
pub fn demo_scenes() -> Vec<Scene> {
    let mut leaf = shapes::ribbon(0.0, 4.0, 1.0, 120, 13);
    for p in &mut leaf.positions {
        // A leaf outline: width grows from the stem and closes at the tip.
        let s = p.x / 4.0;
        p.y *= (std::f64::consts::PI * s).sin().powf(0.7) * 1.2;
    }
    let fish =
        shapes::tube_with(0.0, 4.0, 80, 24, |s| 0.05 + 0.55 * (std::f64::consts::PI * s.powf(0.7)).sin().powf(0.8));
    let mut octopus = shapes::tube_with(0.0, 1.6, 30, 24, |s| 0.05 + 0.6 * (std::f64::consts::PI * s).sin().sqrt());
    for angle in [0.0f64, 90.0, 180.0, 270.0] {
        let arm = shapes::tube_with(0.0, 2.4, 50, 12, |s| 0.18 * (1.0 - s) + 0.03);
        let a = angle.to_radians();
        // Arms hang from the head's lower end, splayed outwards and back along −X; each ring of
        // the arm tube is laid in the plane perpendicular to the arm's axis.
        let start = DVec3::new(0.1, 0.35 * a.cos(), 0.35 * a.sin());
        let dir = DVec3::new(-0.2, 0.95 * a.cos(), 0.95 * a.sin());
        let along = dir.normalize();
        let e1 = (DVec3::X - along * along.x).normalize();
        let e2 = along.cross(e1);
        octopus.append(&arm, |p| start + dir * p.x + e1 * p.y + e2 * p.z);
    }
    // A flat bar (an octagonal section twice as wide in z as thick in y), so that the
    // handles' turns show; it bends in the XY plane, its easy way.
    let mut bar = shapes::tube(0.0, 4.0, 0.12, 160, 8);
    for p in &mut bar.positions {
        p.z *= 2.0;
    }
    let mut list = vec![
        Scene {
            name: "s_ribbon",
            figure: "Fig 7",
            mesh: shapes::ribbon(0.0, 4.0, 0.6, 160, 9),
            rig_json: S_RIBBON.to_owned(),
            intersecting: false,
        },
        Scene {
            name: "butterfly_ribbon",
            figure: "Fig 8",
            mesh: shapes::ribbon(0.0, 4.0, 0.6, 200, 9),
            rig_json: BUTTERFLY.to_owned(),
            intersecting: false,
        },
        Scene {
            name: "twisted_ribbon",
            figure: "Fig 9",
            mesh: shapes::ribbon(0.0, 4.0, 0.6, 160, 9),
            rig_json: TWISTED.to_owned(),
            intersecting: false,
        },
        Scene { name: "leaf", figure: "Fig 10", mesh: leaf, rig_json: LEAF.to_owned(), intersecting: false },
        Scene { name: "fish", figure: "Fig 11", mesh: fish, rig_json: FISH.to_owned(), intersecting: false },
        Scene { name: "octopus", figure: "Fig 12", mesh: octopus, rig_json: OCTOPUS.to_owned(), intersecting: false },
        Scene {
            name: "twisted_ring",
            figure: "§3.6.2",
            mesh: shapes::torus(2.0, 0.35, 192, 16),
            rig_json: RING.to_owned(),
            intersecting: false,
        },
        Scene {
            name: "bar_handles",
            figure: "§3.6.1",
            mesh: bar,
            rig_json: BAR_HANDLES.to_owned(),
            intersecting: false,
        },
    ];
    let wanted = ["u_rod_tight", "s_rod_fold", "ring_ends", "hand"];
    list.extend(detection_scenes().into_iter().filter(|s| wanted.contains(&s.name)));
    list
}

const S_RIBBON: &str = r#"{"version":1,"curves":[{"name":"axis",
  "through_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0]],
  "pose":{"through_points":[[0,0,0],[0.9,0,0.9],[2,0,0],[3.1,0,-0.9],[4,0,0]]}}]}"#;

// Fig 8 from LCF handles (thesis §3.6.1): the straight ribbon's frames are grabbed at five
// points, moved and turned (wings up and down, turned ±90°), and the curve and every frame
// between follow; cubic interpolation keeps the turn smooth across the handles.
const BUTTERFLY: &str = r#"{"version":1,"curves":[{"name":"axis",
  "through_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0]],
  "frames":{"method":"rotation_minimizing"},
  "twist":{"interpolation":"cubic"},
  "handles":[{"t":0,"position":[0,0,0],"twist_degrees":0},
             {"t":0.25,"position":[0.8,0.9,0.4],"twist_degrees":90},
             {"t":0.5,"position":[2,0,0],"twist_degrees":0},
             {"t":0.75,"position":[3.2,-0.9,0.4],"twist_degrees":-90},
             {"t":1,"position":[4,0,0],"twist_degrees":0}]}]}"#;

// Three handles bend and turn a flat bar: the root held, the middle lifted and its frame
// turned towards x, the tip swung down and turned 150°.
const BAR_HANDLES: &str = r#"{"version":1,"curves":[{"name":"bar",
  "control_points":[[0,0,0],[0.5,0,0],[1,0,0],[1.5,0,0],[2,0,0],[2.5,0,0],[3,0,0],[3.5,0,0],[4,0,0]],
  "handles":[{"t":0,"position":[0,0,0],"tangent":[1,0,0],"twist_degrees":0},
             {"t":0.5,"position":[1.9,0.5,0],"tangent":[1,-0.15,0],"x":[0,1,1]},
             {"t":1,"position":[3.7,-0.4,0],"tangent":[1,-0.9,0],"twist_degrees":150}]}]}"#;

const TWISTED: &str = r#"{"version":1,"curves":[{"name":"axis",
  "control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0]],
  "twist":{"interpolation":"cosine","keys":[{"t":0,"degrees":0},{"t":0.5,"degrees":180},{"t":1,"degrees":0}]}}]}"#;

const LEAF: &str = r#"{"version":1,"curves":[{"name":"stem",
  "through_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0]],
  "pose":{"through_points":[[0,0,0],[1,0,0.6],[2,0,0],[3,0,-0.6],[3.8,0,0.2]]},
  "twist":{"interpolation":"cosine","keys":[{"t":0.2,"degrees":0},{"t":1,"degrees":120}]},
  "scale":{"interpolation":"cosine","keys":[{"t":0,"value":1},{"t":1,"value":0.7}]}}]}"#;

const FISH: &str = r#"{"version":1,"curves":[{"name":"spine",
  "through_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0]],
  "pose":{"through_points":[[0,0,0],[1,0,0],[2,0.1,0],[2.9,0.5,0],[3.6,1.2,0]]},
  "twist":{"interpolation":"cosine","keys":[{"t":0.5,"degrees":0},{"t":1,"degrees":45}]}}],
  "animation":{"fps":24,"keyframes":[
    {"time":0,"curves":{"spine":{"pose":{"through_points":[[0,0,0],[1,0,0],[2,0,0.2],[3,0,0.5],[3.9,0,0.9]]}}}},
    {"time":0.5,"curves":{"spine":{"pose":{"through_points":[[0,0,0],[1,0,0],[2,0,-0.2],[3,0,-0.5],[3.9,0,-0.9]]}}}},
    {"time":1,"curves":{"spine":{"pose":{"through_points":[[0,0,0],[1,0,0],[2,0,0.2],[3,0,0.5],[3.9,0,0.9]]}}}}]}}"#;

// The arms are separate tubes pushed into the head, so the surface intersects itself at every
// joint by construction (the oracle agrees), and the head's rim near an arm binds to the arm.
// The scene shows the hierarchy, not detection: its global test is off (docs/detection.md).
const OCTOPUS: &str = r#"{"version":1,"curves":[
  {"name":"body","through_points":[[-0.3,0,0],[0.5,0,0],[1.2,0,0],[1.8,0,0]],
   "pose":{"through_points":[[-0.3,0,0],[0.5,0.05,0],[1.2,0.2,0],[1.7,0.45,0]]}},
  {"name":"arm0","through_points":[[0.1,0.35,0],[-0.1,1.3,0],[-0.3,2.3,0],[-0.38,2.63,0]],
   "pose":{"through_points":[[0.1,0.35,0],[-0.4,1.1,0],[-1.2,1.4,0],[-1.6,0.9,0]]},"parent":{"curve":"body"},"frames":{"up":[1,0,0]}},
  {"name":"arm1","through_points":[[0.1,0,0.35],[-0.1,0,1.3],[-0.3,0,2.3],[-0.38,0,2.63]],
   "pose":{"through_points":[[0.1,0,0.35],[-0.5,0,1.2],[-1.3,0,1.5],[-1.9,0,1.1]]},"parent":{"curve":"body"},"frames":{"up":[1,0,0]}},
  {"name":"arm2","through_points":[[0.1,-0.35,0],[-0.1,-1.3,0],[-0.3,-2.3,0],[-0.38,-2.63,0]],
   "pose":{"through_points":[[0.1,-0.35,0],[-0.3,-1.3,0],[-0.8,-2.1,0.4],[-1.1,-2.4,1.0]]},"parent":{"curve":"body"},"frames":{"up":[1,0,0]},
   "twist":{"keys":[{"t":0,"degrees":0},{"t":1,"degrees":90}]}},
  {"name":"arm3","through_points":[[0.1,0,-0.35],[-0.1,0,-1.3],[-0.3,0,-2.3],[-0.38,0,-2.63]],
   "parent":{"curve":"body"},"frames":{"up":[1,0,0]}}]}"#;

const RING: &str = r#"{"version":1,"curves":[{"name":"ring","closed":true,
  "through_points":[[2,0,0],[1.414,0,1.414],[0,0,2],[-1.414,0,1.414],[-2,0,0],[-1.414,0,-1.414],[0,0,-2],[1.414,0,-1.414]],
  "pose":{"through_points":[[2.2,0,0],[1.414,0.5,1.414],[0,0,1.8],[-1.414,-0.5,1.414],[-2.2,0,0],[-1.414,0.5,-1.414],[0,0,-1.8],[1.414,-0.5,-1.414]]},
  "twist":{"interpolation":"cubic","keys":[{"t":0,"degrees":0},{"t":0.5,"degrees":180}]}}]}"#;

/// The bench's rod (`axdeform bench`, the web page's timing scenes): a tube 5 long, radius 0.3,
/// 64 vertices a ring, with about `vertices` vertices.
#[must_use]
pub fn bench_tube(vertices: usize) -> Mesh {
    let segments = 64;
    shapes::tube(0.0, 5.0, 0.3, (vertices / segments).max(2), segments)
}

/// The bench rig at `frame`: the rod bent and twisted, its pose animated per frame.
#[must_use]
pub fn bench_rig_json(frame: usize) -> String {
    let phase = frame as f64 * 0.1;
    format!(
        r#"{{"version":1,"samples_per_curve":1024,"curves":[{{"name":"rod",
        "control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0],[5,0,0]],
        "pose":{{"control_points":[[0,0,0],[1,{a},0],[2,0,{a}],[3,{b},0],[4,0,{b}],[5,0,0]]}},
        "twist":{{"interpolation":"cubic","keys":[{{"t":0,"degrees":0}},{{"t":0.5,"degrees":{c}}},{{"t":1,"degrees":90}}]}}}}]}}"#,
        a = phase.sin(),
        b = -phase.cos(),
        c = 180.0 + 30.0 * phase.sin()
    )
}
