//! Shared helpers for the workspace integration tests: trivial node kinds whose runs are easy
//! to reason about, and a harness that loads graph text and runs it on a store.
#![allow(dead_code)]

use relievo::exec::{ExecOptions, RunReport, SilentReporter, execute};
use relievo::graph::{Graph, GraphError, Override, load_str};
use relievo::node::{Io, Node, NodeError, Ports, Registry};
use relievo::store::Store;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

pub mod bench;
pub mod browser;
pub mod cli;

/// Parameters of `test.source`.
#[derive(Clone, Debug, Default, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct SourceParams {
    /// The number to emit.
    pub value: f64,
}

/// `test.source`: emits `value`.
pub struct Source;
impl Node for Source {
    const KIND: &'static str = "test.source";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Emits a number.";
    type Params = SourceParams;
    fn ports(p: &mut Ports) {
        p.output::<f64>("y", "the number");
    }
    fn run(p: &SourceParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        io.set("y", p.value);
        Ok(())
    }
}

/// Parameters of `test.add`.
#[derive(Clone, Debug, Default, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct AddParams {
    /// Constant added.
    pub k: f64,
}

/// `test.add`: y = x + x2 + k.
pub struct Add;
impl Node for Add {
    const KIND: &'static str = "test.add";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Adds.";
    type Params = AddParams;
    fn ports(p: &mut Ports) {
        p.input::<f64>("x", "first")
            .optional_input::<f64>("x2", "second")
            .output::<f64>("y", "sum");
    }
    fn run(p: &AddParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let x = *io.input::<f64>("x")?;
        let x2 = io.optional_input::<f64>("x2")?.copied().unwrap_or(0.0);
        io.set("y", x + x2 + p.k);
        Ok(())
    }
}

/// Parameters of `test.floor`.
#[derive(Clone, Debug, Default, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct FloorParams {
    /// Added before flooring.
    pub offset: f64,
}

/// `test.floor`: y = floor(x + offset) — small parameter changes often leave y unchanged.
pub struct Floor;
impl Node for Floor {
    const KIND: &'static str = "test.floor";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Floors.";
    type Params = FloorParams;
    fn ports(p: &mut Ports) {
        p.input::<f64>("x", "in")
            .output::<f64>("y", "floor(x + offset)");
    }
    fn run(p: &FloorParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let x = *io.input::<f64>("x")?;
        io.set("y", (x + p.offset).floor());
        Ok(())
    }
}

/// Parameters of `test.fail`.
#[derive(Clone, Debug, Default, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct FailParams {
    /// Panic instead of returning an error.
    pub panic: bool,
}

/// `test.fail`: always fails (an error, or a panic).
pub struct Fail;
impl Node for Fail {
    const KIND: &'static str = "test.fail";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Fails.";
    type Params = FailParams;
    fn ports(p: &mut Ports) {
        p.input::<f64>("x", "in").output::<f64>("y", "never");
    }
    fn run(p: &FailParams, _io: &mut Io<'_>) -> Result<(), NodeError> {
        assert!(!p.panic, "deliberate panic");
        Err(NodeError::msg("deliberate failure"))
    }
}

/// `test.steps`: reports progress over `x` steps, emits x.
pub struct Steps;
impl Node for Steps {
    const KIND: &'static str = "test.steps";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Reports progress.";
    type Params = relievo::node::NoParams;
    fn ports(p: &mut Ports) {
        p.input::<f64>("x", "steps").output::<f64>("y", "x");
    }
    fn run(_: &relievo::node::NoParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let x = *io.input::<f64>("x")?;
        let bar = io.progress("steps", x as u64);
        for _ in 0..x as u64 {
            bar.inc(1);
        }
        io.set("y", x);
        Ok(())
    }
}

/// Parameters of `test.write`.
#[derive(Clone, Debug, Default, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct WriteParams {
    /// Output file, relative to the graph file.
    #[schemars(length(min = 1), extend("x-relievo-output" = "file"))]
    pub path: String,
}

/// `test.write`: writes `x` as text to `path`.
pub struct WriteFile;
impl Node for WriteFile {
    const KIND: &'static str = "test.write";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Writes a number to a file.";
    type Params = WriteParams;
    fn ports(p: &mut Ports) {
        p.input::<f64>("x", "the number");
    }
    fn run(p: &WriteParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let x = *io.input::<f64>("x")?;
        io.write_file(&io.resolve(&p.path), format!("{x}\n").as_bytes())
    }
}

/// Parameters of `test.write_dir`.
#[derive(Clone, Debug, Default, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct WriteDirParams {
    /// Output folder, relative to the graph file.
    #[schemars(length(min = 1), extend("x-relievo-output" = "folder"))]
    pub dir: String,
}

/// `test.write_dir`: writes a folder of `x` files `f_0.txt` … (like a stroke-set folder).
pub struct WriteDir;
impl Node for WriteDir {
    const KIND: &'static str = "test.write_dir";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Writes a folder with one file per unit of x.";
    type Params = WriteDirParams;
    fn ports(p: &mut Ports) {
        p.input::<f64>("x", "how many files");
    }
    fn run(p: &WriteDirParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let n = *io.input::<f64>("x")? as usize;
        let files: Vec<(String, Vec<u8>)> = (0..n)
            .map(|i| (format!("f_{i}.txt"), format!("{i} of {n}\n").into_bytes()))
            .chain(std::iter::once((
                "manifest.txt".to_string(),
                format!("{n}\n").into_bytes(),
            )))
            .collect();
        io.write_folder(&io.resolve(&p.dir), &files)
    }
}

/// The standard registry plus the test kinds.
pub fn registry() -> Registry {
    let mut r = relievo::registry();
    r.add::<Source>()
        .add::<Add>()
        .add::<Floor>()
        .add::<Fail>()
        .add::<Steps>()
        .add::<WriteFile>()
        .add::<WriteDir>();
    r
}

/// A graph text and a cache in a temp dir.
pub struct Harness {
    pub dir: tempfile::TempDir,
    pub registry: Registry,
    pub store: Store,
}

impl Harness {
    pub fn new() -> Self {
        let dir = tempfile::tempdir().expect("tempdir");
        let store = Store::open(dir.path().join("cache")).expect("store");
        Harness {
            dir,
            registry: registry(),
            store,
        }
    }

    pub fn path(&self) -> &Path {
        self.dir.path()
    }

    pub fn load(&self, src: &str) -> Result<Graph, Vec<GraphError>> {
        load_str(src, "test.ron", self.dir.path(), &self.registry, &[])
    }

    pub fn load_with(&self, src: &str, overrides: &[&str]) -> Result<Graph, Vec<GraphError>> {
        let ov: Vec<Override> = overrides
            .iter()
            .map(|o| o.parse().expect("override"))
            .collect();
        load_str(src, "test.ron", self.dir.path(), &self.registry, &ov)
    }

    pub fn run(&self, src: &str) -> RunReport {
        self.run_jobs(src, 2)
    }

    /// Runs `src` as if it were a graph file in the folder `dir` (relative paths resolve
    /// there), on this harness's cache.
    pub fn run_in(&self, dir: &Path, src: &str) -> RunReport {
        let g = load_str(src, "test.ron", dir, &self.registry, &[])
            .unwrap_or_else(|e| panic!("graph errors: {e:?}"));
        execute(
            &g,
            &self.store,
            &ExecOptions {
                jobs: 2,
                ..ExecOptions::default()
            },
            &SilentReporter,
        )
    }

    pub fn run_jobs(&self, src: &str, jobs: usize) -> RunReport {
        let g = self
            .load(src)
            .unwrap_or_else(|e| panic!("graph errors: {e:?}"));
        execute(
            &g,
            &self.store,
            &ExecOptions {
                jobs,
                ..ExecOptions::default()
            },
            &SilentReporter,
        )
    }
}

/// Sorted ids, for set comparisons.
pub fn sorted(mut v: Vec<&str>) -> Vec<&str> {
    v.sort_unstable();
    v
}

/// The repository root.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Copies the folder `from` to `to` recursively, leaving out hidden entries (`.relievo/`
/// caches and the like): a graph tree of the repository's layout for a test to run in.
pub fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        let name = e.file_name();
        if name.to_string_lossy().starts_with('.') {
            continue;
        }
        let (src, dst) = (e.path(), to.join(&name));
        if src.is_dir() {
            copy_dir(&src, &dst);
        } else {
            std::fs::copy(&src, &dst).unwrap();
        }
    }
}
