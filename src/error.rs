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
    /// A command-line argument is unusable (named in `place`).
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
    /// The GPU failed during a run (validation, device lost, out of memory).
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
            Self::Gpu(_) | Self::NonFinite { .. } => 1,
        }
    }

    pub(crate) fn io(file: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io { file: file.into(), source }
    }
}

/// Shorthand for results in this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;
