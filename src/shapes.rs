//! Procedural meshes for the demo, the benchmarks and the tests: tubes (closed, capped surfaces)
//! and ribbons (open sheets) around a straight axis, and tori around a circle.

use glam::DVec3;

use crate::mesh::Mesh;

/// A capped tube of `radius` along +X from `x0` to `x1`: `rings` cross-sections of `segments`
/// vertices each, plus a centre vertex per cap. Closed and consistently oriented (outward).
#[must_use]
pub fn tube(x0: f64, x1: f64, radius: f64, rings: usize, segments: usize) -> Mesh {
    tube_with(x0, x1, rings, segments, |_| radius)
}

/// A tube whose radius varies along its length (`radius(s)`, s ∈ [0, 1]): a body, a tentacle.
#[must_use]
pub fn tube_with(x0: f64, x1: f64, rings: usize, segments: usize, radius: impl Fn(f64) -> f64) -> Mesh {
    assert!(rings >= 2 && segments >= 3, "a tube needs 2 rings of 3 vertices");
    let mut positions = Vec::with_capacity(rings * segments + 2);
    for r in 0..rings {
        let s = r as f64 / (rings - 1) as f64;
        let x = x0 + (x1 - x0) * s;
        let rad = radius(s);
        for k in 0..segments {
            let a = std::f64::consts::TAU * k as f64 / segments as f64;
            positions.push(DVec3::new(x, rad * a.cos(), rad * a.sin()));
        }
    }
    let start_cap = positions.len() as u32;
    positions.push(DVec3::new(x0, 0.0, 0.0));
    let end_cap = positions.len() as u32;
    positions.push(DVec3::new(x1, 0.0, 0.0));
    let seg = segments as u32;
    let mut triangles = Vec::with_capacity(2 * rings * segments);
    for r in 0..rings as u32 - 1 {
        for k in 0..seg {
            let (a, b) = (r * seg + k, r * seg + (k + 1) % seg);
            let (c, d) = (a + seg, b + seg);
            // Outward: the ring normal (y, z) turns with k, x grows with r.
            triangles.push([a, b, d]);
            triangles.push([a, d, c]);
        }
    }
    let last = (rings as u32 - 1) * seg;
    for k in 0..seg {
        triangles.push([start_cap, (k + 1) % seg, k]);
        triangles.push([end_cap, last + k, last + (k + 1) % seg]);
    }
    Mesh { positions, triangles }
}

/// A flat ribbon in the XY plane, y ∈ [−width/2, width/2] at z = 0, along +X: an open sheet.
#[must_use]
pub fn ribbon(x0: f64, x1: f64, width: f64, columns: usize, rows: usize) -> Mesh {
    assert!(columns >= 2 && rows >= 2);
    let mut positions = Vec::with_capacity(columns * rows);
    for i in 0..columns {
        let x = x0 + (x1 - x0) * i as f64 / (columns - 1) as f64;
        for j in 0..rows {
            let y = -0.5 * width + width * j as f64 / (rows - 1) as f64;
            positions.push(DVec3::new(x, y, 0.0));
        }
    }
    let mut triangles = Vec::new();
    let r = rows as u32;
    for i in 0..columns as u32 - 1 {
        for j in 0..r - 1 {
            let (a, b) = (i * r + j, i * r + j + 1);
            let (c, d) = (a + r, b + r);
            // Outward: (c − a) × (d − a) runs along the ring's tangent × the section's.
            triangles.push([a, d, c]);
            triangles.push([a, b, d]);
        }
    }
    Mesh { positions, triangles }
}

/// A torus in the XZ plane: ring radius `major` around the Y axis, tube radius `minor`; closed
/// and consistently oriented (outward), like [`tube`].
#[must_use]
pub fn torus(major: f64, minor: f64, rings: usize, segments: usize) -> Mesh {
    let mut positions = Vec::with_capacity(rings * segments);
    for i in 0..rings {
        let a = std::f64::consts::TAU * i as f64 / rings as f64;
        let (centre, out) = (DVec3::new(major * a.cos(), 0.0, major * a.sin()), DVec3::new(a.cos(), 0.0, a.sin()));
        for k in 0..segments {
            let b = std::f64::consts::TAU * k as f64 / segments as f64;
            positions.push(centre + out * (minor * b.cos()) + DVec3::Y * (minor * b.sin()));
        }
    }
    let (n, s) = (rings as u32, segments as u32);
    let mut triangles = Vec::new();
    for i in 0..n {
        for k in 0..s {
            let (a, b) = (i * s + k, i * s + (k + 1) % s);
            let (c, d) = (((i + 1) % n) * s + k, ((i + 1) % n) * s + (k + 1) % s);
            // Outward: (c − a) × (d − a) runs along the ring's tangent × the section's.
            triangles.push([a, d, c]);
            triangles.push([a, b, d]);
        }
    }
    Mesh { positions, triangles }
}
