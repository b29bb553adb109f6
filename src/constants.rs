//! The constants the WGSL stages and Rust share, defined once. The crate compiles this file as
//! `crate::constants`; `build.rs` reads the same lines and writes each one into a WGSL
//! prelude that every compute stage starts with (`const NAME: u32 = 64u;`), so no shader
//! declares them itself. One `pub const NAME: u32|f32 = literal;` a line, nothing else.

/// Invocations per workgroup of every per-vertex and per-sample stage.
pub const WG_SIZE: u32 = 64;
/// Curves per workgroup of the frames scan (its spline solve keeps a row of workgroup memory
/// per curve).
pub const SCAN_WG: u32 = 4;
/// Most keys in one twist or scale set, handle keys included (`crate::limits::MAX_KEYS`).
pub const MAX_KEYS: u32 = 64;
/// Highest curve degree (`crate::curve::MAX_DEGREE`).
pub const MAX_DEGREE: u32 = 5;
/// Radii a cross-section stores (`crate::detect::sections::KNOTS`).
pub const KNOTS: u32 = 16;
/// Detect flag bits (`crate::detect::FLAG_*`).
pub const FLAG_FOLD: u32 = 1;
/// Detect flag bit: the vertex overlaps another part of the surface.
pub const FLAG_OVERLAP: u32 = 2;
/// Detect flag bit: the vertex is close to a contact — near a fold (measure ≥ `NEAR_FOLD`) or
/// within `NEAR_EDGES` mean edges of another part's section. Seeds the exact pass's candidate
/// faces so first contacts are tested, never flagged by itself (`crate::detect::FLAG_NEAR`).
pub const FLAG_NEAR: u32 = 8;
/// A fold measure κ·(o·N) at or above this makes the vertex near a fold: at first contact the
/// inner side's crossing faces measured 0.84–0.999 on the test scenes (`crate::detect::local`).
pub const NEAR_FOLD: f32 = 0.75;
/// How far outside another part's section (in the rest mesh's mean edges) a vertex is near it: a
/// face crossing another has a vertex within one of its edges of the other surface
/// (`crate::detect::sections::Sections::near`).
pub const NEAR_EDGES: f32 = 1.5;
/// What the deform pass writes to the flags (`GpuDeformParams::flags_mode`).
pub const FLAGS_NONE: u32 = 0;
/// The deform pass writes each vertex's fold bit (and clears the rest).
pub const FLAGS_FOLD: u32 = 1;
/// The deform pass clears the flags (detection runs, the fold test off).
pub const FLAGS_CLEAR: u32 = 2;
/// Frame methods (`FrameMethod::gpu_id`).
pub const METHOD_NORMAL_PROJECTION: u32 = 0;
/// Frenet frames (principal normal).
pub const METHOD_FRENET: u32 = 1;
/// Rotation-minimizing frames (double reflection).
pub const METHOD_ROTATION_MINIMIZING: u32 = 2;
/// Newton steps the arc-length inverse takes in an interval (`FrameTable::t_at_arc_length`,
/// `t_at_arc` in `wgsl/shared/along.wgsl`).
pub const ARC_NEWTON_STEPS: u32 = 4;
/// How a curve carries its vertices along it (`GpuCurve::along`, `crate::deform::along`):
/// each vertex at its bound t.
pub const ALONG_NONE: u32 = 0;
/// At the posed arc length of its t, plus the slide.
pub const ALONG_STRETCH: u32 = 1;
/// At its rest arc length, plus the slide (`length: "keep"`).
pub const ALONG_KEEP: u32 = 2;
/// Key interpolations (`Interpolation::gpu_id`).
pub const INTERP_LINEAR: u32 = 0;
/// Cosine-eased blend between keys (eq 16).
pub const INTERP_COSINE: u32 = 1;
/// Natural cubic spline through every key over arc length.
pub const INTERP_CUBIC: u32 = 2;
/// Local fold criteria (`LocalCriterion::gpu_id`).
pub const CRITERION_PRINCIPAL_NORMAL: u32 = 0;
/// The thesis's conservative fold test, κ·|o| ≥ 1.
pub const CRITERION_CONSERVATIVE: u32 = 1;
/// Global (overlap) criteria (`GlobalCriterion::gpu_id`).
pub const GLOBAL_WINDING: u32 = 0;
/// The thesis's plane-pair test (eq 22–30).
pub const GLOBAL_THESIS: u32 = 1;
/// Below this |n_i × n_k| the thesis's test takes two planes as parallel (eq 22;
/// `crate::detect::thesis::PARALLEL`).
pub const THESIS_PARALLEL: f32 = 1e-6;
/// Sections shrink by this share before an inside test (`crate::detect::winding::INSIDE_MARGIN`).
pub const INSIDE_MARGIN: f32 = 0.015;
/// Below this |up − (up·lz)·lz| / |up| the normal projection takes the fallback
/// (`crate::frames::methods::VANISH`).
pub const VANISH: f32 = 1e-9;
/// Below this |c′ × c″| / |c′|³·|c′| a curve counts as straight (`crate::frames::methods::STRAIGHT`).
pub const STRAIGHT: f32 = 1e-5;
/// Region bits (`GpuEngine::region`, `wgsl/detect_region.wgsl`): the fold bit as in the flags,
/// the pose's flagged set (red), within one ring of a seed (the candidates' first ring), and
/// a vertex of a crossing face.
pub const REGION_FOLD: u32 = 1;
/// Region bit: in the pose's flagged set.
pub const REGION_FLAGGED: u32 = 2;
/// Region bit: within one face ring of a seed.
pub const REGION_NEAR: u32 = 4;
/// Region bit: a vertex of a crossing face.
pub const REGION_CROSSING: u32 = 8;
/// On the ring the inside test looks at (`wgsl/detect_inside.wgsl`).
pub const REGION_RING: u32 = 16;
/// Region bit: an overlap the pose makes (outside the rest's contact zone), which the inside test
/// confirms or not on a closed mesh.
pub const REGION_OVERLAP: u32 = 32;
/// Which faces the GPU face pass tests (`FaceParams::exact_mode`; `ExactMode`).
pub const EXACT_NONE: u32 = 0;
/// The faces near what the per-vertex tests found.
pub const EXACT_CANDIDATES: u32 = 1;
/// Every face (the ground truth).
pub const EXACT_ALL: u32 = 2;
/// Ends one chain of a vertex's fan and starts the next (`wgsl/normals.wgsl`; `vertex_fans`).
pub const FAN_BREAK: u32 = 4294967295;
/// The bit of a grid chain link that marks its face as tested (`wgsl/detect_faces.wgsl`).
pub const FACE_TESTED: u32 = 2147483648;
/// How far the inside test's rays start off their vertex across their axis, in mean edges
/// (`crate::detect::faces::RAY_SHIFT`): irrational-looking, so no mesh lines up with them.
pub const RAY_SHIFT_U: f32 = 0.0007548;
/// The second offset across the ray's axis (see `RAY_SHIFT_U`).
pub const RAY_SHIFT_W: f32 = 0.0005698;
/// The face pass grid's level-0 cell in mean edges of the rest mesh (`FaceParams::cell`): a
/// regular mesh's faces (boxes up to ~1.3 mean edges) then share one level, so a query visits
/// one level's 27 cells, not two levels' 54.
pub const GRID_CELL: f32 = 1.5;
/// Levels of the face pass's hashed grid: level l has cells of `cell`·2^l, and a face lives at the
/// smallest level whose cell is at least its box's largest side (`wgsl/shared/face_grid.wgsl`).
pub const GRID_LEVELS: u32 = 24;
/// Words of the detection state buffer (counters the passes add to) and of the arguments buffer
/// the indirect face passes are dispatched from (x, y, z, pad each; `wgsl/detect_args.wgsl`).
/// State word: vertices that seed the candidate region.
pub const STATE_SEEDS: u32 = 0;
/// State word: faces inserted into the grid to be tested.
pub const STATE_TESTED: u32 = 1;
/// State word: crossing face pairs found (new versus rest).
pub const STATE_PAIRS: u32 = 2;
/// State word: crossing pairs that cross at rest too.
pub const STATE_REST_PAIRS: u32 = 3;
/// State word: a bit for each grid level that holds a face.
pub const STATE_LEVELS: u32 = 4;
/// State word: vertices on the ring the inside test visits.
pub const STATE_RING: u32 = 5;
/// State word: vertices the overlap pass flagged.
pub const STATE_OVERLAPS: u32 = 6;
/// State word: vertices the overlap pass flagged outside the rest's contact zone (the inside
/// test's seeds beside the crossing faces).
pub const STATE_COUNTED: u32 = 7;
/// State word: vertices the inside test found inside another part (with `STATE_PAIRS`, zero
/// exactly when nothing is flagged).
pub const STATE_INSIDE: u32 = 8;
/// Words of the state buffer.
pub const STATE_WORDS: u32 = 9;
/// Arguments offset: the region pass.
pub const ARGS_REGION: u32 = 0;
/// Arguments offset: clearing the grid's hash heads.
pub const ARGS_CLEAR: u32 = 4;
/// Arguments offset: inserting faces into the grid.
pub const ARGS_INSERT: u32 = 8;
/// Arguments offset: the crossing tests of the inserted faces.
pub const ARGS_CROSS: u32 = 12;
/// Arguments offset: marking the ring around crossing faces.
pub const ARGS_RING: u32 = 16;
/// Arguments offset: the inside test of the ring.
pub const ARGS_INSIDE: u32 = 20;
/// Arguments offset: clearing the previous pose's region bits.
pub const ARGS_REGION_CLEAR: u32 = 24;
/// Whether the region holds a seeded pose's bits (kept across poses, not an argument).
pub const ARGS_DIRTY: u32 = 28;
/// Words of the arguments buffer.
pub const ARGS_WORDS: u32 = 32;
