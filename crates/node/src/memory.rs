//! [`MemoryEnv`]: a [`NodeEnv`] that keeps written files in memory, for testing node adapters
//! without the executor or a disk.

use crate::io::{NodeEnv, Progress};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Paths resolve under `base` (empty by default: as written); `write_file` records the path
/// and bytes instead of touching the disk; progress goes nowhere.
#[derive(Debug, Default)]
pub struct MemoryEnv {
    base: PathBuf,
    files: Mutex<Vec<(PathBuf, Vec<u8>)>>,
}

impl MemoryEnv {
    /// An environment whose relative paths resolve under `base`.
    #[must_use]
    pub fn with_base(base: impl Into<PathBuf>) -> Self {
        MemoryEnv {
            base: base.into(),
            files: Mutex::default(),
        }
    }

    /// The files written so far, in order: resolved path and bytes.
    #[must_use]
    pub fn files(&self) -> Vec<(PathBuf, Vec<u8>)> {
        self.files
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .clone()
    }
}

impl NodeEnv for MemoryEnv {
    fn resolve(&self, path: &str) -> PathBuf {
        self.base.join(path)
    }
    fn write_file(&self, path: &Path, bytes: &[u8]) -> std::io::Result<()> {
        self.files
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .push((path.to_owned(), bytes.to_vec()));
        Ok(())
    }
    fn progress(&self, _: &str, _: u64) -> Progress {
        Progress::hidden()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_writes_under_its_base() {
        let env = MemoryEnv::with_base("out");
        let p = env.resolve("a/b.png");
        assert_eq!(p, PathBuf::from("out/a/b.png"));
        env.write_file(&p, b"xy").unwrap();
        assert_eq!(env.files(), vec![(p, b"xy".to_vec())]);
        assert_eq!(MemoryEnv::default().resolve("c"), PathBuf::from("c"));
    }
}
