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

/// Whole files written one after another, in the order given, on a thread
/// of its own ([`write_atomic`] each: flushed to the disk, then renamed), so
/// that a run computes on while the disk catches up. [`Writer::finish`]
/// (or dropping the writer) waits for every file given; the first error
/// stops the writing and is returned by the next [`Writer::put`] or by
/// `finish`.
pub struct Writer {
    queue: Option<std::sync::mpsc::SyncSender<(PathBuf, Vec<u8>)>>,
    thread: Option<std::thread::JoinHandle<Result<(), OutputError>>>,
}

/// Files a [`Writer`] holds before `put` waits for the disk.
const WRITER_QUEUE: usize = 16;

impl Writer {
    /// A writer with its thread started.
    pub fn new() -> Writer {
        let (queue, files) = std::sync::mpsc::sync_channel::<(PathBuf, Vec<u8>)>(WRITER_QUEUE);
        let thread = std::thread::Builder::new()
            .name("cpm-writer".into())
            .spawn(move || files.iter().try_for_each(|(path, bytes)| write_atomic(&path, &bytes)));
        match thread {
            Ok(thread) => Writer {
                queue: Some(queue),
                thread: Some(thread),
            },
            // No thread to be had: write in place.
            Err(_) => Writer {
                queue: None,
                thread: None,
            },
        }
    }

    /// Writes `bytes` to `path` after the files given before (in place,
    /// waiting for the disk, once the writer is finished or when it has
    /// no thread).
    pub fn put(&mut self, path: PathBuf, bytes: Vec<u8>) -> Result<(), OutputError> {
        let Some(queue) = &self.queue else {
            return write_atomic(&path, &bytes);
        };
        match queue.send((path, bytes)) {
            Ok(()) => Ok(()),
            // The thread stopped at an error: that is the answer.
            Err(std::sync::mpsc::SendError((path, _))) => self.finish().and(Err(OutputError {
                path,
                source: std::io::Error::other("the output writer stopped"),
            })),
        }
    }

    /// Waits until every file given is written; the first error, if any.
    pub fn finish(&mut self) -> Result<(), OutputError> {
        self.queue = None;
        match self.thread.take().map(std::thread::JoinHandle::join) {
            None => Ok(()),
            Some(Ok(result)) => result,
            Some(Err(_)) => Err(OutputError {
                path: PathBuf::from("(the output writer)"),
                source: std::io::Error::other("the output writer's thread panicked"),
            }),
        }
    }
}

impl Default for Writer {
    fn default() -> Self {
        Writer::new()
    }
}

impl Drop for Writer {
    fn drop(&mut self) {
        // Nothing given is lost; an error here has no one to go to.
        let _ = self.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::Writer;

    /// A fresh, empty directory under the system's temporary one.
    fn scratch(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("cpm-writer-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("scratch directory");
        dir
    }

    /// The writer lands every file it was given, in order (a file given
    /// twice holds the second bytes), by the time `finish` returns, and
    /// writes in place after it.
    #[test]
    fn the_writer_lands_every_file_in_order() {
        let dir = scratch("order");
        let mut w = Writer::new();
        for k in 0..100u32 {
            w.put(dir.join(format!("f{}", k % 7)), k.to_le_bytes().to_vec())
                .expect("queued");
        }
        w.finish().expect("written");
        for j in 0..7u32 {
            let last = (0..100).filter(|k| k % 7 == j).max().expect("some");
            let got = std::fs::read(dir.join(format!("f{j}"))).expect("landed");
            assert_eq!(got, last.to_le_bytes(), "f{j}");
        }
        w.put(dir.join("after"), b"late".to_vec()).expect("in place");
        assert_eq!(std::fs::read(dir.join("after")).expect("landed"), b"late");
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// A file the writer cannot write is named by the next `put` or by
    /// `finish`, and nothing given after it is written.
    #[test]
    fn the_writer_names_the_file_it_could_not_write() {
        let dir = scratch("error");
        let bad = dir.join("missing").join("f.vtu");
        let mut w = Writer::new();
        w.put(dir.join("first"), b"1".to_vec()).expect("queued");
        let mut err = w.put(bad.clone(), b"2".to_vec()).err();
        for k in 0..100 {
            if err.is_some() {
                break;
            }
            err = w.put(dir.join(format!("later{k}")), b"3".to_vec()).err();
        }
        let err = err.or_else(|| w.finish().err()).expect("an error");
        assert_eq!(err.path, bad, "{err}");
        assert!(err.to_string().contains("f.vtu"), "{err}");
        assert!(dir.join("first").exists());
        assert!(!dir.join("later99").exists());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
