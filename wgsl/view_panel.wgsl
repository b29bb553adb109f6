// The viewer's side panel (`src/view/panel.rs`): egui's meshes — positions in points, texture
// coordinates, premultiplied sRGB-gamma colours — times their texture, blended premultiplied.
//
// Nothing is decided per pixel: a gamma target (Bgra8Unorm / Rgba8Unorm, the viewer's choice
// where offered) takes the product as it is, a linear target gets its own entry point. On
// lavapipe, egui-wgpu's shader — the same product, with optional dithering and a software
// filtering path behind uniform flags — cost 8 ms a frame for the panel's background alone at
// 300 × 800 pixels; this one about 1 ms (BENCHMARKS.md, *The viewer's frame*). A twin of nothing
// on the CPU: the viewer's screenshot tests read the panel's pixels.

struct PanelScreen {
    // The target's size in points (pixels / pixels_per_point).
    size: vec2<f32>,
    _pad: vec2<f32>,
}

@group(0) @binding(0) var<uniform> screen: PanelScreen;
@group(1) @binding(0) var panel_texture: texture_2d<f32>;
@group(1) @binding(1) var panel_sampler: sampler;

struct PanelOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
    @location(1) color: vec4<f32>,
}

@vertex
fn vs_panel(@location(0) points: vec2<f32>, @location(1) uv: vec2<f32>, @location(2) color: vec4<f32>) -> PanelOut {
    let clip = vec4<f32>(2.0 * points.x / screen.size.x - 1.0, 1.0 - 2.0 * points.y / screen.size.y, 0.0, 1.0);
    return PanelOut(clip, uv, color);
}

@fragment
fn fs_panel_gamma(f: PanelOut) -> @location(0) vec4<f32> {
    return f.color * textureSample(panel_texture, panel_sampler, f.uv);
}

@fragment
fn fs_panel_linear(f: PanelOut) -> @location(0) vec4<f32> {
    let gamma = f.color * textureSample(panel_texture, panel_sampler, f.uv);
    let low = gamma.rgb / 12.92;
    let high = pow((gamma.rgb + 0.055) / 1.055, vec3<f32>(2.4));
    return vec4<f32>(select(high, low, gamma.rgb < vec3<f32>(0.04045)), gamma.a);
}
