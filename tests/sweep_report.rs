//! `relievo sweep sweeps/lstroke_vs_dstroke.ron` then `relievo report`: the table holds all
//! three methods, scored; the page opens from disk in headless Chromium (Debian's, driven
//! over the DevTools protocol by puppeteer-core: `tests/sweep_report/check.cjs`; `.ci/run`
//! installs both) with no console errors, no failed request, no broken image, a screenshot
//! that is not blank, and a table that sorts.
//!
//! The shipped sweep runs as written except for its stroke benchmark sets: one sample per
//! set at 64 px (instead of four at 256), in a temp folder, so the 12 runs take seconds.
//!
//! Needs `node`, `chromium` and puppeteer-core (in `$RELIEVO_NPM` or `~/.relievo-npm`) for the
//! browser half; where one is missing that half says so and passes, except under `CI=true`,
//! where it fails.

mod common;
use common::browser::{chromium, on_path, puppeteer};
use common::repo;
use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_relievo");

fn relievo(args: &[&str], extra: &[&Path]) -> String {
    let o = Command::new(BIN).args(args).args(extra).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "relievo {args:?} failed:\n{err}");
    err
}

/// The shipped sweep with absolute graph paths and small sets in `dir`.
fn sweep_file(dir: &Path) -> PathBuf {
    let src = std::fs::read_to_string(repo().join("sweeps/lstroke_vs_dstroke.ron")).unwrap();
    let sets = dir.join("sets");
    for s in [
        "\"../graphs/",
        "\"../out/sweeps/stroke_sets",
        "count: 4, size: 256",
        "*_256/",
    ] {
        assert!(src.contains(s), "the shipped sweep changed: no {s}");
    }
    let src = src
        .replace(
            "\"../graphs/",
            &format!("\"{}/", repo().join("graphs").display()),
        )
        .replace(
            "\"../out/sweeps/stroke_sets",
            &format!("\"{}", sets.display()),
        )
        .replace("count: 4, size: 256", "count: 1, size: 64")
        .replace("*_256/", "*_64/");
    let path = dir.join("lstroke_vs_dstroke.ron");
    std::fs::write(&path, src).unwrap();
    path
}

#[test]
fn report_of_the_three_methods_renders_in_chromium() {
    let tmp = tempfile::tempdir().unwrap();
    let file = sweep_file(tmp.path());
    let out = tmp.path().join("out");
    let cache = tmp.path().join("cache");
    relievo(
        &["sweep", "-q", "--out"],
        &[&out, Path::new("--cache"), &cache, &file],
    );
    relievo(&["report"], &[&out]);

    // All three methods, each scored on every sample (4 sets × 1 sample).
    let results: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("results.json")).unwrap()).unwrap();
    let rows = results["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 12);
    for g in ["lstroke", "dstroke", "baseline"] {
        let mine: Vec<_> = rows.iter().filter(|r| r["graph"] == g).collect();
        assert_eq!(mine.len(), 4, "{g}");
        for r in mine {
            assert_eq!(r["status"], "ok", "{r}");
            for m in ["mean_iou", "f1_at_05", "valid_rate", "detection_rate"] {
                let v = r["metrics"][m].as_f64().unwrap();
                assert!((0.0..=1.0).contains(&v), "{g} {m} = {v}");
            }
            assert!(r["metrics"]["n_true"].as_f64().unwrap() >= 1.0);
            assert!(!r["images"].as_array().unwrap().is_empty(), "{r}");
        }
    }
    let html = std::fs::read_to_string(out.join("report/index.html")).unwrap();
    for g in ["lstroke", "dstroke", "baseline"] {
        assert!(
            html.contains(&format!("<tr><td>{g}</td>")),
            "summary row of {g}"
        );
    }
    assert!(html.contains("bars_mean_iou.svg") && out.join("report/bars_mean_iou.svg").is_file());
    // No network: nothing but relative links and inline data.
    assert!(
        !html.contains("http://") && !html.contains("https://"),
        "the page reaches out"
    );

    let ci = std::env::var("CI").is_ok_and(|v| v == "true");
    let (Some(node), Some(chromium), Some(pptr)) = (on_path("node"), chromium(), puppeteer())
    else {
        assert!(
            !ci,
            "CI=true but node, chromium or puppeteer-core is missing"
        );
        eprintln!("skipped the browser check: node, chromium or puppeteer-core missing");
        return;
    };
    let shot = tmp.path().join("report.png");
    let url = format!("file://{}", out.join("report/index.html").display());
    let o = Command::new(node)
        .arg(repo().join("tests/sweep_report/check.cjs"))
        .arg(&url)
        .arg(&shot)
        .env("PUPPETEER_CORE", &pptr)
        .env("CHROMIUM", &chromium)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    let line = stdout
        .lines()
        .find_map(|l| l.strip_prefix("RESULT "))
        .unwrap_or_else(|| {
            panic!(
                "no result:\n{stdout}\n{}",
                String::from_utf8_lossy(&o.stderr)
            )
        });
    let r: serde_json::Value = serde_json::from_str(line).unwrap();
    assert!(r.get("fatal").is_none(), "{r}");
    assert_eq!(r["console"], serde_json::json!([]), "console errors: {r}");
    assert_eq!(r["pageErrors"], serde_json::json!([]), "{r}");
    assert_eq!(r["failedRequests"], serde_json::json!([]), "{r}");
    assert_eq!(r["brokenImages"], serde_json::json!([]), "{r}");
    assert!(r["images"].as_u64().unwrap() >= 12 + 2, "{r}");
    assert_eq!(r["rows"], 12, "{r}");
    assert!(r["plots"].as_u64().unwrap() >= 2, "{r}");
    assert_eq!(
        r["graphs"],
        serde_json::json!(["lstroke", "dstroke", "baseline"]),
        "{r}"
    );
    assert_eq!(r["sorted"], true, "{r}");

    // The screenshot is not blank: many distinct colours, not one background.
    let img = relievo_nodes_image::io::load(&shot, &Default::default()).unwrap();
    let mut colours = std::collections::BTreeSet::new();
    for px in img.as_slice().chunks(img.channels()) {
        colours.insert(px.iter().map(|v| (v * 255.0) as u8).collect::<Vec<_>>());
    }
    assert!(
        colours.len() > 50,
        "the screenshot looks blank ({} colours)",
        colours.len()
    );
}
