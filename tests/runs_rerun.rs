//! Run records you can use: `relievo runs` lists them, `runs show` shows one, `runs diff`
//! names the parameters, overrides and outputs that differ, and `relievo rerun RECORD`
//! recomputes every node on a fresh cache and reproduces the outputs byte for byte.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_relievo");

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn relievo(args: &[String]) -> Output {
    Command::new(BIN).args(args).output().unwrap()
}

fn ok(args: &[String]) -> String {
    let o = relievo(args);
    assert!(
        o.status.success(),
        "relievo {args:?}:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Every file under `dir` → its bytes.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_file() {
            out.insert(
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            );
        }
    }
    out
}

#[test]
fn list_show_diff_and_rerun_byte_for_byte() {
    let tmp = tempfile::tempdir().unwrap();
    let graph = tmp.path().join("baseline.ron");
    std::fs::copy(repo().join("graphs/baseline.ron"), &graph).unwrap();
    let painting = repo().join("tests/fixtures/sweep/sunflowers_48.png");
    let strokes = tmp.path().join("strokes");
    let runs = tmp.path().join(".relievo/runs");
    let run = |extra: &[&str]| {
        let mut a: Vec<String> = vec!["run".into(), "-q".into(), graph.display().to_string()];
        a.push(format!(
            "--set=painting.path={:?}",
            painting.display().to_string()
        ));
        a.push(format!(
            "--set=save_strokes.dir={:?}",
            strokes.display().to_string()
        ));
        a.extend(extra.iter().map(|s| (*s).to_string()));
        ok(&a);
    };
    run(&[]);
    let saved = files(&strokes);
    assert!(saved.contains_key("manifest.json") && saved.len() > 3);
    run(&["--set=strokes.k=4"]);

    let dir = format!("--dir={}", runs.display());
    let list = ok(&["runs".into(), dir.clone()]);
    let ids: Vec<String> = {
        let mut v: Vec<String> = std::fs::read_dir(&runs)
            .unwrap()
            .flatten()
            .map(|e| e.path().file_stem().unwrap().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    assert_eq!(ids.len(), 2);
    for id in &ids {
        assert!(list.contains(id.as_str()), "{list}");
    }

    let show = ok(&["runs".into(), "show".into(), ids[0].clone(), dir.clone()]);
    for node in ["painting", "strokes", "save_strokes", "baseline.kmeans_cc"] {
        assert!(show.contains(node), "{show}");
    }

    // The diff names the override, the parameter and the outputs that changed.
    let o = relievo(&[
        "runs".into(),
        "diff".into(),
        ids[0].clone(),
        ids[1].clone(),
        dir.clone(),
    ]);
    assert_eq!(o.status.code(), Some(1), "differing records exit 1");
    let diff = String::from_utf8_lossy(&o.stdout);
    assert!(diff.contains("--set only in B: strokes.k=4"), "{diff}");
    assert!(diff.contains("node `strokes`: param k: 6 → 4"), "{diff}");
    assert!(
        diff.contains("node `strokes`: output strokes differs"),
        "{diff}"
    );
    assert!(
        !diff.contains("node `painting`"),
        "the painting did not change: {diff}"
    );
    let same = relievo(&[
        "runs".into(),
        "diff".into(),
        ids[0].clone(),
        ids[0].clone(),
        dir.clone(),
    ]);
    assert_eq!(same.status.code(), Some(0));

    // Rerun the first record on a fresh cache: every node computed again, every output as
    // recorded, the stroke folder byte-identical to the first run's.
    std::fs::remove_dir_all(&strokes).unwrap();
    let out = ok(&["rerun".into(), ids[0].clone(), dir.clone()]);
    assert!(
        out.contains("3 nodes computed") && out.contains(" 0 differ"),
        "{out}"
    );
    assert_eq!(
        files(&strokes),
        saved,
        "the rerun's files differ from the first run's"
    );
}
