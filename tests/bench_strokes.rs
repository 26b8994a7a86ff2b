//! `relievo bench-strokes` end to end, small: 2 samples per set at 256 px, the baseline graph.
//! Its figures must stay at or above floors a few points under what was measured (README,
//! "Stroke benchmark"), so a regression in the sets, the scoring or the baseline fails here.

mod common;
use common::repo;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_relievo");

/// Floors (mIoU, F1@0.5) of `graphs/baseline.ron` on samples 0 and 1 of each set at 256 px,
/// 3–4 points under what was measured (FORMAT 3, strokes blended in sRGB values: 0.814 / 0.597,
/// 0.611 / 0.353, 0.226 / 0.190, 0.156 / 0.086).
const BASELINE_FLOORS: [(&str, f64, f64); 4] = [
    ("calligraphy_distinct", 0.78, 0.56),
    ("calligraphy_one_ink", 0.57, 0.32),
    ("painted_distinct", 0.19, 0.16),
    ("painted_similar", 0.12, 0.06),
];

#[test]
fn small_benchmark_scores_the_baseline_and_reruns_from_cache() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("bench");
    let run = || {
        Command::new(BIN)
            .args([
                "bench-strokes",
                "--count",
                "2",
                "--graph",
                "graphs/baseline.ron",
                "-q",
            ])
            .arg("--out")
            .arg(&out)
            .arg("--cache")
            .arg(tmp.path().join("cache"))
            .current_dir(repo())
            .output()
            .unwrap()
    };
    let o = run();
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        stdout.contains("| calligraphy, strokes in 3–5 distinct colours | baseline | 2 |"),
        "{stdout}"
    );
    for f in ["results_256.md", "results_256.csv", "results_256.json"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    for set in [
        "calligraphy_distinct",
        "calligraphy_one_ink",
        "painted_distinct",
        "painted_similar",
    ] {
        assert!(out.join(format!("sheets/{set}_256.png")).is_file(), "{set}");
    }
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("results_256.json")).unwrap()).unwrap();
    assert_eq!(json["regions"], "amodal");
    common::bench::assert_floors(&json, "baseline", &BASELINE_FLOORS, &stdout);

    // A second run builds no sample and recomputes no node: every sample folder and every
    // prediction keeps its bytes and times.
    let info = out.join("sets/painted_similar_256/sample_0001/sample.json");
    let pred = out.join("pred/baseline/painted_similar_256/sample_0001/manifest.json");
    let stamp = |p: &std::path::Path| std::fs::metadata(p).unwrap().modified().unwrap();
    let (t_info, t_pred) = (stamp(&info), stamp(&pred));
    let o = run();
    assert!(o.status.success());
    assert_eq!(String::from_utf8_lossy(&o.stdout), stdout, "same table");
    assert_eq!((stamp(&info), stamp(&pred)), (t_info, t_pred));
}
