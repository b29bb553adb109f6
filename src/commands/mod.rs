//! The command-line jobs (docs/design.md §4, a contract). `main.rs` parses arguments and maps errors to
//! exit codes; everything else lives here so tests can drive it.

pub mod animate;
pub mod bench;
pub mod deform;
pub mod demo;
pub mod info;
pub mod lcf;
pub mod render;
pub mod report;

use std::path::Path;

use crate::error::Error;

pub use crate::posing::Backend;

/// Checks an input file exists before work starts, so the error names it.
pub fn require_file(path: &Path) -> Result<(), Error> {
    if path.is_file() {
        Ok(())
    } else {
        Err(Error::io(path, std::io::Error::new(std::io::ErrorKind::NotFound, "no such file")))
    }
}
