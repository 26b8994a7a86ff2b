//! The stroke applications' graphs (`graphs/recolor.ron`, `insert.ron`, `animate.ron`) run as
//! shipped in a copy of the repository's layout: their before/after images are written, a
//! second run is all cached, editing `edit.recolor`'s colour re-runs only the recolouring and
//! what depends on it (asserted from the run record), and the animated GLB passes the Khronos
//! glTF validator with one animation holding channels for every moved stroke.
//!
//! One test, so that the three graphs share one cache: the LStroke chain they have in common
//! runs once.

use std::collections::BTreeSet;
mod common;
use common::{copy_dir, repo};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn run(root: &Path, graph: &str, set: &[&str]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_relievo"));
    c.args(["run", graph, "--quiet"]);
    for s in set {
        c.args(["--set", s]);
    }
    let o = c
        .env_remove("RELIEVO_CACHE")
        .current_dir(root)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{graph}: stdout: {}\nstderr: {}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// Runs `graph` and returns the run record it wrote.
fn run_recorded(root: &Path, graph: &str, set: &[&str]) -> serde_json::Value {
    let runs = root.join("graphs/.relievo/runs");
    let list = || -> BTreeSet<PathBuf> {
        std::fs::read_dir(&runs)
            .map(|d| d.flatten().map(|e| e.path()).collect())
            .unwrap_or_default()
    };
    let old = list();
    run(root, graph, set);
    let new: Vec<PathBuf> = list().difference(&old).cloned().collect();
    assert_eq!(new.len(), 1, "{graph}: one new run record");
    serde_json::from_slice(&std::fs::read(&new[0]).unwrap()).unwrap()
}

fn with_status(rec: &serde_json::Value, status: &str) -> BTreeSet<String> {
    rec["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|n| n["status"] == status)
        .map(|n| n["id"].as_str().unwrap().to_string())
        .collect()
}

fn assert_all_cached(rec: &serde_json::Value, graph: &str) {
    let computed = with_status(rec, "computed");
    assert!(
        computed.is_empty(),
        "{graph}: second run computed {computed:?}"
    );
    assert_eq!(
        with_status(rec, "cached").len(),
        rec["nodes"].as_array().unwrap().len()
    );
}

fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(&bytes[1..4], b"PNG", "{} is a PNG", path.display());
    let be = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().unwrap());
    (be(16), be(20))
}

/// The Khronos validator's report on `file`, or `None` (with a message) where `node` or the
/// npm module `gltf-validator` is missing — never under `CI=true`, where it must run.
fn validate(file: &Path) -> Option<serde_json::Value> {
    let node =
        std::env::var_os("RELIEVO_NODE").map_or_else(|| PathBuf::from("node"), PathBuf::from);
    let module = std::env::var_os("RELIEVO_GLTF_VALIDATOR")
        .map(PathBuf::from)
        .or_else(|| {
            let p = PathBuf::from(std::env::var_os("HOME")?)
                .join(".relievo-npm/node_modules/gltf-validator");
            p.join("package.json").is_file().then_some(p)
        })
        .or_else(|| {
            let o = Command::new(&node)
                .args([
                    "-p",
                    "require('path').dirname(require.resolve('gltf-validator'))",
                ])
                .output()
                .ok()?;
            o.status
                .success()
                .then(|| PathBuf::from(String::from_utf8_lossy(&o.stdout).trim()))
        });
    let Some(module) = module else {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "CI=true: gltf-validator must be installed (.ci/run installs it)"
        );
        eprintln!("SKIPPED: the glTF validator is not installed");
        return None;
    };
    let o = Command::new(&node)
        .arg(repo().join("nodes/mesh/tests/gltf_validate.js"))
        .arg(&module)
        .arg(file)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    Some(serde_json::from_slice(&o.stdout).unwrap())
}

#[test]
fn recolor_insert_and_animate_run_as_shipped_and_rerun_cached() {
    let t = tempfile::tempdir().unwrap();
    let root = t.path();
    copy_dir(&repo().join("graphs"), &root.join("graphs"));
    copy_dir(&repo().join("data"), &root.join("data"));

    // Recolour: before/after paintings and reliefs, the edited stroke set.
    run_recorded(root, "graphs/recolor.ron", &[]);
    let out = root.join("out/recolor");
    for f in ["before.png", "after.png"] {
        assert_eq!(png_size(&out.join(f)), (194, 256), "{f}");
    }
    assert_ne!(
        std::fs::read(out.join("before.png")).unwrap(),
        std::fs::read(out.join("after.png")).unwrap()
    );
    for f in [
        "relief_before.png",
        "relief_after.png",
        "strokes/manifest.json",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    assert_all_cached(&run_recorded(root, "graphs/recolor.ron", &[]), "recolor");
    // A new colour re-runs the recolouring and what reads its outputs, nothing else: the
    // strokes, layers, relief geometry and the "before" side stay cached.
    let rec = run_recorded(root, "graphs/recolor.ron", &["recolor.color=(200, 30, 90)"]);
    let want: BTreeSet<String> = [
        "recolor",
        "mesh_after",
        "preview_after",
        "save_after",
        "save_relief_after",
        "save_strokes",
    ]
    .map(String::from)
    .into();
    assert_eq!(with_status(&rec, "computed"), want);
    let cached = with_status(&rec, "cached");
    for id in [
        "painting",
        "grow",
        "strokes",
        "relief",
        "mesh_before",
        "preview_before",
    ] {
        assert!(cached.contains(id), "{id} re-ran");
    }

    // Insert: the pasted and the inserted object differ (strokes stay translucent over it).
    run_recorded(root, "graphs/insert.ron", &[]);
    let out = root.join("out/insert");
    for f in ["before.png", "pasted.png", "inserted.png"] {
        assert_eq!(png_size(&out.join(f)), (194, 256), "{f}");
    }
    let read = |f: &str| std::fs::read(out.join(f)).unwrap();
    assert_ne!(read("pasted.png"), read("inserted.png"));
    assert_ne!(read("before.png"), read("inserted.png"));
    assert!(out.join("relief.png").is_file());
    let set = relievo_nodes_strokes::load_folder(&out.join("strokes")).unwrap();
    let orig = relievo_nodes_strokes::load_folder(&root.join("out/recolor/strokes")).unwrap();
    assert_eq!(
        set.strokes.len(),
        orig.strokes.len() + 1,
        "the object is a stroke"
    );
    assert_all_cached(&run_recorded(root, "graphs/insert.ron", &[]), "insert");

    // Animate: GLB (validated), APNG, frames, sheets.
    run_recorded(root, "graphs/animate.ron", &[]);
    let out = root.join("out/animate");
    let frames = std::fs::read_dir(out.join("frames")).unwrap().count();
    assert_eq!(frames, 24);
    for f in [
        "strokes.png",
        "paint_it.png",
        "sheet.png",
        "paint_it_sheet.png",
    ] {
        assert!(png_size(&out.join(f)).0 > 0, "{f}");
    }
    for glb in ["strokes.glb", "paint_it.glb"] {
        let bytes = std::fs::read(out.join(glb)).unwrap();
        assert_eq!(&bytes[0..4], b"glTF");
        let jl = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
        let js: serde_json::Value = serde_json::from_slice(&bytes[20..20 + jl]).unwrap();
        let anims = js["animations"].as_array().unwrap();
        assert_eq!(anims.len(), 1, "{glb}: one animation");
        let moved = js["nodes"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|n| n["name"].as_str().unwrap().ends_with("_motion"))
            .count();
        assert!(moved >= 1);
        // A rotation, a translation and a scale channel per moved stroke.
        assert_eq!(anims[0]["channels"].as_array().unwrap().len(), 3 * moved);
        if let Some(report) = validate(&out.join(glb)) {
            eprintln!(
                "{glb}: {moved} moved strokes; gltf-validator: {} errors, {} warnings, {} infos",
                report["numErrors"], report["numWarnings"], report["numInfos"]
            );
            assert_eq!(report["numErrors"], 0, "{glb}: {report}");
        }
    }
    assert_all_cached(&run_recorded(root, "graphs/animate.ron", &[]), "animate");
}
