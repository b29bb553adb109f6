// The face pass's hashed grid, levelled by size (no twin: the CPU finds the same pairs through a
// BVH, `crossing_pairs` in src/detect/faces.rs). A face lives at the smallest level l whose cell
// side params.cell·2^l is at least its box's largest side, in the cell holding its box's centre:
// one entry a face, so the table's size is known before the pose. A face whose box overlaps
// another's at level l ≥ its own has that face's centre within half a cell of its box, so a
// query visits at most 3 × 3 × 3 cells a level, and looks only at its own level and the coarser
// ones: each pair is met from its finer face once, or from both faces of one level (the lower
// index keeps it).

struct FaceBox {
    lo: vec3<f32>,
    hi: vec3<f32>,
}

fn face_box(f: vec3<u32>) -> FaceBox {
    let a = vertex_position(f.x);
    let b = vertex_position(f.y);
    let c = vertex_position(f.z);
    return FaceBox(min(a, min(b, c)), max(a, max(b, c)));
}

fn boxes_overlap(a: FaceBox, b: FaceBox) -> bool {
    return all(a.lo <= b.hi) && all(b.lo <= a.hi);
}

fn cell_side(level: u32) -> f32 {
    return params.cell * f32(1u << level);
}

fn face_level(b: FaceBox) -> u32 {
    let e = b.hi - b.lo;
    let side = max(e.x, max(e.y, e.z));
    var level = 0u;
    while level + 1u < GRID_LEVELS && cell_side(level) < side {
        level++;
    }
    return level;
}

// Grid coordinate of x at a cell side (clamped far inside the i32 range).
fn grid_coord(x: vec3<f32>, side: f32) -> vec3<i32> {
    return vec3<i32>(clamp(floor(x / side), vec3<f32>(-1073741824.0), vec3<f32>(1073741824.0)));
}

fn home_cell(b: FaceBox, level: u32) -> vec3<i32> {
    return grid_coord(0.5 * (b.lo + b.hi), cell_side(level));
}

// Whether a chain entry's face (box `b` at level `b_level`) has its home in `cell` of `level`:
// the chain holds whatever hashed there, so only its own cell counts and each face is met once.
fn homed_in(b: FaceBox, b_level: u32, level: u32, cell: vec3<i32>) -> bool {
    return b_level == level && all(home_cell(b, level) == cell);
}

fn cell_hash(c: vec3<i32>, level: u32) -> u32 {
    let h = (bitcast<u32>(c.x) * 73856093u) ^ (bitcast<u32>(c.y) * 19349663u) ^ (bitcast<u32>(c.z) * 83492791u)
        ^ (level * 2654435761u);
    return (h ^ (h >> 16u)) & params.heads_mask;
}

// The cells of `level` that can hold the home of a face whose box meets `b`: its box widened by
// half a cell, and a little more, so rounding never drops a neighbour's centre (a face at a
// level has its centre within half a cell of any box its own box meets).
struct CellRange {
    lo: vec3<i32>,
    hi: vec3<i32>,
}

fn cells_meeting(b: FaceBox, level: u32) -> CellRange {
    let side = cell_side(level);
    let reach = vec3<f32>(0.5 * side * 1.001);
    return CellRange(grid_coord(b.lo - reach, side), grid_coord(b.hi + reach, side));
}

// Whether only the verdict was asked (`verdict_only`: prevention's step) and it is in already —
// a new crossing pair or an inside vertex counted makes the pose not clean, whatever else the
// passes would find. (Every module holding this binds `params` and `state`.)
fn verdict_reached() -> bool {
    return params.verdict_only == 1u && (atomicLoad(&state[STATE_PAIRS]) > 0u || atomicLoad(&state[STATE_INSIDE]) > 0u);
}
