//! Compute pipelines built from declared binding lists (docs/design.md §7): each stage names its
//! bindings in order, the bind-group layout is generated from that list, index = position.

use super::shaders;

/// What one binding of a stage is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Slot {
    /// A uniform buffer.
    Uniform,
    /// A read-only storage buffer.
    ReadOnly,
    /// A read-write storage buffer.
    ReadWrite,
}

/// What a binding of a bind group points at: a whole buffer, or a byte range of one (a chunk's
/// part of the engine's output buffers).
#[derive(Clone, Copy, Debug)]
pub enum Part<'a> {
    /// The whole buffer.
    Whole(&'a wgpu::Buffer),
    /// (buffer, offset, size) in bytes.
    Range(&'a wgpu::Buffer, u64, u64),
}

/// Which build of the deform pass a chunk runs (`wgsl/deform.wgsl`'s constants).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DeformBuild {
    /// Each vertex loads its own span where it differs from its quad-neighbour's.
    SharedSpans = 0,
    /// Each quad loads its first vertex's span (`ONE_SPAN_QUADS`; the others are listed).
    OneSpan = 1,
    /// One span a quad, and compact bindings: t, u, v only (`COMPACT_BINDINGS`).
    Compact = 2,
}

/// One compute stage: its pipeline and the layout of its bind group 0.
pub struct Stage {
    /// The compute pipeline.
    pub pipeline: wgpu::ComputePipeline,
    /// The layout of its bind group 0.
    pub layout: wgpu::BindGroupLayout,
    /// Its name in GPU labels and errors.
    pub label: &'static str,
}

/// The per-pose stages.
pub struct Pipelines {
    /// Per sample: positions, derivatives, start frames (`wgsl/frames.wgsl`).
    pub frames: Stage,
    /// Per curve: the serial walk — arc length, carried frames, keys (`wgsl/frames_scan.wgsl`).
    pub frames_scan: Stage,
    /// Per sample, after the scan: θ, scale and the keyed intervals (`frames_scan.wgsl`'s
    /// `main_theta`; the scan's bindings).
    pub frames_theta: Stage,
    /// Per interval: the spans the deform pass reads (`wgsl/frames_spans.wgsl`).
    pub frames_spans: Stage,
    /// The deform pass in its six builds, by [`Pipelines::deform`].
    deform: [[Stage; 3]; 2],
    /// The deform pass for listed vertices (`wgsl/deform_listed.wgsl`).
    pub deform_listed: Stage,
    /// The per-vertex overlap test (`wgsl/detect_overlap.wgsl`).
    pub detect_overlap: Stage,
    /// The posed surface's vertex normals (`wgsl/normals.wgsl`).
    pub normals: Stage,
    /// Detection's region pass in its three phases (seed count, region, clear):
    /// `wgsl/detect_region.wgsl`.
    pub region: [Stage; 3],
    /// The face passes' dispatch arguments, four steps (`wgsl/detect_args.wgsl`).
    pub args: [Stage; 4],
    /// The exact face pass: clear and insert (`wgsl/detect_faces.wgsl`), then the pairs
    /// (`wgsl/detect_pairs.wgsl`).
    pub faces: [Stage; 2],
    /// The crossing tests of the inserted faces (`wgsl/detect_pairs.wgsl`).
    pub pairs: Stage,
    /// The inside test around crossing faces: ring, winding (`wgsl/detect_inside.wgsl`).
    pub inside: [Stage; 2],
}

/// Bindings of `wgsl/frames.wgsl`: params, curves, ctrl, knots, samples.
pub const FRAMES_SLOTS: &[Slot] = &[Slot::Uniform, Slot::ReadOnly, Slot::ReadOnly, Slot::ReadOnly, Slot::ReadWrite];
/// Bindings of `wgsl/frames_scan.wgsl`: params, curves, samples, keys, states.
pub const SCAN_SLOTS: &[Slot] = &[Slot::Uniform, Slot::ReadOnly, Slot::ReadWrite, Slot::ReadWrite, Slot::ReadWrite];
/// Bindings of `wgsl/frames_spans.wgsl`: params, curves, samples, spans.
pub const SPANS_SLOTS: &[Slot] = &[Slot::Uniform, Slot::ReadOnly, Slot::ReadOnly, Slot::ReadWrite];
/// Bindings of `wgsl/deform.wgsl`: params, curves, spans, bindings, rest, deformed, flags.
pub const DEFORM_SLOTS: &[Slot] =
    &[Slot::Uniform, Slot::ReadOnly, Slot::ReadOnly, Slot::ReadOnly, Slot::ReadOnly, Slot::ReadWrite, Slot::ReadWrite];
/// Bindings of `wgsl/deform_listed.wgsl`: params, curves, samples, keys, states, listed
/// vertices, rest, deformed, flags.
pub const LISTED_SLOTS: &[Slot] = &[
    Slot::Uniform,
    Slot::ReadOnly,
    Slot::ReadOnly,
    Slot::ReadOnly,
    Slot::ReadOnly,
    Slot::ReadOnly,
    Slot::ReadOnly,
    Slot::ReadWrite,
    Slot::ReadWrite,
];

/// Bindings of `wgsl/detect_region.wgsl`: params, flags, offsets, ring, mesh, state, region,
/// flags again (as quads).
pub const REGION_SLOTS: &[Slot] = &[
    Slot::Uniform,
    Slot::ReadOnly,
    Slot::ReadOnly,
    Slot::ReadOnly,
    Slot::ReadOnly,
    Slot::ReadWrite,
    Slot::ReadWrite,
    Slot::ReadOnly,
];
/// Bindings of `wgsl/detect_args.wgsl`: params, state, args.
pub const ARGS_SLOTS: &[Slot] = &[Slot::Uniform, Slot::ReadOnly, Slot::ReadWrite];
/// Bindings of `wgsl/detect_faces.wgsl`: params, positions, mesh, region, state, heads, lists,
/// boxes.
pub const FACES_SLOTS: &[Slot] = &[
    Slot::Uniform,
    Slot::ReadOnly,
    Slot::ReadOnly,
    Slot::ReadWrite,
    Slot::ReadWrite,
    Slot::ReadWrite,
    Slot::ReadWrite,
    Slot::ReadWrite,
];
/// Bindings of `wgsl/detect_pairs.wgsl`: params, positions, mesh, region, state, heads, lists,
/// pairs, boxes — eight storage buffers, WebGPU's default per-stage limit.
pub const PAIRS_SLOTS: &[Slot] = &[
    Slot::Uniform,
    Slot::ReadOnly,
    Slot::ReadOnly,
    Slot::ReadWrite,
    Slot::ReadWrite,
    Slot::ReadOnly,
    Slot::ReadOnly,
    Slot::ReadWrite,
    Slot::ReadOnly,
];
/// Bindings of `wgsl/detect_inside.wgsl`: params, positions, mesh, offsets, ring, region, state,
/// lists, heads — eight storage buffers, WebGPU's default per-stage limit.
pub const INSIDE_SLOTS: &[Slot] = &[
    Slot::Uniform,
    Slot::ReadOnly,
    Slot::ReadOnly,
    Slot::ReadOnly,
    Slot::ReadOnly,
    Slot::ReadWrite,
    Slot::ReadWrite,
    Slot::ReadWrite,
    Slot::ReadOnly,
];
/// Bindings of `wgsl/normals.wgsl`: params, positions, offsets, fans, normals.
pub const NORMALS_SLOTS: &[Slot] = &[Slot::Uniform, Slot::ReadOnly, Slot::ReadOnly, Slot::ReadOnly, Slot::ReadWrite];

/// Bindings of `wgsl/memory_floor.wgsl` (benchmarks only): params, bindings, deformed.
pub const FLOOR_SLOTS: &[Slot] = &[Slot::Uniform, Slot::ReadOnly, Slot::ReadWrite];

/// Bindings of the overlap pass (`wgsl/shared/detect_bindings.wgsl`): params, curves, samples, keys, states, bindings, deformed,
/// detect data (sections, caps, broad phase), flags — eight storage buffers, WebGPU's default
/// per-stage limit.
pub const DETECT_SLOTS: &[Slot] = &[
    Slot::Uniform,
    Slot::ReadOnly,
    Slot::ReadOnly,
    Slot::ReadOnly,
    Slot::ReadOnly,
    Slot::ReadOnly,
    Slot::ReadOnly,
    Slot::ReadOnly,
    Slot::ReadWrite,
];

/// Every stage's binding list (for [`Pipelines::needs`]).
const ALL_SLOTS: &[&[Slot]] = &[
    FRAMES_SLOTS,
    SCAN_SLOTS,
    SPANS_SLOTS,
    DEFORM_SLOTS,
    LISTED_SLOTS,
    REGION_SLOTS,
    ARGS_SLOTS,
    FACES_SLOTS,
    PAIRS_SLOTS,
    INSIDE_SLOTS,
    NORMALS_SLOTS,
    FLOOR_SLOTS,
    DETECT_SLOTS,
];

/// Workgroup memory of the hungriest stage: `frames_scan.wgsl`'s ten key arrays, a row of
/// `MAX_KEYS` f32 for each of its `SCAN_WG` invocations (checked against the shaders through
/// naga: `stages_need_no_more_than_pipelines_needs_says`).
pub const WORKGROUP_BYTES: u32 = 10 * crate::constants::MAX_KEYS * crate::constants::SCAN_WG * 4;

impl Pipelines {
    /// What the stages need of a device, as (limit, needed, what `limits` has): storage buffers
    /// a stage, bind groups, invocations and x size of a workgroup, workgroup memory. All within
    /// WebGPU's guaranteed defaults.
    #[must_use]
    pub fn needs(limits: &wgpu::Limits) -> [(&'static str, u64, u64); 5] {
        let storage = ALL_SLOTS.iter().map(|slots| slots.iter().filter(|s| **s != Slot::Uniform).count()).max();
        let invocations = u64::from(crate::constants::WG_SIZE.max(crate::constants::SCAN_WG));
        [
            (
                "max_storage_buffers_per_shader_stage",
                storage.unwrap_or(0) as u64,
                u64::from(limits.max_storage_buffers_per_shader_stage),
            ),
            ("max_bind_groups", 1, u64::from(limits.max_bind_groups)),
            (
                "max_compute_invocations_per_workgroup",
                invocations,
                u64::from(limits.max_compute_invocations_per_workgroup),
            ),
            ("max_compute_workgroup_size_x", invocations, u64::from(limits.max_compute_workgroup_size_x)),
            (
                "max_compute_workgroup_storage_size",
                u64::from(WORKGROUP_BYTES),
                u64::from(limits.max_compute_workgroup_storage_size),
            ),
        ]
    }

    /// Compiles every stage.
    #[must_use]
    pub fn new(device: &wgpu::Device) -> Self {
        Self {
            frames: Stage::new(device, "axdeform.frames", shaders::FRAMES, FRAMES_SLOTS),
            frames_scan: Stage::new(device, "axdeform.frames_scan", shaders::FRAMES_SCAN, SCAN_SLOTS),
            frames_theta: Stage::with_entry(
                device,
                "axdeform.frames_theta",
                shaders::FRAMES_SCAN,
                SCAN_SLOTS,
                "main_theta",
                &[],
            ),
            frames_spans: Stage::new(device, "axdeform.frames_spans", shaders::FRAMES_SPANS, SPANS_SLOTS),
            deform: [false, true].map(|carried| {
                [DeformBuild::SharedSpans, DeformBuild::OneSpan, DeformBuild::Compact].map(|build| {
                    let one_span = build != DeformBuild::SharedSpans;
                    Stage::with_constants(
                        device,
                        "axdeform.deform",
                        shaders::DEFORM,
                        DEFORM_SLOTS,
                        &[
                            ("CARRIED_FRAMES", f64::from(u8::from(carried))),
                            ("ONE_SPAN_QUADS", f64::from(u8::from(one_span))),
                            ("COMPACT_BINDINGS", f64::from(u8::from(build == DeformBuild::Compact))),
                        ],
                    )
                })
            }),
            deform_listed: Stage::new(device, "axdeform.deform_listed", shaders::DEFORM_LISTED, LISTED_SLOTS),
            detect_overlap: Stage::new(device, "axdeform.detect_overlap", shaders::DETECT_OVERLAP, DETECT_SLOTS),
            normals: Stage::new(device, "axdeform.normals", shaders::NORMALS, NORMALS_SLOTS),
            region: [0, 1, 2].map(|phase| {
                let label = ["axdeform.detect_seeds", "axdeform.detect_region", "axdeform.region_clear"][phase];
                Stage::with_constants(device, label, shaders::DETECT_REGION, REGION_SLOTS, &[("PHASE", phase as f64)])
            }),
            args: [0, 1, 2, 3].map(|step| {
                Stage::with_constants(
                    device,
                    "axdeform.detect_args",
                    shaders::DETECT_ARGS,
                    ARGS_SLOTS,
                    &[("STEP", f64::from(step))],
                )
            }),
            pairs: Stage::new(device, "axdeform.faces_pairs", shaders::DETECT_PAIRS, PAIRS_SLOTS),
            faces: [0, 1].map(|phase| {
                let label = ["axdeform.faces_clear", "axdeform.faces_insert"][phase];
                Stage::with_constants(device, label, shaders::DETECT_FACES, FACES_SLOTS, &[("PHASE", phase as f64)])
            }),
            inside: [0, 1].map(|phase| {
                let label = ["axdeform.inside_ring", "axdeform.inside_winding"][phase];
                Stage::with_constants(device, label, shaders::DETECT_INSIDE, INSIDE_SLOTS, &[("PHASE", phase as f64)])
            }),
        }
    }

    /// The deform pass built for a rig with (`carried`) or without curves that carry their frames
    /// (without, the carried frames' code is compiled out: `CARRIED_FRAMES` in
    /// `wgsl/shared/span_lcf.wgsl`), and for a chunk's [`DeformBuild`].
    #[must_use]
    pub fn deform(&self, carried: bool, build: DeformBuild) -> &Stage {
        &self.deform[usize::from(carried)][build as usize]
    }
}

impl Stage {
    pub(crate) fn new(device: &wgpu::Device, label: &'static str, source: &str, slots: &[Slot]) -> Self {
        Self::with_constants(device, label, source, slots, &[])
    }

    /// The stage with its pipeline-overridable constants set.
    fn with_constants(
        device: &wgpu::Device,
        label: &'static str,
        source: &str,
        slots: &[Slot],
        constants: &[(&str, f64)],
    ) -> Self {
        Self::with_entry(device, label, source, slots, "main", constants)
    }

    /// The stage of entry point `entry` (a module may hold two stages over the same bindings).
    fn with_entry(
        device: &wgpu::Device,
        label: &'static str,
        source: &str,
        slots: &[Slot],
        entry: &str,
        constants: &[(&str, f64)],
    ) -> Self {
        let entries: Vec<wgpu::BindGroupLayoutEntry> = slots
            .iter()
            .enumerate()
            .map(|(i, slot)| wgpu::BindGroupLayoutEntry {
                binding: i as u32,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: match slot {
                    Slot::Uniform => wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    Slot::ReadOnly | Slot::ReadWrite => wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Storage { read_only: *slot == Slot::ReadOnly },
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                },
                count: None,
            })
            .collect();
        let layout =
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(label), entries: &entries });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(label),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(label),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(label),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some(entry),
            compilation_options: wgpu::PipelineCompilationOptions { constants, ..Default::default() },
            cache: None,
        });
        Self { pipeline, layout, label }
    }

    /// A bind group over `buffers`, in slot order.
    #[must_use]
    pub fn bind(&self, device: &wgpu::Device, buffers: &[&wgpu::Buffer]) -> wgpu::BindGroup {
        let parts: Vec<Part<'_>> = buffers.iter().map(|&b| Part::Whole(b)).collect();
        self.bind_parts(device, &parts)
    }

    /// A bind group over whole buffers and byte ranges of buffers, in slot order.
    #[must_use]
    pub fn bind_parts(&self, device: &wgpu::Device, parts: &[Part<'_>]) -> wgpu::BindGroup {
        let entries: Vec<wgpu::BindGroupEntry> = parts
            .iter()
            .enumerate()
            .map(|(i, p)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: match *p {
                    Part::Whole(b) => b.as_entire_binding(),
                    Part::Range(b, offset, size) => wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: b,
                        offset,
                        size: wgpu::BufferSize::new(size),
                    }),
                },
            })
            .collect();
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(self.label),
            layout: &self.layout,
            entries: &entries,
        })
    }
}
