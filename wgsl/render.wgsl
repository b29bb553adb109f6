// Headless picture of a mesh: shaded triangles (flagged vertices keep their colour), then the
// axial curves and a few LCF axes as lines. Not a compute stage: `vs_main` feeds `fs_surface`
// for triangles and `fs_line` for lines. Twin of nothing: pictures are checked by tests on the
// PNG (coverage, colours), not against a CPU render.

struct Camera {
    view_proj: mat4x4<f32>,
    // Direction towards the light, in world space (w unused).
    light: vec4<f32>,
}

@group(0) @binding(0) var<uniform> camera: Camera;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec3<f32>,
}

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) color: vec3<f32>,
}

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    return VertexOut(camera.view_proj * vec4<f32>(v.position, 1.0), v.normal, v.color);
}

@fragment
fn fs_surface(f: VertexOut) -> @location(0) vec4<f32> {
    // Two-sided Lambert with ambient: ribbons are seen from both sides.
    let n = normalize(f.normal);
    let diffuse = abs(dot(n, camera.light.xyz));
    return vec4<f32>(f.color * (0.35 + 0.65 * diffuse), 1.0);
}

@fragment
fn fs_line(f: VertexOut) -> @location(0) vec4<f32> {
    return vec4<f32>(f.color, 1.0);
}
