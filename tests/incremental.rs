//! Which nodes re-run (salsa style: each test asserts the exact set).

mod common;
use common::{Harness, sorted};
use relievo::exec::Status;

/// a → b → c, a → d, e alone.
fn graph(b_k: f64, e_value: f64) -> String {
    format!(
        r#"Graph(nodes: {{
            "a": (kind: "test.source", params: (value: 1.0)),
            "b": (kind: "test.add", params: (k: {b_k:?}), inputs: {{"x": "a.y"}}),
            "c": (kind: "test.add", params: (k: 1.0), inputs: {{"x": "b.y"}}),
            "d": (kind: "test.add", params: (k: 7.0), inputs: {{"x": "a.y"}}),
            "e": (kind: "test.source", params: (value: {e_value:?})),
        }})"#
    )
}

#[test]
fn first_run_computes_everything() {
    let h = Harness::new();
    let r = h.run(&graph(1.0, 5.0));
    assert_eq!(sorted(r.computed()), ["a", "b", "c", "d", "e"]);
    assert!(r.ok());
}

#[test]
fn unchanged_graph_reruns_nothing() {
    let h = Harness::new();
    h.run(&graph(1.0, 5.0));
    let r = h.run(&graph(1.0, 5.0));
    assert!(r.computed().is_empty(), "re-ran {:?}", r.computed());
    assert_eq!(r.cached().len(), 5);
}

#[test]
fn changing_one_parameter_reruns_exactly_that_node_and_its_descendants() {
    let h = Harness::new();
    h.run(&graph(1.0, 5.0));
    let r = h.run(&graph(2.0, 5.0));
    assert_eq!(sorted(r.computed()), ["b", "c"]);
}

#[test]
fn changing_a_leaf_reruns_only_the_leaf() {
    let h = Harness::new();
    h.run(&graph(1.0, 5.0));
    let r = h.run(&graph(1.0, 6.0));
    assert_eq!(r.computed(), ["e"]);
}

#[test]
fn identical_output_bytes_stop_the_recomputation() {
    // floor(1.0 + 0.1) == floor(1.0 + 0.2): `f` re-runs, `g` does not.
    let src = |offset: f64| {
        format!(
            r#"Graph(nodes: {{
                "a": (kind: "test.source", params: (value: 1.0)),
                "f": (kind: "test.floor", params: (offset: {offset:?}), inputs: {{"x": "a.y"}}),
                "g": (kind: "test.add", params: (k: 1.0), inputs: {{"x": "f.y"}}),
            }})"#
        )
    };
    let h = Harness::new();
    h.run(&src(0.1));
    let r = h.run(&src(0.2));
    assert_eq!(r.computed(), ["f"]);
    assert_eq!(sorted(r.cached()), ["a", "g"]);
    // ... and a change that does alter f's output re-runs g.
    let r = h.run(&src(1.5));
    assert_eq!(sorted(r.computed()), ["f", "g"]);
}

#[test]
fn writing_a_default_explicitly_is_not_a_change() {
    let h = Harness::new();
    h.run(r#"Graph(nodes: {"a": (kind: "test.source")})"#);
    let r = h.run(r#"Graph(nodes: {"a": (kind: "test.source", params: (value: 0.0))})"#);
    assert!(r.computed().is_empty());
}

#[test]
fn equal_work_in_two_nodes_is_computed_once() {
    // Keys are content addresses: two nodes with the same kind, parameters and inputs share
    // one cache entry, whichever runs first.
    let h = Harness::new();
    h.run(r#"Graph(nodes: {"a": (kind: "test.source", params: (value: 3.0)), "x": (kind: "test.add", params: (k: 2.0), inputs: {"x": "a.y"})})"#);
    let r = h.run(r#"Graph(nodes: {"a": (kind: "test.source", params: (value: 3.0)), "y": (kind: "test.add", params: (k: 2.0), inputs: {"x": "a.y"})})"#);
    assert!(r.computed().is_empty());
}

#[test]
fn renaming_a_node_does_not_recompute_it() {
    // Keys depend on kind, version, parameters and inputs — not on ids.
    let h = Harness::new();
    h.run(r#"Graph(nodes: {"a": (kind: "test.source", params: (value: 3.0))})"#);
    let r = h.run(r#"Graph(nodes: {"renamed": (kind: "test.source", params: (value: 3.0))})"#);
    assert!(r.computed().is_empty());
}

#[test]
fn a_failing_node_skips_its_descendants_and_independent_nodes_still_run() {
    let h = Harness::new();
    let r = h.run(
        r#"Graph(nodes: {
            "a": (kind: "test.source", params: (value: 1.0)),
            "bad": (kind: "test.fail", inputs: {"x": "a.y"}),
            "after": (kind: "test.add", inputs: {"x": "bad.y"}),
            "other": (kind: "test.add", inputs: {"x": "a.y"}),
        })"#,
    );
    assert!(!r.ok());
    assert_eq!(r.failed(), ["bad"]);
    assert!(
        matches!(&r.node("bad").unwrap().status, Status::Failed(m) if m.contains("deliberate failure"))
    );
    assert_eq!(
        r.node("after").unwrap().status,
        Status::Skipped("bad".into())
    );
    assert_eq!(r.node("other").unwrap().status, Status::Computed);
}

#[test]
fn a_panicking_node_is_a_failure_not_a_crash() {
    let h = Harness::new();
    let r = h.run(
        r#"Graph(nodes: {
            "a": (kind: "test.source"),
            "bad": (kind: "test.fail", params: (panic: true), inputs: {"x": "a.y"}),
        })"#,
    );
    assert!(
        matches!(&r.node("bad").unwrap().status, Status::Failed(m) if m.contains("panicked") && m.contains("deliberate panic"))
    );
}

#[test]
fn a_failed_node_is_not_cached() {
    let h = Harness::new();
    let src = r#"Graph(nodes: {"a": (kind: "test.source"), "bad": (kind: "test.fail", inputs: {"x": "a.y"})})"#;
    h.run(src);
    let r = h.run(src);
    assert_eq!(r.failed(), ["bad"]);
    assert_eq!(r.cached(), ["a"]);
}

#[test]
fn targets_evaluate_only_what_they_need() {
    let h = Harness::new();
    let g = h.load(&graph(1.0, 5.0)).unwrap();
    let opts = relievo::exec::ExecOptions {
        jobs: 2,
        targets: vec![g.index_of("c").unwrap()],
        ..Default::default()
    };
    let r = relievo::exec::execute(&g, &h.store, &opts, &relievo::exec::SilentReporter);
    assert_eq!(sorted(r.computed()), ["a", "b", "c"]);
    assert_eq!(r.node("d").unwrap().status, Status::NotRequested);
}

#[test]
fn overrides_change_parameters_like_an_edit() {
    let h = Harness::new();
    h.run(&graph(1.0, 5.0));
    let g = h.load_with(&graph(1.0, 5.0), &["b.k=2.0"]).unwrap();
    let r = relievo::exec::execute(
        &g,
        &h.store,
        &Default::default(),
        &relievo::exec::SilentReporter,
    );
    assert_eq!(sorted(r.computed()), ["b", "c"]);
    // The same values as editing the file.
    let edited = h.run(&graph(2.0, 5.0));
    assert!(edited.computed().is_empty());
}

#[test]
fn a_corrupt_stored_input_is_discarded_and_its_producer_recomputed() {
    let h = Harness::new();
    let src = |k: f64| {
        format!(
            r#"Graph(nodes: {{
                "a": (kind: "test.source", params: (value: 4.0)),
                "b": (kind: "test.add", params: (k: 1.0), inputs: {{"x": "a.y"}}),
                "c": (kind: "test.add", params: (k: {k:?}), inputs: {{"x": "b.y"}}),
            }})"#
        )
    };
    let first = h.run(&src(1.0));
    let b_out = first.node("b").unwrap().outputs["y"];
    // Flip a byte of b's stored output in place.
    let path = h.store.object_path(&b_out);
    let mut bytes = std::fs::read(&path).unwrap();
    let last = bytes.len() - 1;
    bytes[last] ^= 0xff;
    std::fs::write(&path, bytes).unwrap();
    // c must run (new k) and so must load b's output: corrupt → b recomputed, c still right.
    let r = h.run(&src(10.0));
    assert_eq!(r.corrupt_discarded, 1);
    assert_eq!(
        r.computed(),
        ["c"],
        "b is recomputed inside c's evaluation, not re-reported"
    );
    let c_hash = r.node("c").unwrap().outputs["y"];
    let v = relievo::store::Store::get_object(&h.store, &c_hash)
        .unwrap()
        .unwrap();
    let val = relievo_value_of(&v);
    assert_eq!(val, 4.0 + 1.0 + 10.0);
    // b's object is healthy again.
    assert!(h.store.get_object(&b_out).unwrap().is_some());
}

fn relievo_value_of(stream: &[u8]) -> f64 {
    // f64 payload: the last 8 bytes, little-endian.
    let n = stream.len();
    f64::from_le_bytes(stream[n - 8..].try_into().unwrap())
}

#[test]
fn a_deleted_output_file_is_written_again() {
    let h = Harness::new();
    std::fs::copy(
        common::repo().join("tests/fixtures/tiny.png"),
        h.path().join("tiny.png"),
    )
    .unwrap();
    let src = r#"Graph(nodes: {
        "load": (kind: "image.load", params: (path: "tiny.png")),
        "save": (kind: "image.save", params: (path: "out/copy.png"), inputs: {"image": "load.image"}),
    })"#;
    let first = h.run(src);
    let out = h.path().join("out/copy.png");
    let written = std::fs::read(&out).unwrap();
    assert!(h.run(src).computed().is_empty());
    // Deleted: written again from the cache's copy, without running the node.
    std::fs::remove_file(&out).unwrap();
    let r = h.run(src);
    assert!(r.computed().is_empty());
    assert_eq!(r.node("save").unwrap().restored, 1);
    assert_eq!(std::fs::read(&out).unwrap(), written);
    // A hand-edited output file is also rewritten.
    std::fs::write(&out, b"not a png").unwrap();
    assert_eq!(h.run(src).node("save").unwrap().restored, 1);
    assert_eq!(std::fs::read(&out).unwrap(), written);
    // With the copy gone from the cache as well, the node runs again.
    let key = first.node("save").unwrap().key.unwrap();
    let rec = h.store.get_key(&key).unwrap().unwrap();
    std::fs::remove_file(h.store.object_path(&rec.files[0].hash)).unwrap();
    std::fs::remove_file(&out).unwrap();
    assert_eq!(h.run(src).computed(), ["save"]);
    assert_eq!(std::fs::read(&out).unwrap(), written);
}

#[test]
fn an_input_file_is_keyed_by_content_not_mtime() {
    let h = Harness::new();
    let img = h.path().join("tiny.png");
    std::fs::copy(common::repo().join("tests/fixtures/tiny.png"), &img).unwrap();
    let src = r#"Graph(nodes: {
        "load": (kind: "image.load", params: (path: "tiny.png")),
        "gray": (kind: "image.gray", inputs: {"image": "load.image"}),
    })"#;
    h.run(src);
    // Same bytes, new mtime: nothing re-runs.
    let bytes = std::fs::read(&img).unwrap();
    std::thread::sleep(std::time::Duration::from_millis(20));
    std::fs::write(&img, &bytes).unwrap();
    assert!(h.run(src).computed().is_empty());
    // New content: the loader and its descendants re-run.
    std::fs::copy(common::repo().join("data/paintings/irises_small.png"), &img).unwrap();
    assert_eq!(sorted(h.run(src).computed()), ["gray", "load"]);
}

#[test]
fn long_nodes_report_progress_to_the_reporter() {
    use relievo::exec::{ExecOptions, Reporter, execute};
    use relievo::graph::GraphNode;
    use relievo::node::{Progress, ProgressSink};
    use std::sync::{Arc, Mutex};

    /// Per bar: node id, label, total, last position, finished.
    type Bars = Arc<Mutex<Vec<(String, String, u64, u64, bool)>>>;
    #[derive(Default)]
    struct Rec(Bars);
    struct Sink(Bars, usize);
    impl ProgressSink for Sink {
        fn set(&self, pos: u64) {
            self.0.lock().unwrap()[self.1].3 = pos;
        }
        fn finish(&self) {
            self.0.lock().unwrap()[self.1].4 = true;
        }
    }
    impl Reporter for Rec {
        fn progress(&self, node: &GraphNode, label: &str, total: u64) -> Progress {
            let mut v = self.0.lock().unwrap();
            v.push((node.id.clone(), label.to_string(), total, 0, false));
            Progress::new(Box::new(Sink(self.0.clone(), v.len() - 1)))
        }
    }
    let h = Harness::new();
    let g = h
        .load(r#"Graph(nodes: {"n": (kind: "test.source", params: (value: 25.0)), "s": (kind: "test.steps", inputs: {"x": "n.y"})})"#)
        .unwrap();
    let rec = Rec::default();
    let r = execute(&g, &h.store, &ExecOptions::default(), &rec);
    assert!(r.ok());
    assert_eq!(
        *rec.0.lock().unwrap(),
        vec![("s".to_string(), "steps".to_string(), 25, 25, true)]
    );
}

#[test]
fn a_directory_input_is_keyed_by_every_file_in_it() {
    use relievo_types::{Image, Stroke, StrokeSet};
    // `strokes.load` declares its whole folder: editing one stroke PNG re-runs it, a hidden
    // file does not.
    let set = |alpha: f32| StrokeSet {
        width: 4,
        height: 3,
        strokes: vec![Stroke {
            id: 1,
            layer: 0,
            color: [200, 10, 30],
            bbox: [1, 0, 3, 2],
            alpha: vec![alpha, 1.0, 1.0, 0.0],
        }],
        labels: vec![0, 1, 1, 0, 0, 1, 0, 0, 0, 0, 0, 0],
        painting: Image::filled(4, 3, 3, 0.5),
    };
    let h = Harness::new();
    let dir = h.path().join("set");
    relievo_nodes_strokes::folder::save_folder_fs(&set(1.0), &dir).unwrap();
    let src = r#"Graph(nodes: {
        "load": (kind: "strokes.load", params: (dir: "set")),
        "m": (kind: "metrics.strokes", inputs: {"pred": "load.strokes", "truth": "load.strokes"}),
    })"#;
    assert_eq!(sorted(h.run(src).computed()), ["load", "m"]);
    std::fs::write(dir.join(".DS_Store"), b"junk").unwrap();
    assert!(
        h.run(src).computed().is_empty(),
        "hidden files are not inputs"
    );
    relievo_nodes_strokes::folder::save_folder_fs(&set(0.0), &dir).unwrap();
    assert_eq!(
        sorted(h.run(src).computed()),
        ["load", "m"],
        "a changed stroke re-runs its readers"
    );
}
