//! Detection on the GPU after the per-vertex passes: the region (the overlaps the pose makes,
//! grown by one face ring, `wgsl/detect_region.wgsl`), the exact face pass over a hashed grid
//! (`wgsl/detect_faces.wgsl`) and, on closed meshes, the inside test around crossing faces
//! (`wgsl/detect_inside.wgsl`) — the twins of [`Detector::finish`]. Everything a pose needs is
//! recorded into the caller's encoder; how much of the face passes runs is decided on the GPU
//! (indirect dispatches, `wgsl/detect_args.wgsl`), so the CPU does nothing per vertex or face
//! per pose, and the result ([`GpuEngine::region`], the counters) is read back only when asked
//! ([`GpuEngine::read_detection`]).
//!
//! What stays fixed is uploaded once, by [`GpuEngine::prepare_detection`]: the faces, the rest's
//! contact zone (what the mesh already runs into at rest: one bit a face and a vertex), and each
//! chunk's vertices by curve segment (so the overlap pass visits the busy segments' vertices
//! without a per-pose vertex list).

use super::*;
use crate::constants::*;
use crate::detect::{Detection, Detector, FLAG_FOLD, FLAG_NEAR, FLAG_OVERLAP, RestContacts};
use crate::rig::{ExactMode, GlobalCriterion};

/// The region and face passes' buffers and bind groups.
pub(super) struct FacePass {
    /// (vertex, the first at its position): welded vertices get their first's flag.
    duplicates: Vec<(u32, u32)>,
    values: GpuFaceParams,
    params: wgpu::Buffer,
    /// The rest mesh's box (with the pose's segment spheres: the rays' reach).
    rest_box: (DVec3, DVec3),
    mesh_buffer: wgpu::Buffer,
    /// Counters (`STATE_*`) and the indirect passes' arguments (`ARGS_*`).
    state: wgpu::Buffer,
    args: wgpu::Buffer,
    _heads: wgpu::Buffer,
    _lists: wgpu::Buffer,
    pairs: wgpu::Buffer,
    _boxes: wgpu::Buffer,
    region_group: wgpu::BindGroup,
    args_group: wgpu::BindGroup,
    faces_group: wgpu::BindGroup,
    pairs_group: wgpu::BindGroup,
    inside_group: wgpu::BindGroup,
    /// The welded faces' vertex rings (offsets, ring) the region and inside passes read.
    /// The welded faces' own fans, where they are not the normals pass's.
    _fans: Option<(wgpu::Buffer, wgpu::Buffer)>,
    /// The rest's contact zone's vertices (sorted): overlaps there are the rest's.
    zone_vertices: Vec<u32>,
    /// Vertices near a contact at rest (sorted): their nearness seeds nothing.
    rest_near: Vec<u32>,
    /// Face pairs that cross at rest.
    rest_pairs: usize,
    /// Whether the zone is uploaded (else it is empty until a pose needs it).
    zone_ready: bool,
    exact: ExactMode,
}

/// The rest's contact zone as the mesh buffer's tail holds it: one bit a face, then one bit a
/// vertex (`faces` bits first; none: all clear).
fn zone_bits(faces: usize, vertices: usize, rest: Option<&RestContacts>) -> Vec<u32> {
    let mut bits = vec![0u32; faces.div_ceil(32) + vertices.div_ceil(32)];
    if let Some(rest) = rest {
        let (face_bits, vertex_bits) = bits.split_at_mut(faces.div_ceil(32));
        for &z in &rest.zone_faces {
            set_bit(face_bits, z);
        }
        for &z in &rest.zone_vertices {
            set_bit(vertex_bits, z);
        }
    }
    bits
}

/// Sets bit `i` of a packed bit set.
fn set_bit(bits: &mut [u32], i: u32) {
    bits[(i >> 5) as usize] |= 1 << (i & 31);
}

impl GpuEngine {
    /// Uploads what detection needs beyond the flags, once per rest state (after
    /// [`GpuEngine::set_faces`], with the same faces): each chunk's vertices by curve segment
    /// (for the overlap pass), the detector's faces and the rest's contact zone if the detector
    /// has built it ([`Detector::rest_contacts_built`]; else [`GpuEngine::read_detection_of`]
    /// uploads it when a pose first needs it). Afterwards [`GpuEngine::encode_detect`] records the
    /// whole of detection.
    ///
    /// `Err(Usage)` when the face passes cannot run here — no faces given, or more than one
    /// storage binding holds — with the overlap pass prepared still: then finish the flags
    /// ([`GpuEngine::read_flags`]) with [`Detector::finish`] on the CPU.
    pub fn prepare_detection(&mut self, detector: &Detector) -> Result<(), Error> {
        let place = "GpuEngine::prepare_detection";
        if detector.segment_count() != self.curve_count * (self.samples_per_curve - 1) {
            return Err(Error::Usage {
                place: place.into(),
                message: format!(
                    "a detector of {} curve segments for an engine of {}",
                    detector.segment_count(),
                    self.curve_count * (self.samples_per_curve - 1)
                ),
            });
        }
        self.face_pass = None;
        self.upload_segments(detector);
        self.overlap_enabled = detector.settings.global;
        let Some(normals) = &self.normals else {
            let limit = self.ctx.limits.max_storage_buffer_binding_size;
            if self.positions.size() > limit {
                return Err(Error::Unsupported {
                    place: place.into(),
                    message: format!(
                        "the positions ({} bytes) exceed one storage binding ({limit} bytes), so the face passes cannot run here: the overlap pass is prepared, the flags are finished on the CPU",
                        self.positions.size()
                    ),
                });
            }
            return Err(Error::Usage {
                place: place.into(),
                message: "no faces given (set_faces): the overlap pass is prepared, the face passes are not".into(),
            });
        };
        let triangles = &detector.triangles;
        let (v, f) = (self.vertex_count, triangles.len());
        let settings = detector.settings;
        let winding = settings.global && settings.global_criterion == GlobalCriterion::Winding;
        let heads_len = f.max(64).next_power_of_two();
        let pairs_capacity = f.max(1024);
        let face_zone = 3 * f;
        let vertex_zone = face_zone + f.div_ceil(32);
        let near_zone = vertex_zone + v.div_ceil(32);
        // Bytes of each buffer the passes bind (what one storage binding must hold).
        let mesh_bytes = 4 * (near_zone + v.div_ceil(32));
        let (heads_bytes, lists_bytes, pairs_bytes, boxes_bytes) = (4 * heads_len, 8 * f, 8 * pairs_capacity, 32 * f);
        let limit = self.ctx.limits.max_storage_buffer_binding_size;
        let largest =
            [mesh_bytes, heads_bytes, lists_bytes, pairs_bytes, boxes_bytes].into_iter().max().unwrap_or(0) as u64;
        if largest > limit {
            return Err(Error::Unsupported {
                place: place.into(),
                message: format!(
                    "{f} faces need a {largest}-byte storage binding for the GPU face pass (the adapter allows {limit}): the flags are finished on the CPU"
                ),
            });
        }
        // The rest's contacts only if the detector has them: building them takes every rest face
        // pair (seconds at a million faces), so a pose that has nothing to judge never needs
        // them ([`GpuEngine::read_detection_of`] uploads them when one does).
        let rest = detector.rest_contacts_built();
        // The mesh: faces, then the zone's face bits, then its vertex bits, then the bits of the
        // vertices near a contact at rest.
        // Written in its parts straight into the upload's staging memory (no copy of the faces
        // assembled first: 24 MB at a million faces).
        let zone = zone_bits(f, v, rest);
        let mut near_bits = vec![0u32; v.div_ceil(32)];
        for &n in detector.rest_near() {
            set_bit(&mut near_bits, n);
        }
        let mesh_parts: [&[u8]; 3] =
            [bytemuck::cast_slice(triangles), bytemuck::cast_slice(&zone), bytemuck::cast_slice(&near_bits)];
        debug_assert_eq!(mesh_parts.iter().map(|p| p.len()).sum::<usize>(), mesh_bytes);
        let rest_box = detector.rest_box();
        let cell = (f64::from(GRID_CELL) * detector.mean_edge()).max(1e-12);
        let mut values = GpuFaceParams {
            vertex_count: v as u32,
            face_count: f as u32,
            heads_mask: (heads_len - 1) as u32,
            exact_mode: match (winding, settings.exact) {
                (false, _) => EXACT_NONE,
                (true, ExactMode::Candidates) => EXACT_CANDIDATES,
                (true, ExactMode::All) => EXACT_ALL,
            },
            winding: u32::from(winding),
            closed: u32::from(detector.is_closed()),
            pairs_capacity: pairs_capacity as u32,
            max_groups: self.ctx.limits.max_compute_workgroups_per_dimension,
            cell: cell as f32,
            face_zone: face_zone as u32,
            vertex_zone: vertex_zone as u32,
            reach_lo_x: 0.0,
            reach_lo_y: 0.0,
            reach_lo_z: 0.0,
            reach_hi_x: 0.0,
            reach_hi_y: 0.0,
            reach_hi_z: 0.0,
            near_zone: near_zone as u32,
            verdict_only: 0,
            _pad0: 0,
        };
        values.set_reach(rest_box.0 - DVec3::splat(2.0 * cell), rest_box.1 + DVec3::splat(2.0 * cell));
        let ctx = self.ctx.clone();
        let pass = ctx.checked("uploading detection", || {
            let p = ctx.pipelines();
            let params = ctx.buffer_with(
                "axdeform.face_params",
                bytemuck::bytes_of(&values),
                wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            );
            let mesh = ctx.buffer_with_parts(
                "axdeform.detect_mesh",
                &mesh_parts,
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            );
            let state = zeroed(&ctx, "axdeform.detect_state", u64::from(STATE_WORDS) * 4);
            let args = ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("axdeform.detect_args"),
                size: u64::from(ARGS_WORDS) * 4,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::INDIRECT,
                mapped_at_creation: false,
            });
            let heads = zeroed(&ctx, "axdeform.grid_heads", heads_bytes as u64);
            let lists = zeroed(&ctx, "axdeform.grid_lists", lists_bytes as u64);
            let pairs = zeroed(&ctx, "axdeform.crossing_pairs", pairs_bytes as u64);
            let boxes = zeroed(&ctx, "axdeform.face_boxes", boxes_bytes as u64);
            let region = &normals.region;
            // The passes read each vertex's faces as fans of the welded faces (the detector's),
            // as the CPU's adjacency does: a seam's split vertices are one vertex to them. Where
            // those are the mesh's own faces (no seam), the normals pass's fans serve.
            let own = if normals.faces_key == super::upload::faces_key(triangles) {
                None
            } else {
                let (offsets, fans) = vertex_fans(v, triangles);
                let usage = wgpu::BufferUsages::STORAGE;
                let fan_bytes: &[u8] = if fans.is_empty() { &[0u8; 16] } else { bytemuck::cast_slice(&fans) };
                Some((
                    ctx.buffer_with("axdeform.detect_fan_offsets", bytemuck::cast_slice(&offsets), usage),
                    ctx.buffer_with("axdeform.detect_fans", fan_bytes, usage),
                ))
            };
            let (offsets, ring) = match &own {
                Some((o, f)) => (o, f),
                None => (&normals.fan_offsets, &normals.fans),
            };
            let region_group = p.region[0]
                .bind(&ctx.device, &[&params, &self.flags, offsets, ring, &mesh, &state, region, &self.flags]);
            let args_group = p.args[0].bind(&ctx.device, &[&params, &state, &args]);
            let faces_group = p.faces[0]
                .bind(&ctx.device, &[&params, &self.positions, &mesh, region, &state, &heads, &lists, &boxes]);
            let pairs_group = p
                .pairs
                .bind(&ctx.device, &[&params, &self.positions, &mesh, region, &state, &heads, &lists, &pairs, &boxes]);
            let inside_group = p.inside[0]
                .bind(&ctx.device, &[&params, &self.positions, &mesh, offsets, ring, region, &state, &lists, &heads]);
            Ok(FacePass {
                values,
                params,
                rest_box,
                mesh_buffer: mesh,
                state,
                args,
                _heads: heads,
                _lists: lists,
                pairs,
                _boxes: boxes,
                region_group,
                args_group,
                faces_group,
                pairs_group,
                inside_group,
                _fans: own,
                zone_vertices: rest.map(|r| r.zone_vertices.clone()).unwrap_or_default(),
                rest_near: detector.rest_near().to_vec(),
                rest_pairs: rest.map_or(0, |r| r.pairs.len()),
                zone_ready: rest.is_some(),
                exact: settings.exact,
                duplicates: detector.duplicates.clone(),
            })
        })?;
        self.face_pass = Some(pass);
        Ok(())
    }

    /// Each chunk's vertices by curve segment (chunk-local CSR), at the front of the detect
    /// data; the per-pose parts follow.
    fn upload_segments(&mut self, detector: &Detector) {
        let segments = detector.segment_count();
        let mut csr: Vec<u32> = Vec::new();
        let mut starts = Vec::new();
        for chunk in &self.chunks {
            let range = chunk.start as u32..(chunk.start + chunk.len) as u32;
            let offsets_at = csr.len();
            csr.resize(offsets_at + segments + 1, 0);
            let mut vertices = Vec::new();
            for g in 0..segments {
                let all = detector.segment_vertices(g);
                let lo = all.partition_point(|&i| i < range.start);
                let hi = all.partition_point(|&i| i < range.end);
                vertices.extend(all[lo..hi].iter().map(|&i| i - range.start));
                csr[offsets_at + g + 1] = vertices.len() as u32;
            }
            starts.push((offsets_at, csr.len()));
            csr.extend(vertices);
        }
        // A new buffer for the new layout (nothing of the old one kept), the CSRs written in front.
        self.detect_layout = DetectLayout::new(csr.len(), self.curve_count, self.samples_per_curve);
        self.replace_detect_data(self.detect_layout.capacity, false);
        let layout = self.detect_layout;
        if !csr.is_empty() {
            self.ctx.queue.write_buffer(&self.detect_data, 0, bytemuck::cast_slice(&csr));
        }
        for (chunk, (offsets_at, vertices_at)) in self.chunks.iter_mut().zip(starts) {
            let d = &mut chunk.detect_values;
            d.radii_offset = layout.radii as u32;
            d.caps_offset = layout.caps as u32;
            d.spheres_offset = layout.spheres as u32;
            d.offsets_offset = layout.offsets as u32;
            d.candidates_offset = layout.candidates as u32;
            d.segment_offsets = offsets_at as u32;
            d.segment_vertices = vertices_at as u32;
            d.work_count = 0;
            self.ctx.queue.write_buffer(&chunk.detect_params, 0, bytemuck::bytes_of(d));
        }
        self.segments_ready = true;
    }

    /// Writes a pose's ray reach for the inside test (from its segment spheres, which hold every
    /// bound vertex, and the rest mesh, which holds the rest): per segment, nothing per vertex.
    pub(super) fn upload_ray_reach(&mut self, broad: &BroadPhase) {
        let Some(fp) = &mut self.face_pass else { return };
        let (mut lo, mut hi) = fp.rest_box;
        for (c, r) in &broad.spheres {
            lo = lo.min(*c - DVec3::splat(*r));
            hi = hi.max(*c + DVec3::splat(*r));
        }
        // Grown by two cells and a hundredth of the box, so f32 rounding never ends a ray short.
        let margin = DVec3::splat(2.0 * f64::from(fp.values.cell)) + (hi - lo).abs() * 0.01;
        fp.values.set_reach(lo - margin, hi + margin);
        self.ctx.queue.write_buffer(&fp.params, 0, bytemuck::bytes_of(&fp.values));
    }

    /// Asks the prepared detection for its verdict alone (`true`: prevention's step) or for the
    /// whole detection (`false`, as prepared). With the verdict alone the face passes stop once a
    /// new crossing pair or an inside vertex is counted — either says the pose is not clean — and
    /// the inside test does not run after a crossing pair: [`GpuEngine::read_intersection_count_of`]
    /// is then a lower bound that is zero exactly when the whole detection's would be, and the
    /// flagged set read back is partial. Takes effect for poses recorded from now on.
    pub fn set_verdict_only(&mut self, verdict_only: bool) -> Result<(), Error> {
        self.prepared("GpuEngine::set_verdict_only")?;
        let fp = self.face_pass.as_mut().expect("prepared");
        fp.values.verdict_only = u32::from(verdict_only);
        self.ctx.queue.write_buffer(&fp.params, 0, bytemuck::bytes_of(&fp.values));
        Ok(())
    }

    /// Whether the rest's contact zone is on the GPU (prepared with it, or uploaded by
    /// [`GpuEngine::read_detection_of`]); false before [`GpuEngine::prepare_detection`].
    #[must_use]
    pub fn rest_zone_ready(&self) -> bool {
        self.face_pass.as_ref().is_some_and(|fp| fp.zone_ready)
    }

    /// Whether [`GpuEngine::prepare_detection`] has run (for these faces).
    #[must_use]
    pub fn detection_prepared(&self) -> bool {
        self.face_pass.is_some()
    }

    /// Records the whole of detection for the pose last recorded (after its deform pass with
    /// detection on and [`GpuEngine::upload_detection`]): the overlap pass over the busy
    /// segments, the region, and the face passes as far as the pose needs them (decided on the
    /// GPU). Nothing is read back; [`GpuEngine::region`] holds the flagged vertices when the
    /// command buffer has run. Before [`GpuEngine::prepare_detection`], only the overlap pass.
    pub fn encode_detect(&self, encoder: &mut wgpu::CommandEncoder) {
        if let Some(fp) = &self.face_pass {
            encoder.clear_buffer(&fp.state, 0, None);
        }
        self.encode_overlap(encoder);
        let Some(fp) = &self.face_pass else { return };
        if self.vertex_count == 0 {
            return;
        }
        let p = self.ctx.pipelines();
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("axdeform.detect_region"),
            timestamp_writes: None,
        });
        let args = |pass: &mut wgpu::ComputePass<'_>, step: usize| {
            pass.set_pipeline(&p.args[step].pipeline);
            pass.set_bind_group(0, &fp.args_group, &[]);
            pass.dispatch_workgroups(1, 1, 1);
        };
        let indirect = |pass: &mut wgpu::ComputePass<'_>, stage: &Stage, group: &wgpu::BindGroup, at: u32| {
            pass.set_pipeline(&stage.pipeline);
            pass.set_bind_group(0, group, &[]);
            pass.dispatch_workgroups_indirect(&fp.args, u64::from(at) * 4);
        };
        pass.set_pipeline(&p.region[0].pipeline);
        pass.set_bind_group(0, &fp.region_group, &[]);
        // A quad of vertices an invocation.
        self.dispatch(&mut pass, self.vertex_count.div_ceil(4) as u32);
        args(&mut pass, 0);
        indirect(&mut pass, &p.region[2], &fp.region_group, ARGS_REGION_CLEAR);
        indirect(&mut pass, &p.region[1], &fp.region_group, ARGS_REGION);
        if fp.values.exact_mode == EXACT_NONE || fp.values.face_count == 0 {
            return;
        }
        indirect(&mut pass, &p.faces[0], &fp.faces_group, ARGS_CLEAR);
        indirect(&mut pass, &p.faces[1], &fp.faces_group, ARGS_INSERT);
        args(&mut pass, 1);
        indirect(&mut pass, &p.pairs, &fp.pairs_group, ARGS_CROSS);
        if fp.values.closed == 1 {
            args(&mut pass, 2);
            indirect(&mut pass, &p.inside[0], &fp.inside_group, ARGS_RING);
            args(&mut pass, 3);
            indirect(&mut pass, &p.inside[1], &fp.inside_group, ARGS_INSIDE);
        }
    }

    /// [`GpuEngine::read_detection`], with the rest's contacts made when the pose is the first
    /// to need them (it flags something, and the detector had not built them when detection
    /// was prepared): then they are built ([`Detector::rest_contacts`]), uploaded, and the
    /// pose's detection passes run again before the result is read. The CLI's way; an app that
    /// cannot wait builds them before [`GpuEngine::prepare_detection`].
    pub fn read_detection_of(&mut self, detector: &Detector) -> Result<Detection, Error> {
        let found = self.read_detection()?;
        let fp = self.prepared("GpuEngine::read_detection_of")?;
        if fp.zone_ready || found.rest_crossing_faces.is_none() {
            return Ok(found);
        }
        self.set_rest_contacts(detector.rest_contacts())?;
        self.run(|e| self.encode_detect(e))?;
        self.read_detection()
    }

    /// Gives the prepared detection the rest's contacts (built apart, say on another thread:
    /// [`Detector::rest_contacts`]), so poses recorded from now on leave them out. Nothing runs;
    /// the pose last recorded must be recorded again to be judged with them.
    pub fn set_rest_contacts(&mut self, rest: &crate::detect::RestContacts) -> Result<(), Error> {
        let fp = self.prepared("GpuEngine::set_rest_contacts")?;
        let bits = zone_bits(fp.values.face_count as usize, fp.values.vertex_count as usize, Some(rest));
        self.ctx.queue.write_buffer(&fp.mesh_buffer, u64::from(fp.values.face_zone) * 4, bytemuck::cast_slice(&bits));
        let fp = self.face_pass.as_mut().expect("prepared");
        fp.zone_vertices = rest.zone_vertices.clone();
        fp.rest_pairs = rest.pairs.len();
        fp.zone_ready = true;
        Ok(())
    }

    /// How much the pose last run intersects, read back as two counters and nothing else (what
    /// prevention's bisection reads per step): the crossing face pairs the pose makes plus the
    /// vertices the inside test found inside another part. Zero exactly when the detection's
    /// `flagged` is empty (with [`GpuEngine::set_verdict_only`], a lower bound, zero exactly then).
    /// The rest's contacts are built first where this pose is the first to
    /// need them, as in [`GpuEngine::read_detection_of`].
    pub fn read_intersection_count_of(&mut self, detector: &Detector) -> Result<u64, Error> {
        let fp = self.prepared("GpuEngine::read_intersection_count_of")?;
        let state = self.read_state(fp)?;
        let count = |state: &[u32]| u64::from(state[STATE_INSIDE as usize]) + u64::from(state[STATE_PAIRS as usize]);
        let judged =
            state[STATE_OVERLAPS as usize] > 0 || state[STATE_PAIRS as usize] + state[STATE_REST_PAIRS as usize] > 0;
        if fp.zone_ready || !judged {
            return Ok(count(&state));
        }
        self.read_detection_of(detector)?;
        let fp = self.prepared("GpuEngine::read_intersection_count_of")?;
        Ok(count(&self.read_state(fp)?))
    }

    /// The detection of the pose last run, read back (blocking): the same fields as
    /// [`Detector::finish`] computes on the CPU. The rest's contacts are left out as far as the
    /// engine has them ([`GpuEngine::read_detection_of`]).
    pub fn read_detection(&self) -> Result<Detection, Error> {
        let fp = self.prepared("GpuEngine::read_detection")?;
        let (flags, region) = (self.read_flags()?, self.read_region()?);
        Ok(self.detection_of(fp, &flags, &region, &self.read_state(fp)?))
    }

    /// Starts reading the detection of the pose last submitted back without waiting (flags,
    /// region and counters); poll the returned [`PendingDetection`]. Like
    /// [`GpuEngine::read_positions_async`] the copy is submitted in a command buffer of its
    /// own: passes the caller recorded but has not submitted are not seen.
    pub fn read_detection_async(&self) -> Result<PendingDetection, Error> {
        let fp = self.prepared("GpuEngine::read_detection_async")?;
        Ok(PendingDetection {
            flags: self.read_async(&self.flags, self.vertex_count),
            region: self.read_async(self.region().expect("prepared"), self.vertex_count),
            state: self.read_async(&fp.state, STATE_WORDS as usize),
        })
    }

    /// The crossing face pairs the face pass found (the pose's, not the rest's), sorted: at most
    /// as many as the mesh has faces (the count in the detection is exact past that).
    pub fn read_crossing_pairs(&self) -> Result<Vec<(u32, u32)>, Error> {
        let fp = self.prepared("GpuEngine::read_crossing_pairs")?;
        let n = (self.read_state(fp)?[STATE_PAIRS as usize] as usize).min(fp.values.pairs_capacity as usize);
        if n == 0 {
            return Ok(Vec::new());
        }
        let raw: Vec<[u32; 2]> = bytemuck::pod_collect_to_vec(&self.read_buffer(&fp.pairs, (8 * n) as u64)?);
        let mut pairs: Vec<(u32, u32)> = raw.into_iter().map(|[a, b]| (a, b)).collect();
        pairs.sort_unstable();
        Ok(pairs)
    }

    /// The counters of the passes last run (`STATE_*`).
    fn read_state(&self, fp: &FacePass) -> Result<Vec<u32>, Error> {
        Ok(bytemuck::pod_collect_to_vec(&self.read_buffer(&fp.state, u64::from(STATE_WORDS) * 4)?))
    }

    fn prepared(&self, place: &str) -> Result<&FacePass, Error> {
        self.face_pass.as_ref().ok_or_else(|| Error::Usage {
            place: place.into(),
            message: "detection not prepared: call prepare_detection first".into(),
        })
    }

    fn detection_of(&self, fp: &FacePass, flags: &[u32], region: &[u32], state: &[u32]) -> Detection {
        fn with(values: &[u32], bit: u32) -> impl Iterator<Item = u32> + '_ {
            (0..values.len() as u32).filter(move |&i| values[i as usize] & bit != 0)
        }
        let raw_overlaps = state[STATE_OVERLAPS as usize] > 0;
        let pairs = state[STATE_PAIRS as usize] as usize;
        let judged = raw_overlaps || pairs + state[STATE_REST_PAIRS as usize] as usize > 0;
        let mut flagged: Vec<u32> = with(region, REGION_FLAGGED).collect();
        let overlaps: Vec<u32> =
            with(flags, FLAG_OVERLAP).filter(|v| fp.zone_vertices.binary_search(v).is_err()).collect();
        let mut unconfirmed: Vec<u32> = if fp.values.winding == 1 {
            overlaps.iter().copied().filter(|&v| region[v as usize] & REGION_FLAGGED == 0).collect()
        } else {
            Vec::new()
        };
        crate::detect::spread_to_duplicates(&mut flagged, &fp.duplicates);
        crate::detect::spread_to_duplicates(&mut unconfirmed, &fp.duplicates);
        Detection {
            folds: with(flags, FLAG_FOLD).collect(),
            overlaps,
            flagged,
            unconfirmed,
            near: with(flags, FLAG_NEAR).filter(|v| fp.rest_near.binary_search(v).is_err()).count(),
            crossing_faces: pairs,
            rest_crossing_faces: judged.then_some(fp.rest_pairs),
            exact: fp.exact,
            exact_faces: state[STATE_TESTED as usize] as usize,
        }
    }
}

/// A detection read-back in flight ([`GpuEngine::read_detection_async`]).
pub struct PendingDetection {
    flags: PendingRead<u32>,
    region: PendingRead<u32>,
    state: PendingRead<u32>,
}

/// A detection's read-backs arrived ([`PendingDetection::arrived`]); [`GpuEngine::detection_from`]
/// makes the detection of them.
pub struct ArrivedDetection {
    flags: Vec<u32>,
    region: Vec<u32>,
    state: Vec<u32>,
}

impl GpuEngine {
    /// The detection of read-backs that arrived (the async twin of [`GpuEngine::read_detection`]'s
    /// last step).
    pub fn detection_from(&self, arrived: &ArrivedDetection) -> Result<Detection, Error> {
        let fp = self.prepared("GpuEngine::detection_from")?;
        Ok(self.detection_of(fp, &arrived.flags, &arrived.region, &arrived.state))
    }
}

impl PendingDetection {
    /// Awaits the three read-backs (the web's way; see [`PendingRead::values`]), holding nothing
    /// of the engine meanwhile.
    pub async fn arrived(self) -> Result<ArrivedDetection, Error> {
        let flags = self.flags.values().await?;
        let region = self.region.values().await?;
        let state = self.state.values().await?;
        Ok(ArrivedDetection { flags, region, state })
    }

    /// Polls without blocking: `None` while in flight, then the detection (or the read's error).
    pub fn poll(&self, engine: &GpuEngine) -> Option<Result<Detection, Error>> {
        // All three first: a read's values can be taken once.
        if !(self.flags.is_ready() && self.region.is_ready() && self.state.is_ready()) {
            return None;
        }
        let (flags, region, state) = (self.flags.poll()?, self.region.poll()?, self.state.poll()?);
        Some((|| {
            let fp = engine.prepared("PendingDetection::poll")?;
            Ok(engine.detection_of(fp, &flags?, &region?, &state?))
        })())
    }
}
