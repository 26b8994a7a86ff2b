//! A data set of synthetic samples on disk (thesis section 5.1: "1000 corresponding paintings
//! are created … then 4000 more augmented images"): sample `i` of data set `seed` goes to the
//! folder `OUT/{i:05}/` ([`encode_sample`] lists its files).
//!
//! # Determinism
//! A sample depends only on the seed, its index, the size, the [`PaintParams`], the stroke
//! library and the scenes, so a data set is the same bytes whatever the number of threads
//! that make it or the order they finish in.
//!
//! # Atomic, resumable writing
//! A sample's files are written into a fresh temp folder beside its final folder (each file
//! synced), which is then renamed into place: a sample folder is either complete or absent,
//! so a killed run loses nothing it had finished. A folder whose `sample.json` records the
//! same [`Origin`] is complete and is skipped on a re-run; a folder of another origin is
//! replaced. Temp folders left by a killed run (`.tmp-synth-*`) are removed when the next run
//! starts. Two runs must not write into the same folder at the same time.

use std::fs::{self, File};
use std::io::Write;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use rayon::prelude::*;
use serde::Deserialize;

use crate::SynthError;
use crate::library::StrokeLibrary;
use crate::paint::PaintParams;
pub use crate::sample::Origin;
use crate::sample::{SAMPLE_FILE, Sample, encode_sample, sample_with};
use crate::scenes::Scenes;

/// Version of the sample folder layout and of the generator's random choices: samples of
/// another format are not reused by a re-run.
pub const FORMAT: u32 = 1;

/// Prefix of the temp folders a sample is written into before it is renamed into place.
pub const TEMP_PREFIX: &str = ".tmp-synth-";

/// What writing one sample did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// The sample was made and written.
    Written,
    /// A complete folder of the same origin was already there.
    Skipped,
}

/// What writing a range of samples did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Summary {
    /// Samples made and written.
    pub written: usize,
    /// Samples already complete.
    pub skipped: usize,
}

/// A data set: samples `0, 1, …` of one seed at one size, painted with one library from one
/// set of scenes.
#[derive(Clone, Debug)]
pub struct Dataset<'a> {
    seed: u64,
    size: usize,
    params: PaintParams,
    library: &'a StrokeLibrary,
    scenes: &'a Scenes,
    library_fp: String,
    scenes_fp: String,
}

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// The folder name of sample `index`: the index on at least 5 digits (`00042`).
#[must_use]
pub fn sample_dir_name(index: u64) -> String {
    format!("{index:05}")
}

impl<'a> Dataset<'a> {
    /// A data set of `size × size` samples.
    ///
    /// # Errors
    /// [`SynthError::Size`] when `size` is 0, [`SynthError::Params`] for bad parameters and
    /// [`SynthError::EmptyLibrary`].
    pub fn new(
        seed: u64,
        size: usize,
        params: PaintParams,
        library: &'a StrokeLibrary,
        scenes: &'a Scenes,
    ) -> Result<Self, SynthError> {
        if size == 0 || u32::try_from(size).is_err() {
            return Err(SynthError::Size(size));
        }
        params.validate()?;
        if library.is_empty() {
            return Err(SynthError::EmptyLibrary);
        }
        Ok(Dataset {
            seed,
            size,
            params,
            library,
            scenes,
            library_fp: format!("{:016x}", library.fingerprint()),
            scenes_fp: format!("{:016x}", scenes.fingerprint()),
        })
    }

    /// The origin of sample `index`.
    #[must_use]
    pub fn origin(&self, index: u64) -> Origin {
        Origin {
            format: FORMAT,
            seed: self.seed,
            index,
            size: self.size,
            library: self.library_fp.clone(),
            scenes: self.scenes_fp.clone(),
            params: self.params.clone(),
        }
    }

    /// Makes sample `index` ([`sample_with`]).
    ///
    /// # Errors
    /// Those of [`sample_with`].
    pub fn sample(&self, index: u64) -> Result<Sample, SynthError> {
        sample_with(
            index,
            self.seed,
            self.size,
            self.library,
            self.scenes,
            &self.params,
        )
    }

    /// The files of sample `index` ([`encode_sample`] with its [`Origin`]).
    ///
    /// # Errors
    /// Those of [`Self::sample`] and [`encode_sample`].
    pub fn encode(&self, index: u64) -> Result<Vec<(String, Vec<u8>)>, SynthError> {
        encode_sample(&self.sample(index)?, Some(&self.origin(index)))
    }

    /// Whether `out` already holds sample `index` complete: its folder's `sample.json`
    /// records this data set's origin for it.
    #[must_use]
    pub fn is_complete(&self, out: &Path, index: u64) -> bool {
        #[derive(Deserialize)]
        struct Info {
            origin: Option<Origin>,
        }
        let path = out.join(sample_dir_name(index)).join(SAMPLE_FILE);
        let Ok(bytes) = fs::read(path) else {
            return false;
        };
        serde_json::from_slice::<Info>(&bytes)
            .is_ok_and(|i| i.origin.as_ref() == Some(&self.origin(index)))
    }

    /// Makes sample `index` and writes it atomically to `out/{index:05}/`, unless it is
    /// complete there already.
    ///
    /// # Errors
    /// Those of [`Self::encode`]; [`SynthError::Write`] naming the file or folder that could
    /// not be written (the final folder is then left as it was).
    pub fn write(&self, out: &Path, index: u64) -> Result<Outcome, SynthError> {
        if self.is_complete(out, index) {
            return Ok(Outcome::Skipped);
        }
        let files = self.encode(index)?;
        write_dir_atomic(out, &sample_dir_name(index), &files)?;
        Ok(Outcome::Written)
    }

    /// Writes samples `range` into `out` in parallel (on the current rayon pool), calling
    /// `done` as each one is finished. Every sample is attempted; the error returned is that
    /// of the lowest failing index.
    ///
    /// # Errors
    /// [`SynthError::Write`] when `out` cannot be created, else the first error of
    /// [`Self::write`].
    pub fn write_range(
        &self,
        out: &Path,
        range: Range<u64>,
        done: &(dyn Fn(u64, Outcome) + Sync),
    ) -> Result<Summary, SynthError> {
        fs::create_dir_all(out).map_err(|source| SynthError::Write {
            path: out.to_owned(),
            source,
        })?;
        remove_stale_temps(out);
        let results: Vec<Result<Outcome, SynthError>> = range
            .into_par_iter()
            .map(|i| {
                let r = self.write(out, i);
                if let Ok(o) = r {
                    done(i, o);
                }
                r
            })
            .collect();
        let mut summary = Summary::default();
        for r in results {
            match r? {
                Outcome::Written => summary.written += 1,
                Outcome::Skipped => summary.skipped += 1,
            }
        }
        Ok(summary)
    }
}

impl Dataset<'_> {
    /// [`Self::write_range`] on a pool of its own of `threads` threads (0 = one per core).
    ///
    /// # Errors
    /// [`SynthError::Threads`] when the pool cannot be started, else those of
    /// [`Self::write_range`].
    pub fn write_range_on(
        &self,
        threads: usize,
        out: &Path,
        range: Range<u64>,
        done: &(dyn Fn(u64, Outcome) + Sync),
    ) -> Result<Summary, SynthError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| SynthError::Threads(e.to_string()))?;
        pool.install(|| self.write_range(out, range, done))
    }
}

/// Removes the temp folders a killed run left in `out` (best effort).
fn remove_stale_temps(out: &Path) {
    let Ok(rd) = fs::read_dir(out) else {
        return;
    };
    for e in rd.flatten() {
        if e.file_name()
            .as_encoded_bytes()
            .starts_with(TEMP_PREFIX.as_bytes())
        {
            let _ = fs::remove_dir_all(e.path());
        }
    }
}

fn write_err(path: PathBuf) -> impl FnOnce(std::io::Error) -> SynthError {
    move |source| SynthError::Write { path, source }
}

/// Writes `files` into a fresh temp folder in `parent`, syncs them, and renames the folder to
/// `parent/name` (replacing a folder of that name).
fn write_dir_atomic(
    parent: &Path,
    name: &str,
    files: &[(String, Vec<u8>)],
) -> Result<(), SynthError> {
    let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    let tmp = parent.join(format!("{TEMP_PREFIX}{name}-{}-{n}", std::process::id()));
    let result = (|| {
        fs::create_dir_all(&tmp).map_err(write_err(tmp.clone()))?;
        for (file, bytes) in files {
            let path = tmp.join(file);
            let mut f = File::create(&path).map_err(write_err(path.clone()))?;
            f.write_all(bytes).map_err(write_err(path.clone()))?;
            f.sync_all().map_err(write_err(path.clone()))?;
        }
        sync_dir(&tmp);
        let dest = parent.join(name);
        if dest.exists() {
            fs::remove_dir_all(&dest).map_err(write_err(dest.clone()))?;
        }
        fs::rename(&tmp, &dest).map_err(write_err(dest.clone()))?;
        sync_dir(parent);
        Ok(())
    })();
    if result.is_err() {
        let _ = fs::remove_dir_all(&tmp);
    }
    result
}

/// Makes a rename durable (best effort).
fn sync_dir(dir: &Path) {
    #[cfg(unix)]
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
    #[cfg(not(unix))]
    let _ = dir;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny() -> (StrokeLibrary, Scenes) {
        (
            StrokeLibrary::procedural(1, 6, (8, 16)),
            Scenes::procedural_only(),
        )
    }

    #[test]
    fn folder_names_are_zero_padded() {
        assert_eq!(sample_dir_name(7), "00007");
        assert_eq!(sample_dir_name(123_456), "123456");
    }

    #[test]
    fn bad_settings_are_errors() {
        let (lib, scenes) = tiny();
        let p = PaintParams::default();
        assert!(matches!(
            Dataset::new(0, 0, p.clone(), &lib, &scenes),
            Err(SynthError::Size(0))
        ));
        let empty = StrokeLibrary::new();
        assert!(matches!(
            Dataset::new(0, 8, p.clone(), &empty, &scenes),
            Err(SynthError::EmptyLibrary)
        ));
        let bad = PaintParams {
            coverage: [0.9, 0.2],
            ..p
        };
        assert!(matches!(
            Dataset::new(0, 8, bad, &lib, &scenes),
            Err(SynthError::Params(_))
        ));
    }

    #[test]
    fn a_written_sample_is_complete_and_skipped_next_time() {
        let (lib, scenes) = tiny();
        let d = Dataset::new(3, 24, PaintParams::default(), &lib, &scenes).unwrap();
        let out = tempfile::tempdir().unwrap();
        assert!(!d.is_complete(out.path(), 0));
        assert_eq!(d.write(out.path(), 0).unwrap(), Outcome::Written);
        assert!(d.is_complete(out.path(), 0));
        assert_eq!(d.write(out.path(), 0).unwrap(), Outcome::Skipped);
    }

    #[test]
    fn another_origin_is_not_complete() {
        let (lib, scenes) = tiny();
        let d = Dataset::new(3, 24, PaintParams::default(), &lib, &scenes).unwrap();
        let out = tempfile::tempdir().unwrap();
        d.write(out.path(), 0).unwrap();
        let other = Dataset::new(4, 24, PaintParams::default(), &lib, &scenes).unwrap();
        assert!(!other.is_complete(out.path(), 0));
        assert_eq!(other.write(out.path(), 0).unwrap(), Outcome::Written);
        assert!(other.is_complete(out.path(), 0));
        assert!(!d.is_complete(out.path(), 0));
    }

    #[test]
    fn a_folder_without_sample_json_is_rewritten() {
        // What a writer that is not atomic would leave after being killed half-way.
        let (lib, scenes) = tiny();
        let d = Dataset::new(3, 16, PaintParams::default(), &lib, &scenes).unwrap();
        let out = tempfile::tempdir().unwrap();
        let dir = out.path().join(sample_dir_name(0));
        fs::create_dir_all(&dir).unwrap();
        fs::write(dir.join("manifest.json"), b"{").unwrap();
        assert!(!d.is_complete(out.path(), 0));
        assert_eq!(d.write(out.path(), 0).unwrap(), Outcome::Written);
        assert!(d.is_complete(out.path(), 0));
        assert!(fs::read(dir.join("manifest.json")).unwrap().len() > 1);
    }

    #[test]
    fn writing_leaves_no_temp_folder() {
        let (lib, scenes) = tiny();
        let d = Dataset::new(3, 16, PaintParams::default(), &lib, &scenes).unwrap();
        let out = tempfile::tempdir().unwrap();
        d.write_range(out.path(), 0..3, &|_, _| {}).unwrap();
        let mut names: Vec<String> = fs::read_dir(out.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, ["00000", "00001", "00002"]);
    }

    #[test]
    fn an_unwritable_output_is_an_error() {
        let (lib, scenes) = tiny();
        let d = Dataset::new(3, 16, PaintParams::default(), &lib, &scenes).unwrap();
        let out = tempfile::tempdir().unwrap();
        let file = out.path().join("a-file");
        fs::write(&file, b"x").unwrap();
        let r = d.write_range(&file, 0..1, &|_, _| {});
        assert!(matches!(r, Err(SynthError::Write { .. })), "{r:?}");
    }

    #[test]
    fn stale_temp_folders_are_removed() {
        let (lib, scenes) = tiny();
        let d = Dataset::new(3, 16, PaintParams::default(), &lib, &scenes).unwrap();
        let out = tempfile::tempdir().unwrap();
        let stale = out.path().join(format!("{TEMP_PREFIX}00000-1-0"));
        fs::create_dir_all(&stale).unwrap();
        fs::write(stale.join("manifest.json"), b"{").unwrap();
        let s = d.write_range(out.path(), 0..1, &|_, _| {}).unwrap();
        assert_eq!(
            s,
            Summary {
                written: 1,
                skipped: 0
            }
        );
        assert!(!stale.exists());
    }
}
