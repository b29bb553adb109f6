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

// The headlight's shade at a point with unit normal n seen from the eye: two-sided, never black.
fn headlight(position: vec3<f32>, n: vec3<f32>) -> f32 {
    return 0.3 + 0.7 * abs(dot(n, normalize(camera.eye.xyz - position)));
}

// The surface colour of a vertex's detect flags (FLAG_FOLD = 1, FLAG_OVERLAP = 2,
// src/constants.rs): red wins over orange.
fn flag_colour(flags: u32) -> vec3<f32> {
    if (flags & 2u) != 0u {
        return vec3<f32>(0.9, 0.05, 0.05);
    } else if (flags & 1u) != 0u {
        return vec3<f32>(1.0, 0.55, 0.0);
    }
    return vec3<f32>(0.72, 0.76, 0.82);
}

// A mesh with the engine's vertex normals: shaded per vertex (Gouraud), so a fragment
// interpolates one value and looks up its colour. Per pixel, the same light cost 0.75 ms more a
// frame for the fish and ~10 ms for 100 k vertices on lavapipe (BENCHMARKS.md, *The viewer's
// frame*); with diffuse light alone the two differ by less than the mesh's own faceting.
struct MeshOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) shade: f32,
    @location(1) @interpolate(flat) flags: u32,
}

@vertex
fn vs_mesh(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>, @location(2) flags: u32) -> MeshOut {
    // A zero normal (faces that cancel) is lit as if it faced the eye.
    let l = length(normal);
    let shade = select(1.0, headlight(position, normal / l), l > 0.0);
    return MeshOut(camera.view_proj * vec4<f32>(position, 1.0), shade, flags);
}

@fragment
fn fs_mesh(f: MeshOut) -> @location(0) vec4<f32> {
    return vec4<f32>(flag_colour(f.flags) * f.shade, 1.0);
}

// A mesh without vertex normals (its faces exceed the engine's one storage binding): each
// face shaded flat from the screen derivatives of its position.
struct FacetedOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) @interpolate(flat) flags: u32,
}

@vertex
fn vs_faceted(@location(0) position: vec3<f32>, @location(2) flags: u32) -> FacetedOut {
    return FacetedOut(camera.view_proj * vec4<f32>(position, 1.0), position, flags);
}

@fragment
fn fs_faceted(f: FacetedOut) -> @location(0) vec4<f32> {
    let face = cross(dpdx(f.world), dpdy(f.world));
    let l = length(face);
    let shade = select(1.0, headlight(f.world, face / l), l > 0.0);
    return vec4<f32>(flag_colour(f.flags) * shade, 1.0);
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
