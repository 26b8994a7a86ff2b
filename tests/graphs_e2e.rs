//! The shipped graphs run as shipped: each is copied with `data/` into a temporary tree of the
//! same layout, run with the `relievo` binary, and its outputs checked; a second run computes
//! nothing.

mod common;
use common::{copy_dir, repo};
use std::path::Path;
use std::process::{Command, Output};

/// A temporary tree with `graphs/` and `data/` copied from the repository.
fn tree() -> tempfile::TempDir {
    let t = tempfile::tempdir().unwrap();
    copy_dir(&repo().join("graphs"), &t.path().join("graphs"));
    copy_dir(&repo().join("data"), &t.path().join("data"));
    t
}

fn run(root: &Path, graph: &str) -> Output {
    Command::new(env!("CARGO_BIN_EXE_relievo"))
        .args(["run", graph, "--quiet"])
        .env_remove("RELIEVO_CACHE")
        .current_dir(root)
        .output()
        .unwrap()
}

fn assert_ok(o: &Output) {
    assert!(
        o.status.success(),
        "stdout: {}\nstderr: {}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(&bytes[1..4], b"PNG", "{} is a PNG", path.display());
    let be = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().unwrap());
    (be(16), be(20))
}

#[test]
fn layers_graph_writes_every_layer_the_recomposite_and_the_error_map() {
    let t = tree();
    assert_ok(&run(t.path(), "graphs/layers.ron"));
    let out = t.path().join("out/layers");
    let stack = out.join("stack");
    // Five palette colours: five RGBA layers, four opacity maps, all at the painting's size.
    for i in 0..5 {
        assert_eq!(png_size(&stack.join(format!("layer_{i}.png"))), (194, 256));
    }
    for i in 1..5 {
        assert_eq!(png_size(&stack.join(format!("alpha_{i}.png"))), (194, 256));
    }
    assert!(!stack.join("layer_5.png").exists());
    for f in ["recomposite.png", "error.png", "lines.png", "flow.png"] {
        assert_eq!(png_size(&out.join(f)), (194, 256), "{f}");
    }
    assert!(stack.join("layers.png").exists() && out.join("palette.png").exists());
    // Nothing is stale: a second run is all cache hits.
    let again = run(t.path(), "graphs/layers.ron");
    assert_ok(&again);
    let err = String::from_utf8_lossy(&again.stderr).to_string()
        + &String::from_utf8_lossy(&again.stdout);
    assert!(err.contains("0 computed"), "{err}");
}

#[test]
fn ablation_graph_writes_table_4_1() {
    let t = tree();
    assert_ok(&run(t.path(), "graphs/ablation_flow_edge.ron"));
    let out = t.path().join("out/ablation_flow_edge");
    let csv = std::fs::read_to_string(out.join("table_4_1.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("painting,layers,layer,Eq. 4.3,Eq. 4.9"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').skip(3).map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 4, "layers 1..4 of a five-colour palette");
    // Table 4.1's finding (the thesis: 31 of 36 layers): Eq. 4.9 embeds the lines on most
    // layers, and the table says on how many.
    let lower = rows.iter().filter(|r| r[1] < r[0]).count();
    assert!(
        lower * 2 > rows.len(),
        "Eq. 4.9 lower on only {lower} layers:\n{csv}"
    );
    let table = std::fs::read_to_string(out.join("table_4_1.txt")).unwrap();
    assert!(
        table.contains(&format!(
            "Eq. 4.9 is lower than Eq. 4.3 on {lower} of 4 layers"
        )),
        "{table}"
    );
    assert!(table.contains("reconstruction RMSE"), "{table}");
    for dir in ["eq4_3", "eq4_9"] {
        assert!(out.join(dir).join("layers.png").exists());
    }
}

#[test]
fn preview_graph_runs() {
    let t = tree();
    assert_ok(&run(t.path(), "graphs/preview.ron"));
    assert!(t.path().join("out/preview/small.png").exists());
}

#[test]
fn lstroke_graph_writes_a_stroke_set_that_loads_back() {
    let t = tree();
    assert_ok(&run(t.path(), "graphs/lstroke.ron"));
    let dir = t.path().join("out/lstroke/strokes");
    let set = relievo_nodes_strokes::load_folder(&dir).unwrap();
    assert_eq!((set.width, set.height), (194, 256));
    assert!(set.strokes.len() >= 5, "{} strokes", set.strokes.len());
    // Every stroke has the colour of a layer and a non-empty soft alpha.
    assert!(set.strokes.iter().all(|s| s.alpha.iter().any(|&a| a > 0.0)));
    for f in ["manifest.json", "labels.png", "painting.png", "overlay.png"] {
        assert!(dir.join(f).exists(), "{f}");
    }
    assert!(t.path().join("out/lstroke/regions.png").exists());
    assert!(t.path().join("out/lstroke/layers/layers.png").exists());
}

#[test]
fn dstroke_graph_writes_a_stroke_set_that_loads_back_and_reruns_cached() {
    let t = tree();
    assert_ok(&run(t.path(), "graphs/dstroke.ron"));
    let dir = t.path().join("out/dstroke/strokes");
    let set = relievo_nodes_strokes::load_folder(&dir).unwrap();
    assert_eq!((set.width, set.height), (194, 256));
    assert!(set.strokes.len() >= 5, "{} strokes", set.strokes.len());
    // The hard segmentation leaves no pixel unassigned, and every stroke has soft alpha.
    assert!(set.labels.iter().all(|&l| l != 0));
    assert!(set.strokes.iter().all(|s| s.alpha.iter().any(|&a| a > 0.0)));
    assert_eq!(
        png_size(&t.path().join("out/dstroke/edges.png")),
        (194, 256)
    );
    assert_eq!(
        png_size(&t.path().join("out/dstroke/regions.png")),
        (194, 256)
    );
    assert!(dir.join("overlay.png").exists());
    let again = run(t.path(), "graphs/dstroke.ron");
    assert_ok(&again);
    let summary = String::from_utf8_lossy(&again.stdout).to_string()
        + &String::from_utf8_lossy(&again.stderr);
    assert!(summary.contains(" 0 computed"), "{summary}");
}

#[test]
fn relief_graphs_write_every_export_and_the_preview() {
    let t = tree();
    for (graph, out) in [
        ("graphs/relief.ron", "out/relief_synth"),
        ("graphs/lstroke_relief.ron", "out/relief"),
        ("graphs/relief_cues_demo.ron", "out/relief_cues"),
        ("graphs/relief_dstroke.ron", "out/relief_dstroke"),
    ] {
        assert_ok(&run(t.path(), graph));
        let out = t.path().join(out);
        for f in [
            "relief.obj",
            "relief.mtl",
            "relief.png",
            "relief.glb",
            "relief.stl",
            "height.png",
            "height.json",
            "preview.png",
        ] {
            let len = std::fs::metadata(out.join(f)).map(|m| m.len()).unwrap_or(0);
            assert!(len > 0, "{graph}: {f} missing or empty");
        }
        // The OBJ names its texture by a relative path, and the GLB is glTF 2.0 binary.
        let mtl = std::fs::read_to_string(out.join("relief.mtl")).unwrap();
        assert!(mtl.contains("map_Kd relief.png"), "{mtl}");
        let glb = std::fs::read(out.join("relief.glb")).unwrap();
        assert_eq!(&glb[0..4], b"glTF");
        // The sidecar gives the scale the heights were written with.
        let side: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("height.json")).unwrap()).unwrap();
        assert!(
            side["mm_per_px"].as_f64().unwrap() > 0.0 && side["z_max_mm"].as_f64().unwrap() > 0.0,
            "{side}"
        );
    }
    // The markup cues (graphs/cues/relief_cues.ron) change the relief of the same strokes.
    let height = |d: &str| std::fs::read(t.path().join(d).join("height.png")).unwrap();
    assert_ne!(height("out/relief_synth"), height("out/relief_cues"));
}
