//! Atomic file writes: a unique temp file in the destination directory, fsync, rename.

use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

/// Prefix of every temp file the store (and [`write_atomic`]) creates. Readers skip such names.
pub const TEMP_PREFIX: &str = ".tmp-";

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// A temp file name unique across threads (counter) and processes (pid), with the time added so
/// a recycled pid after a crash does not meet its predecessor's leftovers.
fn temp_name() -> String {
    let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    let nanos = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    format!("{TEMP_PREFIX}{}-{n}-{nanos}", std::process::id())
}

/// Whether a directory entry name is a temp file.
pub(crate) fn is_temp_name(name: &std::ffi::OsStr) -> bool {
    name.as_encoded_bytes().starts_with(TEMP_PREFIX.as_bytes())
}

fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Writes `bytes` to a fresh temp file beside `final_path`, syncs it, and renames it over
/// `final_path`. If `pause` is given, the first half is written and flushed, then the thread
/// sleeps, then the rest is written (the fault-injection hook). The parent directory must exist.
/// On error the temp file is removed (best effort).
pub(crate) fn write_via_temp(
    final_path: &Path,
    bytes: &[u8],
    pause: Option<Duration>,
) -> io::Result<()> {
    let dir = parent_dir(final_path);
    let tmp: PathBuf = dir.join(temp_name());
    let result = write_then_rename(&tmp, final_path, bytes, pause);
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result?;
    sync_dir(dir);
    Ok(())
}

fn write_then_rename(
    tmp: &Path,
    final_path: &Path,
    bytes: &[u8],
    pause: Option<Duration>,
) -> io::Result<()> {
    let mut f = OpenOptions::new().write(true).create_new(true).open(tmp)?;
    match pause {
        Some(pause) => {
            let (first, rest) = bytes.split_at(bytes.len() / 2);
            f.write_all(first)?;
            f.flush()?;
            f.sync_data()?;
            std::thread::sleep(pause);
            f.write_all(rest)?;
        }
        None => f.write_all(bytes)?,
    }
    f.sync_all()?;
    drop(f);
    fs::rename(tmp, final_path)
}

/// Makes the rename durable (best effort; not possible on every platform).
fn sync_dir(dir: &Path) {
    #[cfg(unix)]
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
    #[cfg(not(unix))]
    let _ = dir;
}

/// Atomically writes `bytes` to `path` (temp file in the same directory + fsync + rename);
/// creates parent directories. Used also by nodes that write output files.
///
/// Another process reading `path` sees either the old content or the new, never a mix, and a
/// crash leaves at most a `.tmp-*` file beside `path`.
///
/// # Errors
///
/// Any I/O error creating the directories, writing the temp file, or renaming it.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    fs::create_dir_all(parent_dir(path))?;
    write_via_temp(path, bytes, None)
}
