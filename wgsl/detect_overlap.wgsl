// Detect pass, per vertex: the axial winding count, twin of `winding` in `src/detect/winding.rs`
// (read that file's docs for the criterion), or under `global_criterion: "thesis"` the thesis's
// plane-pair test, twin of `thesis_flag` in `src/detect/thesis.rs`. Runs after the deform pass with detection on (it
// reads the deformed positions and the fold bits deform wrote) and ORs FLAG_OVERLAP and FLAG_NEAR
// (within the near band of a section other than its own) into the vertex's flags. It runs only over the segments that are not clean, one workgroup each: on an
// ordinary pose there are none and the pass is not dispatched. The region and the exact face
// pass follow on the GPU (wgsl/detect_region.wgsl, wgsl/detect_faces.wgsl).

// `INSIDE_MARGIN` in src/detect/winding.rs.
const TAU: f32 = 6.28318530717959;

fn radius_knot(ci: u32, k: u32, j: u32) -> f32 {
    return bitcast<f32>(detect_data[params.radii_offset + (ci * (params.segments_per_curve + 1u) + k) * KNOTS + j]);
}

// `Sections::radius_at`.
fn radius_at(ci: u32, k: u32, s: f32, angle: f32) -> f32 {
    var x = angle / TAU;
    x = (x - floor(x)) * f32(KNOTS);
    let j = min(u32(floor(x)), KNOTS - 1u);
    let f = x - f32(j);
    let j1 = (j + 1u) % KNOTS;
    let ra = radius_knot(ci, k, j) * (1.0 - f) + radius_knot(ci, k, j1) * f;
    let rb = radius_knot(ci, k + 1u, j) * (1.0 - f) + radius_knot(ci, k + 1u, j1) * f;
    return ra * (1.0 - s) + rb * s;
}

fn cap_height(ci: u32, end: u32) -> f32 {
    return bitcast<f32>(detect_data[params.caps_offset + 2u * ci + end]);
}

// What `inside_section` and `inside_cap` answer: inside (shrunk by INSIDE_MARGIN), and within
// the near band past it (`Sections::near`).
const AT_INSIDE: u32 = 1u;
const AT_NEAR: u32 = 2u;

// `inside_section`: p inside curve ci's section at t (samples k, k+1, fraction s), near it?
fn inside_section(ci: u32, k: u32, s: f32, t: f32, p: vec3<f32>) -> u32 {
    let l = lcf_at(ci, t);
    if abs(l.scale) < 1e-12 {
        return 0u;
    }
    let o = p - l.origin;
    let x = dot(o, l.frame.x) / l.scale;
    let y = dot(o, l.frame.y) / l.scale;
    let r = length(vec2<f32>(x, y));
    let radius = radius_at(ci, k, s, atan2(y, x));
    return select(0u, AT_INSIDE, r < radius * (1.0 - INSIDE_MARGIN)) | select(0u, AT_NEAR, r < radius + params.near);
}

// `inside_cap`: p inside the cap past end `end` of open curve ci, near it?
fn inside_cap(ci: u32, end: u32, p: vec3<f32>) -> u32 {
    let height = cap_height(ci, end);
    if height <= 0.0 {
        return 0u;
    }
    let l = lcf_at(ci, f32(end));
    if abs(l.scale) < 1e-12 {
        return 0u;
    }
    let o = p - l.origin;
    var along = dot(o, l.frame.z);
    if end == 0u {
        along = -along;
    }
    if along <= 0.0 {
        return 0u;
    }
    let x = dot(o, l.frame.x) / l.scale;
    let y = dot(o, l.frame.y) / l.scale;
    var k = 0u;
    if end == 1u {
        k = params.segments_per_curve - 1u;
    }
    let radius = radius_at(ci, k, f32(end), atan2(y, x));
    let base = radius * (1.0 - INSIDE_MARGIN);
    if base <= 0.0 {
        return 0u;
    }
    let r = length(vec2<f32>(x, y));
    let a = r / base;
    let b = along / (height * (1.0 - INSIDE_MARGIN));
    // The near band grows both axes.
    let an = r / (radius + params.near);
    let bn = along / (height + params.near);
    return select(0u, AT_INSIDE, a * a + b * b < 1.0) | select(0u, AT_NEAR, an * an + bn * bn < 1.0);
}

// `cap_end`: the cap a vertex belongs to (0 or 1), or 2 for none.
fn cap_end(b: Binding, closed: bool) -> u32 {
    if closed || abs(b.w) <= 1e-6 * length(vec2<f32>(b.u, b.v)) + 1e-12 {
        return 2u;
    }
    if b.t <= 0.0 && b.w < 0.0 {
        return 0u;
    }
    if b.t >= 1.0 && b.w > 0.0 {
        return 1u;
    }
    return 2u;
}

fn cyclic_distance(a: f32, b: f32, closed: bool) -> f32 {
    var d = abs(a - b);
    if closed {
        d = min(d, 1.0 - d);
    }
    return d;
}

// Events the scan of the candidate list hands to the inside tests: the scan itself is a few
// loads and two dot products per candidate; the tests (an LCF evaluation each) run only for
// the few events found, in batches of MAX_EVENTS, so the hot loop stays small.
const MAX_EVENTS: u32 = 8u;
const EVENT_FORWARD: u32 = 0u;
const EVENT_BACKWARD: u32 = 1u;
const EVENT_CAP_START: u32 = 2u;
const EVENT_CAP_END: u32 = 3u;

// `winding(...)` for a vertex bound by b at posed position p, as flag bits: FLAG_OVERLAP for
// `overlaps()`, FLAG_NEAR for `near`; `folded` by the principal-normal fold measure.
fn overlaps(b: Binding, p: vec3<f32>, folded: bool) -> u32 {
    if b.weight < 1.0 {
        return 0u;
    }
    let own = b.curve;
    let oc = curves[own];
    let ks = table_interval(oc, b.t);
    let k_own = u32(ks.x);
    var t_own = clamp(b.t, 0.0, 1.0);
    if oc.closed == 1u {
        t_own = b.t - floor(b.t);
    }
    let per_curve = params.segments_per_curve;
    let g_own = own * per_curve + k_own;
    let first = detect_data[params.offsets_offset + g_own];
    let last = detect_data[params.offsets_offset + g_own + 1u];
    if first == last {
        return 0u;
    }
    let h = 1.0 / f32(per_curve);
    let own_cap = cap_end(b, oc.closed == 1u);
    var best = 2.0;
    var best_value = 0;
    var best_near = 0;
    var count = 0;
    var sheets = 0;
    var near = 0;
    var event_g: array<u32, MAX_EVENTS>;
    var event_s: array<f32, MAX_EVENTS>;
    var event_kind: array<u32, MAX_EVENTS>;
    var n = first;
    loop {
        // Scan: collect events until the batch is full or the list ends.
        var events = 0u;
        while n < last && events + 2u < MAX_EVENTS {
            let g = detect_data[params.candidates_offset + n];
            n++;
            let sp = params.spheres_offset + 4u * g;
            let d = p - vec3<f32>(
                bitcast<f32>(detect_data[sp]),
                bitcast<f32>(detect_data[sp + 1u]),
                bitcast<f32>(detect_data[sp + 2u]),
            );
            let radius = bitcast<f32>(detect_data[sp + 3u]);
            if dot(d, d) > radius * radius {
                continue;
            }
            let ci = g / per_curve;
            let k = g % per_curve;
            // Single fields, not whole structs.
            let base = curves[ci].sample_offset + k;
            let fa = dot(samples[base].frame_z, p - samples[base].position);
            let fb = dot(samples[base + 1u].frame_z, p - samples[base + 1u].position);
            if (fa >= 0.0) != (fb >= 0.0) {
                event_g[events] = g;
                event_s[events] = fa / (fa - fb);
                event_kind[events] = select(EVENT_BACKWARD, EVENT_FORWARD, fa > fb);
                events++;
            }
            if curves[ci].closed == 0u {
                for (var end = 0u; end < 2u; end++) {
                    let at_end = select(k == 0u, k + 1u == per_curve, end == 1u);
                    let is_own = ci == own && own_cap == end;
                    if at_end && !is_own && cap_height(ci, end) > 0.0 {
                        event_g[events] = g;
                        event_s[events] = f32(end);
                        event_kind[events] = EVENT_CAP_START + end;
                        events++;
                    }
                }
            }
        }
        // Test: one LCF evaluation per event.
        for (var e = 0u; e < events; e++) {
            let g = event_g[e];
            let ci = g / per_curve;
            let k = g % per_curve;
            let kind = event_kind[e];
            if kind >= EVENT_CAP_START {
                let at = inside_cap(ci, kind - EVENT_CAP_START, p);
                if (at & AT_INSIDE) != 0u {
                    count += 1;
                    sheets += 1;
                }
                near += select(0, 1, (at & AT_NEAR) != 0u);
                continue;
            }
            let s = event_s[e];
            let t = (f32(k) + s) * h;
            let at = inside_section(ci, k, s, t, p);
            var value = 0;
            if (at & AT_INSIDE) != 0u {
                value = select(-1, 1, kind == EVENT_FORWARD);
            }
            let is_near = select(0, 1, (at & AT_NEAR) != 0u);
            count += value;
            sheets += abs(value);
            near += is_near;
            if ci == own {
                let d = cyclic_distance(t, t_own, curves[ci].closed == 1u);
                if d < 1.5 * h && d < best {
                    best = d;
                    best_value = value;
                    best_near = is_near;
                }
            }
        }
        if n >= last {
            break;
        }
    }
    if best < 2.0 {
        count -= best_value;
        sheets -= abs(best_value);
        near -= best_near;
    }
    count += select(1, -1, folded);
    sheets += 1;
    return select(0u, FLAG_OVERLAP, count >= 2 || sheets >= 3) | select(0u, FLAG_NEAR, near > 0);
}

// The largest section radius at sample k of curve ci (`Sections::max_at`).
fn section_max(ci: u32, k: u32) -> f32 {
    var m = 0.0;
    for (var j = 0u; j < KNOTS; j++) {
        m = max(m, radius_knot(ci, k, j));
    }
    return m;
}

// `thesis_flag` (eq 22-30): the vertex's normal plane against the planes at the samples of its
// broad-phase candidates, its own arc-length neighbourhood left out; for non-parallel planes
// the intersection line must pass within 2·r_i of p (its circle) and within the reach of the
// other section's centre (its disc).
fn thesis_flag(b: Binding, p: vec3<f32>) -> bool {
    if b.weight < 1.0 {
        return false;
    }
    let own = b.curve;
    let oc = curves[own];
    let k_own = u32(table_interval(oc, b.t).x);
    let l = lcf_at(own, b.t);
    let ci = l.origin;
    let ni = l.frame.z;
    let ri = length(p - ci);
    if ri <= 0.0 {
        return false;
    }
    let own_arc = arc_length_at(oc, b.t);
    let per_curve = params.segments_per_curve;
    let g_own = own * per_curve + k_own;
    let first = detect_data[params.offsets_offset + g_own];
    let last = detect_data[params.offsets_offset + g_own + 1u];
    for (var n = first; n < last; n++) {
        let g = detect_data[params.candidates_offset + n];
        let c = g / per_curve;
        let k0 = g % per_curve;
        for (var kk = 0u; kk < 2u; kk++) {
            let k = k0 + kk;
            let base = curves[c].sample_offset + k;
            let sp = samples[base].position;
            let reach = section_max(c, k) * abs(samples[base].scale);
            if c == own {
                var d = abs(samples[base].arc_length - own_arc);
                if curves[c].closed == 1u {
                    let length = samples[curves[c].sample_offset + curves[c].sample_count - 1u].arc_length;
                    d = min(d, length - d);
                }
                if d < ri + reach {
                    continue;
                }
            }
            let nk = samples[base].frame_z;
            let dir = cross(ni, nk);
            let len2 = dot(dir, dir);
            if sqrt(len2) <= THESIS_PARALLEL {
                continue;
            }
            // The point of L nearest c_i, written with dir (see the CPU twin): near-parallel
            // planes keep their line in f32.
            let y = cross(dir, ni) * (dot(nk, sp - ci) / len2);
            let inv = inverseSqrt(len2);
            if length(cross(p - ci - y, dir)) * inv < 2.0 * ri && length(cross(sp - ci - y, dir)) * inv < reach {
                return true;
            }
        }
    }
    return false;
}

// One vertex's overlap test.
fn test_vertex(i: u32) {
    let b = bindings[i];
    let p = vec3<f32>(deformed[3u * i], deformed[3u * i + 1u], deformed[3u * i + 2u]);
    if params.global_criterion == GLOBAL_THESIS {
        if thesis_flag(b, p) {
            flags[i] |= FLAG_OVERLAP;
        }
        return;
    }
    let folded = fold_measure(b, lcf_at(b.curve, b.t), fold_terms(b.curve, b.t), CRITERION_PRINCIPAL_NORMAL) >= 1.0;
    let bits = overlaps(b, p, folded);
    if bits != 0u {
        flags[i] |= bits;
    }
}

// One workgroup a busy segment: its invocations share the segment's vertices (this chunk's,
// from the CSR the engine uploaded once), so the CPU lists segments, never vertices.
@compute @workgroup_size(WG_SIZE)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let w = wid.y * nwg.x + wid.x;
    if w >= params.work_count {
        return;
    }
    let g = detect_data[params.work_offset + w];
    let first = detect_data[params.segment_offsets + g];
    let last = detect_data[params.segment_offsets + g + 1u];
    for (var n = first + lid; n < last; n += WG_SIZE) {
        test_vertex(detect_data[params.segment_vertices + n]);
    }
}
