//! `axdeform view` (docs/design.md §9): one window on the GPU the engine picks, one device shared by
//! the engine and the drawing. The posed mesh is drawn straight from the engine's buffers, with
//! its curves and every handle as an LCF gizmo; dragging a gizmo's origin, ring or arrow edits
//! the handle, and the curve, the frames between and the mesh follow in the next frame.
//!
//! The house, from input to pixels:
//!
//! - [`camera`]: the orbit camera; every pixel ↔ world question goes through it.
//! - [`edit`]: the rig as edited, the last pose that solved, undo / redo (no window needed).
//! - [`gizmo`]: what the gizmos are in world space and what a pixel grabs.
//! - [`interact`]: the pointer — camera, hover, orbit / pan / handle-drag gestures and the drag's
//!   pose, the editing keys — with no window in it: the window and the web page (`web/`) share it.
//! - [`script`]: `--script EVENTS.json`, checked before a window opens.
//! - `window`: the winit application: input (real or scripted) → [`interact`] → a pose per
//!   frame at most → draw ([`draw`]) → egui panel → present; detection settles on a still pose.
//! - `panel`: the side panel's egui meshes painted on the viewer's device.
//! - [`save`]: Ctrl+S, the rig a later `axdeform deform` reproduces the view with.

pub mod camera;
pub mod draw;
pub mod edit;
pub mod gizmo;
pub mod interact;
#[cfg(feature = "viewer")]
pub mod panel;
pub mod save;
pub mod script;
#[cfg(feature = "viewer")]
pub mod window;

use std::path::PathBuf;

use crate::error::Error;

/// What `axdeform view` was asked for.
#[derive(Clone, Debug)]
pub struct Options {
    /// The rest mesh.
    pub mesh: PathBuf,
    /// The rig file.
    pub rig: PathBuf,
    /// Draw the detection colours live.
    pub detect: bool,
    /// Where Ctrl+S writes the rig.
    pub save_rig: Option<PathBuf>,
    /// Window size in physical pixels.
    pub size: (u32, u32),
    /// Replay this session script, then exit.
    pub script: Option<PathBuf>,
    /// Start with "stop at contact" on ([`crate::prevent`]; also on with `detect.prevent`).
    pub prevent: bool,
}

/// The default window size.
pub const DEFAULT_SIZE: (u32, u32) = (1200, 800);

/// Parses `--size WxH` (each 64..=8192).
pub fn parse_size(text: &str) -> Result<(u32, u32), Error> {
    let bad = |m: &str| Error::Usage { place: format!("--size {text}"), message: m.to_owned() };
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(|| bad("expected WIDTHxHEIGHT, e.g. 1200x800"))?;
    let w: u32 = w.trim().parse().map_err(|_| bad("the width is not a whole number"))?;
    let h: u32 = h.trim().parse().map_err(|_| bad("the height is not a whole number"))?;
    if !(64..=8192).contains(&w) || !(64..=8192).contains(&h) {
        return Err(bad("width and height must be 64 to 8192 pixels"));
    }
    Ok((w, h))
}

/// Runs the viewer (feature `viewer`): everything the files can get wrong is checked (exit 2) before a window
/// opens; no display or adapter is exit 3; Ctrl+Q, closing the window or a script's end is Ok.
#[cfg(feature = "viewer")]
pub fn run(options: &Options) -> Result<(), Error> {
    let session = window::Session::load(options)?;
    window::open(session)
}
