//! Stage 2, frames: the posed curves' local coordinate frames (thesis §3.3–3.6).

pub mod keys;
pub mod local;
pub mod methods;
pub mod spans;
pub mod table;

pub use keys::{Interpolation, KeyCurve, Keys};
pub use local::{LocalKeys, Measure};
pub use methods::{Frame, FrameMethod, FrameSettings};
pub use table::{Along, FrameTable, Lcf};
