//! Checkpoints: the State plus where the time loop stands, in one binary
//! file (magic number, format version, postcard body) written to a
//! temporary name and renamed, so the previous checkpoint stays whole
//! until the new one is complete.

use super::vtk::PvdEntry;
use super::{write_atomic, OutputError};
use crate::case::CaseSource;
use crate::solver::State;
use std::path::Path;

/// First bytes of a checkpoint file.
pub const MAGIC: [u8; 8] = *b"CPMCKPT\0";
/// Format version; bump when the layout changes.
pub const VERSION: u32 = 2;
/// File name inside a run directory.
pub const FILE: &str = "checkpoint.bin";

/// Where the time loop stands, besides the State.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LoopState {
    /// Time of the next history row (s).
    pub next_history: f64,
    /// Time of the next snapshot (s).
    pub next_snapshot: f64,
    /// Simulated time of the next checkpoint by simulated time (s).
    pub next_checkpoint: f64,
    /// PVD entries written so far.
    pub entries: Vec<PvdEntry>,
    /// `fragments.csv` so far.
    pub fragments_csv: String,
    /// The fragment count of the history: (cracks, fully open pieces), count, time counted.
    pub fragment_cache: ((usize, usize), usize, f64),
    /// Bytes of `history.csv` at the checkpoint (rows after it are dropped on resume).
    pub history_bytes: u64,
}

/// A checkpoint of a `D`-dimensional run.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Checkpoint<const D: usize> {
    /// The case's input, to rebuild the model.
    pub source: CaseSource,
    /// Time step (s), checked on resume.
    pub dt: f64,
    /// Steps of the whole run.
    pub steps: u64,
    /// The loop.
    pub run: LoopState,
    /// The State.
    pub state: State<D>,
}

/// Why a checkpoint could not be read.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// No file or unreadable.
    #[error("cannot read checkpoint {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// Not a checkpoint, or another version, or damaged.
    #[error("{path} is not a usable checkpoint: {why}")]
    Invalid {
        /// The file.
        path: String,
        /// What is wrong.
        why: String,
    },
}

impl<const D: usize> Checkpoint<D> {
    /// Writes the checkpoint atomically to `dir/checkpoint.bin`.
    pub fn write(&self, dir: &Path) -> Result<(), OutputError> {
        let path = dir.join(FILE);
        write_atomic(&path, &self.bytes(&path)?)
    }

    /// The bytes of `checkpoint.bin` (`path` names the file in an error).
    pub fn bytes(&self, path: &Path) -> Result<Vec<u8>, OutputError> {
        let body = postcard::to_stdvec(self).map_err(|e| OutputError {
            path: path.to_path_buf(),
            source: std::io::Error::other(e.to_string()),
        })?;
        let mut bytes = Vec::with_capacity(body.len() + 12);
        bytes.extend_from_slice(&MAGIC);
        bytes.extend_from_slice(&VERSION.to_le_bytes());
        bytes.extend_from_slice(&body);
        Ok(bytes)
    }

    /// The case source of `dir/checkpoint.bin` (its first field), which
    /// tells the dimension of the checkpoint before it is read whole.
    pub fn read_source(dir: &Path) -> Result<CaseSource, CheckpointError> {
        let path = dir.join(FILE);
        let shown = path.display().to_string();
        let bytes = Self::checked_bytes(&path)?;
        postcard::take_from_bytes::<CaseSource>(&bytes[12..])
            .map(|(s, _)| s)
            .map_err(|e| CheckpointError::Invalid {
                path: shown,
                why: format!("damaged body ({e})"),
            })
    }

    /// The file's bytes, with its magic number and version checked.
    fn checked_bytes(path: &Path) -> Result<Vec<u8>, CheckpointError> {
        let shown = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|source| CheckpointError::Io {
            path: shown.clone(),
            source,
        })?;
        let invalid = |why: String| CheckpointError::Invalid {
            path: shown.clone(),
            why,
        };
        if bytes.len() < 12 || bytes[..8] != MAGIC {
            return Err(invalid("no checkpoint magic number".into()));
        }
        let version = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
        if version != VERSION {
            return Err(invalid(format!(
                "format version {version}, this cpm reads version {VERSION}"
            )));
        }
        Ok(bytes)
    }

    /// Reads `dir/checkpoint.bin`.
    pub fn read(dir: &Path) -> Result<Self, CheckpointError> {
        let path = dir.join(FILE);
        let shown = path.display().to_string();
        let bytes = Self::checked_bytes(&path)?;
        let invalid = |why: String| CheckpointError::Invalid {
            path: shown.clone(),
            why,
        };
        postcard::from_bytes(&bytes[12..]).map_err(|e| invalid(format!("damaged body ({e})")))
    }
}
