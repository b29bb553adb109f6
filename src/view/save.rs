//! Ctrl+S: the rig as the viewer shows it, written so that `axdeform deform` with it gives the
//! pose on screen. The file the session opened is kept as it was (its animation, detection
//! settings, comments-free JSON and all) except where the session changed something: a curve's
//! `handles` (where the file had some or the user edited them), its `twist` keys (a key gives
//! way to a held handle at its t) and its frame method or twist interpolation (the panel). The
//! result is parsed and its handles solved before anything is written: a rig the session cannot
//! save (a keyframe giving other handles than the curve's) is an error, and no file.

use std::path::Path;

use serde_json::{Value, json};

use super::edit::Edit;
use crate::error::Error;
use crate::rig::Rig;

use crate::rig::handle_json;

/// A rig file's text parsed twice: as the rig, and as the JSON document a save keeps what the
/// file had of (`saved_document`). Errors name the file and the place.
pub fn parse_rig_document(file: &Path, text: &str) -> Result<(Rig, Value), Error> {
    let rig = crate::pose::parse_rig(file, text)?;
    let original = serde_json::from_str(text).map_err(|e| Error::Rig {
        file: file.to_owned(),
        place: format!("line {} column {}", e.line(), e.column()),
        message: e.to_string(),
    })?;
    Ok((rig, original))
}

/// The document to save: `original` (the opened rig file, parsed as `opened`) with the
/// session's changes.
pub fn saved_document(original: &Value, opened: &Rig, edit: &Edit) -> Value {
    let mut doc = original.clone();
    let Some(curves) = doc.get_mut("curves").and_then(Value::as_array_mut) else { return doc };
    for (c, (now, was)) in edit.rig.curves.iter().zip(&opened.curves).enumerate() {
        let Some(curve) = curves.get_mut(c).and_then(Value::as_object_mut) else { continue };
        if edit.explicit[c] {
            curve.insert("handles".into(), Value::Array(now.handles.iter().map(handle_json).collect()));
        }
        if now.twist != was.twist {
            let keys: Vec<Value> =
                now.twist.keys.iter().map(|k| json!({"t": k.0, "degrees": k.1.to_degrees()})).collect();
            curve.insert("twist".into(), json!({"interpolation": now.twist.interpolation, "keys": keys}));
        }
        if now.edit != was.edit {
            curve.insert("edit".into(), json!({"solve": now.edit.solve.name(), "falloff": now.edit.falloff}));
        }
        if now.frames.method != was.frames.method {
            let frames = curve.entry("frames").or_insert_with(|| json!({}));
            if let Some(f) = frames.as_object_mut() {
                f.insert("method".into(), json!(now.frames.method.name()));
            }
        }
    }
    doc
}

/// Writes the session's rig to `path` (atomically), after checking it loads and solves.
pub fn save(path: &Path, original: &Value, opened: &Rig, edit: &Edit) -> Result<(), Error> {
    let text = serde_json::to_string_pretty(&saved_document(original, opened, edit))
        .map_err(|e| Error::Usage { place: path.display().to_string(), message: e.to_string() })?;
    crate::pose::parse_rig(path, &text).map_err(|e| Error::Usage {
        place: path.display().to_string(),
        message: format!("the viewed rig cannot be saved as a valid rig: {e}"),
    })?;
    crate::mesh::write_atomically(path, |w| {
        use std::io::Write;
        w.write_all(text.as_bytes())?;
        w.write_all(b"\n")
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::Handle;
    use crate::scene::BoundScene;

    const RIG: &str = r#"{"version":1,"curves":[{"name":"rod",
        "control_points":[[0,0,0],[0.5,0,0],[1,0,0],[1.5,0,0],[2,0,0],[2.5,0,0],[3,0,0],[3.5,0,0],[4,0,0]],
        "twist":{"keys":[{"t":0.5,"degrees":10}]},
        "handles":[{"t":0.25,"position":[1,0.2,0]}]}],
      "animation":{"fps":10,"keyframes":[
        {"time":0,"curves":{"rod":{"handles":[{"t":0.25,"position":[1,0.2,0]}]}}},
        {"time":1,"curves":{"rod":{"handles":[{"t":0.25,"position":[1,0.5,0]}]}}}]}}"#;

    fn session() -> (Value, Rig, BoundScene, Edit) {
        let rig = crate::pose::parse_rig(Path::new("r.json"), RIG).unwrap();
        let scene = BoundScene::bind(rig.clone(), crate::shapes::tube(0.0, 4.0, 0.2, 40, 8).positions).unwrap();
        let edit = Edit::new(&scene).unwrap();
        (serde_json::from_str(RIG).unwrap(), rig, scene, edit)
    }

    #[test]
    fn a_saved_rig_keeps_the_file_and_carries_the_session_handles_and_keys() {
        let (original, opened, scene, mut edit) = session();
        // The keyframes give this curve's handles: a grab holds nothing more, a move changes the
        // position the handle already gives; and a twist key of the curve changes.
        let base = edit.held(&scene, 0, 0);
        assert_eq!(base, edit.rig);
        assert!(edit.try_rig(&scene, Edit::moved(&base, 0, 0, glam::DVec3::new(0.0, 0.1, 0.0))));
        edit.touch(0);
        edit.rig.curves[0].twist.keys[0].1 = 40f64.to_radians();
        let doc = saved_document(&original, &opened, &edit);
        assert_eq!(doc["animation"], original["animation"]);
        let saved = crate::pose::parse_rig(Path::new("s.json"), &doc.to_string()).unwrap();
        assert_eq!(saved.curves[0].handles, edit.rig.curves[0].handles);
        assert!((saved.curves[0].twist.keys[0].1 - 40f64.to_radians()).abs() < 1e-12);
    }

    #[test]
    fn a_rig_that_would_not_load_is_not_saved() {
        let (original, opened, scene, mut edit) = session();
        // A second handle while the keyframes still give one: the viewer refuses to add it (the
        // rig would not load) and says why...
        assert_eq!(edit.add(&scene, 0, 0.75), None);
        assert!(edit.message.as_deref().is_some_and(|m| m.contains("keyframe")), "{:?}", edit.message);
        // ...and a session state that got there anyway is not saved.
        edit.checkpoint();
        edit.rig.curves[0].handles.push(Handle::at(0.75));
        edit.touch(0);
        let dir = std::env::temp_dir().join(format!("axdeform_save_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("saved.json");
        let err = save(&path, &original, &opened, &edit).unwrap_err().to_string();
        assert!(err.contains("cannot be saved as a valid rig") && err.contains("keyframe gives 1 handles"), "{err}");
        assert!(!path.exists());
        edit.undo(&scene);
        save(&path, &original, &opened, &edit).unwrap();
        assert!(path.exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
