//! USD text layers (`.usda`): one `Mesh` prim, `/axdeform`, the layer's default prim, with
//!
//! - `faceVertexCounts` and `faceVertexIndices` from the mesh (its triangles, as wound:
//!   counter-clockwise seen from outside, USD's `rightHanded`),
//! - `points`, `normals` (per vertex) and `extent` as one time sample a frame, at time code =
//!   frame number, with `timeCodesPerSecond` and `framesPerSecond` the rig's fps and
//!   `startTimeCode` / `endTimeCode` the frames written,
//! - `upAxis = "Y"` (axdeform's default `up`) and `metersPerUnit` as given (1: the mesh's units
//!   are metres).
//!
//! Numbers are the f32 values every other output writes (the PLY frames'), printed shortest so
//! they read back exactly. The points are written as frames arrive; the normals, which USD wants
//! in a block of their own after them, wait in a temporary file beside the output (removed when
//! the writer finishes or is dropped).

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use glam::DVec3;

/// The prim the layer holds.
pub const PRIM: &str = "/axdeform";

/// A `.usda` being written, one frame after another.
pub struct UsdWriter<W: Write> {
    out: W,
    normals: Option<(BufWriter<std::fs::File>, Temporary)>,
    extents: String,
    vertices: usize,
}

/// A temporary file, removed when dropped.
struct Temporary(PathBuf);

impl Drop for Temporary {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// What the layer says of its frames and units.
#[derive(Clone, Copy, Debug)]
pub struct UsdStage {
    /// The first frame written (its time code).
    pub start_frame: usize,
    /// The last frame written.
    pub end_frame: usize,
    /// Frames per second (the rig's): time codes per second too.
    pub fps: f64,
    /// Metres per model unit.
    pub meters_per_unit: f64,
}

fn triple(p: [f32; 3]) -> String {
    format!("({}, {}, {})", p[0], p[1], p[2])
}

impl<W: Write> UsdWriter<W> {
    /// Writes the layer's header and the mesh's topology; `beside` is the output's path (its
    /// folder holds the normals' temporary file).
    pub fn new(
        mut out: W,
        beside: &Path,
        stage: UsdStage,
        vertices: usize,
        triangles: &[[u32; 3]],
    ) -> std::io::Result<Self> {
        writeln!(out, "#usda 1.0")?;
        writeln!(out, "(")?;
        writeln!(out, "    defaultPrim = \"axdeform\"")?;
        writeln!(out, "    doc = \"Baked by axdeform {}\"", env!("CARGO_PKG_VERSION"))?;
        writeln!(out, "    endTimeCode = {}", stage.end_frame)?;
        writeln!(out, "    framesPerSecond = {}", stage.fps)?;
        writeln!(out, "    metersPerUnit = {}", stage.meters_per_unit)?;
        writeln!(out, "    startTimeCode = {}", stage.start_frame)?;
        writeln!(out, "    timeCodesPerSecond = {}", stage.fps)?;
        writeln!(out, "    upAxis = \"Y\"")?;
        writeln!(out, ")")?;
        writeln!(out)?;
        writeln!(out, "def Mesh \"axdeform\"")?;
        writeln!(out, "{{")?;
        let counts = vec!["3"; triangles.len()].join(", ");
        writeln!(out, "    int[] faceVertexCounts = [{counts}]")?;
        let indices: Vec<String> = triangles.iter().flatten().map(u32::to_string).collect();
        writeln!(out, "    int[] faceVertexIndices = [{}]", indices.join(", "))?;
        writeln!(out, "    uniform token orientation = \"rightHanded\"")?;
        writeln!(out, "    uniform token subdivisionScheme = \"none\"")?;
        writeln!(out, "    point3f[] points.timeSamples = {{")?;
        let name = beside.file_name().and_then(|n| n.to_str()).unwrap_or("out.usda");
        let folder = beside.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        let path = folder.join(format!(".{name}.normals.{}.tmp", std::process::id()));
        let normals = BufWriter::new(std::fs::File::create(&path)?);
        Ok(Self { out, normals: Some((normals, Temporary(path))), extents: String::new(), vertices })
    }

    /// Writes frame `frame`'s positions and normals (mesh order).
    pub fn frame(&mut self, frame: usize, positions: &[DVec3], normals: &[DVec3]) -> std::io::Result<()> {
        if positions.len() != self.vertices || normals.len() != self.vertices {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!(
                    "a USD frame of {} positions and {} normals for a mesh of {}",
                    positions.len(),
                    normals.len(),
                    self.vertices
                ),
            ));
        }
        let points: Vec<String> = super::f32_triples(positions).map(triple).collect();
        writeln!(self.out, "        {frame}: [{}],", points.join(", "))?;
        let unit: Vec<DVec3> = normals.iter().map(|n| n.normalize_or_zero()).collect();
        let list: Vec<String> = super::f32_triples(&unit).map(triple).collect();
        let (w, _) = self.normals.as_mut().expect("open until finished");
        writeln!(w, "        {frame}: [{}],", list.join(", "))?;
        let (lo, hi) =
            super::f32_triples(positions).fold(([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]), |(lo, hi), p| {
                (
                    [lo[0].min(p[0]), lo[1].min(p[1]), lo[2].min(p[2])],
                    [hi[0].max(p[0]), hi[1].max(p[1]), hi[2].max(p[2])],
                )
            });
        self.extents.push_str(&format!("        {frame}: [{}, {}],\n", triple(lo), triple(hi)));
        Ok(())
    }

    /// Closes the points, appends the normals and extents, and ends the prim.
    pub fn finish(mut self) -> std::io::Result<W> {
        writeln!(self.out, "    }}")?;
        writeln!(self.out, "    normal3f[] normals (")?;
        writeln!(self.out, "        interpolation = \"vertex\"")?;
        writeln!(self.out, "    )")?;
        writeln!(self.out, "    normal3f[] normals.timeSamples = {{")?;
        let (w, temporary) = self.normals.take().expect("open until finished");
        drop(w.into_inner().map_err(|e| e.into_error())?);
        std::io::copy(&mut std::io::BufReader::new(std::fs::File::open(&temporary.0)?), &mut self.out)?;
        drop(temporary);
        writeln!(self.out, "    }}")?;
        writeln!(self.out, "    float3[] extent.timeSamples = {{")?;
        self.out.write_all(self.extents.as_bytes())?;
        writeln!(self.out, "    }}")?;
        writeln!(self.out, "}}")?;
        Ok(self.out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_layer_holds_the_topology_and_a_time_sample_a_frame() {
        let dir = std::env::temp_dir().join(format!("axdeform-usd-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let stage = UsdStage { start_frame: 3, end_frame: 4, fps: 24.0, meters_per_unit: 1.0 };
        let tri = [[0, 1, 2]];
        let mut w = UsdWriter::new(Vec::new(), &dir.join("x.usda"), stage, 3, &tri).unwrap();
        let p = [DVec3::ZERO, DVec3::X, DVec3::new(0.0, 0.1, 0.0)];
        w.frame(3, &p, &[DVec3::Z; 3]).unwrap();
        w.frame(4, &p.map(|q| q * 2.0), &[DVec3::Z; 3]).unwrap();
        let text = String::from_utf8(w.finish().unwrap()).unwrap();
        assert!(text.starts_with("#usda 1.0\n"));
        for want in [
            "startTimeCode = 3",
            "endTimeCode = 4",
            "timeCodesPerSecond = 24",
            "upAxis = \"Y\"",
            "metersPerUnit = 1",
            "int[] faceVertexCounts = [3]",
            "int[] faceVertexIndices = [0, 1, 2]",
            "        3: [(0, 0, 0), (1, 0, 0), (0, 0.1, 0)],",
            "        4: [(0, 0, 0), (2, 0, 0), (0, 0.2, 0)],",
            "        3: [(0, 0, 1), (0, 0, 1), (0, 0, 1)],",
            "        4: [(0, 0, 0), (2, 0.2, 0)],",
        ] {
            assert!(text.contains(want), "{want:?} missing from\n{text}");
        }
        assert!(std::fs::read_dir(&dir).unwrap().next().is_none(), "the normals' temporary file is gone");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
