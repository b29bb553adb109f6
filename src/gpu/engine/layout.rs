//! How vertices map onto the GPU's records: the span a vertex reads, which vertices straddle
//! their quad's span, which spans hold keys, and the faces around each vertex.

use super::*;

/// The faces around each vertex, CSR: `offsets[v]..offsets[v + 1]` index `ring`, which holds the
/// other two corners of each face on v in the face's winding order (so every corner's cross
/// product points the face's way).
#[must_use]
pub fn vertex_rings(vertex_count: usize, triangles: &[[u32; 3]]) -> (Vec<u32>, Vec<[u32; 2]>) {
    vertex_rings_of(&crate::detect::surface::Adjacency::new(vertex_count, triangles), vertex_count, triangles)
}

/// [`vertex_rings`] from the faces' adjacency already built (the detector's, over its welded
/// faces).
#[must_use]
pub fn vertex_rings_of(
    around: &crate::detect::surface::Adjacency,
    vertex_count: usize,
    triangles: &[[u32; 3]],
) -> (Vec<u32>, Vec<[u32; 2]>) {
    use rayon::prelude::*;
    let offsets = around.offsets().to_vec();
    let mut ring = vec![[0u32; 2]; offsets[vertex_count] as usize];
    // Pieces of vertices in parallel, each writing its own stretch of the ring.
    let mut pieces = Vec::with_capacity(vertex_count.div_ceil(PIECE));
    let mut rest = &mut ring[..];
    for first in (0..vertex_count).step_by(PIECE) {
        let last = (first + PIECE).min(vertex_count);
        let (head, tail) = std::mem::take(&mut rest).split_at_mut((offsets[last] - offsets[first]) as usize);
        pieces.push((first..last, head));
        rest = tail;
    }
    pieces.into_par_iter().for_each(|(vertices, out)| {
        let mut at = 0;
        for v in vertices {
            for pair in ring_of(around, triangles, v as u32) {
                out[at] = pair;
                at += 1;
            }
        }
    });
    (offsets, ring)
}

/// Vertices a rayon piece of the ring and fan builders takes.
const PIECE: usize = 4096;

/// Vertex v's faces as the other two corners of each, in its winding order.
fn ring_of<'a>(
    around: &'a crate::detect::surface::Adjacency,
    triangles: &'a [[u32; 3]],
    v: u32,
) -> impl Iterator<Item = [u32; 2]> + 'a {
    around.of(v).iter().map(move |&f| {
        let t = triangles[f as usize];
        // v's corner, then the next two in the face's winding order.
        let c = t.iter().position(|&x| x == v).expect("the face is around v");
        [t[(c + 1) % 3], t[(c + 2) % 3]]
    })
}

/// The faces around each vertex as fans, for the normals pass: `offsets[v]..offsets[v + 1]`
/// index `fans`, which holds v's neighbours in chains where each consecutive two are the other
/// corners of one face on v in its winding order — `[a, b, c]` stands for the faces (v, a, b)
/// and (v, b, c). An interior vertex of a manifold mesh is one closed chain, its first neighbour
/// repeated last (valence + 1 entries); a boundary vertex one open chain; faces that do not
/// chain (non-manifold fans) start new chains after [`crate::constants::FAN_BREAK`]. Every face
/// on v is one consecutive pair exactly once, so the normal sums the same products as over
/// [`vertex_rings`], reading each neighbour once instead of twice.
#[must_use]
pub fn vertex_fans(vertex_count: usize, triangles: &[[u32; 3]]) -> (Vec<u32>, Vec<u32>) {
    use rayon::prelude::*;
    let around = crate::detect::surface::Adjacency::new(vertex_count, triangles);
    // Pieces of vertices in parallel, each its fans and their lengths; stitched after. A
    // vertex's ring is gathered where it is used (no ring of the whole mesh is kept).
    let pieces: Vec<(Vec<u32>, Vec<u32>)> = (0..vertex_count.div_ceil(PIECE))
        .into_par_iter()
        .map(|p| {
            let (mut lengths, mut fans) = (Vec::with_capacity(PIECE), Vec::with_capacity(PIECE * 7));
            let mut pairs: Vec<[u32; 2]> = Vec::with_capacity(16);
            for v in p * PIECE..((p + 1) * PIECE).min(vertex_count) {
                let before = fans.len();
                pairs.clear();
                pairs.extend(ring_of(&around, triangles, v as u32));
                fan_of(&pairs, &mut fans);
                lengths.push((fans.len() - before) as u32);
            }
            (lengths, fans)
        })
        .collect();
    let mut offsets = Vec::with_capacity(vertex_count + 1);
    let mut fans = Vec::with_capacity(pieces.iter().map(|(_, f)| f.len()).sum());
    offsets.push(0u32);
    for (lengths, piece) in pieces {
        for l in lengths {
            offsets.push(offsets.last().expect("pushed") + l);
        }
        fans.extend(piece);
    }
    (offsets, fans)
}

/// One vertex's fan (see [`vertex_fans`]) from its faces' other corners `pairs`, appended to
/// `fans`: chains start where a face's first corner is no face's second (a boundary), then
/// anywhere (a closed fan); each chain follows, from its last corner, the first unused face
/// that starts there.
fn fan_of(pairs: &[[u32; 2]], fans: &mut Vec<u32>) {
    let start_len = fans.len();
    // Up to 64 faces (every ordinary vertex) the used set is a bit mask and lookups scan;
    // past that (a cone's apex) the faces are sorted by first corner so lookups stay O(log n).
    let mut small = 0u64;
    let mut large = if pairs.len() > 64 { vec![false; pairs.len()] } else { Vec::new() };
    let by_first: Vec<(u32, usize)> = if pairs.len() > 64 {
        let mut b: Vec<(u32, usize)> = pairs.iter().enumerate().map(|(i, p)| (p[0], i)).collect();
        b.sort_unstable();
        b
    } else {
        Vec::new()
    };
    let seconds: Vec<u32> = if pairs.len() > 64 {
        let mut s: Vec<u32> = pairs.iter().map(|p| p[1]).collect();
        s.sort_unstable();
        s
    } else {
        Vec::new()
    };
    let is_used = |i: usize, small: u64, large: &[bool]| if large.is_empty() { small >> i & 1 == 1 } else { large[i] };
    let opens_at = |i: usize| {
        let corner = pairs[i][0];
        if seconds.is_empty() { !pairs.iter().any(|p| p[1] == corner) } else { seconds.binary_search(&corner).is_err() }
    };
    let next_from = |corner: u32, small: u64, large: &[bool]| -> Option<usize> {
        if by_first.is_empty() {
            (0..pairs.len()).find(|&i| pairs[i][0] == corner && !is_used(i, small, large))
        } else {
            let from = by_first.partition_point(|&(c, _)| c < corner);
            by_first[from..]
                .iter()
                .take_while(|&&(c, _)| c == corner)
                .map(|&(_, i)| i)
                .find(|&i| !is_used(i, small, large))
        }
    };
    let order = (0..pairs.len()).filter(|&i| opens_at(i)).chain(0..pairs.len());
    for start in order {
        if is_used(start, small, &large) {
            continue;
        }
        if fans.len() > start_len {
            fans.push(crate::constants::FAN_BREAK);
        }
        let mark = |i: usize, small: &mut u64, large: &mut Vec<bool>| {
            if large.is_empty() { *small |= 1 << i } else { large[i] = true }
        };
        mark(start, &mut small, &mut large);
        fans.extend(pairs[start]);
        let mut last = pairs[start][1];
        while let Some(next) = next_from(last, small, &large) {
            mark(next, &mut small, &mut large);
            last = pairs[next][1];
            fans.push(last);
        }
    }
}

/// The span (curve·K + k) the deform pass reads for a vertex: `span_of` in
/// `wgsl/shared/span_lcf.wgsl`, in the same f32 arithmetic.
pub(super) fn span_index(b: &GpuBinding, k: u32) -> u32 {
    let x = b.t.clamp(0.0, 1.0) * (k - 1) as f32;
    b.curve * k + (x.floor() as u32).min(k - 2)
}

/// A chunk uses the one-span build of the deform pass when at most one in this many of its
/// vertices lie outside their quad's span: on lavapipe each of those costs the listed pass three
/// to five quad-pass vertices, and the build saves about a quarter of the pass (BENCHMARKS.md),
/// so it pays up to about one in 16.
pub(super) const STRAGGLER_SHARE: usize = 64;

/// The vertices (indices in `bindings`, ascending) that the one-span build of the deform pass
/// would place from another vertex's span: those of each quad (`wgsl/shared/quads.wgsl`) whose
/// span differs from the span of the quad's first vertex. None where they are more than one in
/// [`STRAGGLER_SHARE`] of the vertices (the span-sharing build is then cheaper).
pub(super) fn quad_stragglers(bindings: &[GpuBinding], k: u32) -> Option<Vec<u32>> {
    let mut stragglers = Vec::new();
    for (q, quad) in bindings.chunks(QUAD).enumerate() {
        let first = span_index(&quad[0], k);
        for (i, b) in quad.iter().enumerate().skip(1) {
            if span_index(b, k) != first {
                stragglers.push((q * QUAD + i) as u32);
            }
        }
        if stragglers.len() * STRAGGLER_SHARE > bindings.len() {
            return None;
        }
    }
    Some(stragglers)
}

/// The spans whose interval holds a twist or scale key of the pose (sorted; handles' keys
/// included), and their neighbours, so rounding at an interval's end cannot leave one out: those
/// vertices take θ and scale from the keys (`wgsl/deform_listed.wgsl`). A set of fewer than two
/// keys is constant: no kink.
/// Below this share of a chunk's largest offset, w counts as zero (f32 carries the offsets to
/// ~6e-8 of their size).
pub(super) const W_NEGLIGIBLE: f32 = 1e-7;

/// Whether a chunk can take compact bindings (t, u, v only; `COMPACT_BINDINGS` in
/// `wgsl/deform.wgsl`), and the vertices the compact pass cannot place: the chunk must be of one
/// curve, and the vertices past an end of it (w ≠ 0) or in an influence zone (weight < 1) at most
/// one in [`STRAGGLER_SHARE`] — the listed pass redoes them from their full bindings. None: the
/// full bindings.
///
/// Inside the curve a vertex's w is its closest point's residual, ~1e-12 of its offset rather
/// than 0: below [`W_NEGLIGIBLE`] of the chunk's largest offset it is dropped (it moves the vertex
/// less than f32 resolves the offsets).
pub(super) fn compact_specials(bindings: &[GpuBinding]) -> Option<Vec<u32>> {
    let curve = bindings.first()?.curve;
    if bindings.iter().any(|b| b.curve != curve) {
        return None;
    }
    let reach = bindings.iter().map(|b| b.u.abs().max(b.v.abs())).fold(0.0f32, f32::max);
    let negligible = W_NEGLIGIBLE * reach;
    let specials: Vec<u32> = bindings
        .iter()
        .enumerate()
        .filter(|(_, b)| b.w.abs() > negligible || b.weight < 1.0)
        .map(|(i, _)| i as u32)
        .collect();
    (specials.len() * STRAGGLER_SHARE <= bindings.len()).then_some(specials)
}

/// A chunk's vertices grouped by the span they read (CSR, chunk indices ascending within a span):
/// built once at bind, so listing the vertices of a set of spans costs what they hold.
pub(crate) struct SpanIndex {
    offsets: Vec<u32>,
    vertices: Vec<u32>,
}

impl SpanIndex {
    pub(super) fn new(bindings: &[GpuBinding], k: u32, curves: usize) -> Self {
        let spans = curves * k as usize;
        let mut offsets = vec![0u32; spans + 1];
        for b in bindings {
            offsets[span_index(b, k) as usize + 1] += 1;
        }
        for s in 0..spans {
            offsets[s + 1] += offsets[s];
        }
        let mut fill = offsets.clone();
        let mut vertices = vec![0u32; bindings.len()];
        for (i, b) in bindings.iter().enumerate() {
            let s = span_index(b, k) as usize;
            vertices[fill[s] as usize] = i as u32;
            fill[s] += 1;
        }
        Self { offsets, vertices }
    }

    /// The vertices of curve `c`, K spans a curve (sorted by span, then index).
    pub(super) fn of_curve(&self, c: usize, k: usize) -> &[u32] {
        let (a, b) = ((c * k).min(self.offsets.len() - 1), ((c + 1) * k).min(self.offsets.len() - 1));
        &self.vertices[self.offsets[a] as usize..self.offsets[b] as usize]
    }

    /// The vertices reading span `s` (global index curve·K + k).
    pub(super) fn of(&self, s: u32) -> &[u32] {
        let s = s as usize;
        if s + 1 >= self.offsets.len() {
            return &[];
        }
        &self.vertices[self.offsets[s] as usize..self.offsets[s + 1] as usize]
    }
}

pub(super) fn keyed_spans(posed: &[PosedCurve], k: usize) -> Vec<u32> {
    let intervals = (k - 1) as i64;
    let mut spans = Vec::new();
    for (ci, c) in posed.iter().enumerate() {
        // Where θ or scale may kink: the keys of sets that vary, and with reaches every
        // correction key and measure record.
        let mut ts: Vec<f64> = Vec::new();
        for keys in [&c.twist, &c.scale].into_iter().filter(|keys| keys.keys.len() >= 2) {
            ts.extend(keys.keys.iter().map(|k| k.0));
        }
        if let Some(l) = &c.local {
            ts.extend(l.twist.keys.iter().chain(&l.scale.keys).map(|k| k.0));
            ts.extend(l.measure.iter().map(|r| r.0));
        }
        for t in ts {
            let at = (t * intervals as f64).floor() as i64;
            for j in at - 1..=at + 1 {
                let j = if c.spline.closed() { j.rem_euclid(intervals) } else { j.clamp(0, intervals - 1) };
                spans.push((ci * k) as u32 + j as u32);
            }
        }
    }
    spans.sort_unstable();
    spans.dedup();
    spans
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bindings on curve `curve` at t, K = 5 samples (spans a quarter of t long).
    fn at(curve: u32, t: f32) -> GpuBinding {
        GpuBinding { curve, t, u: 0.0, v: 0.0, w: 0.0, weight: 1.0 }
    }

    #[test]
    fn stragglers_are_the_vertices_outside_their_quads_first_span() {
        let k = 5;
        // 512 vertices: up to 8 stragglers take the one-span build.
        let mut b = vec![at(0, 0.1); 512];
        assert_eq!(quad_stragglers(&b, k), Some(vec![]));
        // Same span, other s: no straggler; the next span, or another curve: stragglers.
        b[1] = at(0, 0.2);
        b[6] = at(0, 0.3);
        b[3] = at(1, 0.1);
        assert_eq!(quad_stragglers(&b, k), Some(vec![3, 6]));
        // A quad's first vertex sets its span, whatever the others share.
        b[4] = at(0, 0.9);
        assert_eq!(quad_stragglers(&b, k), Some(vec![3, 5, 6, 7]));
        // The last, partial quad counts too.
        b.extend([at(0, 0.1), at(0, 0.6)]);
        assert_eq!(quad_stragglers(&b, k), Some(vec![3, 5, 6, 7, 513]));
    }

    #[test]
    fn more_than_one_straggler_in_64_takes_the_span_sharing_build() {
        let k = 5;
        let mut b = vec![at(0, 0.1); 256];
        for q in 0..4 {
            b[4 * q + 1] = at(0, 0.6);
        }
        assert_eq!(quad_stragglers(&b, k).map(|s| s.len()), Some(4), "4 in 256: one in 64");
        b[4 * 60 + 2] = at(0, 0.6);
        assert_eq!(quad_stragglers(&b, k), None, "5 in 256");
    }

    #[test]
    fn compact_bindings_take_one_curve_and_list_the_few_they_cannot_place() {
        let mut b = vec![GpuBinding { u: 0.3, w: 1e-9, ..at(0, 0.5) }; 256];
        assert_eq!(compact_specials(&b), Some(vec![]), "a residual w of 1e-9 next to offsets of 0.3 is dropped");
        // Past an end, or in an influence zone: listed, up to one in 64.
        b[7].w = 0.1;
        b[100].weight = 0.5;
        b[200].w = -0.2;
        b[201].weight = 0.0;
        assert_eq!(compact_specials(&b), Some(vec![7, 100, 200, 201]));
        b[202].w = 1.0;
        assert_eq!(compact_specials(&b), None, "5 in 256");
        // Two curves: the full bindings.
        let mut two = vec![at(0, 0.5); 256];
        two[255] = at(1, 0.5);
        assert_eq!(compact_specials(&two), None);
        assert_eq!(compact_specials(&[]), None);
    }

    #[test]
    fn the_span_index_lists_each_spans_vertices_in_order() {
        // K = 5: spans a quarter of t long (t = 1 reads the last); two curves, spans curve·5 + k.
        let b = vec![at(0, 0.1), at(1, 0.9), at(0, 0.3), at(0, 0.1), at(1, 1.0), at(0, 0.6)];
        let index = SpanIndex::new(&b, 5, 2);
        assert_eq!(index.of(0), &[0, 3][..]);
        assert_eq!(index.of(1), &[2][..]);
        assert_eq!(index.of(2), &[5][..]);
        assert_eq!(index.of(8), &[1, 4][..]);
        assert!(index.of(3).is_empty() && index.of(9).is_empty() && index.of(99).is_empty());
        // Every vertex exactly once, each under the span it reads.
        let mut all: Vec<u32> = (0..10).flat_map(|s| index.of(s).to_vec()).collect();
        all.sort_unstable();
        assert_eq!(all, (0..6).collect::<Vec<u32>>());
    }
}

#[cfg(test)]
mod fan_tests {
    use super::*;

    /// The faces a fan stands for: each consecutive two of a chain, as (v, a, b).
    fn faces_of_fans(offsets: &[u32], fans: &[u32]) -> Vec<[u32; 3]> {
        let mut faces = Vec::new();
        for v in 0..offsets.len() - 1 {
            let fan = &fans[offsets[v] as usize..offsets[v + 1] as usize];
            for chain in fan.split(|&x| x == crate::constants::FAN_BREAK) {
                faces.extend(chain.windows(2).map(|w| [v as u32, w[0], w[1]]));
            }
        }
        faces.sort_unstable();
        faces
    }

    /// Each face once per corner, rotated to start at that corner.
    fn corners(triangles: &[[u32; 3]]) -> Vec<[u32; 3]> {
        let mut all: Vec<[u32; 3]> =
            triangles.iter().flat_map(|t| [[t[0], t[1], t[2]], [t[1], t[2], t[0]], [t[2], t[0], t[1]]]).collect();
        all.sort_unstable();
        all
    }

    #[test]
    fn fans_stand_for_every_face_on_every_vertex_once() {
        // A closed tube (interior fans close), an open strip (boundary fans), and a bowtie: two
        // fans sharing their apex (non-manifold), plus a face repeated.
        let tube = crate::shapes::tube(0.0, 2.0, 0.3, 12, 9);
        let strip: Vec<[u32; 3]> = (0..6).flat_map(|i| [[i, i + 1, i + 8], [i + 1, i + 9, i + 8]]).collect();
        let bowtie = vec![[0, 1, 2], [0, 2, 3], [0, 4, 5], [0, 5, 6], [0, 5, 6]];
        for (name, n, triangles) in
            [("tube", tube.positions.len(), tube.triangles.clone()), ("strip", 16, strip), ("bowtie", 7, bowtie)]
        {
            let (offsets, fans) = vertex_fans(n, &triangles);
            assert_eq!(faces_of_fans(&offsets, &fans), corners(&triangles), "{name}");
            let (ring_offsets, _) = vertex_rings(n, &triangles);
            // Never more entries than the pairs' two a face.
            assert!(fans.len() <= 2 * ring_offsets[n] as usize, "{name}");
        }
        // An interior vertex of the tube: valence + 1 entries, one chain, closed.
        let (offsets, fans) = vertex_fans(tube.positions.len(), &tube.triangles);
        let (ring_offsets, _) = vertex_rings(tube.positions.len(), &tube.triangles);
        let v = 4 * 9 + 3;
        let fan = &fans[offsets[v] as usize..offsets[v + 1] as usize];
        assert_eq!(fan.len() as u32, ring_offsets[v + 1] - ring_offsets[v] + 1);
        assert_eq!(fan.first(), fan.last());
        assert!(!fan.contains(&crate::constants::FAN_BREAK));
    }
}
