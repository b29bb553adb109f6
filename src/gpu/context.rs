//! Device setup, apart from the work (docs/design.md §7): one [`GpuContext`] picks the adapter
//! (honouring `WGPU_ADAPTER_NAME`), opens a device with the adapter's own limits, and holds the
//! compiled pipelines — or wraps a device an application opened itself
//! ([`GpuContext::from_device`]), so the engine and the app's drawing share one device.
//!
//! A context is a cheap handle (an `Arc`): engines keep a clone, not a borrow, so an app struct
//! can own its engine and its context side by side.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::Duration;

use crate::error::Error;

use super::pipelines::Pipelines;

/// How long any single wait on the GPU may take before the run fails rather than hangs.
pub const GPU_WAIT: Duration = Duration::from_secs(120);

/// An open device and what it was opened on; clones share it.
#[derive(Clone)]
pub struct GpuContext {
    shared: Arc<Shared>,
}

/// What every clone of a [`GpuContext`] shares (reached through `Deref`: `ctx.device`).
pub struct Shared {
    /// The adapter, where axdeform opened the device itself (None for an app's own device).
    pub adapter: Option<wgpu::Adapter>,
    /// The device the engine records on.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// What the adapter says of itself (name, backend, driver).
    pub info: wgpu::AdapterInfo,
    /// The device's limits (what chunking and dispatch sizes follow).
    pub limits: wgpu::Limits,
    lost: Arc<AtomicBool>,
    pipelines: OnceLock<Pipelines>,
}

impl std::ops::Deref for GpuContext {
    type Target = Shared;
    fn deref(&self) -> &Shared {
        &self.shared
    }
}

fn instance() -> wgpu::Instance {
    wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env())
}

/// Every adapter wgpu can see, with its limits (for `axdeform info`).
#[must_use]
pub fn list_adapters() -> Vec<(wgpu::AdapterInfo, wgpu::Limits)> {
    let adapters = pollster::block_on(instance().enumerate_adapters(wgpu::Backends::all()));
    adapters.iter().map(|a| (a.get_info(), a.limits())).collect()
}

/// One line naming an adapter: `name (backend, device type)`.
#[must_use]
pub fn describe(info: &wgpu::AdapterInfo) -> String {
    format!("{} ({:?}, {:?})", info.name, info.backend, info.device_type)
}

fn rank(t: wgpu::DeviceType) -> u8 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    }
}

/// The adapter named by `WGPU_ADAPTER_NAME` (a case-insensitive substring) among `adapters`,
/// else the best one: discrete, integrated, virtual, then software (lavapipe).
pub fn choose_adapter(adapters: Vec<wgpu::Adapter>) -> Result<wgpu::Adapter, Error> {
    let wanted = std::env::var("WGPU_ADAPTER_NAME").ok().filter(|s| !s.is_empty());
    match &wanted {
        Some(name) => {
            let name = name.to_lowercase();
            adapters
                .into_iter()
                .find(|a| a.get_info().name.to_lowercase().contains(&name))
                .ok_or_else(|| Error::NoAdapter(format!("no adapter's name contains WGPU_ADAPTER_NAME={name:?}")))
        }
        None => adapters.into_iter().min_by_key(|a| rank(a.get_info().device_type)).ok_or_else(|| {
            Error::NoAdapter("wgpu found no adapter (on Linux: apt-get install mesa-vulkan-drivers)".into())
        }),
    }
}

impl GpuContext {
    /// Opens the adapter named by `WGPU_ADAPTER_NAME` (a case-insensitive substring), else the
    /// best one: discrete, integrated, virtual, then software (lavapipe).
    pub fn new() -> Result<Self, Error> {
        let adapters = pollster::block_on(instance().enumerate_adapters(wgpu::Backends::all()));
        Self::on_adapter(choose_adapter(adapters)?)
    }

    /// Opens a device on `adapter` with the adapter's own limits (the largest chunks), as
    /// [`GpuContext::new`] does on the adapter it chose; the viewer passes its window's.
    pub fn on_adapter(adapter: wgpu::Adapter) -> Result<Self, Error> {
        let info = adapter.get_info();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("axdeform"),
            required_limits: adapter.limits(),
            ..Default::default()
        }))
        .map_err(|e| Error::NoAdapter(format!("{}: {e}", describe(&info))))?;
        Ok(Self::wrap(Some(adapter), device, queue, info))
    }

    /// A context on a device the application opened (its window's, say): axdeform's passes are
    /// recorded on it and its output buffers can be bound by the app's own pipelines. The
    /// device's own limits bound chunk sizes; open it with the adapter's limits
    /// (`required_limits: adapter.limits()`) to allow the largest chunks. axdeform sets the
    /// device-lost callback to notice a lost device; an app that needs its own should keep it
    /// and call [`GpuContext::mark_lost`] from it.
    #[must_use]
    pub fn from_device(device: wgpu::Device, queue: wgpu::Queue, info: wgpu::AdapterInfo) -> Self {
        Self::wrap(None, device, queue, info)
    }

    fn wrap(adapter: Option<wgpu::Adapter>, device: wgpu::Device, queue: wgpu::Queue, info: wgpu::AdapterInfo) -> Self {
        let limits = device.limits();
        let lost = Arc::new(AtomicBool::new(false));
        let flag = lost.clone();
        device.set_device_lost_callback(move |_, _| flag.store(true, Ordering::SeqCst));
        Self { shared: Arc::new(Shared { adapter, device, queue, info, limits, lost, pipelines: OnceLock::new() }) }
    }

    /// Records that the device was lost (for apps that keep their own device-lost callback):
    /// every later wait fails with an error instead of hanging.
    pub fn mark_lost(&self) {
        self.lost.store(true, Ordering::SeqCst);
    }

    /// `name (backend, device type)`.
    #[must_use]
    pub fn adapter_name(&self) -> String {
        describe(&self.info)
    }

    /// The compute pipelines, compiled on first use.
    pub fn pipelines(&self) -> &Pipelines {
        self.pipelines.get_or_init(|| Pipelines::new(&self.device))
    }

    /// Whether the device was lost (destroyed, reset, removed).
    #[must_use]
    pub fn is_lost(&self) -> bool {
        self.lost.load(Ordering::SeqCst)
    }

    /// An error if the device is lost: checked before work that would otherwise meet the loss
    /// inside wgpu (mapping a buffer at creation panics there).
    pub fn alive(&self) -> Result<(), Error> {
        if self.is_lost() { Err(Error::Gpu(format!("device lost on {}", self.adapter_name()))) } else { Ok(()) }
    }

    /// A buffer holding `contents`, written through the queue rather than mapped at creation,
    /// so that a device lost meanwhile surfaces as an error of the next submission, not a panic.
    #[must_use]
    pub fn buffer_with(&self, label: &str, contents: &[u8], usage: wgpu::BufferUsages) -> wgpu::Buffer {
        let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: (contents.len() as u64).next_multiple_of(4).max(16),
            usage: usage | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let whole = contents.len() - contents.len() % 4;
        self.queue.write_buffer(&buffer, 0, &contents[..whole]);
        if whole < contents.len() {
            let mut tail = [0u8; 4];
            tail[..contents.len() - whole].copy_from_slice(&contents[whole..]);
            self.queue.write_buffer(&buffer, whole as u64, &tail);
        }
        buffer
    }

    /// Waits for submitted work, failing (not hanging) on a lost device or a stuck queue.
    pub fn wait(&self) -> Result<(), Error> {
        if self.lost.load(Ordering::SeqCst) {
            return Err(Error::Gpu(format!("device lost on {}", self.adapter_name())));
        }
        self.device
            .poll(wgpu::PollType::Wait { submission_index: None, timeout: Some(GPU_WAIT) })
            .map_err(|e| Error::Gpu(format!("waiting for {}: {e}", self.adapter_name())))?;
        if self.lost.load(Ordering::SeqCst) {
            return Err(Error::Gpu(format!("device lost on {}", self.adapter_name())));
        }
        Ok(())
    }

    /// Runs `work` inside validation and out-of-memory error scopes: any wgpu error becomes an
    /// [`Error::Gpu`] even where nothing else would notice it.
    pub fn checked<T>(&self, what: &str, work: impl FnOnce() -> Result<T, Error>) -> Result<T, Error> {
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let result = work();
        let v = pollster::block_on(validation.pop());
        let o = pollster::block_on(oom.pop());
        if let Some(e) = v {
            return Err(Error::Gpu(format!("{what}: validation error: {e}")));
        }
        if let Some(e) = o {
            return Err(Error::Gpu(format!("{what}: out of GPU memory: {e}")));
        }
        result
    }
}
