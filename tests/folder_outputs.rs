//! Output folders are replaced as a whole (no stale files of an earlier, larger output), what
//! killed runs left beside outputs is removed by the next run, and a graph may not write into a
//! folder another node owns.

mod common;
use common::Harness;
use std::path::Path;

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn folder_graph(n: f64) -> String {
    format!(
        r#"Graph(nodes: {{
            "n": (kind: "test.source", params: (value: {n:?})),
            "folder": (kind: "test.write_dir", params: (dir: "out/set"), inputs: {{"x": "n.y"}}),
        }})"#
    )
}

#[test]
fn a_smaller_output_leaves_no_stale_files() {
    let h = Harness::new();
    assert!(h.run(&folder_graph(5.0)).ok());
    assert_eq!(names(&h.path().join("out/set")).len(), 6);
    assert!(h.run(&folder_graph(2.0)).ok());
    assert_eq!(
        names(&h.path().join("out/set")),
        ["f_0.txt", "f_1.txt", "manifest.txt"]
    );
    // Back to five: a cache hit, and the folder is restored whole from the cache.
    let r = h.run(&folder_graph(5.0));
    assert_eq!(r.computed(), Vec::<&str>::new());
    assert_eq!(r.node("folder").unwrap().restored, 1);
    assert_eq!(names(&h.path().join("out/set")).len(), 6);
    // A file dropped into the folder by hand is gone after the next run.
    std::fs::write(h.path().join("out/set/stray.txt"), b"x").unwrap();
    let r = h.run(&folder_graph(5.0));
    assert_eq!(r.node("folder").unwrap().restored, 1);
    assert!(!h.path().join("out/set/stray.txt").exists());
    // Nothing but the folder is left beside it.
    assert_eq!(names(&h.path().join("out")), ["set"]);
}

#[test]
fn strokes_save_replaces_the_folder_of_a_larger_set() {
    use relievo_nodes_strokes::folder::{load_folder, save_folder_fs};
    let h = Harness::new();
    // A stroke set of three strokes to load, saved by the graph, then one of one stroke.
    let set = |ids: &[u32]| {
        let (w, h) = (6u32, 4u32);
        let labels: Vec<u32> = (0..w * h)
            .map(|i| ids.get(i as usize % 4).copied().unwrap_or(0))
            .collect();
        relievo_types::StrokeSet {
            width: w,
            height: h,
            strokes: ids
                .iter()
                .map(|&id| relievo_types::Stroke {
                    id,
                    layer: 0,
                    color: [10 * id as u8, 0, 0],
                    bbox: [0, 0, w, h],
                    alpha: labels
                        .iter()
                        .map(|&l| if l == id { 1.0 } else { 0.0 })
                        .collect(),
                })
                .collect(),
            labels,
            painting: relievo_types::Image::filled(6, 4, 3, 0.25),
        }
    };
    let src = r#"Graph(nodes: {
        "in": (kind: "strokes.load", params: (dir: "in")),
        "save_strokes": (kind: "strokes.save", params: (dir: "out/strokes"), inputs: {"strokes": "in.strokes"}),
    })"#;
    save_folder_fs(&set(&[1, 2, 3]), &h.path().join("in")).unwrap();
    assert!(h.run(src).ok());
    assert!(h.path().join("out/strokes/stroke_00003.png").is_file());
    std::fs::remove_dir_all(h.path().join("in")).unwrap();
    save_folder_fs(&set(&[1]), &h.path().join("in")).unwrap();
    assert!(h.run(src).ok());
    let out = h.path().join("out/strokes");
    assert!(!out.join("stroke_00002.png").exists());
    assert!(!out.join("stroke_00003.png").exists());
    assert_eq!(load_folder(&out).unwrap().strokes.len(), 1);
    assert_eq!(names(&out), names(&h.path().join("in")));
}

#[test]
fn temp_files_of_dead_processes_are_removed_by_the_next_run() {
    if !Path::new("/proc/self").exists() {
        return; // pids are checked on Linux only
    }
    let h = Harness::new();
    let src = r#"Graph(nodes: {
        "n": (kind: "test.source", params: (value: 1.0)),
        "file": (kind: "test.write", params: (path: "out/v.txt"), inputs: {"x": "n.y"}),
        "folder": (kind: "test.write_dir", params: (dir: "out/set"), inputs: {"x": "n.y"}),
    })"#;
    assert!(h.run(src).ok());
    let out = h.path().join("out");
    // What a run killed mid-write leaves: a temp file and a temp folder (pid above Linux's
    // largest, so no such process), and one of a live process (this one).
    let dead_file = out.join(".tmp-4194305-0-17");
    let dead_dir = out.join(".tmp-4194305-1-17");
    let live = out.join(format!(".tmp-{}-9-17", std::process::id()));
    std::fs::write(&dead_file, b"half a png").unwrap();
    std::fs::create_dir(&dead_dir).unwrap();
    std::fs::write(dead_dir.join("f_0.txt"), b"half").unwrap();
    std::fs::write(&live, b"being written").unwrap();
    let r = h.run(src);
    assert_eq!(
        r.computed(),
        Vec::<&str>::new(),
        "all hits, and still swept"
    );
    assert!(!dead_file.exists());
    assert!(!dead_dir.exists());
    assert!(live.exists(), "a live writer's temp file is kept");
}

#[test]
fn writing_into_a_folder_another_node_replaces_is_a_check_error() {
    let h = Harness::new();
    let errs = h
        .load(
            r#"Graph(nodes: {
        "n": (kind: "test.source"),
        "folder": (kind: "test.write_dir", params: (dir: "out/layers"), inputs: {"x": "n.y"}),
        "inside": (kind: "test.write", params: (path: "out/./layers/recomposite.png"), inputs: {"x": "n.y"}),
        "twice": (kind: "test.write", params: (path: "out/x/../v.txt"), inputs: {"x": "n.y"}),
        "again": (kind: "test.write", params: (path: "out/v.txt"), inputs: {"x": "n.y"}),
    })"#,
        )
        .unwrap_err();
    let text: Vec<String> = errs.iter().map(ToString::to_string).collect();
    assert_eq!(errs.len(), 2, "{text:#?}");
    assert!(
        text[0].contains("node `inside`")
            && text[0].contains("inside the folder out/layers, which node `folder` replaces"),
        "{}",
        text[0]
    );
    assert!(text[0].starts_with("test.ron:4:"), "{}", text[0]);
    assert!(
        text[1].contains("node `again`") && text[1].contains("which node `twice` writes too"),
        "{}",
        text[1]
    );
}
