// A mesh drawn straight from the engine's buffers (`render::BufferDraw`, the draw stage of
// `axdeform bench`): positions and normals as two vertex buffers of 3 × f32, two-sided Lambert
// lit per vertex. Checked by the embed example's test and `bench`; a twin of nothing on the CPU.

struct DrawCamera {
    view_proj: mat4x4<f32>,
    light: vec4<f32>,
}

@group(0) @binding(0) var<uniform> camera: DrawCamera;

// Lit per vertex (Gouraud): a fragment interpolates one value (per pixel the same light cost
// llvmpipe ~15 % more of the 100 k-vertex viewer draw; BENCHMARKS.md, *The viewer's frame*).
struct DrawOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) shade: f32,
}

@vertex
fn vs_main(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>) -> DrawOut {
    let l = length(normal);
    let shade = select(1.0, 0.35 + 0.65 * abs(dot(normal / l, camera.light.xyz)), l > 0.0);
    return DrawOut(camera.view_proj * vec4<f32>(position, 1.0), shade);
}

@fragment
fn fs_main(f: DrawOut) -> @location(0) vec4<f32> {
    return vec4<f32>(vec3<f32>(0.72, 0.76, 0.82) * f.shade, 1.0);
}
