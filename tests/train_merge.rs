//! `relievo train-merge` fits `segment.merge` in a DStroke graph's configuration and writes
//! parameters the node accepts.

mod common;
use common::cli::{relievo, stderr, stdout};
use common::repo;
use relievo_nodes_segment::{MergeParams, PAIR_FEATURES, REGION_FEATURES, merge_regions};
use relievo_types::Image;
use std::process::Output;

fn ok(o: &Output) {
    assert!(o.status.success(), "{}", stderr(o));
}

#[test]
fn train_merge_fits_in_the_graphs_configuration_and_writes_what_segment_merge_reads() {
    let t = tempfile::tempdir().unwrap();
    let p = t.path();
    let hanzi = repo().join("data/hanzi/strokes.json");
    let hanzi = hanzi.to_str().unwrap();
    // Tiny training and validation sets of the two kinds the shipped models see most.
    for (out, kind, count, seed) in [
        ("data/painted", "painted", "3", "11"),
        ("data/calligraphy", "calligraphy", "3", "12"),
        ("val/painted", "painted", "1", "13"),
        ("val/calligraphy", "calligraphy", "1", "14"),
    ] {
        ok(&relievo(
            &[
                "synth", "--kind", kind, "--hanzi", hanzi, "--count", count, "--size", "128",
                "--seed", seed, "--out", out, "-q",
            ],
            p,
        ));
    }
    let graph = repo().join("graphs/dstroke.ron");
    let graph = graph.to_str().unwrap();
    let o = relievo(
        &[
            "train-merge",
            "--graph",
            graph,
            "--data",
            "data",
            "--val",
            "val",
            "--rounds",
            "1",
            "--thresholds",
            "0.3,0.5",
            "--out",
            "merge.ron",
        ],
        p,
    );
    ok(&o);
    let log = stderr(&o);
    assert!(
        log.contains("in the configuration of") && log.contains("dstroke.ron"),
        "{log}"
    );
    assert!(
        log.contains("6 training and 2 validation paintings"),
        "{log}"
    );
    // The table: the thesis's row and one per threshold, a cell per validation kind.
    let table = stdout(&o);
    let rows: Vec<&str> = table.lines().filter(|l| l.starts_with("| ")).collect();
    assert_eq!(rows.len(), 4, "{table}");
    assert!(rows[0].contains("calligraphy") && rows[0].contains("painted"));
    assert!(rows[1].starts_with("| thesis (no merge) |"), "{table}");

    // The written parameters are `segment.merge`'s, with models of the right sizes.
    let text = std::fs::read_to_string(p.join("merge.ron")).unwrap();
    assert!(text.contains("dstroke.ron"), "{text}");
    let fitted: MergeParams = relievo_ron::from_str_located(&text, "merge.ron").unwrap();
    assert!([0.3f32, 0.5].contains(&fitted.threshold), "{text}");
    assert_eq!(fitted.affinity.weights.len(), PAIR_FEATURES.len());
    assert_eq!(fitted.background_model.weights.len(), REGION_FEATURES.len());
    assert_ne!(fitted.affinity, MergeParams::default().affinity);
    // The fields not written keep the node's defaults, and the node runs with them.
    let defaults = MergeParams::default();
    assert_eq!(
        (fitted.band, fitted.split, fitted.spread),
        (defaults.band, defaults.split, defaults.spread)
    );
    let (w, h) = (16, 8);
    let painting = Image::from_vec(
        w,
        h,
        3,
        (0..w * h)
            .flat_map(|i| if i % w < 8 { [0.7; 3] } else { [0.1, 0.1, 0.4] })
            .collect(),
    )
    .unwrap();
    let edges = Image::filled(w, h, 1, 0.0);
    let labels: Vec<u32> = (0..w * h).map(|i| 1 + u32::from(i % w >= 8)).collect();
    assert!(merge_regions(&painting, &edges, &labels, &fitted).is_ok());

    // A graph without a `segment.merge` node is an error naming the file and the kind.
    std::fs::write(
        p.join("no_merge.ron"),
        r#"Graph(nodes: {
            "painting": (kind: "image.load", params: (path: "x.png", channels: Rgb)),
            "edges": (kind: "edges.predict", inputs: {"painting": "painting.image"}),
        })"#,
    )
    .unwrap();
    let o = relievo(
        &[
            "train-merge",
            "--graph",
            "no_merge.ron",
            "--data",
            "data",
            "--val",
            "val",
            "--out",
            "m2.ron",
        ],
        p,
    );
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("no_merge.ron") && e.contains("segment.trapped_ball"),
        "{e}"
    );
    assert!(!p.join("m2.ron").exists());
}
