//! `--script EVENTS.json` (docs/design.md §9): a session replayed through the viewer's own input
//! handling — waits, handle drags by pixels, raw mouse presses / moves / releases, keys,
//! screenshots of the frame as presented, rig saves, quit. Parsed (and every event checked)
//! before a window opens, so a bad script is one line naming its JSON path and exit 2.

use std::path::{Path, PathBuf};

use super::edit::Part;
use crate::error::Error;
use crate::rig::json::{Node, parse_document};

/// A mouse button.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Button {
    /// The left button.
    Left,
    /// The right button.
    Right,
    /// The middle button.
    Middle,
}

/// A key with its modifiers, as `"ctrl+shift+z"` names it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Chord {
    /// Ctrl held.
    pub ctrl: bool,
    /// Shift held.
    pub shift: bool,
    /// Alt held.
    pub alt: bool,
    /// Lower-case key name: a letter or digit, `delete`, `escape`, `f`…
    pub key: String,
}

/// Keys the viewer acts on (for checking scripts; real keyboards may send others).
pub const KEYS: &[&str] = &["a", "f", "s", "q", "z", "y", "delete", "backspace", "escape"];

impl Chord {
    /// Parses `ctrl+shift+z` (modifiers in any order, one key, case-insensitive).
    pub fn parse(text: &str) -> Result<Self, String> {
        let mut chord = Self { ctrl: false, shift: false, alt: false, key: String::new() };
        for part in text.split('+').map(|p| p.trim().to_ascii_lowercase()) {
            match part.as_str() {
                "ctrl" | "control" => chord.ctrl = true,
                "shift" => chord.shift = true,
                "alt" => chord.alt = true,
                key if chord.key.is_empty() && KEYS.contains(&key) => chord.key = key.to_owned(),
                other => {
                    return Err(format!(
                        "`{other}` is not a modifier (ctrl, shift, alt) or a key the viewer uses ({})",
                        KEYS.join(", ")
                    ));
                }
            }
        }
        if chord.key.is_empty() {
            return Err(format!("`{text}` names no key"));
        }
        Ok(chord)
    }
}

/// A raw mouse action.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mouse {
    /// A press of a button at a point.
    Press(Button, (f64, f64)),
    /// A move to a point.
    Move((f64, f64)),
    /// A release of a button at a point.
    Release(Button, (f64, f64)),
    /// Wheel lines at a point (positive: zoom in).
    Wheel(f64, (f64, f64)),
}

/// One scripted event.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    /// Wait for this many presented frames.
    WaitFrames(u64),
    /// Save the presented frame as PNG.
    Screenshot(PathBuf),
    /// Press at the part's current screen position, move by the pixels in ten steps, release.
    DragHandle {
        /// The curve's name.
        curve: String,
        /// The handle index (the curve's handles, then its shown defaults).
        handle: usize,
        /// Which part to grab.
        part: Part,
        /// How far to drag, in pixels.
        by_pixels: (f64, f64),
    },
    /// A raw mouse action.
    Mouse(Mouse),
    /// A key chord.
    Key(Chord),
    /// Write the rig with its handles here.
    SaveRig(PathBuf),
    /// The posed mesh as drawn, read back from the engine's buffers (OBJ, PLY or GLB by
    /// extension): what a later `deform` with the saved rig must reproduce.
    SaveMesh(PathBuf),
    /// Quit with exit 0.
    Quit,
}

/// The keys an event may have (exactly one).
const EVENT_KEYS: [&str; 8] =
    ["wait_frames", "screenshot", "drag_handle", "mouse", "key", "save_rig", "save_mesh", "quit"];

/// Moves a scripted handle drag is made of.
pub const DRAG_STEPS: usize = 10;

/// Reads and checks a script; relative paths in it are relative to the working directory.
pub fn load(path: &Path) -> Result<Vec<Event>, Error> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse(path, &text)
}

/// Parses a script's text.
pub fn parse(file: &Path, text: &str) -> Result<Vec<Event>, Error> {
    let doc = parse_document(file, text)?;
    let root = Node::root(file, &doc).object(&["events"])?;
    let mut events = Vec::new();
    for item in root.require("events")?.node().array()? {
        let node = item.node();
        let o = node.object(&EVENT_KEYS)?;
        let given: Vec<_> = EVENT_KEYS.into_iter().filter(|k| o.get(k).is_some()).collect();
        if given.len() != 1 {
            return Err(node.error(format!("an event has exactly one key, found {}", given.len())));
        }
        let child = o.require(given[0])?;
        let v = child.node();
        events.push(match given[0] {
            "wait_frames" => Event::WaitFrames(v.integer(0..=1_000_000)?),
            "screenshot" => Event::Screenshot(file_path(v)?),
            "save_rig" => Event::SaveRig(file_path(v)?),
            "save_mesh" => Event::SaveMesh(file_path(v)?),
            "quit" => {
                if !v.boolean()? {
                    return Err(v.error("quit must be true"));
                }
                Event::Quit
            }
            "key" => Event::Key(Chord::parse(v.string()?).map_err(|m| v.error(m))?),
            "drag_handle" => {
                let d = v.object(&["curve", "handle", "part", "by_pixels"])?;
                let part = d.require("part")?;
                let part = match part.node().string()? {
                    "origin" => Part::Origin,
                    "twist" => Part::Twist,
                    "tangent" => Part::Tangent,
                    other => {
                        return Err(part.node().error(format!("unknown part `{other}` (origin, twist, tangent)")));
                    }
                };
                Event::DragHandle {
                    curve: d.require("curve")?.node().string()?.to_owned(),
                    handle: d.require("handle")?.node().integer(0..=1_000_000)? as usize,
                    part,
                    by_pixels: pixels(d.require("by_pixels")?.node())?,
                }
            }
            _ => {
                let m = v.object(&["action", "button", "at", "lines"])?;
                let at = pixels(m.require("at")?.node())?;
                let action = m.require("action")?;
                let button = || -> Result<Button, Error> {
                    let b = m.require("button")?;
                    match b.node().string()? {
                        "left" => Ok(Button::Left),
                        "right" => Ok(Button::Right),
                        "middle" => Ok(Button::Middle),
                        other => Err(b.node().error(format!("unknown button `{other}` (left, right, middle)"))),
                    }
                };
                Event::Mouse(match action.node().string()? {
                    "press" => Mouse::Press(button()?, at),
                    "release" => Mouse::Release(button()?, at),
                    "move" => Mouse::Move(at),
                    "wheel" => Mouse::Wheel(m.require("lines")?.node().number()?, at),
                    other => {
                        return Err(action
                            .node()
                            .error(format!("unknown action `{other}` (press, move, release, wheel)")));
                    }
                })
            }
        });
    }
    Ok(events)
}

fn pixels(node: Node<'_>) -> Result<(f64, f64), Error> {
    let items = node.array()?;
    if items.len() != 2 {
        return Err(node.error(format!("expected [x, y] in pixels, found {} numbers", items.len())));
    }
    Ok((items[0].node().number()?, items[1].node().number()?))
}

fn file_path(node: Node<'_>) -> Result<PathBuf, Error> {
    let s = node.string()?;
    if s.is_empty() {
        return Err(node.error("expected a file path"));
    }
    Ok(PathBuf::from(s))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_design_example_parses() {
        let text = r#"{ "events": [
          { "wait_frames": 2 }, { "screenshot": "before.png" },
          { "drag_handle": { "curve": "spine", "handle": 1, "part": "origin", "by_pixels": [120, -60] } },
          { "drag_handle": { "curve": "spine", "handle": 1, "part": "twist", "by_pixels": [60, 0] } },
          { "mouse": { "action": "press", "button": "right", "at": [400, 300] } },
          { "mouse": { "action": "move", "at": [460, 300] } },
          { "mouse": { "action": "release", "button": "right", "at": [460, 300] } },
          { "key": "ctrl+s" }, { "save_rig": "after.json" }, { "screenshot": "after.png" }, { "quit": true } ] }"#;
        let events = parse(Path::new("e.json"), text).unwrap();
        assert_eq!(events.len(), 11);
        assert_eq!(
            events[3],
            Event::DragHandle { curve: "spine".into(), handle: 1, part: Part::Twist, by_pixels: (60.0, 0.0) }
        );
        assert_eq!(events[7], Event::Key(Chord { ctrl: true, shift: false, alt: false, key: "s".into() }));
    }

    #[test]
    fn bad_events_name_their_path() {
        for (text, place) in [
            (r#"{"events":[{"wait_frames":1},{"key":"ctrl+k"}]}"#, "events[1].key"),
            (
                r#"{"events":[{"drag_handle":{"curve":"a","handle":0,"part":"ring","by_pixels":[1,2]}}]}"#,
                "events[0].drag_handle.part",
            ),
            (r#"{"events":[{"mouse":{"action":"press","at":[1,2]}}]}"#, "events[0].mouse.button"),
            (r#"{"events":[{"wait_frames":1,"quit":true}]}"#, "events[0]"),
            (r#"{"events":[{"screenshot":"a.png","x":1}]}"#, "events[0].x"),
            (r#"{"events":[{"mouse":{"action":"move","at":[1]}}]}"#, "events[0].mouse.at"),
        ] {
            match parse(Path::new("e.json"), text) {
                Err(Error::Rig { place: p, .. }) => assert_eq!(p, place, "{text}"),
                other => panic!("{text}: {other:?}"),
            }
        }
    }
}
