// The indirect dispatch arguments of detection's face passes (`args`, a buffer of their own: a
// dispatch cannot read its arguments from a buffer it binds), written on the GPU from what the
// passes before counted (`state`), so the CPU never waits to learn how much there is (one invocation):
// STEP 0 after the seed count: the region pass, when the pose has a seed; the grid's clearing and the insertion over every face, when faces are
// to be tested (`exact: "all"`, or candidates and the pose has a seed), else nothing; 1 after
// the insertion: the crossing test over the tested faces; 2 after it: the ring pass over the
// vertices, on a closed mesh with crossing pairs or counted overlaps (none where only the verdict is
// asked and a pair decided it); 3 after that: the inside test over the vertices, when the ring has any.

override STEP: u32 = 0u;

@group(0) @binding(0) var<uniform> params: FaceParams;
@group(0) @binding(1) var<storage, read> state: array<u32>;
@group(0) @binding(2) var<storage, read_write> args: array<u32>;

// Arguments for `invocations` invocations of WG_SIZE-wide workgroups (`groups` = true: that many
// workgroups), two-dimensional past the per-dimension limit.
fn write_args(at: u32, count: u32, per_group: u32) {
    let groups = (count + per_group - 1u) / per_group;
    let x = min(groups, params.max_groups);
    var y = 1u;
    if x > 0u {
        y = (groups + x - 1u) / x;
    }
    args[at] = x;
    args[at + 1u] = y;
    args[at + 2u] = 1u;
}

@compute @workgroup_size(1)
fn main() {
    if STEP == 0u {
        var run = params.exact_mode == EXACT_ALL;
        if params.exact_mode == EXACT_CANDIDATES && state[STATE_SEEDS] > 0u {
            run = true;
        }
        var faces = 0u;
        var heads = 0u;
        if run {
            faces = params.face_count;
            heads = params.heads_mask + 1u;
        }
        write_args(ARGS_CLEAR, heads, WG_SIZE);
        write_args(ARGS_INSERT, faces, WG_SIZE);
        // The region pass writes every vertex when the pose has a seed; without one the region
        // must read zero, which it does already unless the last pose had a seed (`ARGS_DIRTY`,
        // kept across poses): then it is cleared (a quad of vertices an invocation).
        var vertices = 0u;
        var cleared = 0u;
        if state[STATE_SEEDS] > 0u {
            vertices = params.vertex_count;
            args[ARGS_DIRTY] = 1u;
        } else if args[ARGS_DIRTY] == 1u {
            cleared = (params.vertex_count + 3u) / 4u;
            args[ARGS_DIRTY] = 0u;
        }
        write_args(ARGS_REGION, vertices, WG_SIZE);
        write_args(ARGS_REGION_CLEAR, cleared, WG_SIZE);
    } else if STEP == 1u {
        write_args(ARGS_CROSS, state[STATE_TESTED], WG_SIZE);
    } else if STEP == 2u {
        var vertices = 0u;
        if params.closed == 1u && (state[STATE_PAIRS] > 0u || state[STATE_COUNTED] > 0u) {
            vertices = params.vertex_count;
        }
        // A new crossing pair already says the pose is not clean: where only that is asked, no
        // inside test.
        if params.verdict_only == 1u && state[STATE_PAIRS] > 0u {
            vertices = 0u;
        }
        write_args(ARGS_RING, vertices, WG_SIZE);
    } else {
        var vertices = 0u;
        if state[STATE_RING] > 0u {
            vertices = params.vertex_count;
        }
        write_args(ARGS_INSIDE, vertices, WG_SIZE);
    }
}
