// GPU data layouts shared by every stage. Kept in sync with `src/gpu/types.rs`: the test
// `gpu_layouts_match_wgsl` reads these structs through naga and compares sizes and offsets.

// One curve's header: where its data lives in the shared arrays and how to build its frames.
struct Curve {
    degree: u32,
    n_ctrl: u32,
    taylor_offset: u32,
    knot_offset: u32,
    sample_offset: u32,
    sample_count: u32,
    method: u32,
    closed: u32,
    twist_offset: u32,
    twist_count: u32,
    twist_interp: u32,
    scale_offset: u32,
    scale_count: u32,
    scale_interp: u32,
    // Where every handle has a reach (`src/frames/local.rs`): the key measure's records in
    // `keys` (t, value = μ, s = the posed arc length at t, written by the scan), two a piece.
    measure_offset: u32,
    measure_count: u32,
    up: vec4<f32>,
    fallback: vec4<f32>,
    // The twist and scale corrections (keys over μ, never wrapping) and how they blend.
    dtwist_offset: u32,
    dtwist_count: u32,
    dscale_offset: u32,
    dscale_count: u32,
    dtwist_interp: u32,
    dscale_interp: u32,
    // 1: the closing angle is `local_closing` (the pre-handle curve's), not the scan's own.
    local: u32,
    local_closing: f32,
    // Where vertices take their frames (`ALONG_*`, `along.wgsl`) and the slide (a fraction of
    // the posed arc length).
    along: u32,
    slide: f32,
    _pad0: u32,
    _pad1: u32,
}

// One LCF table sample (`src/frames/table.rs`, `Sample`).
struct Sample {
    position: vec3<f32>,
    arc_length: f32,
    d1: vec3<f32>,
    curvature: f32,
    // Frame lx before twist. In the frames pass: the frame's start value (zero where a Frenet
    // frame is undefined); after the scan: the final untwisted lx.
    frame_x: vec3<f32>,
    // Arc length of [t_k, t_k+1] (frames pass output, scan input).
    segment: f32,
    frame_z: vec3<f32>,
    theta: f32,
    normal: vec3<f32>,
    scale: f32,
    // c(t_k+1) − c(t_k), integrated from c' so it carries no cancellation (zero on the last).
    chord: vec3<f32>,
    // dθ/dt and d(scale)/dt here (scan pass output), and 1 where the interval to the next sample
    // holds a key (`KeyedSample` in `src/frames/table.rs`).
    dtheta: f32,
    dscale: f32,
    exact: u32,
    // cos θ and sin θ here: `lcf_at` turns them by the small angle to θ(t) (GPU only; sin and cos
    // per vertex cost a third of the deform pass on lavapipe).
    cos_theta: f32,
    sin_theta: f32,
}

// One sample interval [t_k, t_k+1] of a posed table as polynomials in s ∈ [0, 1], power basis
// (`Span` in `src/frames/spans.rs`, written by `frames_spans.wgsl`): what the deform pass reads
// per vertex instead of two samples. The fields every vertex reads come first.
struct Span {
    // xyz: c(s) = c0 + s(c1 + s(c2 + s·c3)), the Hermite interpolant of the positions;
    // w: θ(s) likewise, from the samples' θ and dθ/dt.
    c0: vec4<f32>,
    c1: vec4<f32>,
    c2: vec4<f32>,
    c3: vec4<f32>,
    // xyz: dc/ds = c1 + s(d1 + s·d2), from the integrated chord (no cancellation);
    // w: scale(s) = d1.w + s(d2.w + s(more.x + s·more.y)).
    d1: vec4<f32>,
    d2: vec4<f32>,
    // The scale's last two coefficients, then cos θ and sin θ at t_k.
    more: vec4<f32>,
    // Normal projection: the curve's up vector; carried frames: lx at t_k before twist.
    axis: vec4<f32>,
    // lz at t_k: the carried frames' start, and the tangent where dc/ds vanishes.
    frame_z: vec4<f32>,
    // Principal normal (xyz) and curvature (w) at t_k and t_k+1 (fold test only).
    normal_a: vec4<f32>,
    normal_b: vec4<f32>,
    // Frame method, the curve's index, unused, unused.
    kind: vec4<u32>,
}

// A twist or scale key: t and value from the rig; s (arc length) and m (cubic spline second
// derivative) written by the scan pass.
struct Key {
    t: f32,
    value: f32,
    s: f32,
    m: f32,
}

// Per-curve results of the scan pass.
struct CurveState {
    length: f32,
    closing: f32,
    _pad0: f32,
    _pad1: f32,
}

// One part of a vertex the quad deform pass cannot place, for `deform_listed.wgsl`: its index
// in the chunk, a binding and the weight of that binding's place in the vertex's (1 unless the
// vertex blends several curves), its rest arc length (what `ALONG_KEEP` holds), and on a
// vertex's first part how many parts follow from it (0 on the others).
struct ListedVertex {
    index: u32,
    binding: Binding,
    blend: f32,
    rest_arc: f32,
    parts: u32,
}

// Axial coordinates of one vertex (`src/bind/mod.rs`, `Binding`).
struct Binding {
    curve: u32,
    t: f32,
    u: f32,
    v: f32,
    w: f32,
    weight: f32,
}

struct FramesParams {
    curve_count: u32,
    samples_per_curve: u32,
    _pad0: u32,
    _pad1: u32,
}

struct DeformParams {
    vertex_count: u32,
    flags_mode: u32,
    criterion: u32,
    // K: vertex i's span is curve·K + k (`Span`).
    samples_per_curve: u32,
    // The one curve of a chunk with compact bindings (`COMPACT_BINDINGS` in deform.wgsl).
    curve: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

struct DetectParams {
    vertex_count: u32,
    criterion: u32,
    // 1 where the fold test (local) and the overlap test (global) run.
    local_enabled: u32,
    global_enabled: u32,
    // Segments per curve (samples − 1): segment g = curve·(K−1) + k.
    segments_per_curve: u32,
    // Where the parts of `detect_data` start (u32 index): caps (2 f32 per curve), the broad
    // phase's segment spheres (centre, radius: 4 f32 per segment), offsets (one per segment,
    // plus one) and candidate list. Radii start at 0.
    caps_offset: u32,
    spheres_offset: u32,
    offsets_offset: u32,
    candidates_offset: u32,
    // The overlap pass's work: `work_count` segments that are not clean (global indices) at
    // `work_offset`, one workgroup each (none: no dispatch).
    work_offset: u32,
    work_count: u32,
    // GLOBAL_WINDING or GLOBAL_THESIS.
    global_criterion: u32,
    // This chunk's vertices by segment, CSR (chunk-local indices, weight-1 vertices only): segment
    // g's are `detect_data[segment_vertices + detect_data[segment_offsets + g] ..
    // segment_vertices + detect_data[segment_offsets + g + 1]]`.
    segment_offsets: u32,
    segment_vertices: u32,
    // Where the radii start (after the CSRs).
    radii_offset: u32,
    // The near band past the sections (`Sections::near`, rest units): FLAG_NEAR.
    near: f32,
}

// Parameters of the region and face passes (wgsl/detect_region.wgsl, detect_args.wgsl,
// detect_faces.wgsl, detect_inside.wgsl): `GpuFaceParams`.
struct FaceParams {
    vertex_count: u32,
    face_count: u32,
    // Hash table size − 1 (a power of two).
    heads_mask: u32,
    // EXACT_NONE, EXACT_CANDIDATES or EXACT_ALL.
    exact_mode: u32,
    // 1: the winding criterion (the overlaps seed the exact passes, which flag); 0: the flagged
    // set is the overlaps themselves (thesis criterion, or no global test).
    winding: u32,
    // 1 on a closed mesh: the pose's overlaps and the ring around crossing faces are tested for
    // being inside.
    closed: u32,
    // Crossing pairs the pairs buffer holds (the count is kept past it).
    pairs_capacity: u32,
    // Workgroups per dimension of a dispatch.
    max_groups: u32,
    // Side of a level-0 grid cell (GRID_CELL of the rest mesh's mean edges).
    cell: f32,
    // Where the rest's contact zone starts in `mesh` (u32 index): one bit a face, one a vertex.
    face_zone: u32,
    vertex_zone: u32,
    // Where the bits of the vertices near a contact at rest start in `mesh` (one a vertex).
    near_zone: u32,
    // A box holding every posed vertex (the pose's segment spheres and the rest mesh, grown by a
    // cell): the inside test's rays end at its side, not beyond.
    reach_lo_x: f32,
    reach_lo_y: f32,
    reach_lo_z: f32,
    reach_hi_x: f32,
    reach_hi_y: f32,
    reach_hi_z: f32,
    // 1: only whether the pose is clean is asked (prevention): the passes stop once a new
    // crossing pair or an inside vertex is counted, since either decides it.
    verdict_only: u32,
    _pad0: u32,
}





const PI: f32 = 3.14159265358979;
// Relative size below which a projection or a curvature counts as vanished (docs/design.md §2).
// Relative |c' × c''| below which a curve counts as straight (Frenet, principal normal): chosen
// above f32 rounding so both backends agree (`STRAIGHT` in `src/frames/methods.rs`).

// Parameters of the normals pass (wgsl/normals.wgsl).
struct NormalsParams {
    vertex_count: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}
