//! Device setup, apart from the work (docs/design.md §7): one [`GpuContext`] picks the adapter
//! (honouring `WGPU_ADAPTER_NAME`), opens a device with the adapter's own limits, and holds the
//! compiled pipelines — or wraps a device an application opened itself
//! ([`GpuContext::from_device`]), so the engine and the app's drawing share one device.
//!
//! A context is a cheap handle (an `Arc`): engines keep a clone, not a borrow, so an app struct
//! can own its engine and its context side by side.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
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
    /// A GPU error that arrived after the call that caused it returned (the web's error scopes).
    deferred: Arc<Mutex<Option<Fault>>>,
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

/// Every adapter wgpu can see, with its limits (for `axdeform info`; native only).
#[cfg(not(target_arch = "wasm32"))]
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
    /// best one: discrete, integrated, virtual, then software (lavapipe). Blocking: native only
    /// ([`GpuContext::new_async`] is its twin).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn new() -> Result<Self, Error> {
        pollster::block_on(Self::new_async())
    }

    /// [`GpuContext::new`] without blocking. On the web (wasm32) there is one adapter to ask
    /// for, the browser's WebGPU: `WGPU_ADAPTER_NAME` does not apply.
    pub async fn new_async() -> Result<Self, Error> {
        #[cfg(not(target_arch = "wasm32"))]
        let adapter = choose_adapter(instance().enumerate_adapters(wgpu::Backends::all()).await)?;
        #[cfg(target_arch = "wasm32")]
        let adapter = instance()
            .request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                ..Default::default()
            })
            .await
            .map_err(|e| Error::NoAdapter(format!("the browser offers no WebGPU adapter: {e}")))?;
        Self::on_adapter_async(adapter).await
    }

    /// Opens a device on `adapter` with the adapter's own limits (the largest chunks), as
    /// [`GpuContext::new`] does on the adapter it chose; the viewer passes its window's.
    /// Blocking: native only ([`GpuContext::on_adapter_async`] is its twin).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn on_adapter(adapter: wgpu::Adapter) -> Result<Self, Error> {
        pollster::block_on(Self::on_adapter_async(adapter))
    }

    /// [`GpuContext::on_adapter`] without blocking (the web page's way: its adapter is the
    /// one its canvas's surface was made on).
    pub async fn on_adapter_async(adapter: wgpu::Adapter) -> Result<Self, Error> {
        let info = adapter.get_info();
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("axdeform"),
                required_limits: adapter.limits(),
                ..Default::default()
            })
            .await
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

    // On the web wgpu's handles are neither Send nor Sync (one thread): the Arc is for clones.
    #[cfg_attr(target_arch = "wasm32", allow(clippy::arc_with_non_send_sync))]
    fn wrap(adapter: Option<wgpu::Adapter>, device: wgpu::Device, queue: wgpu::Queue, info: wgpu::AdapterInfo) -> Self {
        let limits = device.limits();
        let lost = Arc::new(AtomicBool::new(false));
        let deferred = Arc::new(Mutex::new(None));
        let (flag, why) = (lost.clone(), deferred.clone());
        device.set_device_lost_callback(move |reason, message| {
            flag.store(true, Ordering::SeqCst);
            why.lock().expect("deferred errors").get_or_insert(Fault::Lost(format!("{reason:?}: {message}")));
        });
        // On the web an error outside every scope must not panic (wgpu's default): it is kept,
        // and the next check of the device returns it.
        #[cfg(target_arch = "wasm32")]
        {
            let uncaptured = deferred.clone();
            device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
                uncaptured.lock().expect("deferred errors").get_or_insert(Fault::of(&e, "uncaptured".into()));
            }));
        }
        Self {
            shared: Arc::new(Shared {
                adapter,
                device,
                queue,
                info,
                limits,
                lost,
                deferred,
                pipelines: OnceLock::new(),
            }),
        }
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
        let deferred = self.deferred.lock().expect("deferred errors").clone();
        if self.is_lost() {
            let why = match deferred {
                Some(Fault::Lost(w)) => format!(" ({w})"),
                Some(other) => format!(" (after {})", other.into_error()),
                None => String::new(),
            };
            return Err(Error::GpuLost(format!("{}{why}", self.adapter_name())));
        }
        deferred.map_or(Ok(()), |f| Err(f.into_error()))
    }

    /// The error for a GPU call that failed with `message`: the device's own (lost, out of
    /// memory, invalid) where it has one, since a lost device is what most failed mappings and
    /// waits are; else [`Error::Gpu`].
    #[must_use]
    pub fn failure(&self, message: String) -> Error {
        match self.alive() {
            Err(e) => e,
            Ok(()) => Error::Gpu(message),
        }
    }

    /// A buffer holding `parts` one after the other (each a multiple of 4 bytes), copied
    /// straight into the queue's staging memory: what [`GpuContext::buffer_with`] does without
    /// the parts first joined into one allocation.
    #[must_use]
    pub fn buffer_with_parts(&self, label: &str, parts: &[&[u8]], usage: wgpu::BufferUsages) -> wgpu::Buffer {
        let total: usize = parts.iter().map(|p| p.len()).sum();
        debug_assert!(parts.iter().all(|p| p.len() % 4 == 0), "{label}: parts of whole words");
        let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: (total as u64).max(16),
            usage: usage | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        if let Some(size) = wgpu::BufferSize::new(total as u64)
            && let Some(mut view) = self.queue.write_buffer_with(&buffer, 0, size)
        {
            let mut at = 0;
            for p in parts {
                view.slice(at..at + p.len()).copy_from_slice(p);
                at += p.len();
            }
        }
        buffer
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

    /// Waits for submitted work, failing (not hanging) on a lost device or a stuck queue. On the
    /// web nothing may block: there it is an error naming the call, and the async reads
    /// ([`crate::gpu::engine::PendingRead`]) are the way.
    pub fn wait(&self) -> Result<(), Error> {
        self.alive()?;
        #[cfg(target_arch = "wasm32")]
        {
            Err(Error::Gpu(
                "a blocking wait on the GPU was asked for on the web: use the async reads (PendingRead)".into(),
            ))
        }
        #[cfg(not(target_arch = "wasm32"))]
        {
            self.device
                .poll(wgpu::PollType::Wait { submission_index: None, timeout: Some(GPU_WAIT) })
                .map_err(|e| self.failure(format!("waiting for {}: {e}", self.adapter_name())))?;
            self.alive()
        }
    }

    /// Runs `work` inside validation and out-of-memory error scopes: any wgpu error becomes an
    /// [`Error::Gpu`] even where nothing else would notice it.
    ///
    /// On the web the scopes' answers come later (nothing may block): the first error is kept
    /// and the next [`GpuContext::alive`] — which every async read checks when its values
    /// arrive — returns it.
    pub fn checked<T>(&self, what: &str, work: impl FnOnce() -> Result<T, Error>) -> Result<T, Error> {
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let result = work();
        let (validation, oom) = (validation.pop(), oom.pop());
        let what = what.to_owned();
        let name = move |v: Option<wgpu::Error>, o: Option<wgpu::Error>| {
            v.or(o).map(|e| Fault::of(&e, format!("{what}: {e}")))
        };
        #[cfg(not(target_arch = "wasm32"))]
        if let Some(f) = name(pollster::block_on(validation), pollster::block_on(oom)) {
            // On a destroyed device every later call is invalid: the loss is the error to
            // report (a poll lets its callback run), not the first invalid buffer it left.
            let _ = self.device.poll(wgpu::PollType::Poll);
            if self.is_lost() {
                return Err(self.alive().err().unwrap_or_else(|| f.into_error()));
            }
            return Err(f.into_error());
        }
        #[cfg(target_arch = "wasm32")]
        {
            let deferred = Arc::clone(&self.deferred);
            wasm_bindgen_futures::spawn_local(async move {
                if let Some(e) = name(validation.await, oom.await) {
                    deferred.lock().expect("deferred errors").get_or_insert(e);
                }
            });
        }
        result
    }

    /// The first limit this device has below what the engine's stages need ([`Pipelines::needs`]),
    /// as an error naming it: WebGPU's defaults are below some adapters' own, and a stage past a
    /// limit must fail here, not as a lost device later.
    pub fn check_limits(&self) -> Result<(), Error> {
        for (name, needed, has) in Pipelines::needs(&self.limits) {
            if has < needed {
                return Err(Error::Unsupported {
                    place: format!("the device on {}", self.adapter_name()),
                    message: format!("its {name} is {has}; axdeform's stages need {needed}"),
                });
            }
        }
        Ok(())
    }
}

/// A GPU failure kept until the next check of the device (the lost-device callback, and on the
/// web every error scope's late answer): which [`Error`] it becomes.
#[derive(Clone, Debug)]
enum Fault {
    Lost(String),
    OutOfMemory(String),
    Validation(String),
    Other(String),
}

impl Fault {
    fn of(e: &wgpu::Error, message: String) -> Self {
        match e {
            wgpu::Error::OutOfMemory { .. } => Self::OutOfMemory(message),
            wgpu::Error::Validation { .. } => Self::Validation(message),
            _ => Self::Other(message),
        }
    }

    fn into_error(self) -> Error {
        match self {
            Self::Lost(m) => Error::GpuLost(m),
            Self::OutOfMemory(m) => Error::GpuOutOfMemory(m),
            Self::Validation(m) => Error::GpuValidation(m),
            Self::Other(m) => Error::Gpu(m),
        }
    }
}
