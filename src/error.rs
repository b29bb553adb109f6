//! The crate's one error type. Every variant that comes from user input names the file and the
//! place inside it, so the CLI can print it as one line and exit 2.

use std::path::PathBuf;

/// Everything that can go wrong in axdeform.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A rig file is malformed; `place` is a JSON path (`curves[1].twist.keys[2].t`) or
    /// `line L column C` for syntax errors.
    #[error("{}: {place}: {message}", file.display())]
    Rig {
        /// The rig file.
        file: PathBuf,
        /// Where in it.
        place: String,
        /// What is wrong.
        message: String,
    },
    /// A mesh file is malformed; `place` is `line N` or a description of the element.
    #[error("{}: {place}: {message}", file.display())]
    Mesh {
        /// The mesh file.
        file: PathBuf,
        /// Where in it.
        place: String,
        /// What is wrong.
        message: String,
    },
    /// Reading or writing a file failed.
    #[error("{}: {source}", file.display())]
    Io {
        /// The file read or written.
        file: PathBuf,
        /// The system's error.
        source: std::io::Error,
    },
    /// A pose (a rig value, or a rig at an animation time) cannot be resolved: an LCF handle
    /// cannot be met. `place` is the JSON path of the handle (`curves[0].handles[1].x`).
    #[error("{place}: {message}")]
    Pose {
        /// The JSON path of the handle.
        place: String,
        /// Why it cannot be met.
        message: String,
    },
    /// A rig value (built in code, or changed after parsing) breaks a rule of the rig file
    /// ([`crate::rig::Rig::validate`]); `place` is the JSON path the field would have.
    #[error("{place}: {message}")]
    Invalid {
        /// The JSON path of the field.
        place: String,
        /// The rule it breaks.
        message: String,
    },
    /// A command-line argument is unusable, or a library call is out of order or mismatched
    /// with the engine it is made on (a pose of another rig's curve count, a read before the
    /// pass that writes it): `place` names the argument or the call. Bad data — a value that
    /// breaks a rule — is [`Error::Invalid`] (or a file's own error).
    #[error("{place}: {message}")]
    Usage {
        /// The argument or call.
        place: String,
        /// Why it is unusable.
        message: String,
    },
    /// The job does not fit this GPU adapter (a binding past its storage limit, more keys than
    /// the engine holds): the one engine error after which the CPU path is the answer
    /// ([`crate::posing::run_with_fallback`] falls back on it; `place` names the call).
    #[error("{place}: {message}")]
    Unsupported {
        /// The call that found it.
        place: String,
        /// The limit and what was asked.
        message: String,
    },
    /// `--backend gpu` was asked for and no adapter exists.
    #[error("no GPU adapter: {0}")]
    NoAdapter(String),
    /// The viewer cannot open a window (no display, or no adapter can present to it).
    #[error("no window: {0}")]
    NoWindow(String),
    /// A deformed vertex came out non-finite (a numerical failure, not bad input): names the
    /// path that computed it.
    #[error("deformed vertex {vertex} is not finite ({backend} path)")]
    NonFinite {
        /// `cpu` or `gpu`.
        backend: String,
        /// The first such vertex.
        vertex: usize,
    },
    /// The GPU device was lost during a run (destroyed, reset by its driver, removed): the
    /// engine on it is gone; a new [`crate::gpu::GpuContext`] may work, or the CPU
    /// ([`crate::posing::run_with_fallback`] falls back on it).
    #[error("GPU error: device lost: {0}")]
    GpuLost(String),
    /// The GPU ran out of memory for a buffer or a pass (a smaller mesh, or the CPU, fits).
    #[error("GPU error: out of GPU memory: {0}")]
    GpuOutOfMemory(String),
    /// wgpu refused a call as invalid: a limit axdeform did not check first, or a bug in it
    /// (worth a report, with the message).
    #[error("GPU error: validation: {0}")]
    GpuValidation(String),
    /// Another GPU failure during a run: a wait that timed out, a read-back that never came.
    #[error("GPU error: {0}")]
    Gpu(String),
}

impl Error {
    /// The process exit code the CLI uses for this error (docs/design.md §4).
    #[must_use]
    pub fn exit_code(&self) -> i32 {
        match self {
            Self::Rig { .. } | Self::Mesh { .. } | Self::Usage { .. } | Self::Pose { .. } | Self::Invalid { .. } => 2,
            Self::Io { .. } => 2,
            Self::NoAdapter(_) | Self::NoWindow(_) | Self::Unsupported { .. } => 3,
            Self::Gpu(_)
            | Self::GpuLost(_)
            | Self::GpuOutOfMemory(_)
            | Self::GpuValidation(_)
            | Self::NonFinite { .. } => 1,
        }
    }

    /// Whether the GPU failed during a run (lost, out of memory, invalid, or another failure):
    /// the errors after which the same work on the CPU is the answer where the caller allows it.
    #[must_use]
    pub fn is_gpu_failure(&self) -> bool {
        matches!(self, Self::Gpu(_) | Self::GpuLost(_) | Self::GpuOutOfMemory(_) | Self::GpuValidation(_))
    }

    pub(crate) fn io(file: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io { file: file.into(), source }
    }
}

/// Shorthand for results in this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;
