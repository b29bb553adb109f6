// What both deform stages share: how a vertex is placed, and what they write to the flags.

// `flags_mode`: leave the flags alone (no detection), write the fold bit, or clear them (the
// global test alone).

// A vertex bound by b at its LCF l (eq 4, 13), before the influence blend.
fn at_lcf(b: Binding, l: Lcf) -> vec3<f32> {
    return l.origin + (l.frame.x * b.u + l.frame.y * b.v) * l.scale + l.frame.z * b.w;
}

// Position p blended with the rest position r by the influence weight.
fn blend(r: vec3<f32>, p: vec3<f32>, weight: f32) -> vec3<f32> {
    return r + (p - r) * weight;
}
