//! A run's output files, written all or none (docs/design.md §4: "a failed run never leaves a partial
//! output file behind"). Each output is written in full to a temporary file beside its
//! destination as the run produces it; only when every one is written does [`Outputs::commit`]
//! rename them into place. A run that fails before then drops its `Outputs`, which removes the
//! temporaries: no output, old or new, is touched.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::Error;

/// Staged outputs of one run.
#[derive(Debug, Default)]
pub struct Outputs {
    /// (temporary file, destination), in the order they were staged.
    staged: Vec<(PathBuf, PathBuf)>,
    /// Folders made for staging, removed again unless committed (deepest last).
    folders: Vec<PathBuf>,
}

/// The temporary name beside `path`: hidden, and unique to this process and this output.
fn temporary(path: &Path, n: usize) -> PathBuf {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    dir.join(format!(".{name}.{}.{n}.tmp", std::process::id()))
}

impl Outputs {
    #[must_use]
    /// No outputs staged yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Writes one output, in full, to its temporary file (an error names the destination).
    pub fn stage(
        &mut self,
        path: &Path,
        write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
    ) -> Result<(), Error> {
        let tmp = temporary(path, self.staged.len());
        let result = (|| {
            let file = std::fs::File::create(&tmp)?;
            let mut w = std::io::BufWriter::new(file);
            write(&mut w)?;
            w.flush()?;
            w.into_inner().map_err(|e| e.into_error())?.sync_all()
        })();
        match result {
            Ok(()) => {
                self.staged.push((tmp, path.to_owned()));
                Ok(())
            }
            Err(e) => {
                let _ = std::fs::remove_file(&tmp);
                Err(Error::io(path, e))
            }
        }
    }

    /// Opens one output to be written piece by piece (a point cache, frame after frame): its
    /// temporary file is registered at once, so a run that fails before [`StagedFile::finish`]
    /// and [`Outputs::commit`] leaves nothing behind.
    pub fn open(&mut self, path: &Path) -> Result<StagedFile, Error> {
        let tmp = temporary(path, self.staged.len());
        let file = std::fs::File::create(&tmp).map_err(|e| Error::io(path, e))?;
        self.staged.push((tmp, path.to_owned()));
        Ok(StagedFile { writer: std::io::BufWriter::new(file), path: path.to_owned() })
    }

    /// Makes `dir` (and its missing parents) for outputs to be staged in; folders this made are
    /// removed again if the run fails (those that existed are left as they were).
    pub fn make_folder(&mut self, dir: &Path) -> Result<(), Error> {
        let mut missing = Vec::new();
        let mut at = Some(dir);
        while let Some(d) = at.filter(|d| !d.as_os_str().is_empty() && !d.exists()) {
            missing.push(d.to_owned());
            at = d.parent();
        }
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        self.folders.extend(missing.into_iter().rev());
        Ok(())
    }

    /// Renames every staged output into place. Renames inside one folder do not fail for want of
    /// space; should one fail anyway, the error names it and the outputs not yet renamed are
    /// removed.
    pub fn commit(mut self) -> Result<(), Error> {
        let staged = std::mem::take(&mut self.staged);
        self.folders.clear();
        let mut rest = staged.into_iter();
        while let Some((tmp, dest)) = rest.next() {
            if let Err(e) = std::fs::rename(&tmp, &dest) {
                let _ = std::fs::remove_file(&tmp);
                for (t, _) in rest {
                    let _ = std::fs::remove_file(t);
                }
                return Err(Error::io(&dest, e));
            }
        }
        Ok(())
    }
}

/// An output being written piece by piece ([`Outputs::open`]).
#[derive(Debug)]
pub struct StagedFile {
    writer: std::io::BufWriter<std::fs::File>,
    path: PathBuf,
}

impl StagedFile {
    /// The writer.
    pub fn writer(&mut self) -> &mut std::io::BufWriter<std::fs::File> {
        &mut self.writer
    }

    /// The destination (for errors).
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Flushes and syncs it: ready for [`Outputs::commit`].
    pub fn finish(self) -> Result<(), Error> {
        let path = self.path;
        (|| {
            let mut w = self.writer;
            w.flush()?;
            w.into_inner().map_err(|e| e.into_error())?.sync_all()
        })()
        .map_err(|e| Error::io(&path, e))
    }
}

impl Write for StagedFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.writer.write(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.writer.flush()
    }
}

impl Drop for Outputs {
    fn drop(&mut self) {
        for (tmp, _) in &self.staged {
            let _ = std::fs::remove_file(tmp);
        }
        for dir in self.folders.iter().rev() {
            let _ = std::fs::remove_dir(dir);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("axdeform-outputs-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn nothing_lands_until_commit_and_a_failed_run_leaves_nothing() {
        let d = dir("commit");
        let (a, b) = (d.join("a.txt"), d.join("b.txt"));
        std::fs::write(&b, "old").unwrap();
        let mut o = Outputs::new();
        o.stage(&a, |w| w.write_all(b"new a")).unwrap();
        o.stage(&b, |w| w.write_all(b"new b")).unwrap();
        assert!(!a.exists() && std::fs::read_to_string(&b).unwrap() == "old", "nothing renamed yet");
        o.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "new a");
        assert_eq!(std::fs::read_to_string(&b).unwrap(), "new b");
        // A run whose third output cannot be written: the first two never land, no temporary
        // is left, and the old file is untouched.
        let mut o = Outputs::new();
        o.stage(&a, |w| w.write_all(b"newer a")).unwrap();
        o.make_folder(&d.join("made/deeper")).unwrap();
        o.stage(&d.join("made/deeper/c.txt"), |w| w.write_all(b"c")).unwrap();
        let e = o.stage(&d.join("missing/dir/r.json"), |w| w.write_all(b"{}")).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        drop(o);
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "new a");
        assert!(!d.join("made").exists(), "folders made for the run are removed");
        let left: Vec<_> = std::fs::read_dir(&d).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(left.len(), 2, "{left:?}");
    }
}
