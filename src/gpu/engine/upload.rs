//! What the CPU writes to the engine: each pose's curves and keys (bytes per curve), the faces
//! around each vertex (once), the listed pass's vertex lists (when the keys' intervals move) and
//! the detection data (per pose, per curve segment).

use super::*;

/// The normals pass (`wgsl/normals.wgsl`) and what it reads: the faces around each vertex, as fans.
pub(super) struct NormalsPass {
    /// 3 × f32 a vertex, mesh order (the positions' layout).
    pub(super) normals: wgpu::Buffer,
    pub(super) bind_group: wgpu::BindGroup,
    /// The region of the pose (`wgsl/detect_region.wgsl`), u32 a vertex, mesh order: written by
    /// detection's passes once [`GpuEngine::prepare_detection`] has run.
    pub(super) region: wgpu::Buffer,
    _params: wgpu::Buffer,
    /// The faces around each vertex as fans ([`vertex_fans`]: CSR offsets, then the chains);
    /// detection's region and inside passes read them too where its welded faces are these.
    pub(super) fan_offsets: wgpu::Buffer,
    pub(super) fans: wgpu::Buffer,
    /// Which faces the fans are of: their count and a hash of their corners.
    pub(super) faces_key: (usize, u64),
}

/// A key for a list of faces (their count and an FNV-1a hash of every corner), so detection can
/// tell whether its welded faces are the ones the normals' fans were built from.
pub(super) fn faces_key(triangles: &[[u32; 3]]) -> (usize, u64) {
    use rayon::prelude::*;
    let hash = triangles
        .par_chunks(1 << 16)
        .enumerate()
        .map(|(i, piece)| {
            let mut h = 0xcbf2_9ce4_8422_2325u64 ^ i as u64;
            for &c in piece.iter().flatten() {
                h = (h ^ u64::from(c)).wrapping_mul(0x0100_0000_01b3);
            }
            h
        })
        .reduce(|| 0, |a, b| a.rotate_left(7) ^ b);
    (triangles.len(), hash)
}

impl GpuEngine {
    /// Writes a pose: the posed curves (after handles and hierarchy, `pose::hierarchy::resolve`)
    /// with their key sets.
    pub fn upload_pose(&mut self, posed: &[PosedCurve]) -> Result<(), Error> {
        let mismatch = |message: String| Error::Usage { place: "GpuEngine::upload_pose".into(), message };
        if posed.len() != self.curve_count {
            return Err(mismatch(format!("a pose of {} curves for an engine of {}", posed.len(), self.curve_count)));
        }
        if let Some(c) = posed.iter().find(|c| c.samples != self.samples_per_curve) {
            return Err(mismatch(format!(
                "the pose has {} samples a curve; the engine was built for {} (samples_per_curve is fixed per engine)",
                c.samples, self.samples_per_curve
            )));
        }
        for (i, c) in posed.iter().enumerate() {
            if c.twist.keys.len() > MAX_KEYS || c.scale.keys.len() > MAX_KEYS {
                return Err(Error::Unsupported {
                    place: "GpuEngine::upload_pose".into(),
                    message: format!("curve {i} has more than {MAX_KEYS} keys in a set"),
                });
            }
        }
        let up = CurveUpload::new(posed, self.samples_per_curve);
        if up.keys.len() > self.curve_count * KEY_SLOTS {
            return Err(Error::Unsupported {
                place: "GpuEngine::upload_pose".into(),
                message: format!("the pose's key records ({}) exceed the engine's {KEY_SLOTS} a curve", up.keys.len()),
            });
        }
        // More knot spans or knots than any pose before (a curve given more points, a higher
        // degree): the buffers grow and the frames pass is rebound.
        let (taylor, knots) = ((up.taylor.len() * 16) as u64, (up.knots.len() * 4) as u64);
        if taylor > self.taylor.borrow().size() || knots > self.knots.borrow().size() {
            let grow = |label: &str, bytes: u64, old: &Slot<wgpu::Buffer>| {
                if bytes > old.borrow().size() {
                    *old.borrow_mut() = zeroed(&self.ctx, label, bytes.next_multiple_of(256));
                }
            };
            grow("axdeform.taylor", taylor, &self.taylor);
            grow("axdeform.knots", knots, &self.knots);
            *self.frames_bg.borrow_mut() = self.ctx.pipelines().frames.bind(
                &self.ctx.device,
                &[&self.frames_params, &self.headers, &self.taylor.borrow(), &self.knots.borrow(), &self.samples],
            );
        }
        // Another frame method: the deform build follows the pose.
        self.carried.set(posed.iter().any(|c| c.settings.method != FrameMethod::NormalProjection));
        let q = &self.ctx.queue;
        q.write_buffer(&self.headers, 0, bytemuck::cast_slice(&up.headers));
        q.write_buffer(&self.taylor.borrow(), 0, bytemuck::cast_slice(&up.taylor));
        q.write_buffer(&self.knots.borrow(), 0, bytemuck::cast_slice(&up.knots));
        q.write_buffer(&self.keys, 0, bytemuck::cast_slice(&up.keys));
        let key = (keyed_spans(posed, self.samples_per_curve), posed.iter().map(|c| c.along.moves()).collect());
        if self.keyed_spans.borrow().as_ref() != Some(&key) {
            self.build_listed(&key);
            *self.keyed_spans.borrow_mut() = Some(key);
        }
        Ok(())
    }

    /// Gives the engine the mesh's triangles (once per rest state, like the bindings): uploads the
    /// faces around each vertex, so [`GpuEngine::encode_normals`] can compute the posed
    /// surface's normals on the GPU. The normals pass reads the positions buffer whole, so the
    /// mesh must fit one storage binding (lavapipe: 128 MiB, 11 M vertices); larger meshes are
    /// an error here, and their normals come from the CPU.
    pub fn set_faces(&mut self, triangles: &[[u32; 3]]) -> Result<(), Error> {
        let n = self.vertex_count;
        if let Some(t) = triangles.iter().find(|t| t.iter().any(|&v| v as usize >= n)) {
            return Err(Error::Invalid {
                place: "GpuEngine::set_faces".into(),
                message: format!("triangle {t:?} names a vertex past the engine's {n}"),
            });
        }
        let limit = self.ctx.limits.max_storage_buffer_binding_size;
        if self.positions.size() > limit {
            return Err(Error::Unsupported {
                place: "GpuEngine::set_faces".into(),
                message: format!(
                    "{n} vertices' positions ({} bytes) exceed one storage binding ({limit} bytes): normals of this mesh come from the CPU",
                    self.positions.size()
                ),
            });
        }
        let (offsets, fans) = vertex_fans(n, triangles);
        let ctx = self.ctx.clone();
        let pass = ctx.checked("uploading the faces", || {
            let usage = wgpu::BufferUsages::STORAGE;
            let params = ctx.buffer_with(
                "axdeform.normals_params",
                bytemuck::bytes_of(&GpuNormalsParams { vertex_count: n as u32, _pad0: 0, _pad1: 0, _pad2: 0 }),
                wgpu::BufferUsages::UNIFORM,
            );
            let offsets = ctx.buffer_with("axdeform.ring_offsets", bytemuck::cast_slice(&offsets), usage);
            let fans_buf = if fans.is_empty() {
                zeroed(&ctx, "axdeform.fans", 16)
            } else {
                ctx.buffer_with("axdeform.fans", bytemuck::cast_slice(&fans), usage)
            };
            let normals = ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("axdeform.normals"),
                size: self.positions.size(),
                usage: self.positions.usage(),
                mapped_at_creation: false,
            });
            let bind_group =
                ctx.pipelines().normals.bind(&ctx.device, &[&params, &self.positions, &offsets, &fans_buf, &normals]);
            let region = ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("axdeform.region"),
                size: self.flags.size(),
                usage: self.flags.usage(),
                mapped_at_creation: false,
            });
            Ok(NormalsPass {
                normals,
                bind_group,
                region,
                _params: params,
                fan_offsets: offsets,
                fans: fans_buf,
                faces_key: faces_key(triangles),
            })
        })?;
        self.normals = Some(pass);
        // Detection prepared for other faces is not this mesh's.
        self.face_pass = None;
        Ok(())
    }

    /// Lists each chunk's vertices in the keyed intervals `spans`, its stragglers and (with
    /// compact bindings) the vertices the compact pass cannot place, and builds its listed pass.
    fn build_listed(&self, (spans, along): &ListedKey) {
        let p = self.ctx.pipelines();
        let k = self.samples_per_curve;
        for chunk in &self.chunks {
            // The keyed spans' vertices from the chunk's span index (what they hold, not a walk
            // over the chunk), with its stragglers and specials, and every vertex of a curve that
            // moves its vertices along it, in order and once each.
            let mut listed: Vec<u32> = spans.iter().flat_map(|&s| chunk.by_span.of(s).iter().copied()).collect();
            listed.extend(chunk.stragglers.iter().flatten().copied());
            listed.extend(chunk.specials.iter().copied());
            for (c, _) in along.iter().enumerate().filter(|(_, moves)| **moves) {
                listed.extend(chunk.by_span.of_curve(c, k).iter().copied());
            }
            listed.sort_unstable();
            listed.dedup();
            // Blended vertices are listed with all their parts (every pose).
            let blended: Vec<u32> = chunk.blends.iter().map(|b| b.index).collect();
            listed.retain(|i| blended.binary_search(i).is_err());
            let single = |i: u32| {
                let binding = chunk.gpu_bindings[i as usize];
                let rest_arc = self.rest_tables[binding.curve as usize].arc_length_at(f64::from(binding.t)) as f32;
                GpuListedVertex { index: i, binding, blend: 1.0, rest_arc, parts: 1 }
            };
            let mut vertices: Vec<GpuListedVertex> = listed.into_iter().map(single).collect();
            for b in &chunk.blends {
                for (n, &(binding, blend, rest_arc)) in b.parts.iter().enumerate() {
                    let parts = if n == 0 { b.parts.len() as u32 } else { 0 };
                    vertices.push(GpuListedVertex { index: b.index, binding, blend, rest_arc, parts });
                }
            }
            *chunk.listed.borrow_mut() = (!vertices.is_empty()).then(|| {
                let values = GpuDeformParams { vertex_count: vertices.len() as u32, ..chunk.deform_values };
                // Written through the queue, not mapped at creation: this runs per pose, where a
                // lost device must surface as an error from the next submission, not a panic.
                let params = self.ctx.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("axdeform.listed_params"),
                    size: size_of::<GpuDeformParams>() as u64,
                    usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                self.ctx.queue.write_buffer(&params, 0, bytemuck::bytes_of(&values));
                let list = zeroed(&self.ctx, "axdeform.listed", (vertices.len() * size_of::<GpuListedVertex>()) as u64);
                self.ctx.queue.write_buffer(&list, 0, bytemuck::cast_slice(&vertices));
                let bind_group = p.deform_listed.bind_parts(
                    &self.ctx.device,
                    &[
                        Part::Whole(&params),
                        Part::Whole(&self.headers),
                        Part::Whole(&self.samples),
                        Part::Whole(&self.keys),
                        Part::Whole(&self.states),
                        Part::Whole(&list),
                        Part::Whole(&chunk.rest),
                        self.chunk_positions(chunk),
                        self.chunk_flags(chunk),
                    ],
                );
                ListedPass { count: vertices.len() as u32, params, bind_group, _vertices: list }
            });
        }
    }

    /// Writes the detect pass's data for a pose: the sections (fixed per scene, cheap enough to
    /// rewrite), the pose's broad phase and the segments that are not clean (all per curve
    /// segment: nothing per vertex; the overlap pass finds each segment's vertices in the CSR
    /// [`GpuEngine::prepare_detection`] uploaded). Grows the buffer, and rebuilds the detect bind
    /// groups, when the candidate lists outgrow it (the CSR is copied over on the GPU).
    pub fn upload_detection(&mut self, sections: &Sections, broad: &BroadPhase) -> Result<(), Error> {
        let layout = self.detect_layout;
        let busy: Vec<u32> =
            if self.segments_ready && self.overlap_enabled { broad.busy().collect() } else { Vec::new() };
        let work_offset = layout.candidates + broad.candidates.len();
        let needed = work_offset + busy.len();
        self.upload_ray_reach(broad);
        let ctx = self.ctx.clone();
        ctx.checked("uploading detection data", || {
            if needed > self.detect_layout.capacity {
                self.replace_detect_data(needed + needed / 2, true);
            }
            let mut head: Vec<f32> = sections.radii.iter().map(|&r| r as f32).collect();
            head.extend(sections.caps.iter().flat_map(|c| [c[0] as f32, c[1] as f32]));
            // Radii rounded up so f32 never shrinks a sphere below the CPU's.
            head.extend(
                broad
                    .spheres
                    .iter()
                    .flat_map(|(c, r)| [c.x as f32, c.y as f32, c.z as f32, (*r * (1.0 + 1e-6)) as f32]),
            );
            let q = &self.ctx.queue;
            q.write_buffer(&self.detect_data, (layout.radii * 4) as u64, bytemuck::cast_slice(&head));
            q.write_buffer(&self.detect_data, (layout.offsets * 4) as u64, bytemuck::cast_slice(&broad.offsets));
            if !broad.candidates.is_empty() {
                q.write_buffer(
                    &self.detect_data,
                    (layout.candidates * 4) as u64,
                    bytemuck::cast_slice(&broad.candidates),
                );
            }
            if !busy.is_empty() {
                q.write_buffer(&self.detect_data, (work_offset * 4) as u64, bytemuck::cast_slice(&busy));
            }
            for chunk in &mut self.chunks {
                chunk.detect_values.work_offset = work_offset as u32;
                chunk.detect_values.work_count = busy.len() as u32;
                chunk.detect_values.near = sections.near as f32;
                q.write_buffer(&chunk.detect_params, 0, bytemuck::bytes_of(&chunk.detect_values));
            }
            Ok(())
        })
    }

    /// A new detect data buffer of `capacity` u32, with the fixed prefix (the segment CSRs,
    /// before the radii) copied over on the GPU when `keep_prefix`, and the overlap pass rebound
    /// to it.
    pub(super) fn replace_detect_data(&mut self, capacity: usize, keep_prefix: bool) {
        let old =
            std::mem::replace(&mut self.detect_data, zeroed(&self.ctx, "axdeform.detect_data", (capacity * 4) as u64));
        let prefix = (self.detect_layout.radii * 4) as u64;
        if keep_prefix && prefix > 0 {
            let mut encoder = self.ctx.device.create_command_encoder(&Default::default());
            encoder.copy_buffer_to_buffer(&old, 0, &self.detect_data, 0, prefix);
            self.ctx.queue.submit([encoder.finish()]);
        }
        self.detect_layout.capacity = capacity;
        let p = self.ctx.pipelines();
        let groups: Vec<wgpu::BindGroup> = self
            .chunks
            .iter()
            .map(|chunk| {
                p.detect_overlap.bind_parts(
                    &self.ctx.device,
                    &[
                        Part::Whole(&chunk.detect_params),
                        Part::Whole(&self.headers),
                        Part::Whole(&self.samples),
                        Part::Whole(&self.keys),
                        Part::Whole(&self.states),
                        Part::Whole(&chunk.bindings),
                        self.chunk_positions(chunk),
                        Part::Whole(&self.detect_data),
                        self.chunk_flags(chunk),
                    ],
                )
            })
            .collect();
        for (chunk, group) in self.chunks.iter_mut().zip(groups) {
            chunk.detect_group = group;
        }
    }

    /// Turns detection on or off for the following poses: on, the deform pass also writes each
    /// vertex's detect flags (the fold bit where the rig's local test is on, else zero) for the
    /// overlap pass and [`GpuEngine::read_flags`]. Off (the default), it writes only positions.
    pub fn set_detection(&mut self, on: bool, rig: &Rig) {
        let mode = match (on, rig.detect.local) {
            (false, _) => FLAGS_NONE,
            (true, true) => FLAGS_FOLD,
            (true, false) => FLAGS_CLEAR,
        };
        for chunk in &mut self.chunks {
            chunk.deform_values.flags_mode = mode;
            chunk.deform_values.criterion = rig.detect.local_criterion.gpu_id();
            self.ctx.queue.write_buffer(&chunk.deform_params, 0, bytemuck::bytes_of(&chunk.deform_values));
            if let Some(listed) = &*chunk.listed.borrow() {
                let values = GpuDeformParams { vertex_count: listed.count, ..chunk.deform_values };
                self.ctx.queue.write_buffer(&listed.params, 0, bytemuck::bytes_of(&values));
            }
        }
    }
}
