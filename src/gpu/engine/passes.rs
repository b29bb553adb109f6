//! Recording the per-pose passes into a command encoder (frames, deform and its listed pass,
//! normals, overlap, memory floor; detection's later passes are in `detect.rs`), and the
//! blocking conveniences built on them.

use super::*;

impl GpuEngine {
    /// Records the normals pass (after a deform pass): the posed surface's area-weighted vertex
    /// normals into [`GpuEngine::normals`]. Nothing before [`GpuEngine::set_faces`].
    pub fn encode_normals(&self, encoder: &mut wgpu::CommandEncoder) {
        let Some(pass_data) = &self.normals else { return };
        if self.vertex_count == 0 {
            return;
        }
        let p = self.ctx.pipelines();
        let mut pass = encoder
            .begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(p.normals.label), timestamp_writes: None });
        pass.set_pipeline(&p.normals.pipeline);
        pass.set_bind_group(0, &pass_data.bind_group, &[]);
        self.dispatch(&mut pass, self.vertex_count as u32);
    }

    /// Uploads a pose and records its passes into the caller's encoder — frames, deform, and the
    /// normals once the engine has faces — without waiting: the pose's positions (and normals)
    /// are in [`GpuEngine::positions`] when the caller's command buffer has run. Per pose the CPU
    /// writes only per-curve data (control points, knots, keys: [`GpuEngine::upload_pose`]) and,
    /// when a key's interval changes, the listed pass's vertex list. Detection adds the broad
    /// phase over curve samples on the CPU, [`GpuEngine::upload_detection`] (bytes per curve
    /// segment) and [`GpuEngine::encode_detect`]: nothing per vertex or face.
    pub fn encode_pose(&mut self, encoder: &mut wgpu::CommandEncoder, posed: &[PosedCurve]) -> Result<(), Error> {
        self.upload_pose(posed)?;
        self.encode_frames(encoder);
        self.encode_deform(encoder);
        self.encode_normals(encoder);
        Ok(())
    }

    /// Records the frames pass, the scan, θ per sample and the spans pass.
    pub fn encode_frames(&self, encoder: &mut wgpu::CommandEncoder) {
        self.encode_frames_passes(encoder, &[0, 1, 2, 3]);
    }

    /// Records the frames stage's dispatches `which` (indices into [`FRAMES_PASSES`]), in that
    /// order, in one compute pass: [`GpuEngine::encode_frames`] records all three, a profiler
    /// (the web page's `profile`) one at a time. Each reads what the one before it wrote.
    pub fn encode_frames_passes(&self, encoder: &mut wgpu::CommandEncoder, which: &[usize]) {
        let p = self.ctx.pipelines();
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("axdeform.frames"),
            timestamp_writes: None,
        });
        let per_sample = ((self.curve_count * self.samples_per_curve) as u32).div_ceil(WG_SIZE);
        for &i in which {
            match i {
                0 => {
                    pass.set_pipeline(&p.frames.pipeline);
                    pass.set_bind_group(0, &*self.frames_bg.borrow(), &[]);
                    pass.dispatch_workgroups(per_sample, 1, 1);
                }
                1 => {
                    pass.set_pipeline(&p.frames_scan.pipeline);
                    pass.set_bind_group(0, &self.scan_bg, &[]);
                    pass.dispatch_workgroups((self.curve_count as u32).div_ceil(SCAN_WG), 1, 1);
                }
                2 => {
                    pass.set_pipeline(&p.frames_theta.pipeline);
                    pass.set_bind_group(0, &self.theta_bg, &[]);
                    pass.dispatch_workgroups(per_sample, 1, 1);
                }
                _ => {
                    pass.set_pipeline(&p.frames_spans.pipeline);
                    pass.set_bind_group(0, &self.spans_bg, &[]);
                    pass.dispatch_workgroups(per_sample, 1, 1);
                }
            }
        }
    }

    /// Records one full-mesh stage over every chunk, a quad of vertices per invocation, chunk i
    /// with the build of the stage and the bind group `pick(i)` gives.
    fn encode_per_quad<'a>(
        &'a self,
        encoder: &mut wgpu::CommandEncoder,
        pick: impl Fn(usize) -> (&'a Stage, &'a wgpu::BindGroup),
    ) {
        if self.chunks.is_empty() {
            return;
        }
        let mut pass = encoder
            .begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(pick(0).0.label), timestamp_writes: None });
        for (i, chunk) in self.chunks.iter().enumerate() {
            let (stage, group) = pick(i);
            pass.set_pipeline(&stage.pipeline);
            pass.set_bind_group(0, group, &[]);
            self.dispatch(&mut pass, chunk.len.div_ceil(QUAD) as u32);
        }
    }

    /// Dispatches `invocations` invocations of the bound stage, in two dimensions past the
    /// per-dimension workgroup limit (`invocation_index` in `wgsl/shared/dispatch.wgsl`).
    pub(super) fn dispatch(&self, pass: &mut wgpu::ComputePass<'_>, invocations: u32) {
        self.dispatch_groups(pass, invocations.div_ceil(WG_SIZE));
    }

    /// Dispatches `groups` workgroups, in two dimensions past the per-dimension limit.
    fn dispatch_groups(&self, pass: &mut wgpu::ComputePass<'_>, groups: u32) {
        let x = groups.min(self.ctx.limits.max_compute_workgroups_per_dimension);
        pass.dispatch_workgroups(x, groups.div_ceil(x), 1);
    }

    /// Records the deform pass over every chunk (each in its build: one span per quad or
    /// shared), then the listed pass over the chunks' vertices in intervals that hold a key and
    /// their stragglers (none: no listed pass).
    pub fn encode_deform(&self, encoder: &mut wgpu::CommandEncoder) {
        let p = self.ctx.pipelines();
        self.encode_per_quad(encoder, |i| {
            let chunk = &self.chunks[i];
            let carried = self.carried.get();
            (p.deform(carried, chunk.build), &chunk.bind_groups[usize::from(carried)])
        });
        if self.chunks.iter().all(|c| c.listed.borrow().is_none()) {
            return;
        }
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some(p.deform_listed.label),
            timestamp_writes: None,
        });
        pass.set_pipeline(&p.deform_listed.pipeline);
        for chunk in &self.chunks {
            if let Some(listed) = &*chunk.listed.borrow() {
                pass.set_bind_group(0, &listed.bind_group, &[]);
                self.dispatch(&mut pass, listed.count);
            }
        }
    }

    /// Records the memory-floor pass over every chunk (`wgsl/memory_floor.wgsl`): the deform
    /// pass's reads and writes without its math, for benchmarks. Overwrites the positions. Not
    /// part of the API: a probe for the crate's benches.
    #[doc(hidden)]
    pub fn encode_memory_floor(&self, encoder: &mut wgpu::CommandEncoder) {
        let (stage, groups) = self.floor.get_or_init(|| {
            let stage = Stage::new(
                &self.ctx.device,
                "axdeform.memory_floor",
                crate::gpu::shaders::MEMORY_FLOOR,
                crate::gpu::pipelines::FLOOR_SLOTS,
            );
            let groups = self
                .chunks
                .iter()
                .map(|c| {
                    stage.bind_parts(
                        &self.ctx.device,
                        &[Part::Whole(&c.deform_params), Part::Whole(&c.bindings), self.chunk_positions(c)],
                    )
                })
                .collect();
            (stage, groups)
        });
        self.encode_per_quad(encoder, |i| (stage, &groups[i]));
    }

    /// Records the overlap pass (after a deform pass with detection on, which wrote the fold
    /// bits: it reads the deformed positions and the flags, and the broad phase from
    /// [`GpuEngine::upload_detection`]): one workgroup a busy segment, in each chunk. Nothing when
    /// no segment is busy. Part of [`GpuEngine::encode_detect`].
    pub(super) fn encode_overlap(&self, encoder: &mut wgpu::CommandEncoder) {
        let p = self.ctx.pipelines();
        if !self.overlap_enabled || self.chunks.iter().all(|c| c.detect_values.work_count == 0) {
            return;
        }
        // Its own compute pass: it reads and updates the flags the deform pass wrote.
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some(p.detect_overlap.label),
            timestamp_writes: None,
        });
        pass.set_pipeline(&p.detect_overlap.pipeline);
        for chunk in self.chunks.iter().filter(|c| c.detect_values.work_count > 0) {
            pass.set_bind_group(0, &chunk.detect_group, &[]);
            self.dispatch_groups(&mut pass, chunk.detect_values.work_count);
        }
    }

    /// Uploads a pose and runs its passes ([`GpuEngine::encode_pose`]), waiting for the GPU: the
    /// CLI's and the tests' way; an app records [`GpuEngine::encode_pose`] into its own frame.
    ///
    /// Posing takes `&mut self`, as [`GpuEngine::upload_pose`] and [`GpuEngine::encode_pose`]
    /// do: a pose's upload and the passes that read it cannot be interleaved with another
    /// thread's. An engine shared by threads sits behind a `Mutex`, whose guard is held from the
    /// upload to the read-back. Through a shared reference it does not compile:
    ///
    /// ```compile_fail
    /// fn pose_shared(engine: &axdeform::gpu::GpuEngine, posed: &[axdeform::pose::hierarchy::PosedCurve]) {
    ///     let _ = engine.pose(posed);
    /// }
    /// ```
    ///
    /// and through the lock it does:
    ///
    /// ```no_run
    /// fn pose_locked(
    ///     engine: &std::sync::Mutex<axdeform::gpu::GpuEngine>,
    ///     posed: &[axdeform::pose::hierarchy::PosedCurve],
    /// ) -> Result<Vec<[f32; 3]>, axdeform::Error> {
    ///     let mut engine = engine.lock().expect("not poisoned");
    ///     engine.pose(posed)?;
    ///     engine.read_positions()
    /// }
    /// ```
    pub fn pose(&mut self, posed: &[PosedCurve]) -> Result<(), Error> {
        let ctx = self.ctx.clone();
        ctx.checked("posing", || {
            let mut encoder = self
                .ctx
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("axdeform.pose") });
            self.encode_pose(&mut encoder, posed)?;
            self.ctx.queue.submit([encoder.finish()]);
            self.ctx.wait()
        })
    }

    /// Records with `f`, submits, and waits.
    pub fn run(&self, f: impl FnOnce(&mut wgpu::CommandEncoder)) -> Result<(), Error> {
        let mut encoder =
            self.ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("axdeform") });
        f(&mut encoder);
        self.ctx.queue.submit([encoder.finish()]);
        self.ctx.wait()
    }
}
