// A vertex's `Binding` read as three 8-byte pairs. Lavapipe loads storage memory lane by lane,
// one loop per load instruction, and does not merge a struct's six scalar loads: three pair
// loads took 20 % less time in the memory-floor pass. Expects the including stage to declare
// `bindings: array<vec2<u32>>` over the bindings buffer.

fn load_binding(i: u32) -> Binding {
    let a = bindings[3u * i];
    let b = bindings[3u * i + 1u];
    let c = bindings[3u * i + 2u];
    return Binding(a.x, bitcast<f32>(a.y), bitcast<f32>(b.x), bitcast<f32>(b.y), bitcast<f32>(c.x), bitcast<f32>(c.y));
}
