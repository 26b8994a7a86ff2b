//! `graphs/lstroke.ron` as shipped on the small stroke benchmark (`relievo bench-strokes`, 2
//! samples per set at 256 px): its mIoU and F1@0.5 must stay at or above floors a few points
//! under what was measured (README, "Stroke benchmark"), so a regression of LStroke's palette,
//! layers, seeds, growth or crossing split fails here. Beside `tests/bench_strokes.rs`, which
//! holds the baseline's floors and the benchmark's own behaviour.

mod common;
use common::repo;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_relievo");

/// Floors (mIoU, F1@0.5) of `graphs/lstroke.ron` on samples 0 and 1 of each set at 256 px,
/// about 4 points under what was measured (0.918 / 0.906, 0.722 / 0.781, 0.283 / 0.154;
/// the similar-palette set, 0.009 / 0.004, has no floor worth the name: LStroke's convex-hull
/// palette cannot tell a narrow ramp's colours apart, see the README).
const LSTROKE_FLOORS: [(&str, f64, f64); 3] = [
    ("calligraphy_distinct", 0.88, 0.86),
    ("calligraphy_one_ink", 0.68, 0.74),
    ("painted_distinct", 0.24, 0.11),
];

#[test]
fn lstroke_stays_above_its_floors_on_the_small_benchmark() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("bench");
    let o = Command::new(BIN)
        .args([
            "bench-strokes",
            "--count",
            "2",
            "--graph",
            "graphs/lstroke.ron",
            "-q",
        ])
        .arg("--out")
        .arg(&out)
        .arg("--cache")
        .arg(tmp.path().join("cache"))
        .current_dir(repo())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("results_256.json")).unwrap()).unwrap();
    let rows = json["summary"].as_array().unwrap();
    let row = |set: &str| {
        rows.iter()
            .find(|r| r["set"] == set && r["graph"] == "lstroke")
            .unwrap_or_else(|| panic!("no row for {set}"))
    };
    for (set, miou, f1) in LSTROKE_FLOORS {
        let r = row(set);
        let (m, f) = (r["miou"].as_f64().unwrap(), r["f1"].as_f64().unwrap());
        assert!(
            m >= miou && f >= f1,
            "{set}: mIoU {m:.3} (floor {miou}), F1 {f:.3} (floor {f1})\n{stdout}"
        );
        assert_eq!(r["failed"], 0, "{set}");
    }
    assert_eq!(row("painted_similar")["failed"], 0);
}
