//! `relievo sweep sweeps/layer_energy.ron` over the shared cache: on a cold cache the image,
//! the palette, the flow and the coherent lines are computed once per painting however many
//! weight points there are (counted from the run records), every weight point solves once,
//! and a second run computes nothing.
//!
//! The shipped sweep runs as written except for its inputs, which point at two 48 px copies
//! of the bench paintings (tests/fixtures/sweep/) so the 2 × 10 runs take seconds.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_relievo");

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The shipped sweep, its graph and inputs made absolute (inputs: the 48 px fixtures).
fn sweep_file(dir: &Path) -> PathBuf {
    let src = std::fs::read_to_string(repo().join("sweeps/layer_energy.ron")).unwrap();
    let graphs = repo().join("graphs");
    let fixtures = repo().join("tests/fixtures/sweep");
    assert!(
        src.contains("\"../graphs/layers.ron\"") && src.contains("\"../data/bench/*_256.png\"")
    );
    let src = src
        .replace("\"../graphs/", &format!("\"{}/", graphs.display()))
        .replace(
            "\"../data/bench/*_256.png\"",
            &format!("\"{}/*_48.png\"", fixtures.display()),
        );
    let path = dir.join("layer_energy.ron");
    std::fs::write(&path, src).unwrap();
    path
}

fn sweep(file: &Path, out: &Path, cache: &Path) {
    let o = Command::new(BIN)
        .args(["sweep", "-q", "--jobs", "2"])
        .arg(file)
        .arg("--out")
        .arg(out)
        .arg("--cache")
        .arg(cache)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "relievo sweep failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// kind → number of `computed` nodes, over the run records in `dir` not in `skip`.
fn computed_by_kind(dir: &Path, skip: &[PathBuf]) -> (BTreeMap<String, usize>, Vec<PathBuf>) {
    let mut counts = BTreeMap::new();
    let mut seen = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_none_or(|x| x != "json") || skip.contains(&p) {
            continue;
        }
        let rec: serde_json::Value = serde_json::from_slice(&std::fs::read(&p).unwrap()).unwrap();
        for n in rec["nodes"].as_array().unwrap() {
            if n["status"] == "computed" {
                *counts
                    .entry(n["kind"].as_str().unwrap().to_string())
                    .or_insert(0) += 1;
            }
        }
        seen.push(p);
    }
    (counts, seen)
}

#[test]
fn shared_prefix_computed_once_per_painting_and_rerun_computes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let file = sweep_file(tmp.path());
    let out = tmp.path().join("out");
    let cache = tmp.path().join("cache");
    sweep(&file, &out, &cache);

    // 2 paintings × (1 point of Eq. 4.3 + 3 × 3 points of Eq. 4.9) = 20 runs.
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["runs"].as_array().unwrap().len(), 20);
    let (counts, records) = computed_by_kind(&out.join("runs"), &[]);
    assert_eq!(records.len(), 20, "one run record per run");
    for kind in [
        "image.load",
        "palette.hull",
        "flow.etf",
        "flow.coherent_lines",
    ] {
        assert_eq!(
            counts.get(kind),
            Some(&2),
            "{kind}: once per painting ({counts:?})"
        );
    }
    assert_eq!(
        counts.get("layers.solve"),
        Some(&20),
        "one solve per point ({counts:?})"
    );
    assert_eq!(counts.get("layers.coherent_rmse"), Some(&20), "{counts:?}");

    // The results: one row per run, the collected figures filled in.
    let results: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("results.json")).unwrap()).unwrap();
    let rows = results["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 20);
    for r in rows {
        assert_eq!(r["status"], "ok", "{r}");
        for m in ["rmse_0_255", "coherent_rmse", "reconstruction_rmse"] {
            let v = r["metrics"][m].as_f64().unwrap_or(f64::NAN);
            assert!(v.is_finite() && v >= 0.0, "{m} = {v} in {r}");
        }
        // Each point's outputs in its own folder.
        let dir = out.join(r["out_dir"].as_str().unwrap());
        assert!(dir.join("recomposite.png").is_file(), "{}", dir.display());
        assert!(dir.join("stack").is_dir(), "{}", dir.display());
    }
    // Two paintings' solve reports agree with the score node's reconstruction RMSE.
    for r in rows {
        let a = r["metrics"]["rmse_0_255"].as_f64().unwrap();
        let b = r["metrics"]["reconstruction_rmse"].as_f64().unwrap();
        assert!((a - b).abs() < 1e-3 * a.max(1.0), "{a} vs {b}");
    }
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert_eq!(csv.lines().count(), 21, "{csv}");
    let head = csv.lines().next().unwrap();
    for col in [
        "solve.w_flow",
        "solve.w_edge",
        "coherent_rmse",
        "ms.solve",
        "computed",
        "cached",
    ] {
        assert!(
            head.split(',').any(|c| c == col),
            "no column {col} in {head}"
        );
    }

    // Second run: nothing computed, every row served from the cache.
    let before = std::fs::read(out.join("results.csv")).unwrap();
    sweep(&file, &out, &cache);
    let (again, new_records) = computed_by_kind(&out.join("runs"), &records);
    assert_eq!(new_records.len(), 20);
    assert!(again.is_empty(), "the second run computed {again:?}");
    let after = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let figures = |s: &str| -> Vec<String> {
        // Run, graph, input, point, the 4 parameter columns and the 3 figures; the times and
        // the record differ between runs.
        s.lines()
            .map(|l| l.split(',').take(4 + 4 + 3).collect::<Vec<_>>().join(","))
            .collect()
    };
    assert_eq!(
        figures(&after),
        figures(&String::from_utf8(before).unwrap())
    );
}
