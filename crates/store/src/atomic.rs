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
/// a recycled pid after a crash does not meet its predecessor's leftovers, and the host, so a
/// process on another machine sharing the folder (a cluster run) is never taken for a dead one
/// here: `.tmp-<pid>-<counter>-<nanos>-<host>`.
fn temp_name() -> String {
    let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    let nanos = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    format!(
        "{TEMP_PREFIX}{}-{n}-{nanos}-{}",
        std::process::id(),
        host_tag()
    )
}

/// Eight hex digits naming this machine (a hash of its host name; `0…` when unknown).
fn host_tag() -> &'static str {
    static TAG: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    TAG.get_or_init(|| {
        let name = fs::read_to_string("/proc/sys/kernel/hostname")
            .or_else(|_| fs::read_to_string("/etc/hostname"))
            .or_else(|_| std::env::var("HOSTNAME").map_err(io::Error::other))
            .or_else(|_| std::env::var("COMPUTERNAME").map_err(io::Error::other))
            .unwrap_or_default();
        // FNV-1a: stable, and enough to tell machines apart.
        let mut h: u32 = 0x811c_9dc5;
        for b in name.trim().bytes() {
            h = (h ^ u32::from(b)).wrapping_mul(0x0100_0193);
        }
        format!("{h:08x}")
    })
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

/// Whether the temp file or folder `name` (`.tmp-<pid>-<counter>-<nanos>[-<host>]`) was left
/// by a writer that is gone: one of this machine whose process no longer runs, or any older
/// than `max_age` (`mtime` its last modification). A name written on another machine, or
/// whose pid cannot be read, counts as live until it is that old.
pub(crate) fn temp_abandoned(name: &str, mtime: Option<SystemTime>, max_age: Duration) -> bool {
    let too_old = mtime
        .and_then(|t| SystemTime::now().duration_since(t).ok())
        .is_some_and(|age| age > max_age);
    let Some(rest) = name.strip_prefix(TEMP_PREFIX) else {
        return false;
    };
    let mut parts = rest.split('-');
    let pid = parts.next().and_then(|p| p.parse::<u32>().ok());
    let host = parts.nth(2);
    let here = host.is_none_or(|h| h == host_tag());
    too_old || (here && pid.is_some_and(|p| !process_alive(p)))
}

/// Whether a process with this pid is running. Known on Linux (`/proc/<pid>`); elsewhere every
/// pid counts as running, so nothing is removed by pid there (age-based cleanup still applies).
#[must_use]
pub fn process_alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    let proc_root = Path::new("/proc");
    if proc_root.join("self").exists() {
        proc_root.join(pid.to_string()).exists()
    } else {
        true
    }
}

/// Removes the temp files and temp folders (`.tmp-<pid>-…`) in `dir` whose writer is gone: a
/// process of this machine that no longer runs (a run killed mid-write leaves them behind), or
/// any writer, after [`crate::TEMP_MAX_AGE`]. Those of running processes (this one included)
/// and young ones of other machines are left alone. Returns how many were removed; a missing
/// `dir` removes nothing.
///
/// # Errors
/// An I/O error listing `dir` (other than its absence). Entries that vanish meanwhile, or that
/// cannot be removed, are skipped.
pub fn remove_stale_temps(dir: &Path) -> io::Result<usize> {
    let rd = match fs::read_dir(dir) {
        Ok(rd) => rd,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(0),
        Err(e) => return Err(e),
    };
    let mut removed = 0;
    for entry in rd.flatten() {
        let name = entry.file_name();
        let Some(name) = name.to_str() else { continue };
        if !name.starts_with(TEMP_PREFIX) {
            continue;
        }
        let mtime = entry.metadata().ok().and_then(|m| m.modified().ok());
        if !temp_abandoned(name, mtime, crate::TEMP_MAX_AGE) {
            continue;
        }
        let path = entry.path();
        let gone = match entry.file_type() {
            Ok(t) if t.is_dir() => fs::remove_dir_all(&path).is_ok(),
            Ok(_) => fs::remove_file(&path).is_ok(),
            Err(_) => false,
        };
        removed += usize::from(gone);
    }
    Ok(removed)
}

/// Replaces the folder `dir` as a whole by one holding exactly `files` (names relative to
/// `dir`, `/`-separated; sub-folders are created): everything is written and synced into a
/// fresh temp folder beside `dir`, the old folder (if any) is renamed out of the way, the new
/// one renamed into place, and the old one deleted. So no file of an earlier, larger output
/// stays behind, and a reader never sees a mix of old and new files. A run killed between the
/// two renames leaves no `dir` and a `.tmp-<pid>-…` folder, which [`remove_stale_temps`] removes
/// later.
///
/// # Errors
/// An I/O error writing the temp folder (it is removed again), an error when `dir` exists and
/// is not a folder, or a failed rename (the old folder is put back where possible). A name that
/// is empty, absolute, or has `..` or `.` components is an `InvalidInput` error.
pub fn replace_dir(dir: &Path, files: &[(String, Vec<u8>)]) -> io::Result<()> {
    for (name, _) in files {
        let p = Path::new(name);
        let plain = !name.is_empty()
            && p.components()
                .all(|c| matches!(c, std::path::Component::Normal(_)));
        if !plain {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("`{name}` is not a plain relative file name"),
            ));
        }
    }
    if let Ok(meta) = fs::symlink_metadata(dir)
        && !meta.is_dir()
    {
        return Err(io::Error::new(
            io::ErrorKind::AlreadyExists,
            format!("{} exists and is not a folder", dir.display()),
        ));
    }
    let parent = parent_dir(dir);
    fs::create_dir_all(parent)?;
    let tmp = parent.join(temp_name());
    fs::create_dir(&tmp)?;
    let result = fill_dir(&tmp, files).and_then(|()| swap_in(&tmp, dir, parent));
    if result.is_err() {
        let _ = fs::remove_dir_all(&tmp);
    }
    result
}

fn fill_dir(tmp: &Path, files: &[(String, Vec<u8>)]) -> io::Result<()> {
    // Sub-folders first (one thread), then the files, synced on many threads at once
    // (`par_io`: one `fsync` at a time is what made a folder of a few hundred strokes slow).
    let mut subs: Vec<&Path> = files
        .iter()
        .filter_map(|(name, _)| Path::new(name).parent())
        .filter(|p| !p.as_os_str().is_empty())
        .collect();
    subs.sort_unstable();
    subs.dedup();
    for sub in subs {
        fs::create_dir_all(tmp.join(sub))?;
    }
    crate::par_io(files, |(name, bytes)| {
        let mut f = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(tmp.join(name))?;
        f.write_all(bytes)?;
        f.sync_all()
    })?;
    sync_dir(tmp);
    Ok(())
}

fn swap_in(tmp: &Path, dir: &Path, parent: &Path) -> io::Result<()> {
    let old = parent.join(temp_name());
    let had_old = match fs::rename(dir, &old) {
        Ok(()) => true,
        Err(e) if e.kind() == io::ErrorKind::NotFound => false,
        Err(e) => return Err(e),
    };
    if let Err(e) = fs::rename(tmp, dir) {
        if had_old {
            let _ = fs::rename(&old, dir);
        }
        return Err(e);
    }
    sync_dir(parent);
    if had_old {
        // The new folder is in place; failing to delete the old one only leaves a temp folder.
        let _ = fs::remove_dir_all(&old);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replace_dir_leaves_exactly_the_new_files() {
        let t = tempfile::tempdir().unwrap();
        let dir = t.path().join("out/set");
        let many: Vec<(String, Vec<u8>)> = (0..5)
            .map(|i| (format!("s_{i}.png"), vec![i as u8; 3]))
            .collect();
        replace_dir(&dir, &many).unwrap();
        let few = vec![
            ("s_0.png".to_string(), b"new".to_vec()),
            ("sub/m.json".to_string(), b"{}".to_vec()),
        ];
        replace_dir(&dir, &few).unwrap();
        let mut names: Vec<String> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, ["s_0.png", "sub"]);
        assert_eq!(fs::read(dir.join("s_0.png")).unwrap(), b"new");
        assert_eq!(fs::read(dir.join("sub/m.json")).unwrap(), b"{}");
        // Nothing else is left beside it.
        let beside: Vec<_> = fs::read_dir(t.path().join("out")).unwrap().collect();
        assert_eq!(beside.len(), 1);
    }

    #[test]
    fn replace_dir_refuses_bad_names_and_files_in_the_way() {
        let t = tempfile::tempdir().unwrap();
        for bad in ["", "../x", "/abs", "a/../b", "./a"] {
            let e = replace_dir(&t.path().join("d"), &[(bad.to_string(), vec![])]).unwrap_err();
            assert_eq!(e.kind(), io::ErrorKind::InvalidInput, "{bad}");
        }
        fs::write(t.path().join("f"), b"x").unwrap();
        assert!(replace_dir(&t.path().join("f"), &[]).is_err());
        assert_eq!(fs::read(t.path().join("f")).unwrap(), b"x");
    }

    #[test]
    fn stale_temps_of_dead_processes_are_removed_and_live_ones_kept() {
        let t = tempfile::tempdir().unwrap();
        // pid 0 is never a user process; 4194304 is above Linux's largest pid.
        let dead = format!("{TEMP_PREFIX}4194305-0-1");
        let mine = format!("{TEMP_PREFIX}{}-0-1", std::process::id());
        // A dead pid of another machine: young, so kept.
        let elsewhere = format!("{TEMP_PREFIX}4194305-0-1-zzzzzzzz");
        fs::write(t.path().join(&elsewhere), b"remote").unwrap();
        fs::write(t.path().join(&dead), b"half").unwrap();
        fs::create_dir(t.path().join(format!("{dead}9"))).unwrap();
        fs::write(t.path().join(format!("{dead}9/x")), b"x").unwrap();
        fs::write(t.path().join(&mine), b"busy").unwrap();
        fs::write(t.path().join("keep.png"), b"out").unwrap();
        let n = remove_stale_temps(t.path()).unwrap();
        if Path::new("/proc/self").exists() {
            assert_eq!(n, 2);
            assert!(!t.path().join(&dead).exists());
        }
        assert!(t.path().join(&mine).exists());
        assert!(t.path().join(&elsewhere).exists());
        assert!(t.path().join("keep.png").exists());
        // Named by this machine, as written now: removed once its pid is gone.
        let ours = temp_name().replacen(&std::process::id().to_string(), "4194305", 1);
        fs::write(t.path().join(&ours), b"x").unwrap();
        remove_stale_temps(t.path()).unwrap();
        if Path::new("/proc/self").exists() {
            assert!(!t.path().join(&ours).exists(), "{ours}");
        }
        assert_eq!(remove_stale_temps(&t.path().join("absent")).unwrap(), 0);
    }
}
