//! Rust/WGSL struct layouts are checked, not assumed (docs/design.md §7): every struct in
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
                taylor_offset,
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
                measure_offset,
                measure_count,
                up,
                fallback,
                dtwist_offset,
                dtwist_count,
                dscale_offset,
                dscale_count,
                dtwist_interp,
                dscale_interp,
                local,
                local_closing,
                along,
                slide,
                _pad0,
                _pad1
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
        ("ListedVertex", rust_layout!(GpuListedVertex, index, binding, blend, rest_arc, parts)),
        ("Key", rust_layout!(GpuKey, t, value, s, m)),
        ("CurveState", rust_layout!(GpuCurveState, length, closing, _pad0, _pad1)),
        ("Binding", rust_layout!(GpuBinding, curve, t, u, v, w, weight)),
        ("FramesParams", rust_layout!(GpuFramesParams, curve_count, samples_per_curve, _pad0, _pad1)),
        (
            "DeformParams",
            rust_layout!(
                GpuDeformParams,
                vertex_count,
                flags_mode,
                criterion,
                samples_per_curve,
                curve,
                _pad0,
                _pad1,
                _pad2
            ),
        ),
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
                global_criterion,
                segment_offsets,
                segment_vertices,
                radii_offset,
                near
            ),
        ),
        (
            "FaceParams",
            rust_layout!(
                GpuFaceParams,
                vertex_count,
                face_count,
                heads_mask,
                exact_mode,
                winding,
                closed,
                pairs_capacity,
                max_groups,
                cell,
                face_zone,
                vertex_zone,
                near_zone,
                reach_lo_x,
                reach_lo_y,
                reach_lo_z,
                reach_hi_x,
                reach_hi_y,
                reach_hi_z,
                verdict_only,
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

/// Every constant the WGSL shares with Rust has one value. They are defined once, in
/// `src/constants.rs`, which `build.rs` turns into the prelude every compute stage starts with;
/// here each stage's assembled source is read through naga and its constants are compared with
/// the Rust constants the code uses (those derived from `src/constants.rs`, and the ids the
/// enums hand the GPU), so a Rust constant written as a literal again, or a shader that stops
/// taking the prelude, fails.
#[test]
fn wgsl_constants_agree_with_rust() {
    use axdeform::frames::{FrameMethod, Interpolation};
    use axdeform::gpu::{engine, shaders};
    use axdeform::rig::LocalCriterion;
    let expected: Vec<(&str, f64)> = vec![
        ("WG_SIZE", engine::WG_SIZE.into()),
        ("SCAN_WG", engine::SCAN_WG.into()),
        ("MAX_KEYS", axdeform::limits::MAX_KEYS as f64),
        ("MAX_DEGREE", axdeform::curve::MAX_DEGREE as f64),
        ("KNOTS", axdeform::detect::sections::KNOTS as f64),
        ("FLAG_FOLD", axdeform::detect::FLAG_FOLD.into()),
        ("FLAG_OVERLAP", axdeform::detect::FLAG_OVERLAP.into()),
        ("FLAGS_NONE", engine::FLAGS_NONE.into()),
        ("FLAGS_FOLD", engine::FLAGS_FOLD.into()),
        ("FLAGS_CLEAR", engine::FLAGS_CLEAR.into()),
        ("METHOD_NORMAL_PROJECTION", FrameMethod::NormalProjection.gpu_id().into()),
        ("METHOD_FRENET", FrameMethod::Frenet.gpu_id().into()),
        ("METHOD_ROTATION_MINIMIZING", FrameMethod::RotationMinimizing.gpu_id().into()),
        ("INTERP_LINEAR", Interpolation::Linear.gpu_id().into()),
        ("INTERP_COSINE", Interpolation::Cosine.gpu_id().into()),
        ("INTERP_CUBIC", Interpolation::Cubic.gpu_id().into()),
        ("CRITERION_PRINCIPAL_NORMAL", LocalCriterion::PrincipalNormal.gpu_id().into()),
        ("CRITERION_CONSERVATIVE", LocalCriterion::Conservative.gpu_id().into()),
        ("INSIDE_MARGIN", axdeform::detect::winding::INSIDE_MARGIN),
        ("VANISH", axdeform::frames::methods::VANISH),
        ("STRAIGHT", axdeform::frames::methods::STRAIGHT),
    ];
    let stages = [
        ("FRAMES", shaders::FRAMES),
        ("FRAMES_SCAN", shaders::FRAMES_SCAN),
        ("FRAMES_SPANS", shaders::FRAMES_SPANS),
        ("DEFORM", shaders::DEFORM),
        ("DEFORM_LISTED", shaders::DEFORM_LISTED),
        ("DETECT_OVERLAP", shaders::DETECT_OVERLAP),
        ("NORMALS", shaders::NORMALS),
        ("MEMORY_FLOOR", shaders::MEMORY_FLOOR),
    ];
    let mut seen = std::collections::BTreeSet::new();
    for (stage, source) in stages {
        let module = naga::front::wgsl::parse_str(source).unwrap_or_else(|e| panic!("{stage}: {e}"));
        for (_, c) in module.constants.iter() {
            let Some(name) = c.name.as_deref() else { continue };
            let Some(&(_, want)) = expected.iter().find(|e| e.0 == name) else { continue };
            let got = match module.global_expressions[c.init] {
                naga::Expression::Literal(naga::Literal::U32(v)) => f64::from(v),
                naga::Expression::Literal(naga::Literal::I32(v)) => f64::from(v),
                naga::Expression::Literal(naga::Literal::F32(v)) => f64::from(v),
                naga::Expression::Literal(naga::Literal::AbstractInt(v)) => v as f64,
                naga::Expression::Literal(naga::Literal::AbstractFloat(v)) => v,
                ref other => panic!("{stage}: {name} is not a literal: {other:?}"),
            };
            let tolerance = if want.fract() == 0.0 { 0.0 } else { want.abs() * 1e-6 };
            assert!((got - want).abs() <= tolerance, "{stage}: WGSL {name} = {got}, Rust says {want}");
            seen.insert(name.to_owned());
        }
    }
    for (name, _) in &expected {
        assert!(seen.contains(*name), "no shader declares {name} any more: drop it here or restore it");
    }
}

/// What every compute stage declares, read through naga: storage buffers, workgroup memory and
/// workgroup size, each at most what `Pipelines::needs` says — the numbers a device is checked
/// against before an engine is made (so a stage past a WebGPU limit fails by name, not later).
#[test]
fn stages_need_no_more_than_pipelines_needs_says() {
    use axdeform::gpu::shaders::*;
    let stages = [
        ("frames", FRAMES),
        ("frames_scan", FRAMES_SCAN),
        ("frames_spans", FRAMES_SPANS),
        ("deform", DEFORM),
        ("deform_listed", DEFORM_LISTED),
        ("detect_overlap", DETECT_OVERLAP),
        ("normals", NORMALS),
        ("detect_region", DETECT_REGION),
        ("detect_args", DETECT_ARGS),
        ("detect_faces", DETECT_FACES),
        ("detect_pairs", DETECT_PAIRS),
        ("detect_inside", DETECT_INSIDE),
        ("memory_floor", MEMORY_FLOOR),
    ];
    let needs = axdeform::gpu::pipelines::Pipelines::needs(&wgpu::Limits::default());
    let need = |name: &str| needs.iter().find(|n| n.0 == name).unwrap().1;
    let (mut most_storage, mut most_workgroup, mut most_invocations) = (0u64, 0u64, 0u64);
    for (name, source) in stages {
        let module = naga::front::wgsl::parse_str(source).unwrap_or_else(|e| panic!("{name}: {e}"));
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).unwrap();
        let storage = module
            .global_variables
            .iter()
            .filter(|(_, g)| matches!(g.space, naga::AddressSpace::Storage { .. }))
            .count() as u64;
        let workgroup: u64 = module
            .global_variables
            .iter()
            .filter(|(_, g)| g.space == naga::AddressSpace::WorkGroup)
            .map(|(_, g)| u64::from(layouter[g.ty].size))
            .sum();
        let size = module
            .entry_points
            .iter()
            .map(|e| e.workgroup_size.iter().map(|&s| u64::from(s)).product::<u64>())
            .max()
            .unwrap();
        assert!(storage <= need("max_storage_buffers_per_shader_stage"), "{name}: {storage} storage buffers");
        assert!(
            workgroup <= need("max_compute_workgroup_storage_size"),
            "{name}: {workgroup} bytes of workgroup memory"
        );
        assert!(size <= need("max_compute_invocations_per_workgroup"), "{name}: {size} invocations a workgroup");
        most_storage = most_storage.max(storage);
        most_workgroup = most_workgroup.max(workgroup);
        most_invocations = most_invocations.max(size);
    }
    // The declared needs are the stages' own, not loose bounds.
    assert_eq!(most_storage, need("max_storage_buffers_per_shader_stage"));
    assert_eq!(most_workgroup, need("max_compute_workgroup_storage_size"));
    assert_eq!(most_invocations, need("max_compute_invocations_per_workgroup"));
    // WebGPU's guaranteed defaults meet every need; WebGL2's downlevel limits (no compute) do not.
    assert!(needs.iter().all(|(_, needed, has)| needed <= has), "{needs:?}");
    let webgl = axdeform::gpu::pipelines::Pipelines::needs(&wgpu::Limits::downlevel_webgl2_defaults());
    assert!(webgl.iter().any(|(name, needed, has)| *name == "max_storage_buffers_per_shader_stage" && has < needed));
}
