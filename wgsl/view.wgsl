// The viewer's window (`src/view/draw.rs`): the posed mesh straight from the engine's buffers —
// positions, normals and detect flags as three vertex buffers — lit from the eye, flagged
// vertices red and fold-only vertices orange (docs/design.md §4's colours), and coloured lines for the
// curves and the handles' gizmos drawn over it, each a screen-space quad of its own width in
// pixels (the viewer gives widths in logical pixels times the scale factor). A twin of nothing
// on the CPU: the screenshots the viewer tests take check it.

struct ViewCamera {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    // The 3D view's width and height in pixels, and the camera's near distance (clip w there).
    viewport: vec4<f32>,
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
    // The face's own normal, from the screen derivatives, for a vertex without faces (no
    // normal). Taken before the branch: WGSL allows derivatives only in uniform control flow
    // (Chromium's compiler rejects the shader otherwise; naga does not check it).
    let face = cross(dpdx(f.world), dpdy(f.world));
    var n = f.normal;
    if dot(n, n) < 1e-20 {
        n = face;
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

// Six vertices per line (two triangles), `corner` picking the end (0: a, 1: b) and the side.
const LINE_END = array<f32, 6>(0.0, 0.0, 1.0, 1.0, 0.0, 1.0);
const LINE_SIDE = array<f32, 6>(-1.0, 1.0, -1.0, -1.0, 1.0, 1.0);

@vertex
fn vs_line(
    @builtin(vertex_index) corner: u32,
    @location(0) a: vec3<f32>,
    @location(1) b: vec3<f32>,
    @location(2) color: vec3<f32>,
    @location(3) width: f32,
) -> LineOut {
    var ca = camera.view_proj * vec4<f32>(a, 1.0);
    var cb = camera.view_proj * vec4<f32>(b, 1.0);
    // An end behind the near plane is moved along the line onto it, so both ends project.
    let near = camera.viewport.z;
    if ca.w < near && cb.w >= near {
        ca = mix(ca, cb, (near - ca.w) / (cb.w - ca.w));
    } else if cb.w < near && ca.w >= near {
        cb = mix(cb, ca, (near - cb.w) / (ca.w - cb.w));
    }
    let pixels = camera.viewport.xy;
    let along = (cb.xy / cb.w - ca.xy / ca.w) * pixels;
    var dir = vec2<f32>(1.0, 0.0);
    if dot(along, along) > 1e-12 {
        dir = normalize(along);
    }
    let offset = vec2<f32>(-dir.y, dir.x) * (0.5 * width * LINE_SIDE[corner]) * 2.0 / pixels;
    var clip = select(ca, cb, LINE_END[corner] > 0.5);
    clip = vec4<f32>(clip.xy + offset * clip.w, clip.zw);
    if ca.w < near && cb.w < near {
        // Wholly behind the eye: nothing.
        clip = vec4<f32>(0.0, 0.0, 0.0, 0.0);
    }
    return LineOut(clip, color);
}

@fragment
fn fs_line(f: LineOut) -> @location(0) vec4<f32> {
    return vec4<f32>(f.color, 1.0);
}
