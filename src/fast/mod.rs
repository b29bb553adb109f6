//! The fast CPU backend (`--backend cpu-fast`), for machines without a GPU Vulkan can use (render
//! farms, CI runners, servers): the GPU path's arithmetic on the CPU's vector units.
//!
//! Per pose the CPU builds the posed tables (f64, per curve sample: what the reference does,
//! [`crate::scene::BoundScene::pose`]) and from them the power-basis span records the GPU's deform
//! pass reads ([`spans::span_records`]); then every vertex is placed in f32 from its span by
//! the GPU's own steps, eight vertices at a time in lanes the compiler vectorizes
//! ([`kernel`], [`lanes`]), over rayon pieces of the mesh. What the GPU's listed pass redoes,
//! this redoes from the f64 reference, vertex by vertex: the vertices in intervals that hold a
//! twist or scale key (θ and scale may kink there), those of curves that slide or keep their
//! length, and those bound to several curves. Influence zones blend towards the rest after.
//! Normals are the area-weighted sum over each vertex's faces; the fold measure comes from the
//! same LCF as the position. `cpu` stays the f64 reference that judges this path as it judges
//! the GPU's.

pub mod kernel;
pub mod lanes;
pub mod spans;

use glam::{DVec3, Vec3};
use rayon::prelude::*;

use crate::frames::FrameTable;
use crate::gpu::types::GpuSpan;
use crate::rig::LocalCriterion;
use crate::scene::BoundScene;
use kernel::{Coefficients, Group};
use lanes::{F8, LANES, V8};

/// Vertices a rayon piece places (a multiple of [`LANES`]).
const PIECE: usize = 8192;

/// Sort the vertices by span where more than one group of eight in this many straddles spans.
const SORT_ABOVE: usize = 8;

/// A run of consecutive vertices of one curve, at most [`PIECE`] long.
#[derive(Clone, Copy, Debug)]
struct Run {
    start: usize,
    len: usize,
    curve: usize,
    /// Its first stretch of vertices in one span (in `stretches`; the rest follow it).
    first: usize,
}

/// Consecutive vertices of a run in one span: from `at` (in the run), `len` of them.
#[derive(Clone, Copy, Debug)]
struct Stretch {
    at: u32,
    len: u32,
    span: u32,
}

/// A run and the parts of the output it writes: positions, and fold measures where asked.
type Piece<'a> = (Run, &'a mut [[f32; 3]], Option<&'a mut [f32]>);

/// A bound scene laid out for the fast kernel (made once per rest state).
pub struct FastDeformer {
    k: usize,
    /// Per slot (a vertex, in the order the kernel places them): its span (curve·K + k),
    /// local parameter and offsets, in f32.
    span: Vec<u32>,
    /// Where the slots are the vertices sorted by span: each vertex's slot (None: mesh order).
    slot_of: Option<Vec<u32>>,
    s: Vec<f32>,
    u: Vec<f32>,
    v: Vec<f32>,
    w: Vec<f32>,
    runs: Vec<Run>,
    stretches: Vec<Stretch>,
    /// Vertices in an influence zone: (vertex, weight, rest position).
    zoned: Vec<(u32, f32, Vec3)>,
    /// Vertices by span, CSR: the vertices of intervals that hold a key are redone.
    span_offsets: Vec<u32>,
    span_vertices: Vec<u32>,
    /// Vertices by curve, CSR (a curve that slides or keeps its length is redone whole).
    curve_offsets: Vec<u32>,
    curve_vertices: Vec<u32>,
    /// The faces around each vertex (for the normals), CSR: the other two corners of each, in
    /// its winding order.
    ring_offsets: Vec<u32>,
    ring: Vec<[u32; 2]>,
}

/// One pose's output.
#[derive(Default)]
pub struct FastPose {
    /// Positions, mesh order.
    pub positions: Vec<[f32; 3]>,
    /// Fold measures, where they were asked for.
    pub measures: Option<Vec<f32>>,
    /// The kernel's output in slot order, where the slots are sorted by span (kept, like the
    /// rest, from pose to pose).
    slots: Vec<[f32; 3]>,
    slot_measures: Vec<f32>,
}

impl FastDeformer {
    /// Lays a bound scene out: every vertex's span and local parameter (from its f64 t, as
    /// `FrameTable::interval` finds them), its offsets in f32, runs of one curve, and the
    /// indices the redone vertices and the normals need. An error where a face names a vertex
    /// past the scene's.
    pub fn new(scene: &BoundScene, triangles: &[[u32; 3]]) -> Result<Self, crate::Error> {
        crate::mesh::check_faces(scene.bindings.len(), triangles)?;
        let k = scene.rig.samples_per_curve;
        let n = scene.bindings.len();
        let (mut span, mut s) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for b in &scene.bindings {
            let (_, interval, local) = scene.rest_tables[b.curve as usize].interval(b.t);
            span.push((b.curve as usize * k + interval) as u32);
            s.push(local as f32);
        }
        // Mesh order where most groups of eight lie in one span (a mesh built ring by ring
        // along its curve); else the vertices sorted by span, so each group broadcasts one
        // span's coefficients instead of gathering eight (a gathered group costs 2.6× a
        // broadcast one), and placed back in mesh order after.
        let mixed = span.chunks(LANES).filter(|g| g.iter().any(|&j| j != g[0])).count();
        let order: Option<Vec<u32>> = (mixed * SORT_ABOVE > n.div_ceil(LANES)).then(|| {
            let mut order: Vec<u32> = (0..n as u32).collect();
            order.sort_by_key(|&i| (span[i as usize], i));
            order
        });
        let in_slots = |a: &[f32]| -> Vec<f32> {
            match &order {
                Some(o) => o.iter().map(|&i| a[i as usize]).collect(),
                None => a.to_vec(),
            }
        };
        let f32s = |f: fn(&crate::bind::Binding) -> f64| -> Vec<f32> {
            in_slots(&scene.bindings.iter().map(|b| f(b) as f32).collect::<Vec<_>>())
        };
        let slot_span: Vec<u32> = match &order {
            Some(o) => o.iter().map(|&i| span[i as usize]).collect(),
            None => span.clone(),
        };
        let slot_of = order.as_ref().map(|o| {
            let mut slot_of = vec![0u32; n];
            for (slot, &i) in o.iter().enumerate() {
                slot_of[i as usize] = slot as u32;
            }
            slot_of
        });
        let (mut runs, mut stretches) = (Vec::new(), Vec::new());
        let mut start = 0;
        while start < n {
            let curve = slot_span[start] as usize / k;
            let mut end = start + 1;
            while end < n && end - start < PIECE && slot_span[end] as usize / k == curve {
                end += 1;
            }
            let first = stretches.len();
            let mut at = start;
            while at < end {
                let here = slot_span[at];
                let stop = at + slot_span[at..end].iter().take_while(|&&j| j == here).count();
                stretches.push(Stretch { at: (at - start) as u32, len: (stop - at) as u32, span: here });
                at = stop;
            }
            runs.push(Run { start, len: end - start, curve, first });
            start = end;
        }
        // Blended vertices take each part's zone with the part (`BoundScene::deform_cpu`).
        let blended: std::collections::HashSet<u32> = scene.blends.iter().map(|b| b.vertex).collect();
        let zoned = scene
            .bindings
            .iter()
            .enumerate()
            .filter(|(i, b)| b.weight < 1.0 && !blended.contains(&(*i as u32)))
            .map(|(i, b)| (i as u32, b.weight as f32, scene.rest_positions[i].as_vec3()))
            .collect();
        let csr = |groups: usize, key: &dyn Fn(usize) -> usize| {
            let mut offsets = vec![0u32; groups + 1];
            for i in 0..n {
                offsets[key(i) + 1] += 1;
            }
            for g in 0..groups {
                offsets[g + 1] += offsets[g];
            }
            let mut fill = offsets.clone();
            let mut items = vec![0u32; n];
            for i in 0..n {
                let g = key(i);
                items[fill[g] as usize] = i as u32;
                fill[g] += 1;
            }
            (offsets, items)
        };
        let curves = scene.rig.curves.len();
        let (span_offsets, span_vertices) = csr(curves * k, &|i| span[i] as usize);
        let (curve_offsets, curve_vertices) = csr(curves, &|i| scene.bindings[i].curve as usize);
        let (ring_offsets, ring) = crate::gpu::engine::vertex_rings(n, triangles);
        Ok(Self {
            k,
            u: f32s(|b| b.u),
            v: f32s(|b| b.v),
            w: f32s(|b| b.w),
            s: in_slots(&s),
            span: slot_span,
            slot_of,
            runs,
            stretches,
            zoned,
            span_offsets,
            span_vertices,
            curve_offsets,
            curve_vertices,
            ring_offsets,
            ring,
        })
    }

    /// Places every vertex on the posed `tables` of `scene` (the scene this was laid out from),
    /// with the fold measures where `criterion` is given.
    #[must_use]
    pub fn pose(&self, scene: &BoundScene, tables: &[FrameTable], criterion: Option<LocalCriterion>) -> FastPose {
        let mut pose = FastPose::default();
        self.pose_into(scene, tables, criterion, &mut pose);
        pose
    }

    /// [`FastDeformer::pose`] into `pose`'s buffers, which are kept where they fit (a pose
    /// after a pose allocates nothing, and its pages are not faulted in again).
    pub fn pose_into(
        &self,
        scene: &BoundScene,
        tables: &[FrameTable],
        criterion: Option<LocalCriterion>,
        pose: &mut FastPose,
    ) {
        let spans = spans::span_records(tables);
        let n = self.s.len();
        // Every element is written below: the buffers need the length, not zeroes.
        pose.positions.resize(n, [0.0; 3]);
        match criterion {
            Some(_) => pose.measures.get_or_insert_with(Vec::new).resize(n, 0.0),
            None => pose.measures = None,
        }
        let sorted = self.slot_of.is_some();
        if sorted {
            pose.slots.resize(n, [0.0; 3]);
            pose.slot_measures.resize(if criterion.is_some() { n } else { 0 }, 0.0);
        }
        // The output (in slot order) split along the runs, each piece written by one task.
        let mut pieces: Vec<Piece<'_>> = Vec::with_capacity(self.runs.len());
        let (mut rest_p, mut rest_m) = if sorted {
            (&mut pose.slots[..], criterion.map(|_| &mut pose.slot_measures[..]))
        } else {
            (&mut pose.positions[..], pose.measures.as_deref_mut())
        };
        for run in &self.runs {
            let (head, tail) = std::mem::take(&mut rest_p).split_at_mut(run.len);
            rest_p = tail;
            let m = match rest_m.take() {
                Some(all) => {
                    let (h, t) = all.split_at_mut(run.len);
                    rest_m = Some(t);
                    Some(h)
                }
                None => None,
            };
            pieces.push((*run, head, m));
        }
        pieces.into_par_iter().for_each(|(run, out, measures)| {
            let table = &tables[run.curve];
            let carried = table.settings.method != crate::frames::FrameMethod::NormalProjection;
            let fallback = table.settings.fallback.as_vec3();
            self.place_run(&spans, run, carried, fallback, criterion, out, measures);
        });
        if let Some(slot_of) = &self.slot_of {
            // Back into mesh order: a gather, parallel over the output.
            let (slots, slot_measures) = (&pose.slots, &pose.slot_measures);
            pose.positions.par_chunks_mut(PIECE).zip(slot_of.par_chunks(PIECE)).for_each(|(out, from)| {
                for (o, &j) in out.iter_mut().zip(from) {
                    *o = slots[j as usize];
                }
            });
            if let Some(m) = &mut pose.measures {
                m.par_chunks_mut(PIECE).zip(slot_of.par_chunks(PIECE)).for_each(|(out, from)| {
                    for (o, &j) in out.iter_mut().zip(from) {
                        *o = slot_measures[j as usize];
                    }
                });
            }
        }
        self.redo(scene, tables, criterion, pose);
        for &(i, weight, rest) in &self.zoned {
            let p = Vec3::from_array(pose.positions[i as usize]);
            pose.positions[i as usize] = (rest + (p - rest) * weight).to_array();
        }
    }

    /// Places one run: each stretch of vertices in one span with that span's coefficients
    /// broadcast once (whole groups of eight inside it), a group that straddles spans with each
    /// lane's own gathered.
    #[expect(clippy::too_many_arguments, reason = "one run's inputs and its two outputs")]
    fn place_run(
        &self,
        spans: &[GpuSpan],
        run: Run,
        carried: bool,
        fallback: Vec3,
        criterion: Option<LocalCriterion>,
        out: &mut [[f32; 3]],
        mut measures: Option<&mut [f32]>,
    ) {
        let span = &self.span[run.start..run.start + run.len];
        let mut at = 0;
        let mut store = |at: usize, count: usize, (p, m): (V8, Option<F8>)| {
            for i in 0..count {
                out[at + i] = [p.x.0[i], p.y.0[i], p.z.0[i]];
            }
            if let (Some(dst), Some(m)) = (measures.as_deref_mut(), m) {
                dst[at..at + count].copy_from_slice(&m.0[..count]);
            }
        };
        // The stretch that holds vertex `at` of the run.
        let mut stretch = run.first;
        while at < run.len {
            while {
                let st = self.stretches[stretch];
                (st.at + st.len) as usize <= at
            } {
                stretch += 1;
            }
            let Stretch { at: from, len, span: here } = self.stretches[stretch];
            let end = (from + len) as usize;
            if end - at >= LANES {
                let k = Coefficients::broadcast(&spans[here as usize]);
                while at + LANES <= end {
                    // Whole groups load each input as one vector.
                    let base = run.start + at;
                    let load = |a: &[f32]| F8(a[base..base + LANES].try_into().expect("eight lanes"));
                    let group = Group { s: load(&self.s), u: load(&self.u), v: load(&self.v), w: load(&self.w) };
                    store(at, LANES, kernel::place(&k, carried, fallback, &group, criterion));
                    at += LANES;
                }
                if at == run.len {
                    break;
                }
            }
            // A group across spans (or the run's short last one, which repeats its last vertex
            // in the spare lanes; nothing is stored from them).
            let count = LANES.min(run.len - at);
            let lane = |i: usize| at + i.min(count - 1);
            let load = |a: &[f32]| F8(std::array::from_fn(|i| a[run.start + lane(i)]));
            let k = Coefficients::gather(spans, &std::array::from_fn(|i| span[lane(i)]));
            let group = Group { s: load(&self.s), u: load(&self.u), v: load(&self.v), w: load(&self.w) };
            store(at, count, kernel::place(&k, carried, fallback, &group, criterion));
            at += count;
        }
    }

    /// The vertices the span records cannot place, from the f64 reference: those in intervals
    /// holding a key, those of curves that slide or keep their length, the blended ones.
    fn redo(&self, scene: &BoundScene, tables: &[FrameTable], criterion: Option<LocalCriterion>, pose: &mut FastPose) {
        let mut listed: Vec<u32> = Vec::new();
        for (c, t) in tables.iter().enumerate() {
            if t.along.moves() {
                listed.extend(&self.curve_vertices[self.curve_offsets[c] as usize..self.curve_offsets[c + 1] as usize]);
                continue;
            }
            for (j, keyed) in t.keyed.iter().enumerate().take(self.k - 1) {
                if keyed.exact {
                    let g = c * self.k + j;
                    listed
                        .extend(&self.span_vertices[self.span_offsets[g] as usize..self.span_offsets[g + 1] as usize]);
                }
            }
        }
        listed.extend(scene.blends.iter().map(|b| b.vertex));
        listed.sort_unstable();
        listed.dedup();
        if listed.is_empty() {
            return;
        }
        let blends: std::collections::HashMap<u32, &crate::bind::Blend> =
            scene.blends.iter().map(|b| (b.vertex, b)).collect();
        let placed: Vec<(u32, DVec3, f64)> = listed
            .par_iter()
            .map(|&i| {
                let b = &scene.bindings[i as usize];
                let c = b.curve as usize;
                let moved = crate::deform::along::along(b, &scene.rest_tables[c], &tables[c]);
                let lcf = tables[c].lcf_at(moved.t);
                let measure = criterion.map_or(0.0, |cr| crate::detect::local::measure_at(&moved, &lcf, cr));
                let rest = scene.rest_positions[i as usize];
                let p = match blends.get(&i) {
                    Some(blend) => blend
                        .each()
                        .map(|(part, w)| {
                            let pc = part.curve as usize;
                            let part = crate::deform::along::along(part, &scene.rest_tables[pc], &tables[pc]);
                            crate::deform::deform_vertex(&part, rest, tables) * w
                        })
                        .sum(),
                    // Placed unblended: the influence zone blends after, with every vertex's.
                    None => crate::deform::deform_vertex(&crate::bind::Binding { weight: 1.0, ..moved }, rest, tables),
                };
                (i, p, measure)
            })
            .collect();
        for (i, p, m) in placed {
            pose.positions[i as usize] = p.as_vec3().to_array();
            if let Some(ms) = &mut pose.measures {
                ms[i as usize] = m as f32;
            }
        }
    }

    /// The kernel's memory traffic without its arithmetic, for the cost breakdown
    /// (`examples/fast_costs.rs`): every vertex's span, s, u, v and w read over the same rayon
    /// pieces and a position written from them.
    pub fn loads_and_stores(&self, out: &mut Vec<[f32; 3]>) {
        out.resize(self.s.len(), [0.0; 3]);
        out.par_chunks_mut(PIECE).enumerate().for_each(|(c, piece)| {
            let base = c * PIECE;
            for (i, o) in piece.iter_mut().enumerate() {
                let j = base + i;
                *o = [self.s[j] + self.span[j] as f32, self.u[j] + self.w[j], self.v[j]];
            }
        });
    }

    /// The area-weighted vertex normals of `positions` (unit; zero on no face of any area).
    #[must_use]
    pub fn normals(&self, positions: &[[f32; 3]]) -> Vec<[f32; 3]> {
        let p = |i: u32| Vec3::from_array(positions[i as usize]);
        (0..positions.len())
            .into_par_iter()
            .map(|v| {
                let own = p(v as u32);
                let faces = &self.ring[self.ring_offsets[v] as usize..self.ring_offsets[v + 1] as usize];
                let sum: Vec3 = faces.iter().map(|&[b, c]| (p(b) - own).cross(p(c) - own)).sum();
                sum.normalize_or_zero().to_array()
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    /// A bent rod's tube, ring by ring, and the same vertices shuffled: mesh order where the
    /// groups share spans, slots sorted by span where they do not, and the same placement of
    /// every vertex either way (lanes are independent: a vertex's result does not depend on
    /// its neighbours in the group).
    #[test]
    fn shuffled_vertices_are_sorted_by_span_and_placed_as_in_mesh_order() {
        let rig = crate::rig::parse_rig(
            std::path::Path::new("rod.json"),
            r#"{"version":1,"samples_per_curve":64,"curves":[{"name":"rod",
            "control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]],
            "pose":{"control_points":[[0,0,0],[1,0.5,0],[2,0,0.5],[3,0,0]]},
            "twist":{"keys":[{"t":0,"degrees":0},{"t":1,"degrees":90}]}}]}"#,
        )
        .unwrap();
        let tube = crate::shapes::tube(0.0, 3.0, 0.2, 200, 16);
        let ordered = BoundScene::bind(rig.clone(), tube.positions.clone()).unwrap();
        let n = tube.positions.len();
        // A fixed permutation (multiplicative, coprime with n).
        let step = (1..n).rev().find(|s| gcd(*s, n) == 1 && *s > n / 3).unwrap();
        let perm: Vec<usize> = (0..n).map(|i| i * step % n).collect();
        let shuffled_positions: Vec<DVec3> = perm.iter().map(|&i| tube.positions[i]).collect();
        let shuffled = BoundScene::bind(rig.clone(), shuffled_positions).unwrap();
        let (a, b) = (FastDeformer::new(&ordered, &[]).unwrap(), FastDeformer::new(&shuffled, &[]).unwrap());
        assert!(a.slot_of.is_none(), "a tube ring by ring keeps mesh order");
        assert!(b.slot_of.is_some(), "shuffled vertices are sorted by span");
        assert!(b.stretches.len() < n / 8, "sorted, a stretch holds many vertices: {}", b.stretches.len());
        let (_, tables) = ordered.pose(&rig).unwrap();
        let fold = Some(LocalCriterion::PrincipalNormal);
        let (pa, pb) = (a.pose(&ordered, &tables, fold), b.pose(&shuffled, &tables, fold));
        for (j, &i) in perm.iter().enumerate() {
            assert_eq!(pb.positions[j], pa.positions[i], "vertex {i}");
            assert_eq!(pb.measures.as_ref().unwrap()[j], pa.measures.as_ref().unwrap()[i], "vertex {i}");
        }
    }

    fn gcd(a: usize, b: usize) -> usize {
        if b == 0 { a } else { gcd(b, a % b) }
    }
}
