//! `history.csv`: one row per history interval, appended and flushed row by
//! row, so a stopped run keeps every row it wrote.

use super::OutputError;
use crate::solver::Energy;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Column names of a 2D run, in order (a 3D run has `momentum_z` after `momentum_y`).
pub const COLUMNS: &[&str] = &[
    "time",
    "kinetic",
    "strain",
    "external_work",
    "dissipated",
    "total",
    "balance_error",
    "momentum_x",
    "momentum_y",
    "step",
    "dissipated_cohesive",
    "dissipated_damage",
    "cracked_particles",
    "fragments",
];

/// Fracture figures of a history row.
#[derive(Debug, Clone, Copy, Default)]
pub struct FractureRow {
    /// Particles with their own crack (notches included).
    pub cracked_particles: usize,
    /// Fragments (all pieces); 1 without fracture.
    pub fragments: usize,
}

/// An open history file.
pub struct History {
    path: PathBuf,
    /// None on a rank that does not write (it counts the bytes only).
    file: Option<std::fs::File>,
    bytes: u64,
}

impl History {
    /// The column names of a `dimension`-D run.
    pub fn columns(dimension: usize) -> Vec<&'static str> {
        let mut c = COLUMNS.to_vec();
        if dimension == 3 {
            c.insert(9, "momentum_z");
        }
        c
    }

    /// Creates (truncates) the file and writes the header of a `dimension`-D run.
    pub fn create(path: &Path, dimension: usize) -> Result<Self, OutputError> {
        let err = |source| OutputError {
            path: path.to_path_buf(),
            source,
        };
        let mut file = std::fs::File::create(path).map_err(err)?;
        let header = format!("{}\n", History::columns(dimension).join(","));
        file.write_all(header.as_bytes()).map_err(err)?;
        Ok(History {
            path: path.to_path_buf(),
            file: Some(file),
            bytes: header.len() as u64,
        })
    }

    /// A history that counts the rows' bytes as [`History::create`]
    /// (`bytes` = None) or [`History::resume`] would, but writes nothing:
    /// the history of a rank other than the one that writes.
    pub fn counting(path: &Path, dimension: usize, bytes: Option<u64>) -> Self {
        let header = History::columns(dimension).join(",").len() as u64 + 1;
        History {
            path: path.to_path_buf(),
            file: None,
            bytes: bytes.unwrap_or(header),
        }
    }

    /// Reopens a history for a resumed run: rows after the first `bytes`
    /// (written after the checkpoint) are dropped, new rows append.
    pub fn resume(path: &Path, bytes: u64) -> Result<Self, OutputError> {
        use std::io::Seek;
        let err = |source| OutputError {
            path: path.to_path_buf(),
            source,
        };
        let mut file = std::fs::OpenOptions::new().write(true).open(path).map_err(err)?;
        file.set_len(bytes).map_err(err)?;
        file.seek(std::io::SeekFrom::End(0)).map_err(err)?;
        Ok(History {
            path: path.to_path_buf(),
            file: Some(file),
            bytes,
        })
    }

    /// Bytes written so far.
    pub fn bytes(&self) -> u64 {
        self.bytes
    }

    /// Appends one row in a single write (`momentum` has the run's dimension).
    pub fn row(
        &mut self,
        time: f64,
        step: u64,
        e: &Energy,
        momentum: &[f64],
        f: FractureRow,
    ) -> Result<(), OutputError> {
        use std::fmt::Write as _;
        let mut line = format!(
            "{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.6e}",
            time, e.kinetic, e.strain, e.external_work, e.dissipated, e.total, e.balance_error,
        );
        for m in momentum {
            let _ = write!(line, ",{m:.9e}");
        }
        let _ = writeln!(
            line,
            ",{},{:.9e},{:.9e},{},{}",
            step, e.dissipated_cohesive, e.dissipated_damage, f.cracked_particles, f.fragments
        );
        self.bytes += line.len() as u64;
        let Some(file) = self.file.as_mut() else {
            return Ok(());
        };
        file.write_all(line.as_bytes())
            .and_then(|_| file.flush())
            .map_err(|source| OutputError {
                path: self.path.clone(),
                source,
            })
    }
}
