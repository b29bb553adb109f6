// The viewer's window (`src/view/draw.rs`): the posed mesh straight from the engine's buffers —
// positions, normals and detect flags as three vertex buffers — lit from the eye, flagged
// vertices red and fold-only vertices orange (docs/design.md §4's colours), and coloured lines for the
// curves and the handles' gizmos drawn over it. A twin of nothing on the CPU: the screenshots
// the viewer tests take check it.

struct ViewCamera {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
}

@group(0) @binding(0) var<uniform> camera: ViewCamera;

struct MeshOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) @interpolate(flat) flags: u32,
}

@vertex
fn vs_mesh(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>, @location(2) flags: u32) -> MeshOut {
    return MeshOut(camera.view_proj * vec4<f32>(position, 1.0), position, normal, flags);
}

// FLAG_FOLD = 1, FLAG_OVERLAP = 2 (src/constants.rs): red wins over orange.
@fragment
fn fs_mesh(f: MeshOut) -> @location(0) vec4<f32> {
    var n = f.normal;
    if dot(n, n) < 1e-20 {
        // No normal (a vertex without faces): the face's own, from the screen derivatives.
        n = cross(dpdx(f.world), dpdy(f.world));
    }
    let to_eye = normalize(camera.eye.xyz - f.world);
    let shade = 0.3 + 0.7 * abs(dot(normalize(n), to_eye));
    var color = vec3<f32>(0.72, 0.76, 0.82);
    if (f.flags & 2u) != 0u {
        color = vec3<f32>(0.9, 0.05, 0.05);
    } else if (f.flags & 1u) != 0u {
        color = vec3<f32>(1.0, 0.55, 0.0);
    }
    return vec4<f32>(color * shade, 1.0);
}

struct LineOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec3<f32>,
}

@vertex
fn vs_line(@location(0) position: vec3<f32>, @location(1) color: vec3<f32>) -> LineOut {
    return LineOut(camera.view_proj * vec4<f32>(position, 1.0), color);
}

@fragment
fn fs_line(f: LineOut) -> @location(0) vec4<f32> {
    return vec4<f32>(f.color, 1.0);
}
