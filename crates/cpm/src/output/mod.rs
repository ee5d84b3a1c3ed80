//! Writers for run outputs: VTU/PVD snapshots, history CSV, summary JSON.
//! Every whole-file write goes to a temporary name and is renamed into
//! place, so an interrupted run never leaves a half-written file.

pub mod checkpoint;
pub mod fields;
pub mod history;
pub mod pictures;
pub mod plot;
pub mod report;
pub mod summary;
pub mod vtk;

use std::io::Write;
use std::path::{Path, PathBuf};

/// An output problem, naming the file.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {path}: {source}")]
pub struct OutputError {
    /// The file or directory.
    pub path: PathBuf,
    /// The OS error.
    pub source: std::io::Error,
}

/// Writes `bytes` to `path` atomically (temporary file in the same
/// directory, flushed, then renamed over `path`).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let err = |source| OutputError {
        path: path.to_path_buf(),
        source,
    };
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    {
        let mut f = std::fs::File::create(&tmp).map_err(err)?;
        f.write_all(bytes).map_err(err)?;
        f.sync_data().map_err(err)?;
    }
    std::fs::rename(&tmp, path).map_err(err)
}
