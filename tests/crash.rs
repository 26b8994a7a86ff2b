//! A run killed with SIGKILL mid-write leaves a cache the next run reads correctly, and two
//! processes running one graph on one cache at once both succeed. These drive the real binary.

mod common;
use common::repo;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_relievo");

const GRAPH: &str = r#"Graph(nodes: {
    "painting": (kind: "image.load", params: (path: "painting.png")),
    "big": (kind: "image.resize", params: (scale: 2.0), inputs: {"image": "painting.image"}),
    "gray": (kind: "image.gray", inputs: {"image": "big.image"}),
    "save": (kind: "image.save", params: (path: "out/gray.png", bit_depth: 16), inputs: {"image": "gray.image"}),
})"#;

fn setup() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        repo().join("data/paintings/irises_small.png"),
        dir.path().join("painting.png"),
    )
    .unwrap();
    let g = dir.path().join("graph.ron");
    std::fs::write(&g, GRAPH).unwrap();
    (dir, g)
}

fn relievo(graph: &Path) -> Command {
    let mut c = Command::new(BIN);
    c.arg("run")
        .arg(graph)
        .arg("--quiet")
        .env_remove("RELIEVO_CACHE")
        .env_remove("RELIEVO_FAULT_SLOW_WRITE_MS");
    c
}

fn files_under(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let Ok(rd) = std::fs::read_dir(dir) else {
        return out;
    };
    for e in rd.flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(files_under(&p));
        } else {
            out.push(p);
        }
    }
    out
}

/// Every final object's bytes hash to its name.
fn assert_objects_intact(cache: &Path) {
    for p in files_under(&cache.join("objects")) {
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if name.starts_with(".tmp-") {
            continue;
        }
        let dir = p
            .parent()
            .unwrap()
            .file_name()
            .unwrap()
            .to_string_lossy()
            .to_string();
        let bytes = std::fs::read(&p).unwrap();
        assert_eq!(
            blake3::hash(&bytes).to_hex().to_string(),
            format!("{dir}{name}"),
            "corrupt object {}",
            p.display()
        );
    }
}

#[test]
fn sigkill_mid_write_leaves_a_readable_cache() {
    let (dir, graph) = setup();
    let cache = dir.path().join(".relievo/cache");
    // Slow every object write: half the bytes, a pause, the rest; kill during the pause.
    let mut child = relievo(&graph)
        .env("RELIEVO_FAULT_SLOW_WRITE_MS", "5000")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let temp = loop {
        if let Some(t) = files_under(&cache.join("objects")).into_iter().find(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with(".tmp-")
        }) {
            break t;
        }
        assert!(t0.elapsed() < Duration::from_secs(60), "no write started");
        std::thread::sleep(Duration::from_millis(5));
    };
    std::thread::sleep(Duration::from_millis(50));
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();
    assert!(temp.exists(), "the half-written temp file is left behind");
    assert_objects_intact(&cache);

    // The next run recovers: computes what is missing, ignores the temp file.
    let out = relievo(&graph).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_objects_intact(&cache);
    let png = std::fs::read(dir.path().join("out/gray.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");

    // And a third run is fully cached.
    let out = relievo(&graph).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("0 computed, 4 cached, 0 failed"), "{err}");
}

#[test]
fn a_truncated_object_is_discarded_and_recomputed() {
    let (dir, graph) = setup();
    let cache = dir.path().join(".relievo/cache");
    assert!(relievo(&graph).status().unwrap().success());
    // Truncate every object, as a crash without atomic renames would have.
    for p in files_under(&cache.join("objects")) {
        let b = std::fs::read(&p).unwrap();
        std::fs::write(&p, &b[..b.len() / 2]).unwrap();
    }
    std::fs::remove_file(dir.path().join("out/gray.png")).unwrap();
    let out = relievo(&graph).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("corrupt cache entries discarded"), "{err}");
    assert_objects_intact(&cache);
    assert!(dir.path().join("out/gray.png").exists());
}

#[test]
fn two_processes_on_one_cache_both_succeed() {
    let (dir, graph) = setup();
    for round in 0..3 {
        let spawn = || {
            relievo(&graph)
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        };
        let (a, b) = (spawn(), spawn());
        let (ra, rb) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
        assert!(
            ra.status.success(),
            "round {round}: {}",
            String::from_utf8_lossy(&ra.stderr)
        );
        assert!(
            rb.status.success(),
            "round {round}: {}",
            String::from_utf8_lossy(&rb.stderr)
        );
        assert_objects_intact(&dir.path().join(".relievo/cache"));
        // Start the next round from a cold cache but a warm output file.
        if round == 0 {
            std::fs::remove_dir_all(dir.path().join(".relievo/cache")).unwrap();
        }
    }
    let out = relievo(&graph).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("0 computed, 4 cached"));
}
