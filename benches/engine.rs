//! Engine overhead: how long relievo takes to decide there is nothing to do, and how much it
//! adds per node when everything has to run.
//!
//! The nodes are trivial (`bench.const`, `bench.add` on `f64`), so the figures are the
//! engine's own cost: loading and validating the graph, computing the cache keys, reading the
//! key records, checking that the objects exist, touching them for LRU, scheduling, and (cold)
//! encoding and writing every output and key record.
//!
//! Run with `cargo bench --bench engine`. See `bench/README.md` for how to read the output;
//! after the divan table a short summary prints per-run and per-node figures.

use divan::Bencher;
use relievo::exec::{ExecOptions, RunReport, SilentReporter, execute};
use relievo::graph::{Graph, load_str};
use relievo::node::{Io, Node, NodeError, Ports, Registry};
use relievo::store::Store;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::fmt::{self, Write as _};
use std::path::Path;
use std::time::{Duration, Instant};

/// Nodes in every benchmark graph.
const NODES: usize = 50;

fn main() {
    divan::main();
    // Only when benchmarking (`cargo bench` passes `--bench`; `cargo test --benches` does not,
    // and then divan runs each benchmark once, as a test).
    let args: Vec<String> = std::env::args().collect();
    let benching = args.iter().any(|a| a == "--bench")
        && !args
            .iter()
            .any(|a| a == "--list" || a == "-h" || a == "--help");
    if benching && std::env::var_os("RELIEVO_BENCH_NO_SUMMARY").is_none() {
        summary();
    }
}

// ---------------------------------------------------------------------------------------------
// Trivial node kinds.

/// Parameters of `bench.const`.
#[derive(Clone, Debug, Default, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
struct ConstParams {
    /// The value produced.
    value: f64,
}

/// `bench.const`: `y = value`.
struct Const;
impl Node for Const {
    const KIND: &'static str = "bench.const";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Outputs `value`.";
    type Params = ConstParams;
    fn ports(p: &mut Ports) {
        p.output::<f64>("y", "value");
    }
    fn run(params: &ConstParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        io.set("y", params.value);
        Ok(())
    }
}

/// Parameters of `bench.add`.
#[derive(Clone, Debug, Default, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
struct AddParams {
    /// Constant added.
    k: f64,
}

/// `bench.add`: `y = x + x2 + k`.
struct Add;
impl Node for Add {
    const KIND: &'static str = "bench.add";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Outputs `x + x2 + k` (`x2` defaults to 0).";
    type Params = AddParams;
    fn ports(p: &mut Ports) {
        p.input::<f64>("x", "first term")
            .optional_input::<f64>("x2", "second term (0 when unconnected)")
            .output::<f64>("y", "x + x2 + k");
    }
    fn run(params: &AddParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let x = *io.input::<f64>("x")?;
        let x2 = io.optional_input::<f64>("x2")?.copied().unwrap_or(0.0);
        io.set("y", x + x2 + params.k);
        Ok(())
    }
}

fn registry() -> Registry {
    let mut r = Registry::new();
    r.add::<Const>().add::<Add>();
    r
}

// ---------------------------------------------------------------------------------------------
// Graph shapes.

/// A benchmark graph shape, always [`NODES`] nodes.
#[derive(Clone, Copy, Debug)]
enum Shape {
    /// 1 const + 49 adds, each reading the previous one.
    Chain50,
    /// const → 16 diamonds (two adds reading the source, a join add reading both) → 1 tail add.
    Diamond50,
}

impl fmt::Display for Shape {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Shape::Chain50 => "chain50",
            Shape::Diamond50 => "diamond50",
        })
    }
}

const SHAPES: [Shape; 2] = [Shape::Chain50, Shape::Diamond50];

/// Graph text builder. Every add gets a distinct `k`, so no two nodes share a cache key.
struct Text {
    src: String,
    count: usize,
}

impl Text {
    fn new(value: f64) -> Text {
        let mut t = Text {
            src: String::from("Graph(\n    nodes: {\n"),
            count: 0,
        };
        writeln!(
            t.src,
            "        \"n00\": (kind: \"bench.const\", params: (value: {value:.1})),"
        )
        .expect("write to String");
        t.count = 1;
        t
    }

    /// Adds `n{count} = x + x2 + count`; returns its id.
    fn add(&mut self, x: &str, x2: Option<&str>) -> String {
        let id = format!("n{:02}", self.count);
        let k = self.count as f64;
        let x2 = x2.map_or_else(String::new, |s| format!(", \"x2\": \"{s}.y\""));
        writeln!(
            self.src,
            "        \"{id}\": (kind: \"bench.add\", params: (k: {k:.1}), inputs: {{\"x\": \"{x}.y\"{x2}}}),"
        )
        .expect("write to String");
        self.count += 1;
        id
    }

    fn finish(mut self) -> String {
        assert_eq!(self.count, NODES, "benchmark graphs have {NODES} nodes");
        self.src.push_str("    },\n)\n");
        self.src
    }
}

fn graph_text(shape: Shape) -> String {
    let mut t = Text::new(1.0);
    let mut last = String::from("n00");
    match shape {
        Shape::Chain50 => {
            for _ in 1..NODES {
                last = t.add(&last, None);
            }
        }
        Shape::Diamond50 => {
            // 1 source + 16 × 3 + 1 tail = 50.
            for _ in 0..(NODES - 2) / 3 {
                let a = t.add(&last, None);
                let b = t.add(&last, None);
                last = t.add(&a, Some(&b));
            }
            while t.count < NODES {
                last = t.add(&last, None);
            }
        }
    }
    t.finish()
}

fn load(src: &str, registry: &Registry) -> Graph {
    match load_str(src, "bench.ron", Path::new("."), registry, &[]) {
        Ok(g) => g,
        Err(errors) => {
            let msgs: Vec<String> = errors.iter().map(|e| e.message.clone()).collect();
            panic!("benchmark graph does not load: {msgs:?}")
        }
    }
}

fn opts(jobs: usize) -> ExecOptions {
    ExecOptions {
        jobs,
        ..Default::default()
    }
}

fn run(graph: &Graph, store: &Store, jobs: usize) -> RunReport {
    execute(graph, store, &opts(jobs), &SilentReporter)
}

/// A store in a fresh temp dir with `graph` computed into it, checked to re-run as a no-op.
fn warm_store(graph: &Graph, jobs: usize) -> (tempfile::TempDir, Store) {
    let dir = tempfile::tempdir().expect("temp dir");
    let store = Store::open(dir.path().join("cache")).expect("open store");
    let first = run(graph, &store, jobs);
    assert!(first.ok(), "first run failed: {:?}", first.failed());
    assert_eq!(first.computed().len(), NODES);
    let again = run(graph, &store, jobs);
    assert!(
        again.computed().is_empty(),
        "re-run computed {:?}",
        again.computed()
    );
    assert_eq!(again.cached().len(), NODES, "re-run did not hit the cache");
    (dir, store)
}

/// A fresh, empty store (and the temp dir that holds it).
fn empty_store() -> (tempfile::TempDir, Store) {
    let dir = tempfile::tempdir().expect("temp dir");
    let store = Store::open(dir.path().join("cache")).expect("open store");
    (dir, store)
}

// ---------------------------------------------------------------------------------------------
// Benchmarks. Names: `<bench>/<jobs>/<shape>`.

/// Fully cached re-run of an already loaded graph.
#[divan::bench(consts = [1, 2], args = SHAPES)]
fn noop_rerun<const JOBS: usize>(bencher: Bencher, shape: Shape) {
    let registry = registry();
    let graph = load(&graph_text(shape), &registry);
    let (_dir, store) = warm_store(&graph, JOBS);
    bencher.bench_local(|| run(&graph, &store, JOBS));
}

/// Fully cached re-run including parsing and validating the graph text (what `relievo run`
/// does, less process start-up, opening the store and printing).
#[divan::bench(consts = [1, 2], args = SHAPES)]
fn noop_rerun_with_load<const JOBS: usize>(bencher: Bencher, shape: Shape) {
    let registry = registry();
    let src = graph_text(shape);
    let (_dir, store) = warm_store(&load(&src, &registry), JOBS);
    bencher.bench_local(|| {
        let graph = load(divan::black_box(&src), &registry);
        run(&graph, &store, JOBS)
    });
}

/// Not the engine: the store calls a cache hit makes for each of the 50 nodes (read and parse
/// the key record, check its objects exist, touch them), in a plain loop on one thread. The
/// I/O floor of a no-op re-run; `noop_rerun` minus this is scheduling and key computation.
#[divan::bench(args = SHAPES)]
fn noop_store_io(bencher: Bencher, shape: Shape) {
    let registry = registry();
    let graph = load(&graph_text(shape), &registry);
    let (_dir, store) = warm_store(&graph, 1);
    let keys: Vec<_> = run(&graph, &store, 1)
        .nodes
        .iter()
        .map(|n| n.key.expect("every node has a key"))
        .collect();
    bencher.bench_local(|| {
        for key in &keys {
            let rec = store.get_key(key).expect("read").expect("hit");
            for hash in rec.referenced_hashes() {
                assert!(store.has_object(hash));
            }
            store.touch(key, &rec).expect("touch");
        }
    });
}

/// Every node computed into a fresh, empty store (created outside the timing). Divide by 50
/// for the per-node overhead.
#[divan::bench(consts = [1, 2], args = SHAPES, sample_count = 20, sample_size = 1)]
fn cold_run<const JOBS: usize>(bencher: Bencher, shape: Shape) {
    let registry = registry();
    let graph = load(&graph_text(shape), &registry);
    // Checked once, outside the timing.
    let (_dir, store) = empty_store();
    assert_eq!(run(&graph, &store, JOBS).computed().len(), NODES);
    bencher
        .with_inputs(empty_store)
        .bench_local_refs(|(_dir, store)| run(&graph, store, JOBS));
}

// ---------------------------------------------------------------------------------------------
// Summary: per-run and per-node figures, measured again here with plain timers (median).

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort_unstable();
    v[v.len() / 2]
}

fn time_n(n: usize, mut f: impl FnMut() -> Duration) -> Duration {
    median((0..n).map(|_| f()).collect())
}

fn summary() {
    const JOBS: usize = 2;
    let registry = registry();
    println!();
    println!("summary (jobs = {JOBS}, median; per node = time / {NODES}):");
    println!(
        "  {:<10} {:>24} {:>24} {:>24}",
        "shape", "noop_rerun", "noop_rerun_with_load", "cold_run"
    );
    for shape in SHAPES {
        let src = graph_text(shape);
        let graph = load(&src, &registry);
        let (_dir, store) = warm_store(&graph, JOBS);
        let noop = time_n(200, || {
            let t = Instant::now();
            let r = run(&graph, &store, JOBS);
            let d = t.elapsed();
            assert_eq!(r.cached().len(), NODES);
            d
        });
        let with_load = time_n(200, || {
            let t = Instant::now();
            let g = load(&src, &registry);
            let r = run(&g, &store, JOBS);
            let d = t.elapsed();
            assert_eq!(r.cached().len(), NODES);
            d
        });
        let cold = time_n(20, || {
            let (_d, s) = empty_store();
            let t = Instant::now();
            let r = run(&graph, &s, JOBS);
            let d = t.elapsed();
            assert_eq!(r.computed().len(), NODES);
            d
        });
        let cell = |d: Duration| {
            format!(
                "{:.3} ms ({:.1} µs/node)",
                d.as_secs_f64() * 1e3,
                d.as_secs_f64() * 1e6 / NODES as f64
            )
        };
        println!(
            "  {:<10} {:>24} {:>24} {:>24}",
            shape.to_string(),
            cell(noop),
            cell(with_load),
            cell(cold)
        );
    }
    println!("  target: noop_rerun < 10 ms");
}
