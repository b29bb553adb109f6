// A mesh drawn straight from the engine's buffers (`render::BufferDraw`, the draw stage of
// `axdeform bench`): positions and normals as two vertex buffers of 3 × f32, two-sided Lambert.
// Checked by the embed example's test and `bench`; a twin of nothing on the CPU.

struct DrawCamera {
    view_proj: mat4x4<f32>,
    light: vec4<f32>,
}

@group(0) @binding(0) var<uniform> camera: DrawCamera;

struct DrawOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
}

@vertex
fn vs_main(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>) -> DrawOut {
    return DrawOut(camera.view_proj * vec4<f32>(position, 1.0), normal);
}

@fragment
fn fs_main(f: DrawOut) -> @location(0) vec4<f32> {
    let shade = 0.35 + 0.65 * abs(dot(normalize(f.normal), camera.light.xyz));
    return vec4<f32>(vec3<f32>(0.72, 0.76, 0.82) * shade, 1.0);
}
