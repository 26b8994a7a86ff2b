//! The command-line program end to end: run, check, nodes, cache, run records.

mod common;
use common::cli::{BIN, relievo, stderr, stdout};
use common::repo;
use std::process::{Command, Output};

fn project() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("graphs")).unwrap();
    std::fs::copy(
        repo().join("tests/fixtures/tiny.png"),
        dir.path().join("tiny.png"),
    )
    .unwrap();
    std::fs::write(
        dir.path().join("graphs/g.ron"),
        r#"Graph(nodes: {
            "load": (kind: "image.load", params: (path: "../tiny.png")),
            "small": (kind: "image.resize", params: (max_side: 6), inputs: {"image": "load.image"}),
            "save": (kind: "image.save", params: (path: "../out/small.png"), inputs: {"image": "small.image"}),
        })"#,
    )
    .unwrap();
    dir
}

#[test]
fn run_writes_outputs_and_a_second_run_is_cached() {
    let p = project();
    let o = relievo(&["run", "graphs/g.ron"], p.path());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("run: 3 computed, 0 cached, 0 failed"),
        "{}",
        stderr(&o)
    );
    assert!(p.path().join("out/small.png").exists());
    assert!(
        p.path().join("graphs/.relievo/cache/objects").is_dir(),
        "cache beside the graph"
    );
    let o = relievo(&["run", "graphs/g.ron"], p.path());
    assert!(
        stderr(&o).contains("run: 0 computed, 3 cached, 0 failed"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn set_overrides_a_parameter_without_editing_the_file() {
    let p = project();
    relievo(&["run", "graphs/g.ron"], p.path());
    let o = relievo(
        &[
            "run",
            "graphs/g.ron",
            "--set",
            "small.max_side=4",
            "--set",
            "save.bit_depth=16",
        ],
        p.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("run: 2 computed, 1 cached"),
        "{}",
        stderr(&o)
    );
    let png = std::fs::read(p.path().join("out/small.png")).unwrap();
    assert_eq!(png[24], 16, "16-bit PNG (IHDR bit depth)");
}

#[test]
fn cache_dir_can_be_moved() {
    let p = project();
    let o = Command::new(BIN)
        .args(["run", "graphs/g.ron", "--quiet"])
        .current_dir(p.path())
        .env("RELIEVO_CACHE", p.path().join("elsewhere"))
        .output()
        .unwrap();
    assert!(o.status.success());
    assert!(p.path().join("elsewhere/objects").is_dir());
    assert!(!p.path().join("graphs/.relievo/cache").exists());
    let o = relievo(
        &["run", "graphs/g.ron", "--quiet", "--cache", "c2"],
        p.path(),
    );
    assert!(o.status.success());
    assert!(p.path().join("c2/keys").is_dir());
}

#[test]
fn every_run_writes_a_run_record() {
    let p = project();
    relievo(
        &["run", "graphs/g.ron", "--set", "small.max_side=5"],
        p.path(),
    );
    let runs: Vec<_> = std::fs::read_dir(p.path().join("graphs/.relievo/runs"))
        .unwrap()
        .flatten()
        .collect();
    assert_eq!(runs.len(), 1);
    let rec: serde_json::Value =
        serde_json::from_slice(&std::fs::read(runs[0].path()).unwrap()).unwrap();
    assert_eq!(rec["format"], 1);
    assert_eq!(rec["relievo_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(rec["graph_hash"].as_str().unwrap().len(), 64);
    assert_eq!(rec["overrides"][0], "small.max_side=5");
    let nodes = rec["nodes"].as_array().unwrap();
    assert_eq!(nodes.len(), 3);
    let small = nodes.iter().find(|n| n["id"] == "small").unwrap();
    assert_eq!(small["status"], "computed");
    assert_eq!(small["params"]["max_side"], 5);
    assert_eq!(
        small["params"]["filter"], "Lanczos3",
        "defaults are recorded"
    );
    assert_eq!(small["key"].as_str().unwrap().len(), 64);
    assert!(small["wall_ms"].as_f64().unwrap() >= 0.0);
    assert!(rec.get("git_commit").is_some());
}

#[test]
fn check_validates_without_running() {
    let p = project();
    let o = relievo(&["check", "graphs/g.ron"], p.path());
    assert!(o.status.success());
    assert!(
        stdout(&o).contains("ok (3 nodes, 2 edges)"),
        "{}",
        stdout(&o)
    );
    assert!(
        !p.path().join("graphs/.relievo").exists(),
        "check runs nothing"
    );
}

#[test]
fn check_reports_errors_with_position_snippet_and_exit_code_2() {
    let p = project();
    std::fs::write(
        p.path().join("graphs/bad.ron"),
        "Graph(nodes: {\n  \"p\": (kind: \"image.lod\"),\n})",
    )
    .unwrap();
    let o = relievo(&["check", "graphs/bad.ron"], p.path());
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("graphs/bad.ron:2:15: node `p`: unknown node kind `image.lod` (did you mean `image.load`?)"), "{e}");
    assert!(
        e.contains("2 │   \"p\": (kind: \"image.lod\"),"),
        "snippet shown: {e}"
    );
}

#[test]
fn a_failing_node_exits_1_and_names_the_node() {
    let p = project();
    std::fs::write(
        p.path().join("graphs/missing.ron"),
        r#"Graph(nodes: {"load": (kind: "image.load", params: (path: "../nope.png"))})"#,
    )
    .unwrap();
    let o = relievo(&["run", "graphs/missing.ron"], p.path());
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("FAILED") && e.contains("load") && e.contains("nope.png"),
        "{e}"
    );
}

#[test]
fn a_corrupt_image_is_an_error_not_a_panic() {
    let p = project();
    std::fs::write(
        p.path().join("tiny.png"),
        b"\x89PNG\r\n\x1a\nthis is not really a png",
    )
    .unwrap();
    let o = relievo(&["run", "graphs/g.ron"], p.path());
    assert_eq!(o.status.code(), Some(1));
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
}

#[test]
fn nodes_lists_kinds_with_ports_params_defaults_and_docs() {
    let p = project();
    let o = relievo(&["nodes"], p.path());
    let s = stdout(&o);
    for k in ["image.load", "image.save", "image.resize", "image.gray"] {
        assert!(s.contains(&format!("{k} (version ")), "{k} missing");
    }
    let o = relievo(&["nodes", "image.save"], p.path());
    let s = stdout(&o);
    assert!(s.contains("bit_depth      8 | 16 = 8"), "{s}");
    assert!(
        s.contains("path           string = \"\"  (allowed: non-empty)"),
        "{s}"
    );
    let o = relievo(&["nodes", "image.resize"], p.path());
    assert!(
        stdout(&o).contains("max_side       Option<usize> = None  (allowed: 1 ..= 268435456)"),
        "{}",
        stdout(&o)
    );
    assert!(s.contains("Bits per sample: 8 or 16."), "{s}");
    assert!(s.contains("image          Image"), "{s}");
    let o = relievo(&["nodes", "image.sav"], p.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("did you mean `image.save`?"));
}

#[test]
fn cache_stats_and_gc() {
    let p = project();
    relievo(&["run", "graphs/g.ron"], p.path());
    let o = relievo(&["cache", "stats", "graphs/g.ron"], p.path());
    let s = stdout(&o);
    // Two values and the copy of the saved PNG (for restoring it elsewhere).
    assert!(s.contains("objects:     3"), "{s}");
    let o = relievo(
        &["cache", "gc", "graphs/g.ron", "--max-size", "0"],
        p.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("removed 3 objects"), "{}", stdout(&o));
    let o = relievo(&["run", "graphs/g.ron"], p.path());
    assert!(
        stderr(&o).contains("3 computed, 0 cached"),
        "after gc the values are recomputed: {}",
        stderr(&o)
    );
    let o = relievo(
        &["cache", "gc", "graphs/g.ron", "--max-size", "lots"],
        p.path(),
    );
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn watch_cli_runs_a_pass_and_exits_when_told() {
    let p = project();
    let o = relievo(&["watch", "graphs/g.ron", "--max-passes", "1"], p.path());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("pass 1: 3 computed"), "{}", stderr(&o));
}

#[test]
fn shipped_graphs_type_check() {
    for entry in std::fs::read_dir(repo().join("graphs")).unwrap().flatten() {
        let path = entry.path();
        if path.extension().is_some_and(|e| e == "ron") {
            let o = relievo(&["check", path.to_str().unwrap()], &repo());
            assert!(o.status.success(), "{}: {}", path.display(), stderr(&o));
            assert!(
                !stdout(&o).contains("warning"),
                "{}: {}",
                path.display(),
                stdout(&o)
            );
        }
    }
}

fn tiny_set(labels: Vec<u32>, ids: &[u32]) -> relievo_types::StrokeSet {
    use relievo_types::{Image, Stroke, StrokeSet};
    let (w, h) = (6u32, 4u32);
    let strokes = ids
        .iter()
        .map(|&id| {
            let alpha = (0..w * h)
                .map(|i| if labels[i as usize] == id { 1.0 } else { 0.0 })
                .collect();
            Stroke {
                id,
                layer: 0,
                color: [10 * id as u8, 0, 0],
                bbox: [0, 0, w, h],
                alpha,
            }
        })
        .collect();
    StrokeSet {
        width: w,
        height: h,
        strokes,
        labels,
        painting: Image::filled(6, 4, 3, 0.25),
    }
}

#[test]
fn eval_prints_metrics_writes_json_and_a_contact_sheet() {
    use relievo_nodes_strokes::folder::save_folder_fs;
    let p = tempfile::tempdir().unwrap();
    // Truth: left half stroke 1, right half stroke 2. Prediction a: perfect; b: one blob.
    let truth: Vec<u32> = (0..24).map(|i| if i % 6 < 3 { 1 } else { 2 }).collect();
    for s in ["a", "b"] {
        save_folder_fs(
            &tiny_set(truth.clone(), &[1, 2]),
            &p.path().join("truth").join(s),
        )
        .unwrap();
    }
    save_folder_fs(&tiny_set(truth.clone(), &[1, 2]), &p.path().join("pred/a")).unwrap();
    save_folder_fs(&tiny_set(vec![7; 24], &[7]), &p.path().join("pred/b")).unwrap();
    let o = relievo(
        &[
            "eval",
            "pred",
            "truth",
            "--json",
            "m.json",
            "--contact-sheet",
            "sheet.png",
        ],
        p.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("mean"), "{out}");
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(p.path().join("m.json")).unwrap()).unwrap();
    assert_eq!(json["samples"][0]["mean_iou"], 1.0);
    assert_eq!(
        json["samples"][1]["valid_rate"], 0.0,
        "a blob over two strokes is not valid"
    );
    assert_eq!(json["samples"][1]["mean_iou"], 0.5);
    assert_eq!(json["mean"]["f1_at_05"], 0.5);
    let sheet = std::fs::read(p.path().join("sheet.png")).unwrap();
    assert_eq!(&sheet[1..4], b"PNG");
    // A single pair of folders works too.
    let o = relievo(&["eval", "pred/a", "truth/a"], p.path());
    assert!(stdout(&o).contains("mean IoU"), "{}", stdout(&o));
    // A missing prediction is named.
    std::fs::remove_dir_all(p.path().join("pred/b")).unwrap();
    let o = relievo(&["eval", "pred", "truth"], p.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("no prediction for sample `b`"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn synth_writes_sample_folders_reproducibly_and_skips_them_on_a_rerun() {
    let p = tempfile::tempdir().unwrap();
    let args = |out: &'static str, jobs: &'static str| {
        [
            "synth", "--count", "2", "--size", "64", "--seed", "5", "--out", out, "-j", jobs, "-q",
        ]
    };
    let o = relievo(&args("a", "1"), p.path());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("2 written, 0 skipped"),
        "{}",
        stdout(&o)
    );
    for f in [
        "painting.png",
        "edges.png",
        "height.png",
        "manifest.json",
        "labels.png",
        "stroke_00001.png",
    ] {
        assert!(p.path().join("a/00001").join(f).is_file(), "{f}");
    }
    let o = relievo(&args("a", "2"), p.path());
    assert!(
        stdout(&o).contains("0 written, 2 skipped"),
        "{}",
        stdout(&o)
    );
    let o = relievo(&args("b", "2"), p.path());
    assert!(o.status.success(), "{}", stderr(&o));
    for s in ["00000", "00001"] {
        for f in ["painting.png", "manifest.json", "height.png", "sample.json"] {
            let read = |d: &str| std::fs::read(p.path().join(d).join(s).join(f)).unwrap();
            assert!(
                read("a") == read("b"),
                "{s}/{f} differs between -j 1 and -j 2"
            );
        }
    }
    let o = relievo(&["synth", "--size", "0", "--out", "c"], p.path());
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn train_edges_trains_checkpoints_resumes_and_refuses_too_small_samples() {
    let t = tempfile::tempdir().unwrap();
    let p = t.path();
    let ok = |o: &Output| assert!(o.status.success(), "{}", stderr(o));
    ok(&relievo(
        &[
            "synth", "--count", "3", "--size", "128", "--seed", "5", "--out", "data", "-q",
        ],
        p,
    ));
    ok(&relievo(
        &[
            "synth", "--count", "1", "--size", "128", "--seed", "6", "--out", "val", "-q",
        ],
        p,
    ));
    let args = [
        "train-edges",
        "--data",
        "data",
        "--val",
        "val",
        "--out",
        "w",
        "--epochs",
        "1",
        "-q",
    ];
    let o = relievo(&args, p);
    ok(&o);
    let log = stderr(&o);
    assert!(
        log.contains("\"f_score\"") && log.contains("\"mean_iou\""),
        "{log}"
    );
    for f in [
        "edges.bpk",
        "edges.json",
        "generator.bpk",
        "opt_g.bpk",
        "state.json",
    ] {
        assert!(p.join("w").join(f).is_file(), "{f}");
    }
    // A resumed run continues from the checkpoint's step.
    let mut more = args.to_vec();
    more[8] = "2";
    more.push("--resume");
    let o = relievo(&more, p);
    ok(&o);
    assert!(stderr(&o).contains("resumed at step 1"), "{}", stderr(&o));
    // Samples smaller than the training crop are a clean error.
    ok(&relievo(
        &[
            "synth", "--count", "1", "--size", "64", "--out", "small", "-q",
        ],
        p,
    ));
    let o = relievo(&["train-edges", "--data", "small", "--out", "w2", "-q"], p);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("smaller than the 128x128 training crop"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn synth_params_files_are_read_like_graph_files() {
    // `relievo synth --params` reads RON with relievo-ron, so its errors name file, line and
    // column like a graph file's.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("bad.ron"), "(\n  max_strokes: \"many\",\n)").unwrap();
    let o = relievo(
        &[
            "synth", "--count", "1", "--size", "32", "--params", "bad.ron", "--out", "d", "-q",
        ],
        dir.path(),
    );
    assert!(!o.status.success());
    assert!(stderr(&o).contains("bad.ron:2:16: "), "{}", stderr(&o));
    std::fs::write(dir.path().join("ok.ron"), "(max_strokes: 20, relief: 0.0)").unwrap();
    let o = relievo(
        &[
            "synth", "--count", "1", "--size", "32", "--params", "ok.ron", "--out", "d", "-q",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.path().join("d/00000/painting.png").is_file());
}
