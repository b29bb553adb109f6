//! Stage 4, detect: where the deformed surface runs into itself (thesis chapter 4).
//!
//! Per vertex, in parallel, on either backend (the CPU functions here are the reference twins of
//! the fold bit in `wgsl/deform.wgsl` and `wgsl/detect_overlap.wgsl`):
//!
//! 1. **Fold** ([`local`], eq 31–32): κ·(o·N) ≥ 1 — material turned inside out. Reported as
//!    `fold_vertices`, orange.
//! 2. **Overlap** ([`winding`], §4.2 made exact): the axial winding count — how many of the
//!    thesis's normal planes pass through the vertex while it lies inside their cross-section,
//!    signed by the sweep direction, own plane included; ≥ 2 is overlap. The broad phase
//!    ([`broad`]) gives each vertex's curve segment the segments it must visit; the sections
//!    ([`sections`]) say how far the surface reaches in each direction of the LCF.
//!
//! Then over faces ([`surface`], [`faces`]; [`Detector::finish`] here, its GPU twins in
//! `wgsl/detect_region.wgsl`, `detect_faces.wgsl` and `detect_inside.wgsl`, recorded by
//! `GpuEngine::encode_detect`): overlap flags are dilated by one face ring, and the faces within
//! two rings of any overlap or fold vertex are tested exactly against each other, the vertices
//! of crossing faces added (on closed meshes, with the ring around them that lies inside another
//! part). The union is `flagged_vertices`, red. The mesh-density
//! condition (eq 34) is a separate warning. The thesis's own plane-pair test is kept as the
//! documented mode `global_criterion: "thesis"` ([`thesis`]).

pub mod broad;
pub mod faces;
pub mod local;
pub mod oracle;
pub mod sections;
pub mod surface;
pub mod thesis;
pub mod winding;

use glam::DVec3;
use rayon::prelude::*;

pub use local::{FOLD_MARGIN, fold_measure, fold_vertices};

use crate::bind::Binding;
use crate::frames::FrameTable;
use crate::rig::{DetectSettings, ExactMode, GlobalCriterion};
use broad::BroadPhase;
use sections::Sections;
use surface::Adjacency;
use winding::OverlapInput;

/// Per-vertex flag bits written by the detect pass (`src/constants.rs`, shared with the WGSL).
pub const FLAG_FOLD: u32 = crate::constants::FLAG_FOLD;
/// Overlap bit: the vertex lies where the surface covers itself twice.
pub const FLAG_OVERLAP: u32 = crate::constants::FLAG_OVERLAP;
/// CPU reference only: a decision in this vertex's test was within the documented margin.
pub const FLAG_UNCERTAIN: u32 = 4;
/// Near bit: the vertex is close to a contact — its fold measure is at least
/// [`local::NEAR_FOLD`], or it lies within the near band of another part's section
/// ([`sections::Sections::near`]). It seeds the exact pass's candidate faces, so a contact is
/// tested before any vertex is inside another part; it never flags by itself.
pub const FLAG_NEAR: u32 = crate::constants::FLAG_NEAR;

/// What stays fixed across poses: the sections and the mesh's face adjacency.
pub struct Detector {
    /// What the rig asked detection to do.
    pub settings: DetectSettings,
    /// The cross-sections the overlap test measures against.
    pub sections: Sections,
    /// The mesh's faces, each corner its position's first vertex ([`crate::mesh::weld_by_position`]).
    pub triangles: Vec<[u32; 3]>,
    /// (vertex, the first vertex at its position) for every vertex welded onto another.
    pub duplicates: Vec<(u32, u32)>,
    adjacency: Adjacency,
    /// Vertices (influence weight 1) by their curve segment, CSR: segment g holds
    /// `segment_vertices[segment_offsets[g]..segment_offsets[g+1]]`, sorted.
    segment_offsets: Vec<u32>,
    segment_vertices: Vec<u32>,
    /// The rest positions and the vertices the overlap test flags at rest, for [`RestContacts`].
    rest_positions: Vec<DVec3>,
    rest_overlaps: Vec<u32>,
    /// Vertices near a contact at rest already (sorted): a joint's material sits within the
    /// near band of its parent for good, so only nearness a pose adds seeds the exact pass.
    rest_near: Vec<u32>,
    /// What already runs into itself at rest: built the first time a pose has something to
    /// judge (every face pair of the rest mesh through a BVH: seconds at a million faces on
    /// this machine's CPU, so not for poses that flag nothing).
    rest: std::sync::OnceLock<RestContacts>,
    /// Whether the mesh is closed (every edge shared by two faces): then "inside another part"
    /// is defined, and the neighbours of crossing faces are tested for it.
    closed: bool,
    /// The rest mesh's mean edge length (the GPU face pass's grid cell).
    mean_edge: f64,
}

/// What runs into itself at rest (parts pushed into others when the mesh was made: eyes, limbs).
#[derive(Clone, Debug, Default)]
pub struct RestContacts {
    /// Face pairs that cross at rest (sorted).
    pub pairs: Vec<(u32, u32)>,
    /// The rest's contact zone: the faces within one ring of a face crossing at rest or of a
    /// vertex the overlap test flags at rest (sorted), and their vertices. A pose moves such a
    /// joint a little, so its faces cross other faces of the same joint than at rest: a crossing
    /// between two zone faces, or an overlap at a zone vertex, is the rest's contact, not one
    /// the pose adds.
    pub zone_faces: Vec<u32>,
    /// Vertices of the rest's contact zone (sorted).
    pub zone_vertices: Vec<u32>,
}

/// The exact pass of one pose: how many faces it tested, the crossing pairs the pose makes
/// (sorted), and whether any crossed before the rest's were left out.
struct PosePairs {
    tested: usize,
    pairs: Vec<(u32, u32)>,
    any: bool,
}

/// A pose's seeds of the exact pass (see `Detector::seeds`).
struct Seeds {
    folds: Vec<u32>,
    overlaps: Vec<u32>,
    near: Vec<u32>,
    rest_crossing_faces: Option<usize>,
}

/// The result of detection on one pose.
#[derive(Clone, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct Detection {
    /// Sorted vertices where the fold condition holds.
    pub folds: Vec<u32>,
    /// Sorted vertices whose winding count is ≥ 2 (thesis mode: that the thesis's test flags).
    pub overlaps: Vec<u32>,
    /// Sorted vertices in self-intersecting regions, as the exact passes confirm them: the
    /// vertices of crossing faces and, on a closed mesh, the vertices inside another part.
    pub flagged: Vec<u32>,
    /// Sorted overlap vertices (the pose's) the exact passes did not confirm: no crossing face
    /// of theirs, not inside another part (on an open mesh nothing is inside, so every overlap
    /// that is no vertex of a crossing face).
    pub unconfirmed: Vec<u32>,
    /// Vertices near a contact the pose adds ([`FLAG_NEAR`]): seeds of the candidate faces.
    pub near: usize,
    /// Crossing face pairs the exact pass found that do not cross at rest.
    pub crossing_faces: usize,
    /// Face pairs that cross already at rest (left out of `flagged`); `None` where the pose
    /// had nothing to judge against them (no overlap, no crossing), so they were not counted.
    pub rest_crossing_faces: Option<usize>,
    /// Which faces the exact pass tested, and how many.
    pub exact: ExactMode,
    /// See `exact`.
    pub exact_faces: usize,
}

/// Colour of vertices where only the local fold condition holds (docs/design.md §4): orange.
pub const FOLD: [f32; 3] = [1.0, 0.55, 0.0];
/// Colour of vertices in self-intersecting regions (the thesis's figures): red.
pub const FLAGGED: [f32; 3] = [0.9, 0.05, 0.05];
/// Colour of unflagged surface.
pub const SURFACE: [f32; 3] = [0.72, 0.76, 0.82];

impl Detection {
    /// Per-vertex colours of a mesh of `vertices` vertices: those in self-intersecting regions
    /// red ([`FLAGGED`]), fold-only vertices orange ([`FOLD`]),
    /// the rest the plain surface — what every output of axdeform colours by.
    #[must_use]
    pub fn colors(&self, vertices: usize) -> Vec<[f32; 3]> {
        let mut c = vec![SURFACE; vertices];
        for &i in self.folds.iter().filter(|&&i| (i as usize) < vertices) {
            c[i as usize] = FOLD;
        }
        for &i in self.flagged.iter().filter(|&&i| (i as usize) < vertices) {
            c[i as usize] = FLAGGED;
        }
        c
    }
}

/// Mean edge length of a mesh (0 without faces).
#[must_use]
pub fn mean_edge(positions: &[DVec3], triangles: &[[u32; 3]]) -> f64 {
    if triangles.is_empty() {
        return 0.0;
    }
    let sum: f64 = triangles
        .par_iter()
        .map(|f| (0..3).map(|e| (positions[f[e] as usize] - positions[f[(e + 1) % 3] as usize]).length()).sum::<f64>())
        .sum();
    sum / (3 * triangles.len()) as f64
}

/// The largest |coordinate| of any point (0 for none).
fn max_abs_coordinate(positions: &[DVec3]) -> f64 {
    positions.iter().fold(0.0, |m, p| m.max(p.abs().max_element()))
}

/// [`Detector::new`]'s checks: everything it indexes is in range and every position finite.
fn check_inputs(
    bindings: &[Binding],
    rest_positions: &[DVec3],
    rest_tables: &[FrameTable],
    triangles: &[[u32; 3]],
) -> Result<(), crate::Error> {
    let invalid = |place: String, message: String| crate::Error::Invalid { place, message };
    let n = rest_positions.len();
    if let Some(i) = rest_positions.iter().position(|p| !p.is_finite()) {
        return Err(invalid(format!("rest_positions[{i}]"), format!("{} is not finite", rest_positions[i])));
    }
    crate::mesh::check_faces(n, triangles)?;
    if bindings.len() != n {
        return Err(invalid("bindings".into(), format!("{} bindings for {n} vertices (one a vertex)", bindings.len())));
    }
    if let Some(i) = bindings.iter().position(|b| b.curve as usize >= rest_tables.len() || !b.t.is_finite()) {
        let b = &bindings[i];
        return Err(invalid(
            format!("bindings[{i}]"),
            format!("curve {} at t = {} is not one of the {} curves' places", b.curve, b.t, rest_tables.len()),
        ));
    }
    if let Some(c) = rest_tables.iter().position(|t| t.samples.len() < 2) {
        return Err(invalid(format!("rest_tables[{c}]"), "a frame table needs two samples or more".into()));
    }
    Ok(())
}

/// Adds to the sorted `flagged` every welded vertex whose first vertex is in it.
pub fn spread_to_duplicates(flagged: &mut Vec<u32>, duplicates: &[(u32, u32)]) {
    if duplicates.is_empty() || flagged.is_empty() {
        return;
    }
    let added: Vec<u32> =
        duplicates.iter().filter(|(_, first)| flagged.binary_search(first).is_ok()).map(|(v, _)| *v).collect();
    flagged.extend(added);
    flagged.sort_unstable();
    flagged.dedup();
}

impl Detector {
    /// Prepares detection for a bound rest mesh. An error (naming the argument) where the faces
    /// name vertices past `rest_positions`, a position is not finite, the bindings are not one a
    /// vertex, or a binding names a curve past `rest_tables`.
    pub fn new(
        settings: DetectSettings,
        bindings: &[Binding],
        rest_positions: &[DVec3],
        rest_tables: &[FrameTable],
        triangles: &[[u32; 3]],
    ) -> Result<Self, crate::Error> {
        check_inputs(bindings, rest_positions, rest_tables, triangles)?;
        let edge = mean_edge(rest_positions, triangles);
        let per_curve = rest_tables.first().map_or(1, |t| t.samples.len() - 1);
        let segment_of = |b: &Binding| b.curve as usize * per_curve + rest_tables[b.curve as usize].interval(b.t).1;
        let mut segment_offsets = vec![0u32; rest_tables.len() * per_curve + 1];
        for b in bindings.iter().filter(|b| b.weight >= 1.0) {
            segment_offsets[segment_of(b) + 1] += 1;
        }
        for g in 1..segment_offsets.len() {
            segment_offsets[g] += segment_offsets[g - 1];
        }
        let mut fill = segment_offsets.clone();
        let mut segment_vertices = vec![0u32; *segment_offsets.last().unwrap() as usize];
        for (i, b) in bindings.iter().enumerate().filter(|(_, b)| b.weight >= 1.0) {
            let g = segment_of(b);
            segment_vertices[fill[g] as usize] = i as u32;
            fill[g] += 1;
        }
        // Topology from the mesh welded by position (a glTF's seams split vertices): faces keep
        // their indices, with each corner its position's first vertex; the others are reported
        // as their first's.
        let first = crate::mesh::weld_by_position(rest_positions);
        let duplicates: Vec<(u32, u32)> =
            first.iter().enumerate().filter(|(i, f)| **f as usize != *i).map(|(i, f)| (i as u32, *f)).collect();
        let triangles: Vec<[u32; 3]> =
            triangles.iter().map(|t| t.map(|v| first.get(v as usize).copied().unwrap_or(v))).collect();
        let triangles = &triangles[..];
        let mut detector = Self {
            settings,
            sections: Sections::build(bindings, rest_tables, edge),
            triangles: triangles.to_vec(),
            duplicates,
            adjacency: Adjacency::new(rest_positions.len(), triangles),
            segment_offsets,
            segment_vertices,
            rest_positions: rest_positions.to_vec(),
            rest_overlaps: Vec::new(),
            rest_near: Vec::new(),
            rest: std::sync::OnceLock::new(),
            closed: oracle::is_closed(triangles),
            mean_edge: edge,
        };
        // The per-vertex tests on the rest pose (as a pose's): what overlaps or is near already.
        if (settings.global || settings.local) && !rest_tables.is_empty() {
            let broad = detector.broad_phase(rest_tables);
            let flags = detector.per_vertex(bindings, rest_tables, rest_positions, &broad);
            let with = |bit: u32| (0..flags.len() as u32).filter(|&i| flags[i as usize] & bit != 0).collect();
            if settings.global {
                detector.rest_overlaps = with(FLAG_OVERLAP);
            }
            detector.rest_near = with(FLAG_NEAR);
        }
        Ok(detector)
    }

    /// Curve segments (curves × (samples − 1)).
    #[must_use]
    pub fn segment_count(&self) -> usize {
        self.segment_offsets.len() - 1
    }

    /// The vertices (influence weight 1) bound to segment `g`, sorted.
    #[must_use]
    pub fn segment_vertices(&self, g: usize) -> &[u32] {
        &self.segment_vertices[self.segment_offsets[g] as usize..self.segment_offsets[g + 1] as usize]
    }

    /// Whether every edge of the mesh is shared by two faces.
    #[must_use]
    pub fn is_closed(&self) -> bool {
        self.closed
    }

    /// The rest mesh's bounding box (a unit box at the origin for an empty mesh).
    #[must_use]
    pub fn rest_box(&self) -> (DVec3, DVec3) {
        crate::mesh::bbox(&self.rest_positions).unwrap_or((DVec3::splat(-1.0), DVec3::splat(1.0)))
    }

    /// The rest mesh's mean edge length.
    #[must_use]
    pub fn mean_edge(&self) -> f64 {
        self.mean_edge
    }

    /// What runs into itself at rest, if it was built already.
    #[must_use]
    pub fn rest_contacts_built(&self) -> Option<&RestContacts> {
        self.rest.get()
    }

    /// What runs into itself at rest (built on first use).
    pub fn rest_contacts(&self) -> &RestContacts {
        self.rest.get_or_init(|| {
            let all: Vec<u32> = (0..self.triangles.len() as u32).collect();
            let pairs = if all.is_empty() {
                Vec::new()
            } else {
                faces::crossing_pairs(&self.rest_positions, &self.triangles, &all)
            };
            let mut touched = self.rest_overlaps.clone();
            touched.extend(surface::vertices_of_pairs(&self.triangles, &pairs));
            touched.sort_unstable();
            touched.dedup();
            let (zone_faces, zone_vertices) = if touched.is_empty() {
                (Vec::new(), Vec::new())
            } else {
                (self.adjacency.faces_around(&touched), surface::dilate(&self.adjacency, &self.triangles, &touched))
            };
            RestContacts { pairs, zone_faces, zone_vertices }
        })
    }

    /// The broad phase of one pose (from the posed CPU tables; shared by both backends).
    #[must_use]
    pub fn broad_phase(&self, tables: &[FrameTable]) -> BroadPhase {
        BroadPhase::build(tables, &self.sections, self.settings.global_criterion == GlobalCriterion::Winding)
    }

    /// The per-vertex pass on the CPU: `FLAG_*` bits per vertex.
    #[must_use]
    pub fn per_vertex(
        &self,
        bindings: &[Binding],
        tables: &[FrameTable],
        positions: &[DVec3],
        broad: &BroadPhase,
    ) -> Vec<u32> {
        self.per_vertex_measured(bindings, tables, positions, broad, None)
    }

    /// [`Detector::per_vertex`] with the fold measures already taken (by
    /// [`crate::deform::cpu::deform_measuring`], under this detector's criterion).
    #[must_use]
    pub fn per_vertex_measured(
        &self,
        bindings: &[Binding],
        tables: &[FrameTable],
        positions: &[DVec3],
        broad: &BroadPhase,
        measures: Option<&[f64]>,
    ) -> Vec<u32> {
        self.per_vertex_on(&self.sections, bindings, tables, positions, broad, measures)
    }

    /// [`Detector::per_vertex_measured`] against `sections`.
    fn per_vertex_on(
        &self,
        sections: &Sections,
        bindings: &[Binding],
        tables: &[FrameTable],
        positions: &[DVec3],
        broad: &BroadPhase,
        measures: Option<&[f64]>,
    ) -> Vec<u32> {
        let input = OverlapInput { bindings, positions, tables, sections, broad };
        (0..bindings.len())
            .into_par_iter()
            .map(|i| {
                let mut bits = 0;
                if self.settings.local {
                    let m = match measures {
                        Some(m) => m[i],
                        None => fold_measure(&bindings[i], tables, self.settings.local_criterion),
                    };
                    if m >= 1.0 {
                        bits |= FLAG_FOLD;
                    }
                    if m >= local::NEAR_FOLD {
                        bits |= FLAG_NEAR;
                    }
                    if (m - 1.0).abs() < FOLD_MARGIN || (m - local::NEAR_FOLD).abs() < FOLD_MARGIN {
                        bits |= FLAG_UNCERTAIN;
                    }
                }
                if self.settings.global {
                    match self.settings.global_criterion {
                        GlobalCriterion::Winding => {
                            let w = winding::winding(&input, i);
                            if w.overlaps() {
                                bits |= FLAG_OVERLAP;
                            }
                            if w.near {
                                bits |= FLAG_NEAR;
                            }
                            if w.uncertain {
                                bits |= FLAG_UNCERTAIN;
                            }
                        }
                        GlobalCriterion::Thesis => {
                            let (flag, uncertain) =
                                thesis::thesis_flag_measured(bindings, positions, tables, sections, broad, i);
                            if flag {
                                bits |= FLAG_OVERLAP;
                            }
                            if uncertain {
                                bits |= FLAG_UNCERTAIN;
                            }
                        }
                    }
                }
                bits
            })
            .collect()
    }

    /// The face passes after the per-vertex pass (either backend's flags): the exact pass on the
    /// candidate faces and, on a closed mesh, the inside test (winding mode; the thesis mode
    /// reports its own flags as they are).
    #[must_use]
    pub fn finish(&self, flags: &[u32], positions: &[DVec3]) -> Detection {
        self.finish_with(flags, positions, true)
    }

    /// [`Detector::finish`], with the exact passes optional: without them `flagged` is the
    /// per-vertex estimate, the overlaps grown by one face ring (to measure what the exact passes
    /// add; nothing confirms it).
    ///
    /// What the rest mesh already has is left out (the rest's contact zone, see
    /// `rest_zone_faces`): `flagged` is what the pose adds; `rest_crossing_faces` reports the
    /// rest's own crossing pairs.
    #[must_use]
    pub fn finish_with(&self, flags: &[u32], positions: &[DVec3], exact_pass: bool) -> Detection {
        let mut found = self.finish_welded(flags, positions, exact_pass);
        spread_to_duplicates(&mut found.flagged, &self.duplicates);
        spread_to_duplicates(&mut found.unconfirmed, &self.duplicates);
        found
    }

    /// [`Detector::finish_with`] on the welded topology, before welded vertices get their
    /// first's flags.
    fn finish_welded(&self, flags: &[u32], positions: &[DVec3], exact_pass: bool) -> Detection {
        let seeds = self.seeds(flags);
        let pose_pairs = (self.exact_passes_run() && exact_pass).then(|| self.pose_pairs(&seeds, positions));
        let Seeds { folds, overlaps, near, rest_crossing_faces } = seeds;
        let mut found =
            Detection { exact: self.settings.exact, rest_crossing_faces, near: near.len(), ..Detection::default() };
        if !self.exact_passes_run() {
            return Detection { flagged: overlaps.clone(), folds, overlaps, ..found };
        }
        let Some(PosePairs { tested, pairs, any }) = pose_pairs else {
            let flagged = surface::dilate(&self.adjacency, &self.triangles, &overlaps);
            return Detection { flagged, folds, overlaps, ..found };
        };
        if any {
            found.rest_crossing_faces = Some(self.rest_contacts().pairs.len());
        }
        // What the exact passes confirm: the vertices of crossing faces, then (closed meshes)
        // the vertices inside another part among the crossing faces', the overlaps' and the
        // folds' one ring — a vertex pushed through a face of another part at mesh resolution
        // can sit inside it with every face around it crossing only its own neighbours (pairs
        // that do not count), and material a fold swallows lies inside next to the overlaps.
        // Inside: the signed crossings of a ray along its outward axis
        // (`faces::inside_other_part`, through a BVH over every face).
        let mut flagged = surface::vertices_of_pairs(&self.triangles, &pairs);
        let look = self.inside_candidates(&flagged, &overlaps, &folds);
        if !look.is_empty() {
            let (bvh, far) = self.inside_setup(positions);
            let inside: Vec<u32> = look.into_par_iter().filter(|&v| self.inside(positions, &bvh, far, v)).collect();
            flagged.extend(inside);
            flagged.sort_unstable();
        }
        found.unconfirmed = overlaps.iter().copied().filter(|v| flagged.binary_search(v).is_err()).collect();
        found.exact_faces = tested;
        found.crossing_faces = pairs.len();
        Detection { folds, overlaps, flagged, ..found }
    }

    /// The vertices the inside test looks at, on a closed mesh with crossing vertices (`crossing`)
    /// or overlaps: those, the folds and the one ring around all of them, less the crossing
    /// vertices (flagged already); none on an open mesh (sorted).
    fn inside_candidates(&self, crossing: &[u32], overlaps: &[u32], folds: &[u32]) -> Vec<u32> {
        if !self.closed || (crossing.is_empty() && overlaps.is_empty()) {
            return Vec::new();
        }
        let mut marked = [crossing, overlaps, folds].concat();
        marked.sort_unstable();
        marked.dedup();
        let mut look = surface::dilate(&self.adjacency, &self.triangles, &marked);
        look.retain(|v| crossing.binary_search(v).is_err());
        look
    }

    /// What the inside test of a pose reads: a BVH over every face and the rays' reach.
    fn inside_setup(&self, positions: &[DVec3]) -> (faces::Bvh, f64) {
        let bvh = faces::Bvh::new(positions, &self.triangles, (0..self.triangles.len() as u32).collect());
        (bvh, max_abs_coordinate(positions) + 1.0)
    }

    /// Whether vertex `v` lies inside another part (`faces::inside_other_part`, its normal from
    /// the faces around it).
    fn inside(&self, positions: &[DVec3], bvh: &faces::Bvh, far: f64, v: u32) -> bool {
        let normal = self.adjacency.of(v).iter().fold(DVec3::ZERO, |n, &f| {
            let [a, b, c] = self.triangles[f as usize].map(|i| positions[i as usize]);
            n + (b - a).cross(c - a)
        });
        faces::inside_other_part(positions, &self.triangles, bvh, v, self.adjacency.of(v), normal, far, self.mean_edge)
    }

    /// Whether [`Detector::detect_cpu`] would flag nothing on this pose, answered as soon as it is
    /// known (prevention's question): a crossing pair the pose makes settles it without the
    /// inside test, and the inside test stops at its first vertex inside.
    #[must_use]
    pub fn is_clean_cpu(&self, bindings: &[Binding], tables: &[FrameTable], positions: &[DVec3]) -> bool {
        let broad = self.broad_phase(tables);
        let flags = self.per_vertex(bindings, tables, positions, &broad);
        let seeds = self.seeds(&flags);
        if !self.exact_passes_run() {
            return seeds.overlaps.is_empty();
        }
        if !self.pose_pairs(&seeds, positions).pairs.is_empty() {
            return false;
        }
        let look = self.inside_candidates(&[], &seeds.overlaps, &seeds.folds);
        if look.is_empty() {
            return true;
        }
        let (bvh, far) = self.inside_setup(positions);
        !look.into_par_iter().any(|v| self.inside(positions, &bvh, far, v))
    }

    /// The exact pass of a pose: the faces it tests (candidates within two rings of the seeds —
    /// the counted overlaps, the folds and the near vertices —, or all), and the crossing pairs
    /// among them that are not the rest's (both faces in its contact zone), sorted; with whether
    /// any crossing was found before that filter.
    fn pose_pairs(&self, seeds: &Seeds, positions: &[DVec3]) -> PosePairs {
        let tested: Vec<u32> = match self.settings.exact {
            ExactMode::All => (0..self.triangles.len() as u32).collect(),
            ExactMode::Candidates => {
                let mut all: Vec<u32> = [&seeds.overlaps[..], &seeds.folds, &seeds.near].concat();
                all.sort_unstable();
                all.dedup();
                surface::candidate_faces(&self.adjacency, &self.triangles, &all)
            }
        };
        let mut pairs =
            if tested.is_empty() { Vec::new() } else { faces::crossing_pairs(positions, &self.triangles, &tested) };
        let any = !pairs.is_empty();
        if any {
            let rest = self.rest_contacts();
            let zone = |f: u32| rest.zone_faces.binary_search(&f).is_ok();
            pairs.retain(|&(a, b)| !(zone(a) && zone(b)));
        }
        PosePairs { tested: tested.len(), pairs, any }
    }

    /// The crossing face pairs the exact pass of [`Detector::finish`] finds on a pose (the pose's,
    /// not the rest's), sorted: what `GpuEngine::read_crossing_pairs` reads from the GPU's.
    #[must_use]
    pub fn crossing_pairs(&self, flags: &[u32], positions: &[DVec3]) -> Vec<(u32, u32)> {
        if !self.exact_passes_run() {
            return Vec::new();
        }
        self.pose_pairs(&self.seeds(flags), positions).pairs
    }

    /// Whether the exact passes decide what is flagged: the winding criterion with the global
    /// test on (the thesis criterion, or no global test, flags the per-vertex overlaps as they
    /// are).
    fn exact_passes_run(&self) -> bool {
        self.settings.global && self.settings.global_criterion == GlobalCriterion::Winding
    }

    /// The pose's seeds: fold vertices, the overlaps it makes (those at the rest's contact zone
    /// left out) and the near vertices it makes (those near at rest left out), sorted; with the
    /// rest's crossing count where an overlap needed the rest's contacts.
    fn seeds(&self, flags: &[u32]) -> Seeds {
        let with = |bit: u32| (0..flags.len() as u32).filter(|&i| flags[i as usize] & bit != 0).collect::<Vec<_>>();
        let mut overlaps = with(FLAG_OVERLAP);
        let mut rest_crossing_faces = None;
        if !overlaps.is_empty() {
            let rest = self.rest_contacts();
            overlaps.retain(|v| rest.zone_vertices.binary_search(v).is_err());
            rest_crossing_faces = Some(rest.pairs.len());
        }
        let mut near = with(FLAG_NEAR);
        near.retain(|v| self.rest_near.binary_search(v).is_err());
        Seeds { folds: with(FLAG_FOLD), overlaps, near, rest_crossing_faces }
    }

    /// The faces around each vertex, over the welded faces ([`Detector::triangles`]).
    #[must_use]
    pub fn adjacency(&self) -> &Adjacency {
        &self.adjacency
    }

    /// Vertices near a contact at rest already (sorted; their nearness seeds nothing).
    #[must_use]
    pub fn rest_near(&self) -> &[u32] {
        &self.rest_near
    }

    /// The whole of detection on the CPU.
    #[must_use]
    pub fn detect_cpu(&self, bindings: &[Binding], tables: &[FrameTable], positions: &[DVec3]) -> Detection {
        self.detect_cpu_measured(bindings, tables, positions, None)
    }

    /// [`Detector::detect_cpu_measured`] for a pose whose vertices take their frames elsewhere
    /// than at their bound t (slide, keep length: `bindings` are the pose's,
    /// [`crate::deform::along`]): the sections are measured again from where the pose puts
    /// each vertex on its curve (the rest's would sit at the wrong samples), the rest's
    /// contacts and the face passes are the detector's own.
    #[must_use]
    pub fn detect_cpu_along(
        &self,
        bindings: &[Binding],
        rest_tables: &[FrameTable],
        tables: &[FrameTable],
        positions: &[DVec3],
        measures: Option<&[f64]>,
    ) -> Detection {
        let sections = Sections::build(bindings, rest_tables, self.mean_edge);
        let broad = BroadPhase::build(tables, &sections, self.settings.global_criterion == GlobalCriterion::Winding);
        let flags = self.per_vertex_on(&sections, bindings, tables, positions, &broad, measures);
        self.finish(&flags, positions)
    }

    /// [`Detector::detect_cpu`] with the fold measures already taken.
    #[must_use]
    pub fn detect_cpu_measured(
        &self,
        bindings: &[Binding],
        tables: &[FrameTable],
        positions: &[DVec3],
        measures: Option<&[f64]>,
    ) -> Detection {
        let broad = self.broad_phase(tables);
        let flags = self.per_vertex_measured(bindings, tables, positions, &broad, measures);
        self.finish(&flags, positions)
    }
}
