//! Reading the engine's buffers back: blocking (the CLI, the tests) and not ([`PendingRead`],
//! for apps).

use super::*;

/// A read-back in flight ([`GpuEngine::read_positions_async`]): nothing blocks; poll it once a
/// frame ([`PendingRead::poll`]) or await it ([`PendingRead::values`]).
pub struct PendingRead<T> {
    ctx: GpuContext,
    staging: wgpu::Buffer,
    count: usize,
    state: std::sync::Arc<std::sync::Mutex<ReadState>>,
    _t: std::marker::PhantomData<T>,
}

/// What the map callback hands over: its result, and who to wake for it.
#[derive(Default)]
struct ReadState {
    mapped: Option<Result<(), wgpu::BufferAsyncError>>,
    waker: Option<std::task::Waker>,
}

impl<T: bytemuck::Pod> PendingRead<T> {
    /// Whether the values have arrived (or the read failed): [`PendingRead::poll`] then yields.
    pub fn is_ready(&self) -> bool {
        let _ = self.ctx.device.poll(wgpu::PollType::Poll);
        self.ctx.is_lost() || self.state.lock().expect("read-back state").mapped.is_some()
    }

    /// Polls the device once without blocking: `None` while the copy is in flight, then the
    /// values (mesh order), or the error that ended the read (a lost device, say). The values
    /// can be taken once.
    pub fn poll(&self) -> Option<Result<Vec<T>, Error>> {
        if self.ctx.is_lost() {
            return Some(self.ctx.alive().map(|()| Vec::new()));
        }
        let _ = self.ctx.device.poll(wgpu::PollType::Poll);
        let state = self.state.lock().expect("read-back state").mapped.clone()?;
        Some(match state {
            Err(e) => Err(self.ctx.failure(format!("mapping the read-back buffer: {e}"))),
            Ok(()) => {
                let bytes = match self.staging.get_mapped_range(..) {
                    Ok(view) => view.to_vec(),
                    Err(e) => return Some(Err(self.ctx.failure(format!("mapping: {e}")))),
                };
                self.staging.unmap();
                // An error the web's error scopes reported since (the copy's own included).
                self.ctx.alive().map(|()| bytemuck::pod_collect_to_vec::<u8, T>(&bytes)[..self.count].to_vec())
            }
        })
    }

    /// The values once they have arrived, awaited (the web's way: the browser runs the map
    /// callback, which wakes the task). On native the device only runs callbacks when polled,
    /// so each poll of the future polls it once and asks to be polled again: await it there on
    /// an executor that may spin, or use the blocking reads.
    pub async fn values(self) -> Result<Vec<T>, Error> {
        std::future::poll_fn(|cx| {
            if let Some(done) = self.poll() {
                return std::task::Poll::Ready(done);
            }
            self.state.lock().expect("read-back state").waker = Some(cx.waker().clone());
            #[cfg(not(target_arch = "wasm32"))]
            cx.waker().wake_by_ref();
            std::task::Poll::Pending
        })
        .await
    }
}

impl GpuEngine {
    /// The posed normals of every vertex, in mesh order (blocking).
    pub fn read_normals(&self) -> Result<Vec<[f32; 3]>, Error> {
        let buffer = self.normals().ok_or_else(|| Error::Usage {
            place: "GpuEngine::read_normals".into(),
            message: "no faces given: call set_faces first".into(),
        })?;
        self.read_per_vertex(buffer)
    }

    /// The region ([`GpuEngine::region`]), in mesh order (blocking).
    pub fn read_region(&self) -> Result<Vec<u32>, Error> {
        let buffer = self.region().ok_or_else(|| Error::Usage {
            place: "GpuEngine::read_region".into(),
            message: "no faces given: call set_faces first".into(),
        })?;
        self.read_per_vertex(buffer)
    }

    /// Reads the first `vertex_count` elements of an output buffer (mesh order).
    fn read_per_vertex<T: bytemuck::Pod>(&self, buffer: &wgpu::Buffer) -> Result<Vec<T>, Error> {
        if self.vertex_count == 0 {
            return Ok(Vec::new());
        }
        let bytes = self.read_buffer(buffer, (self.vertex_count * size_of::<T>()) as u64)?;
        Ok(bytemuck::pod_collect_to_vec(&bytes))
    }

    /// The detect pass's flags of every vertex, in mesh order (`FLAG_*` in `src/detect/mod.rs`).
    pub fn read_flags(&self) -> Result<Vec<u32>, Error> {
        self.read_per_vertex(&self.flags)
    }

    /// Starts reading the posed positions back without waiting: records a copy into a staging
    /// buffer, submits it, and asks for the mapping. Poll the returned [`PendingRead`] (it polls
    /// the device without blocking) once a frame; it yields the positions, in mesh order, when the
    /// GPU has got there.
    ///
    /// **Ordering:** the copy goes in a command buffer of its own, submitted now, so it reads
    /// what the queue has been given before this call: a pose recorded into the caller's encoder
    /// ([`GpuEngine::encode_pose`]) that is not submitted yet is *not* seen — submit it first
    /// (tested: `async_read_backs_see_what_was_submitted_before_them`).
    pub fn read_positions_async(&self) -> PendingRead<[f32; 3]> {
        self.read_async(&self.positions, self.vertex_count)
    }

    /// [`GpuEngine::read_positions_async`] for the detect flags (the same ordering: what was
    /// submitted before the call).
    pub fn read_flags_async(&self) -> PendingRead<u32> {
        self.read_async(&self.flags, self.vertex_count)
    }

    /// Starts reading the first `count` values of `buffer`.
    pub(super) fn read_async<T: bytemuck::Pod>(&self, buffer: &wgpu::Buffer, count: usize) -> PendingRead<T> {
        let size = ((count * size_of::<T>()) as u64).max(4);
        let staging = self.ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("axdeform.readback_async"),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut encoder = self.ctx.device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(buffer, 0, &staging, 0, size);
        self.ctx.queue.submit([encoder.finish()]);
        let state = std::sync::Arc::new(std::sync::Mutex::new(ReadState::default()));
        let done = state.clone();
        staging.map_async(wgpu::MapMode::Read, .., move |r| {
            let mut state = done.lock().expect("read-back state");
            state.mapped = Some(r);
            if let Some(waker) = state.waker.take() {
                waker.wake();
            }
        });
        PendingRead { ctx: self.ctx.clone(), staging, count, state, _t: std::marker::PhantomData }
    }

    pub(super) fn read_buffer(&self, buffer: &wgpu::Buffer, size: u64) -> Result<Vec<u8>, Error> {
        self.read_buffer_with(buffer, size, <[u8]>::to_vec)
    }

    /// Copies the first `size` bytes of `buffer` to a staging buffer, maps it and hands the
    /// mapped bytes to `take` (blocking): what `take` copies out is the only copy made.
    fn read_buffer_with<R>(&self, buffer: &wgpu::Buffer, size: u64, take: impl FnOnce(&[u8]) -> R) -> Result<R, Error> {
        self.ctx.checked("reading back", || {
            let staging = self.ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("axdeform.readback"),
                size,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            self.run(|e| e.copy_buffer_to_buffer(buffer, 0, &staging, 0, size))?;
            let (tx, rx) = std::sync::mpsc::channel();
            staging.map_async(wgpu::MapMode::Read, .., move |r| {
                let _ = tx.send(r);
            });
            self.ctx.wait()?;
            rx.recv()
                .map_err(|_| self.ctx.failure("readback never completed".into()))?
                .map_err(|e| self.ctx.failure(format!("mapping the readback buffer: {e}")))?;
            let taken = take(&staging.get_mapped_range(..).map_err(|e| self.ctx.failure(format!("mapping: {e}")))?);
            staging.unmap();
            Ok(taken)
        })
    }

    /// Reads an output buffer's first `out.len()` values (mesh order) into `out`.
    fn read_per_vertex_into<T: bytemuck::Pod>(&self, buffer: &wgpu::Buffer, out: &mut [T]) -> Result<(), Error> {
        if out.len() != self.vertex_count {
            return Err(Error::Invalid {
                place: "GpuEngine::read_*_into".into(),
                message: format!("room for {} vertices given; the mesh has {}", out.len(), self.vertex_count),
            });
        }
        if out.is_empty() {
            return Ok(());
        }
        let bytes = std::mem::size_of_val(out);
        self.read_buffer_with(buffer, bytes as u64, |mapped| {
            bytemuck::cast_slice_mut::<T, u8>(out).copy_from_slice(&mapped[..bytes]);
        })
    }

    /// [`GpuEngine::read_positions`] written into `out` (one value a vertex, mesh order): the
    /// mapped read-back copied once, straight into the caller's memory (a numpy array, say).
    pub fn read_positions_into(&self, out: &mut [[f32; 3]]) -> Result<(), Error> {
        self.read_per_vertex_into(&self.positions, out)
    }

    /// [`GpuEngine::read_normals`] written into `out`, as [`GpuEngine::read_positions_into`].
    pub fn read_normals_into(&self, out: &mut [[f32; 3]]) -> Result<(), Error> {
        let buffer = self.normals().ok_or_else(|| Error::Usage {
            place: "GpuEngine::read_normals_into".into(),
            message: "no faces given: call set_faces first".into(),
        })?;
        self.read_per_vertex_into(buffer, out)
    }

    /// [`GpuEngine::read_positions`] widened to f64, the CPU reference's type
    /// ([`crate::BoundScene::deform`]), so the two compare element by element.
    pub fn read_positions_f64(&self) -> Result<Vec<glam::DVec3>, Error> {
        Ok(self.read_positions()?.iter().map(|p| glam::DVec3::new(p[0].into(), p[1].into(), p[2].into())).collect())
    }

    /// The deformed positions of every vertex, in mesh order.
    pub fn read_positions(&self) -> Result<Vec<[f32; 3]>, Error> {
        self.read_per_vertex(&self.positions)
    }

    /// The posed tables' spans, `samples_per_curve` per curve (the last of each unused).
    pub fn read_spans(&self) -> Result<Vec<GpuSpan>, Error> {
        let bytes =
            self.read_buffer(&self.spans, (self.curve_count * self.samples_per_curve * size_of::<GpuSpan>()) as u64)?;
        Ok(bytemuck::pod_collect_to_vec(&bytes))
    }

    /// The posed LCF tables, `samples_per_curve` samples per curve. Not part of the API: a
    /// probe for the crate's tests.
    #[doc(hidden)]
    pub fn read_samples(&self) -> Result<Vec<GpuSample>, Error> {
        let bytes = self
            .read_buffer(&self.samples, (self.curve_count * self.samples_per_curve * size_of::<GpuSample>()) as u64)?;
        Ok(bytemuck::pod_collect_to_vec(&bytes))
    }

    /// Per-curve arc length and RMF closing angle.
    pub fn read_states(&self) -> Result<Vec<GpuCurveState>, Error> {
        let bytes = self.read_buffer(&self.states, (self.curve_count * size_of::<GpuCurveState>()) as u64)?;
        Ok(bytemuck::pod_collect_to_vec(&bytes))
    }
}
