//! Rust/WGSL struct layouts are checked, not assumed (STYLE.md §4): every struct in
//! `wgsl/shared/types.wgsl` is read through naga and compared with its `Gpu*` mirror.

use std::mem::{offset_of, size_of};

use axdeform::gpu::types::*;

/// (struct name, size, [(member name, offset)]).
type Layout = (String, u32, Vec<(String, u32)>);

fn wgsl_layouts() -> Vec<Layout> {
    let src = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/wgsl/shared/types.wgsl")).unwrap();
    let module = naga::front::wgsl::parse_str(&src).unwrap();
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let mut out = Vec::new();
    for (handle, ty) in module.types.iter() {
        if let naga::TypeInner::Struct { members, span } = &ty.inner {
            let _ = layouter[handle];
            out.push((
                ty.name.clone().unwrap_or_default(),
                *span,
                members.iter().map(|m| (m.name.clone().unwrap_or_default(), m.offset)).collect(),
            ));
        }
    }
    out
}

macro_rules! rust_layout {
    ($t:ty, $($f:ident),*) => {
        (size_of::<$t>() as u32, vec![$((stringify!($f).to_owned(), offset_of!($t, $f) as u32)),*])
    };
}

#[test]
fn gpu_layouts_match_wgsl() {
    let wgsl = wgsl_layouts();
    let rust = [
        (
            "Curve",
            rust_layout!(
                GpuCurve,
                degree,
                n_ctrl,
                ctrl_offset,
                knot_offset,
                sample_offset,
                sample_count,
                method,
                closed,
                twist_offset,
                twist_count,
                twist_interp,
                scale_offset,
                scale_count,
                scale_interp,
                _pad0,
                _pad1,
                up,
                fallback
            ),
        ),
        (
            "Sample",
            rust_layout!(
                GpuSample, position, arc_length, d1, curvature, frame_x, segment, frame_z, theta, normal, scale, chord,
                dtheta, dscale, exact, cos_theta, sin_theta
            ),
        ),
        ("Span", rust_layout!(GpuSpan, c0, c1, c2, c3, d1, d2, more, axis, frame_z, normal_a, normal_b, kind)),
        ("ListedVertex", rust_layout!(GpuListedVertex, index, binding)),
        ("Key", rust_layout!(GpuKey, t, value, s, m)),
        ("CurveState", rust_layout!(GpuCurveState, length, closing, _pad0, _pad1)),
        ("Binding", rust_layout!(GpuBinding, curve, t, u, v, w, weight)),
        ("FramesParams", rust_layout!(GpuFramesParams, curve_count, samples_per_curve, _pad0, _pad1)),
        ("DeformParams", rust_layout!(GpuDeformParams, vertex_count, flags_mode, criterion, samples_per_curve)),
        ("NormalsParams", rust_layout!(GpuNormalsParams, vertex_count, _pad0, _pad1, _pad2)),
        (
            "DetectParams",
            rust_layout!(
                GpuDetectParams,
                vertex_count,
                criterion,
                local_enabled,
                global_enabled,
                segments_per_curve,
                caps_offset,
                spheres_offset,
                offsets_offset,
                candidates_offset,
                work_offset,
                work_count,
                _pad0
            ),
        ),
    ];
    assert_eq!(
        wgsl.len(),
        rust.len(),
        "every WGSL struct has a Rust mirror: {:?}",
        wgsl.iter().map(|w| &w.0).collect::<Vec<_>>()
    );
    for (name, (size, members)) in rust {
        let w = wgsl.iter().find(|w| w.0 == name).unwrap_or_else(|| panic!("no WGSL struct {name}"));
        assert_eq!(w.1, size, "{name}: WGSL size {} vs Rust {size}", w.1);
        assert_eq!(w.2, members, "{name}: member names and offsets");
    }
}
