//! The small stroke benchmark as the floor tests use it: `relievo bench-strokes --count 2
//! -q` (samples 0 and 1 of each set at 256 px) for chosen graphs, and the check that each
//! set's mIoU and F1@0.5 stay at or above a floor.

use std::path::Path;
use std::process::Command;

/// Runs `relievo` (`bin`) `bench-strokes --count 2 -q` with each of `graphs` (paths relative
/// to the repository) into `out`, on the cache `cache`. Returns the printed table and
/// `results_256.json`. Panics with the output when the command fails.
pub fn run_small(
    bin: &str,
    graphs: &[&str],
    out: &Path,
    cache: &Path,
) -> (String, serde_json::Value) {
    let mut cmd = Command::new(bin);
    cmd.args(["bench-strokes", "--count", "2", "-q"]);
    for g in graphs {
        cmd.args(["--graph", g]);
    }
    let o = cmd
        .arg("--out")
        .arg(out)
        .arg("--cache")
        .arg(cache)
        .current_dir(super::repo())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let json =
        serde_json::from_slice(&std::fs::read(out.join("results_256.json")).unwrap()).unwrap();
    (stdout, json)
}

/// Asserts that `graph`'s row of every set in `floors` (set, mIoU floor, F1@0.5 floor) in a
/// `results_<size>.json` summary reaches both floors and has no failed sample.
pub fn assert_floors(
    json: &serde_json::Value,
    graph: &str,
    floors: &[(&str, f64, f64)],
    table: &str,
) {
    let rows = json["summary"].as_array().unwrap();
    for &(set, miou, f1) in floors {
        let row = rows
            .iter()
            .find(|r| r["set"] == set && r["graph"] == graph)
            .unwrap_or_else(|| panic!("no {graph} row for {set}\n{table}"));
        let (m, f) = (row["miou"].as_f64().unwrap(), row["f1"].as_f64().unwrap());
        assert!(
            m >= miou && f >= f1,
            "{graph} on {set}: mIoU {m:.3} (floor {miou:.3}), F1 {f:.3} (floor {f1:.3})\n{table}"
        );
        assert_eq!(
            row["failed"], 0,
            "{graph} on {set}: failed samples\n{table}"
        );
    }
}
