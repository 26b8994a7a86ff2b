//! Content-addressed on-disk cache for relievo.
//!
//! # Layout
//!
//! A store lives under one root directory (by default `.relievo/cache/` beside a graph; the
//! caller chooses):
//!
//! ```text
//! <root>/objects/ab/cdef…   value streams; the name is the blake3 hex of the file's bytes
//!                           (2 hex digits of directory, 62 of file name)
//! <root>/keys/ab/cdef…      node key (a hash computed by the caller) → KeyRecord, pretty JSON
//! <root>/*/ab/.tmp-…        a write in progress, or one a killed process left behind
//! ```
//!
//! # Guarantees
//!
//! - **Atomic writes.** Every file is written to a fresh temp file in the same directory as its
//!   final name (`.tmp-<pid>-<counter>-<nanos>`, opened with `create_new`, so two threads or two
//!   processes never share one), synced with `sync_all`, then renamed over the final name. A
//!   final name therefore always holds a complete file, even if the writer is killed or two
//!   processes share a cache. Readers ignore `.tmp-*` names; [`Store::gc`] removes those older
//!   than [`TEMP_MAX_AGE`] or whose writing process is gone. [`write_atomic`] offers the same
//!   to nodes writing output files, [`replace_dir`] replaces a whole output folder, and
//!   [`remove_stale_temps`] clears what killed writers left beside outputs.
//! - **Verified reads.** [`Store::get_object`] re-hashes what it reads; a file whose bytes do not
//!   match its name (bit rot, truncation, a hand edit) is deleted and reported as a miss.
//!   [`Store::get_key`] does the same for a record that does not parse. Each such discard is
//!   counted by [`Store::corrupt_discarded`], so the caller can report it.
//! - **LRU eviction.** The modification time of a file is its last use. Writing an object (or
//!   putting one that is already present) and [`Store::touch`] set it to now; [`Store::gc`]
//!   evicts the least recently used objects first, then drops key records whose outputs are
//!   gone. Directories are never removed, so gc cannot pull a directory from under a writer;
//!   a reader that finds an object gone simply sees a miss.
//!
//! # Fault injection
//!
//! For crash tests: if the environment variable `RELIEVO_FAULT_SLOW_WRITE_MS`
//! ([`FAULT_SLOW_WRITE_ENV`]) holds a number `N` when [`Store::open`] runs, every
//! [`Store::put_object`] / [`Store::put_object_hashed`] that actually writes first writes half of
//! the bytes to its temp file, flushes and syncs it, sleeps `N` ms, then writes the rest. Killing
//! the process during the sleep leaves a half-written `.tmp-*` file and no final entry. The
//! variable is read once per `open`; an unparseable value is ignored.

mod atomic;
mod parallel;
mod record;
mod size;

pub use atomic::{TEMP_PREFIX, process_alive, remove_stale_temps, replace_dir, write_atomic};
pub use parallel::par_io;
pub use record::{FileRef, FolderRef, KeyRecord, OutputRef};
pub use size::{format_size, parse_size};

use std::collections::HashSet;
use std::fmt;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, SystemTime};

use filetime::FileTime;
use relievo_value::{ContentHash, hash_bytes};

use crate::atomic::{is_temp_name, temp_abandoned, write_via_temp};

/// Environment variable of the slow-write fault hook (see the crate docs).
pub const FAULT_SLOW_WRITE_ENV: &str = "RELIEVO_FAULT_SLOW_WRITE_MS";

/// Temp files older than this are assumed abandoned and removed by [`Store::gc`]; a live
/// writer's temp file is younger.
pub const TEMP_MAX_AGE: Duration = Duration::from_secs(15 * 60);

const OBJECTS_DIR: &str = "objects";
const KEYS_DIR: &str = "keys";

/// An error from the store. Messages name the file involved.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// A filesystem operation failed.
    #[error("cache I/O error on {}: {source}", path.display())]
    Io {
        /// The file or directory involved.
        path: PathBuf,
        /// The underlying error.
        source: io::Error,
    },
    /// A key record could not be encoded as JSON.
    #[error("cannot encode the key record for {}: {source}", path.display())]
    Encode {
        /// The key file that was to be written.
        path: PathBuf,
        /// The underlying error.
        source: serde_json::Error,
    },
}

fn io_err(path: &Path) -> impl FnOnce(io::Error) -> StoreError + '_ {
    move |source| StoreError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Removes a file; `Ok(false)` if it was already gone.
fn remove_if_exists(path: &Path) -> Result<bool, StoreError> {
    match fs::remove_file(path) {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(false),
        Err(e) => Err(io_err(path)(e)),
    }
}

/// Sets a file's mtime to `now`; a missing file is not an error.
fn set_mtime(path: &Path, now: FileTime) -> Result<(), StoreError> {
    match filetime::set_file_mtime(path, now) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(io_err(path)(e)),
    }
}

/// Reads a file; `Ok(None)` if it does not exist.
fn read_if_exists(path: &Path) -> Result<Option<Vec<u8>>, StoreError> {
    match fs::read(path) {
        Ok(b) => Ok(Some(b)),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(io_err(path)(e)),
    }
}

/// `<dir>/ab/cdef…` for a hash.
fn sharded_path(dir: &Path, hash: &ContentHash) -> PathBuf {
    let hex = hash.to_hex();
    dir.join(&hex[..2]).join(&hex[2..])
}

/// The `ab/` directory of a sharded path.
fn shard_dir(path: &Path) -> &Path {
    path.parent().unwrap_or(path)
}

/// One file found while scanning `objects/` or `keys/`.
struct Entry {
    path: PathBuf,
    /// `None` for temp files.
    hash: Option<ContentHash>,
    len: u64,
    mtime: Option<SystemTime>,
}

/// A content-addressed store rooted at one directory. It is `Sync`: share it between threads
/// by reference or `Arc`. Several processes may use the same root at once.
#[derive(Debug)]
pub struct Store {
    root: PathBuf,
    objects: PathBuf,
    keys: PathBuf,
    corrupt: AtomicU64,
    /// The fault-injection pause (see the crate docs).
    slow_write: Option<Duration>,
}

impl Store {
    /// Opens (creating if needed) the store at `root`, with its `objects/` and `keys/`
    /// directories, and reads the fault-injection variable.
    ///
    /// # Errors
    ///
    /// [`StoreError::Io`] if the directories cannot be created.
    pub fn open(root: impl Into<PathBuf>) -> Result<Store, StoreError> {
        let root = root.into();
        let objects = root.join(OBJECTS_DIR);
        let keys = root.join(KEYS_DIR);
        for dir in [&objects, &keys] {
            fs::create_dir_all(dir).map_err(io_err(dir))?;
        }
        let slow_write = std::env::var(FAULT_SLOW_WRITE_ENV)
            .ok()
            .and_then(|v| v.trim().parse::<u64>().ok())
            .map(Duration::from_millis);
        Ok(Store {
            root,
            objects,
            keys,
            corrupt: AtomicU64::new(0),
            slow_write,
        })
    }

    /// The root directory.
    #[must_use]
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Stores `bytes` as an object and returns its name, `blake3(bytes)`. If an object of that
    /// name and size is already present, nothing is written (its last-use time is refreshed).
    ///
    /// # Errors
    ///
    /// [`StoreError::Io`] if the object cannot be written.
    pub fn put_object(&self, bytes: &[u8]) -> Result<ContentHash, StoreError> {
        let hash = hash_bytes(bytes);
        self.put_object_hashed(&hash, bytes)?;
        Ok(hash)
    }

    /// Like [`Store::put_object`] when the caller has already computed `hash = blake3(bytes)`
    /// (checked in debug builds only).
    ///
    /// # Errors
    ///
    /// [`StoreError::Io`] if the object cannot be written.
    ///
    /// # Panics
    ///
    /// In debug builds, if `hash` is not `blake3(bytes)`.
    pub fn put_object_hashed(&self, hash: &ContentHash, bytes: &[u8]) -> Result<(), StoreError> {
        debug_assert_eq!(
            hash_bytes(bytes),
            *hash,
            "put_object_hashed: the hash is not blake3 of the bytes"
        );
        let path = self.object_path(hash);
        if let Ok(meta) = fs::metadata(&path)
            && meta.is_file()
            && meta.len() == bytes.len() as u64
        {
            // Present already; a put counts as a use. Failing to record that is harmless.
            let _ = filetime::set_file_mtime(&path, FileTime::now());
            return Ok(());
        }
        let dir = shard_dir(&path);
        fs::create_dir_all(dir).map_err(io_err(dir))?;
        write_via_temp(&path, bytes, self.slow_write).map_err(io_err(&path))
    }

    /// Whether an object file of that name exists (its content is verified only on read).
    #[must_use]
    pub fn has_object(&self, hash: &ContentHash) -> bool {
        self.object_path(hash).is_file()
    }

    /// Where the object `hash` lives (whether or not it exists).
    #[must_use]
    pub fn object_path(&self, hash: &ContentHash) -> PathBuf {
        sharded_path(&self.objects, hash)
    }

    fn key_path(&self, key: &ContentHash) -> PathBuf {
        sharded_path(&self.keys, key)
    }

    /// Deletes a corrupt entry (best effort) and counts it.
    fn discard_corrupt(&self, path: &Path) {
        let _ = fs::remove_file(path);
        self.corrupt.fetch_add(1, Ordering::Relaxed);
    }

    /// Reads and verifies the object `hash`. `Ok(None)` if it is absent, or if its bytes do not
    /// hash to its name, in which case the file is deleted and [`Store::corrupt_discarded`]
    /// goes up by one.
    ///
    /// # Errors
    ///
    /// [`StoreError::Io`] if the file exists but cannot be read.
    pub fn get_object(&self, hash: &ContentHash) -> Result<Option<Vec<u8>>, StoreError> {
        let path = self.object_path(hash);
        let Some(bytes) = read_if_exists(&path)? else {
            return Ok(None);
        };
        if hash_bytes(&bytes) == *hash {
            Ok(Some(bytes))
        } else {
            self.discard_corrupt(&path);
            Ok(None)
        }
    }

    /// Reads the record for node key `key`. `Ok(None)` if there is none, or if it does not
    /// parse, in which case the file is deleted and [`Store::corrupt_discarded`] goes up by one.
    ///
    /// # Errors
    ///
    /// [`StoreError::Io`] if the file exists but cannot be read.
    pub fn get_key(&self, key: &ContentHash) -> Result<Option<KeyRecord>, StoreError> {
        let path = self.key_path(key);
        let Some(bytes) = read_if_exists(&path)? else {
            return Ok(None);
        };
        match serde_json::from_slice(&bytes) {
            Ok(rec) => Ok(Some(rec)),
            Err(_) => {
                self.discard_corrupt(&path);
                Ok(None)
            }
        }
    }

    /// Writes (atomically, replacing any older one) the record for node key `key`.
    ///
    /// # Errors
    ///
    /// [`StoreError::Encode`] if the record cannot be encoded, [`StoreError::Io`] if it cannot
    /// be written.
    pub fn put_key(&self, key: &ContentHash, rec: &KeyRecord) -> Result<(), StoreError> {
        let path = self.key_path(key);
        let json = serde_json::to_vec_pretty(rec).map_err(|source| StoreError::Encode {
            path: path.clone(),
            source,
        })?;
        let dir = shard_dir(&path);
        fs::create_dir_all(dir).map_err(io_err(dir))?;
        write_via_temp(&path, &json, None).map_err(io_err(&path))
    }

    /// Deletes the record for `key`; no error if there is none.
    ///
    /// # Errors
    ///
    /// [`StoreError::Io`] if the file exists but cannot be deleted.
    pub fn remove_key(&self, key: &ContentHash) -> Result<(), StoreError> {
        remove_if_exists(&self.key_path(key)).map(|_| ())
    }

    /// Marks `key` and every object `rec` references (outputs, and copies of its files where
    /// the store holds them) as used now, for LRU eviction. Files that are missing are skipped.
    ///
    /// # Errors
    ///
    /// [`StoreError::Io`] if an existing file's time cannot be set.
    pub fn touch(&self, key: &ContentHash, rec: &KeyRecord) -> Result<(), StoreError> {
        let now = FileTime::now();
        set_mtime(&self.key_path(key), now)?;
        for hash in rec.referenced_hashes() {
            set_mtime(&self.object_path(hash), now)?;
        }
        Ok(())
    }

    /// How many corrupt objects or key records this `Store` has found and deleted so far.
    #[must_use]
    pub fn corrupt_discarded(&self) -> u64 {
        self.corrupt.load(Ordering::Relaxed)
    }

    /// Lists the files under `dir/xx/`: entries with a well-formed hash name, and temp files.
    /// Anything else, and files that vanish while scanning, are skipped.
    fn scan(dir: &Path) -> Result<Vec<Entry>, StoreError> {
        let mut out = Vec::new();
        let shards = match fs::read_dir(dir) {
            Ok(rd) => rd,
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(out),
            Err(e) => return Err(io_err(dir)(e)),
        };
        for shard in shards {
            let shard = shard.map_err(io_err(dir))?;
            let shard_name = shard.file_name();
            let Some(prefix) = shard_name.to_str() else {
                continue;
            };
            if prefix.len() != 2 || !shard.file_type().is_ok_and(|t| t.is_dir()) {
                continue;
            }
            let shard_path = shard.path();
            let files = match fs::read_dir(&shard_path) {
                Ok(rd) => rd,
                Err(e) if e.kind() == io::ErrorKind::NotFound => continue,
                Err(e) => return Err(io_err(&shard_path)(e)),
            };
            for file in files {
                let file = file.map_err(io_err(&shard_path))?;
                let name = file.file_name();
                let hash = if is_temp_name(&name) {
                    None
                } else {
                    let Some(rest) = name.to_str() else { continue };
                    let full = format!("{prefix}{rest}");
                    match full.parse::<ContentHash>() {
                        Ok(h) if h.to_hex() == full => Some(h),
                        _ => continue,
                    }
                };
                let meta = match file.metadata() {
                    Ok(m) if m.is_file() => m,
                    Ok(_) => continue,
                    Err(e) if e.kind() == io::ErrorKind::NotFound => continue,
                    Err(e) => return Err(io_err(&file.path())(e)),
                };
                out.push(Entry {
                    path: file.path(),
                    hash,
                    len: meta.len(),
                    mtime: meta.modified().ok(),
                });
            }
        }
        Ok(out)
    }

    /// Counts the store's objects, key records and temp files, and the range of last-use times.
    ///
    /// # Errors
    ///
    /// [`StoreError::Io`] if a directory cannot be listed.
    pub fn stats(&self) -> Result<Stats, StoreError> {
        let mut s = Stats::default();
        for (dir, is_object) in [(&self.objects, true), (&self.keys, false)] {
            for e in Self::scan(dir)? {
                if e.hash.is_none() {
                    s.temp_files += 1;
                    s.temp_bytes += e.len;
                    continue;
                }
                if is_object {
                    s.objects += 1;
                    s.object_bytes += e.len;
                } else {
                    s.keys += 1;
                    s.key_bytes += e.len;
                }
                if let Some(t) = e.mtime {
                    s.oldest_use = Some(s.oldest_use.map_or(t, |o| o.min(t)));
                    s.newest_use = Some(s.newest_use.map_or(t, |n| n.max(t)));
                }
            }
        }
        Ok(s)
    }

    /// Shrinks the store to at most `max_bytes` (objects plus key records):
    ///
    /// 1. deletes temp files older than [`TEMP_MAX_AGE`] or whose writing process is gone;
    /// 2. deletes objects, least recently used (oldest mtime) first, until the total fits;
    /// 3. deletes key records that reference an output object that no longer exists, or a file
    ///    copy that this run evicted, and records that do not parse.
    ///
    /// Safe to run while other processes read and write the store.
    ///
    /// # Errors
    ///
    /// [`StoreError::Io`] if a directory cannot be listed or a file cannot be deleted.
    pub fn gc(&self, max_bytes: u64) -> Result<GcReport, StoreError> {
        let mut report = GcReport::default();
        let mut objects = Vec::new();
        let mut keys = Vec::new();
        for (dir, is_object) in [(&self.objects, true), (&self.keys, false)] {
            for e in Self::scan(dir)? {
                if e.hash.is_some() {
                    if is_object {
                        objects.push(e);
                    } else {
                        keys.push(e);
                    }
                    continue;
                }
                let abandoned = e
                    .path
                    .file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| temp_abandoned(n, e.mtime, TEMP_MAX_AGE));
                if abandoned && remove_if_exists(&e.path)? {
                    report.removed_temp += 1;
                    report.freed_bytes += e.len;
                }
            }
        }

        let mut total: u64 = objects.iter().chain(&keys).map(|e| e.len).sum();
        objects.sort_by_key(|e| (e.mtime, e.hash));
        let mut evicted = HashSet::new();
        for e in &objects {
            if total <= max_bytes {
                break;
            }
            if remove_if_exists(&e.path)? {
                report.removed_objects += 1;
                report.freed_bytes += e.len;
                evicted.extend(e.hash);
            }
            total -= e.len;
        }

        for e in &keys {
            let Some(bytes) = read_if_exists(&e.path)? else {
                total -= e.len;
                continue;
            };
            let dangling = match serde_json::from_slice::<KeyRecord>(&bytes) {
                Ok(rec) => {
                    rec.outputs.values().any(|o| !self.has_object(&o.hash))
                        || rec.written_files().any(|f| evicted.contains(&f.hash))
                }
                Err(_) => {
                    self.corrupt.fetch_add(1, Ordering::Relaxed);
                    true
                }
            };
            if dangling {
                if remove_if_exists(&e.path)? {
                    report.removed_keys += 1;
                    report.freed_bytes += e.len;
                }
                total -= e.len;
            }
        }
        report.remaining_bytes = total;
        Ok(report)
    }
}

/// What [`Store::stats`] found.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Number of object files.
    pub objects: u64,
    /// Their total size.
    pub object_bytes: u64,
    /// Number of key records.
    pub keys: u64,
    /// Their total size.
    pub key_bytes: u64,
    /// Number of `.tmp-*` files (writes in progress or abandoned).
    pub temp_files: u64,
    /// Their total size.
    pub temp_bytes: u64,
    /// The oldest last-use time of an object or key record.
    pub oldest_use: Option<SystemTime>,
    /// The newest last-use time of an object or key record.
    pub newest_use: Option<SystemTime>,
}

impl Stats {
    /// Bytes that count against a [`Store::gc`] limit: objects plus key records.
    #[must_use]
    pub fn total_bytes(&self) -> u64 {
        self.object_bytes + self.key_bytes
    }
}

/// "5s ago", "3m 12s ago", "2h 5m ago", "4d 3h ago".
fn format_age(t: SystemTime) -> String {
    let secs = SystemTime::now()
        .duration_since(t)
        .map_or(0, |d| d.as_secs());
    let (d, h, m, s) = (secs / 86_400, secs / 3600 % 24, secs / 60 % 60, secs % 60);
    if d > 0 {
        format!("{d}d {h}h ago")
    } else if h > 0 {
        format!("{h}h {m}m ago")
    } else if m > 0 {
        format!("{m}m {s}s ago")
    } else {
        format!("{s}s ago")
    }
}

impl fmt::Display for Stats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "objects:     {} ({})",
            self.objects,
            format_size(self.object_bytes)
        )?;
        writeln!(
            f,
            "key records: {} ({})",
            self.keys,
            format_size(self.key_bytes)
        )?;
        writeln!(
            f,
            "temp files:  {} ({})",
            self.temp_files,
            format_size(self.temp_bytes)
        )?;
        writeln!(f, "total:       {}", format_size(self.total_bytes()))?;
        match (self.oldest_use, self.newest_use) {
            (Some(o), Some(n)) => write!(
                f,
                "last used:   oldest {}, newest {}",
                format_age(o),
                format_age(n)
            ),
            _ => write!(f, "last used:   never (empty)"),
        }
    }
}

/// What [`Store::gc`] did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct GcReport {
    /// Objects evicted.
    pub removed_objects: u64,
    /// Key records deleted (dangling or unparseable).
    pub removed_keys: u64,
    /// Abandoned temp files deleted.
    pub removed_temp: u64,
    /// Bytes freed, all three kinds together.
    pub freed_bytes: u64,
    /// Bytes of objects and key records left.
    pub remaining_bytes: u64,
}

impl fmt::Display for GcReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let plural =
            |n: u64, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
        write!(
            f,
            "removed {}, {} and {}; freed {}, {} remain",
            plural(self.removed_objects, "object", "objects"),
            plural(self.removed_keys, "key record", "key records"),
            plural(self.removed_temp, "temp file", "temp files"),
            format_size(self.freed_bytes),
            format_size(self.remaining_bytes)
        )
    }
}

#[cfg(test)]
mod tests;
