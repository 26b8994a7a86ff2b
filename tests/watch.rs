//! The watcher re-runs on edits saved by rename-over (as vim and VS Code save), keeps running
//! through a broken edit, re-runs when an input file changes, and turns a burst of writes into
//! one pass.

mod common;
use common::{registry, repo, sorted};
use relievo::exec::{ExecOptions, SilentReporter};
use relievo::store::Store;
use relievo::watch::{Pass, WatchOptions, watch};
use std::ops::ControlFlow;
use std::path::Path;
use std::time::Duration;

fn graph(bit_depth: u8) -> String {
    format!(
        r#"Graph(nodes: {{
            "load": (kind: "image.load", params: (path: "input.png")),
            "gray": (kind: "image.gray", inputs: {{"image": "load.image"}}),
            "save": (kind: "image.save", params: (path: "out/gray.png", bit_depth: {bit_depth}), inputs: {{"image": "gray.image"}}),
        }})"#
    )
}

/// Saves like an editor: write a temp file beside the target, then rename it over.
fn save_by_rename(path: &Path, bytes: &[u8]) {
    let tmp = path.with_file_name(format!(
        ".{}.swp",
        path.file_name().unwrap().to_string_lossy()
    ));
    std::fs::write(&tmp, bytes).unwrap();
    std::fs::rename(&tmp, path).unwrap();
}

#[derive(Debug, PartialEq)]
enum Seen {
    Ran(Vec<String>),
    Invalid(String),
}

#[test]
fn watcher_follows_rename_over_edits_and_survives_a_broken_graph() {
    let dir = tempfile::tempdir().unwrap();
    let g = dir.path().join("graph.ron");
    let input = dir.path().join("input.png");
    std::fs::copy(repo().join("tests/fixtures/tiny.png"), &input).unwrap();
    std::fs::write(&g, graph(8)).unwrap();
    let store = Store::open(dir.path().join(".relievo/cache")).unwrap();
    let reg = registry();
    let opts = WatchOptions {
        graph: g.clone(),
        overrides: Vec::new(),
        exec: ExecOptions {
            jobs: 2,
            ..Default::default()
        },
        debounce: Duration::from_millis(150),
        max_idle: Some(Duration::from_secs(3)),
    };
    let mut seen: Vec<Seen> = Vec::new();
    let mut restored: Vec<Vec<String>> = Vec::new();
    watch(&opts, &reg, &store, &SilentReporter, &mut |p| {
        restored.push(match p {
            Pass::Ran { report, .. } => report
                .nodes
                .iter()
                .filter(|n| n.restored > 0)
                .map(|n| n.id.clone())
                .collect(),
            Pass::Invalid { .. } => Vec::new(),
        });
        seen.push(match p {
            Pass::Ran { report, .. } => Seen::Ran(
                sorted(report.computed())
                    .into_iter()
                    .map(String::from)
                    .collect(),
            ),
            Pass::Invalid { errors, .. } => Seen::Invalid(errors[0].to_string()),
        });
        match seen.len() {
            1 => save_by_rename(&g, graph(16).as_bytes()),
            2 => save_by_rename(&g, b"Graph(nodes: { \"load\": (kind: \"image.lod\") })"),
            3 => save_by_rename(&g, graph(8).as_bytes()),
            4 => {
                // A burst of three writes of a new input image: one pass.
                let other = std::fs::read(repo().join("data/paintings/irises_small.png")).unwrap();
                for _ in 0..3 {
                    save_by_rename(&input, &other);
                    std::thread::sleep(Duration::from_millis(20));
                }
            }
            _ => {}
        }
        if seen.len() >= 7 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    })
    .unwrap();
    let ran = |v: &[&str]| Seen::Ran(v.iter().map(|s| (*s).to_string()).collect());
    assert_eq!(seen.len(), 5, "{seen:#?}");
    assert_eq!(seen[0], ran(&["gray", "load", "save"]));
    assert_eq!(seen[1], ran(&["save"]), "only the edited node re-runs");
    assert!(
        matches!(&seen[2], Seen::Invalid(e) if e.contains("unknown node kind `image.lod`")),
        "{:?}",
        seen[2]
    );
    // Back to 8 bits: the first pass's cache entry is a hit, but the file on disk is pass 2's,
    // so `save`'s output is written again from the cache; nothing runs.
    assert_eq!(seen[3], ran(&[]));
    assert_eq!(restored[3], ["save"]);
    assert_eq!(
        seen[4],
        ran(&["gray", "load", "save"]),
        "a changed input file re-runs its readers"
    );
    // The broken edit did not touch the outputs: the file is the last good pass's.
    assert!(dir.path().join("out/gray.png").exists());
}
