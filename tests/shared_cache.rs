//! One cache shared by the same graph in many folders (a sweep, a cluster run): every folder
//! gets its own output files, even when every node is a cache hit. Output paths are recorded
//! relative to the graph file, and hits write the files again from the cache's copies where
//! they are missing or changed.

mod common;
use common::cli::{relievo, stderr};
use common::{Harness, repo};

const GRAPH: &str = r#"Graph(nodes: {
    "painting": (kind: "image.load", params: (path: "../tiny.png")),
    "small": (kind: "image.resize", params: (max_side: 6), inputs: {"image": "painting.image"}),
    "gray": (kind: "image.gray", inputs: {"image": "small.image"}),
    "save": (kind: "image.save", params: (path: "out/small.png"), inputs: {"image": "small.image"}),
    "save_gray": (kind: "image.save", params: (path: "out/gray.png", bit_depth: 16), inputs: {"image": "gray.image"}),
})"#;

/// A project with the graph in each of `folders` (all reading the same `tiny.png`).
fn project(folders: &[&str]) -> tempfile::TempDir {
    let t = tempfile::tempdir().unwrap();
    std::fs::copy(
        repo().join("tests/fixtures/tiny.png"),
        t.path().join("tiny.png"),
    )
    .unwrap();
    for f in folders {
        std::fs::create_dir_all(t.path().join(f)).unwrap();
        std::fs::write(t.path().join(f).join("g.ron"), GRAPH).unwrap();
    }
    t
}

#[test]
fn the_same_graph_in_two_folders_on_one_cache_writes_both() {
    let t = project(&["x1", "x2"]);
    let o = relievo(&["run", "x1/g.ron", "--cache", "c"], t.path());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("5 computed, 0 cached"),
        "{}",
        stderr(&o)
    );
    let o = relievo(&["run", "x2/g.ron", "--cache", "c"], t.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("0 computed, 5 cached, 0 failed"), "{e}");
    assert!(e.contains("wrote 1 output again from the cache"), "{e}");
    for f in ["out/small.png", "out/gray.png"] {
        let a = std::fs::read(t.path().join("x1").join(f)).unwrap();
        let b = std::fs::read(t.path().join("x2").join(f))
            .unwrap_or_else(|e| panic!("x2/{f} was not written: {e}"));
        assert_eq!(a, b, "{f}");
    }
    // The first folder's files are still right, and a rerun there restores nothing.
    let o = relievo(&["run", "x1/g.ron", "--cache", "c"], t.path());
    assert!(
        !stderr(&o).contains("again from the cache"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_changed_or_deleted_output_is_written_again_from_the_cache() {
    let t = project(&["x1"]);
    relievo(&["run", "x1/g.ron", "--cache", "c"], t.path());
    let small = t.path().join("x1/out/small.png");
    let good = std::fs::read(&small).unwrap();
    std::fs::write(&small, b"hand edit").unwrap();
    std::fs::remove_file(t.path().join("x1/out/gray.png")).unwrap();
    let o = relievo(&["run", "x1/g.ron", "--cache", "c"], t.path());
    let e = stderr(&o);
    assert!(e.contains("0 computed, 5 cached"), "{e}");
    assert_eq!(std::fs::read(&small).unwrap(), good);
    assert!(t.path().join("x1/out/gray.png").is_file());
}

#[test]
fn a_sweep_of_many_folders_on_one_cache_gives_every_folder_its_files() {
    let h = Harness::new();
    let src = r#"Graph(nodes: {
        "n": (kind: "test.source", params: (value: 3.0)),
        "plus": (kind: "test.add", params: (k: 1.0), inputs: {"x": "n.y"}),
        "file": (kind: "test.write", params: (path: "out/value.txt"), inputs: {"x": "plus.y"}),
        "folder": (kind: "test.write_dir", params: (dir: "out/set"), inputs: {"x": "plus.y"}),
    })"#;
    let folders: Vec<_> = (0..8)
        .map(|i| h.path().join(format!("sweep/{i:02}")))
        .collect();
    for (i, dir) in folders.iter().enumerate() {
        std::fs::create_dir_all(dir).unwrap();
        let r = h.run_in(dir, src);
        assert!(r.ok());
        if i == 0 {
            assert_eq!(r.computed().len(), 4);
        } else {
            assert_eq!(r.computed().len(), 0, "folder {i}: every node is a hit");
            assert_eq!(r.node("file").unwrap().restored, 1);
            assert_eq!(r.node("folder").unwrap().restored, 1);
        }
    }
    for dir in &folders {
        assert_eq!(
            std::fs::read_to_string(dir.join("out/value.txt")).unwrap(),
            "4\n"
        );
        let mut names: Vec<String> = std::fs::read_dir(dir.join("out/set"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(
            names,
            ["f_0.txt", "f_1.txt", "f_2.txt", "f_3.txt", "manifest.txt"]
        );
    }
}

#[test]
fn key_records_keep_output_paths_relative_to_the_graph_file() {
    let h = Harness::new();
    let dir = h.path().join("deep/inside");
    std::fs::create_dir_all(&dir).unwrap();
    let src = r#"Graph(nodes: {
        "n": (kind: "test.source", params: (value: 2.0)),
        "file": (kind: "test.write", params: (path: "../out/v.txt"), inputs: {"x": "n.y"}),
    })"#;
    let r = h.run_in(&dir, src);
    let key = r.node("file").unwrap().key.unwrap();
    let rec = h.store.get_key(&key).unwrap().unwrap();
    assert_eq!(rec.files.len(), 1);
    assert_eq!(rec.files[0].path, "../out/v.txt", "as written in the graph");
    assert!(h.path().join("deep/out/v.txt").is_file());
}
