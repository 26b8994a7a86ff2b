//! `relievo studio` in a real headless browser: Debian's Chromium driven over the DevTools
//! protocol by puppeteer-core (`tests/studio/browser.cjs`; `.ci/run` installs both). The page
//! loads with the graph, a parameter changed through its control is written into the graph
//! file (only that value) and re-runs what is stale, the preview changes; cues placed, moved
//! and deleted on the stroke overlay are written to the cue file and change the relief; no
//! console errors. Raw HTTP checks: 403 without the token, with a wrong one, from a foreign
//! `Host`, for a POST with the token only in the URL, and for any `..` in a request.
//!
//! Needs `node`, `chromium` and puppeteer-core (in `$RELIEVO_NPM` or `~/.relievo-npm`); where
//! one is missing the test says so and passes, except under `CI=true`, where it fails.

mod common;
use common::browser::{chromium, on_path, puppeteer};
use common::repo;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// Stops the studio by its pid when the test ends, however it ends.
struct Studio(Child);
impl Drop for Studio {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn copy(from: &Path, to: &Path) {
    std::fs::create_dir_all(to.parent().unwrap()).unwrap();
    std::fs::copy(from, to).unwrap_or_else(|e| panic!("{}: {e}", from.display()));
}

/// One raw HTTP/1.1 request (no client library: `..` must reach the server unnormalised).
fn raw(port: u16, request: &str) -> (u16, String) {
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    s.write_all(request.as_bytes()).unwrap();
    let mut buf = Vec::new();
    let _ = s.read_to_end(&mut buf);
    let text = String::from_utf8_lossy(&buf).into_owned();
    let code = text
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    (code, text)
}

fn get(port: u16, target: &str, extra: &str) -> (u16, String) {
    raw(
        port,
        &format!(
            "GET {target} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n{extra}Connection: close\r\n\r\n"
        ),
    )
}

/// A pixel deep inside a stroke (its 7×7 neighbourhood on the same stroke), at least `gap`
/// pixels from every point in `avoid` and not on a stroke in `not`.
fn stroke_pixel(
    set: &relievo_types::StrokeSet,
    avoid: &[(i64, i64)],
    not: &[u32],
    gap: i64,
) -> (i64, i64, u32) {
    let (w, h) = (i64::from(set.width), i64::from(set.height));
    let at = |x: i64, y: i64| set.labels[(y * w + x) as usize];
    for y in 3..h - 3 {
        for x in 3..w - 3 {
            let l = at(x, y);
            if l == 0 || not.contains(&l) {
                continue;
            }
            let far = avoid
                .iter()
                .all(|&(ax, ay)| (ax - x).abs().max((ay - y).abs()) >= gap);
            let inside = (-3..=3).all(|dy| (-3..=3).all(|dx| at(x + dx, y + dy) == l));
            if far && inside {
                return (x, y, l);
            }
        }
    }
    panic!("no stroke pixel far from the cues");
}

#[test]
fn studio_edits_parameters_and_cues_in_a_headless_browser() {
    let (node, chromium, pptr) = (on_path("node"), chromium(), puppeteer());
    let (Some(node), Some(chromium), Some(pptr)) = (node, chromium, pptr) else {
        let msg =
            "studio browser test needs node, chromium and puppeteer-core (.ci/run installs them)";
        assert!(std::env::var("CI").as_deref() != Ok("true"), "{msg}");
        eprintln!("skipped: {msg}");
        return;
    };

    // The demo graph with its cue file and painting, in a folder of its own.
    let t = tempfile::tempdir().unwrap();
    let root = t.path();
    copy(
        &repo().join("graphs/relief_cues_demo.ron"),
        &root.join("graphs/relief_cues_demo.ron"),
    );
    copy(
        &repo().join("graphs/cues/relief_cues.ron"),
        &root.join("graphs/cues/relief_cues.ron"),
    );
    copy(
        &repo().join("data/paintings/irises_small.png"),
        &root.join("data/paintings/irises_small.png"),
    );
    let graph_path = root.join("graphs/relief_cues_demo.ron");
    let cue_path = root.join("graphs/cues/relief_cues.ron");
    let graph_before = std::fs::read_to_string(&graph_path).unwrap();
    let cues_before = std::fs::read_to_string(&cue_path).unwrap();

    let mut child = Command::new(env!("CARGO_BIN_EXE_relievo"))
        .args([
            "studio",
            "graphs/relief_cues_demo.ron",
            "--port",
            "0",
            "--jobs",
            "2",
        ])
        .env_remove("RELIEVO_CACHE")
        .current_dir(root)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stdout = child.stdout.take().unwrap();
    let stderr = child.stderr.take().unwrap();
    let studio = Studio(child);
    let (tx, rx) = mpsc::channel::<String>();
    let tx2 = tx.clone();
    std::thread::spawn(move || {
        for l in BufReader::new(stdout).lines().map_while(Result::ok) {
            let _ = tx.send(l);
        }
    });
    std::thread::spawn(move || {
        for l in BufReader::new(stderr).lines().map_while(Result::ok) {
            let _ = tx2.send(l);
        }
    });
    // The URL, then the first pass.
    let mut url = None;
    let mut log = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(300);
    while url.is_none() || !log.iter().any(|l: &String| l.starts_with("pass 1:")) {
        let left = deadline.saturating_duration_since(Instant::now());
        let line = rx
            .recv_timeout(left)
            .unwrap_or_else(|_| panic!("studio did not start: {log:#?}"));
        if let Some(u) = line.strip_prefix("relievo studio: ") {
            url = Some(u.to_string());
        }
        log.push(line);
    }
    let url = url.unwrap();
    assert!(url.starts_with("http://127.0.0.1:"), "{url}");
    let port: u16 = url[17..].split('/').next().unwrap().parse().unwrap();
    let token = url.split("token=").nth(1).unwrap().to_string();
    assert!(token.len() >= 32, "{token}");
    assert!(
        log.iter()
            .any(|l| l.starts_with("pass 1:") && l.contains(" 0 failed")),
        "{log:#?}"
    );

    // Token and traversal, as raw requests.
    let auth = format!("X-Relievo-Token: {token}\r\n");
    assert_eq!(get(port, "/", "").0, 403);
    assert_eq!(get(port, "/api/graph", "").0, 403);
    assert_eq!(get(port, "/?token=0123", "").0, 403);
    assert_eq!(get(port, "/api/graph", &auth).0, 200);
    let (code, page) = get(port, &format!("/?token={token}"), "");
    assert_eq!(code, 200);
    assert!(
        page.contains("relievo studio") && page.contains("Set-Cookie"),
        "{page}"
    );
    let foreign = raw(
        port,
        &format!(
            "GET /?token={token} HTTP/1.1\r\nHost: evil.example:{port}\r\nConnection: close\r\n\r\n"
        ),
    );
    assert_eq!(foreign.0, 403);
    for target in [
        format!("/static/../../graphs/relief_cues_demo.ron?token={token}"),
        format!("/%2e%2e/graphs/relief_cues_demo.ron?token={token}"),
        format!(
            "/api/file?node=save_strokes&param=dir&name=..%2F..%2Fgraphs%2Frelief_cues_demo.ron&token={token}"
        ),
    ] {
        let (code, body) = get(port, &target, "");
        assert_eq!(code, 403, "{target}: {body}");
        assert!(!body.contains("Graph("), "{target} leaked the file");
    }
    // A file that is not a declared output is not served, even by a plain name.
    assert_eq!(
        get(
            port,
            &format!("/api/file?node=save_strokes&param=dir&name=.hidden&token={token}"),
            ""
        )
        .0,
        403
    );
    let body = r#"{"node":"relief","param":"depth_mm","value":"9"}"#;
    let (code, _) = raw(
        port,
        &format!(
            "POST /api/param?token={token} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
            body.len()
        ),
    );
    assert_eq!(code, 403, "a POST needs the token in its header");
    assert_eq!(std::fs::read_to_string(&graph_path).unwrap(), graph_before);

    // Cue positions on strokes, away from the cues the file has.
    let strokes =
        relievo_nodes_strokes::load_folder(&root.join("out/relief_cues/strokes")).unwrap();
    let existing = [(30, 50), (36, 50), (80, 40), (60, 120)];
    let (sx, sy, sl) = stroke_pixel(&strokes, &existing, &[], 10);
    let mut avoid = existing.to_vec();
    avoid.push((sx, sy));
    let (cx, cy, _) = stroke_pixel(&strokes, &avoid, &[sl], 10);

    let preview = root.join("out/relief_cues/preview.png");
    let height = root.join("out/relief_cues/height.png");
    let preview_before = std::fs::read(&preview).unwrap();
    let height_before = std::fs::read(&height).unwrap();

    let shots = std::env::var("STUDIO_SCREENSHOTS").ok();
    let mut cmd = Command::new(node);
    cmd.arg(repo().join("tests/studio/browser.cjs"))
        .arg(&url)
        .env("PUPPETEER_CORE", &pptr)
        .env("CHROMIUM", &chromium)
        .env("CUE_SLOPE", format!("{sx},{sy}"))
        .env("CUE_CURV", format!("{cx},{cy}"));
    if let Some(s) = &shots {
        cmd.arg(s);
    }
    let out = cmd.output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let studio_log: Vec<String> = rx.try_iter().collect();
    let result = stdout
        .lines()
        .find_map(|l| l.strip_prefix("RESULT "))
        .unwrap_or_else(|| panic!("no result from the browser\n{stdout}\n{stderr}"));
    let r: serde_json::Value = serde_json::from_str(result).unwrap();
    eprintln!("browser: {}", serde_json::to_string_pretty(&r).unwrap());
    eprintln!("studio: {studio_log:#?}");
    assert!(
        out.status.success() && r.get("error").is_none(),
        "{r:#}\n{stderr}"
    );
    let s = &r["steps"];

    // The page drew every node and the relief.compose panel.
    let ids: Vec<&str> = s["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|v| v.as_str())
        .collect();
    for id in [
        "synth",
        "inflation",
        "relief",
        "mesh",
        "glb",
        "save_preview",
        "save_strokes",
    ] {
        assert!(ids.contains(&id), "{id} missing from the diagram: {ids:?}");
    }
    assert_eq!(s["panelKind"], "relief.compose");
    assert_eq!(s["depthBefore"], "8");
    assert_eq!(s["depthAfter"], "12");
    // Only that value changed in the graph file.
    let graph_after = std::fs::read_to_string(&graph_path).unwrap();
    assert_eq!(
        graph_after,
        graph_before.replacen("params: (depth_mm: 8,", "params: (depth_mm: 12,", 1)
    );
    assert_ne!(graph_after, graph_before);
    assert_eq!(
        s["previewChanged"], true,
        "the preview image changed on the page"
    );
    assert_ne!(std::fs::read(&preview).unwrap(), preview_before);
    // The refused value came back as `relievo check`'s located error.
    let bad = s["badValueError"].as_str().unwrap();
    assert!(
        bad.contains("relief_cues_demo.ron:") && bad.contains("depth_mm"),
        "{bad}"
    );

    // Cues: the slope cue placed at the drag's start with an upward slope, then moved by a
    // pixel; the curvature cue at the click; both deleted at the end.
    let slopes = |k: &str| s[k]["slopes"].as_array().unwrap().clone();
    let curvs = |k: &str| s[k]["curvatures"].as_array().unwrap().clone();
    assert_eq!(slopes("cuesBefore").len(), 2);
    let added = slopes("cuesAdded");
    assert_eq!(added.len(), 3);
    let new = &added[2];
    assert_eq!(
        (new["x"].as_i64(), new["y"].as_i64()),
        (Some(sx), Some(sy)),
        "{new}"
    );
    let slope = new["slope"].as_array().unwrap();
    assert!(
        slope[1].as_f64().unwrap() < -0.1 && slope[0].as_f64().unwrap().abs() < 0.05,
        "{new}"
    );
    assert_eq!(
        s["heightChanged"], true,
        "the slope cue changed the height map"
    );
    assert_eq!(s["reliefReloaded"], true);
    let moved = &slopes("cuesMoved")[2];
    assert_eq!(
        (moved["x"].as_i64(), moved["y"].as_i64()),
        (Some(sx + 1), Some(sy + 1))
    );
    let curved = curvs("cuesCurved");
    assert_eq!(curved.len(), 3);
    assert_eq!(
        (curved[2]["x"].as_i64(), curved[2]["y"].as_i64()),
        (Some(cx), Some(cy))
    );
    assert_eq!(
        s["inflateAfterCurvature"]["state"], "computed",
        "{}",
        s["inflateAfterCurvature"]
    );
    assert_eq!(slopes("cuesAfter"), slopes("cuesBefore"));
    assert_eq!(curvs("cuesAfter"), curvs("cuesBefore"));
    assert_eq!(
        s["inflateFinal"]["state"], "computed",
        "{}",
        s["inflateFinal"]
    );
    // The cue file kept its comments and holds the original cues again.
    let cues_after = std::fs::read_to_string(&cue_path).unwrap();
    let head: String = cues_before
        .lines()
        .take_while(|l| l.starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n");
    assert!(cues_after.starts_with(&head), "{cues_after}");
    assert!(
        cues_after.contains("(x: 30, y: 50, slope: (0.6, 0)),"),
        "{cues_after}"
    );
    assert_ne!(
        std::fs::read(&height).unwrap(),
        height_before,
        "depth_mm changed the heights"
    );

    // No console errors. The latency from an edit to the pictures shown is printed, not
    // asserted (speed is measured, never a timed test; see the README's Studio section).
    // The one refused edit (step 2's 422) is the only failed request Chromium logs.
    let errors: Vec<&str> = r["consoleErrors"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|e| e.as_str())
        .collect();
    let (refused, others): (Vec<&str>, Vec<&str>) =
        errors.iter().partition(|e| e.contains("status of 422"));
    assert_eq!(refused.len(), 1, "{errors:?}");
    assert!(others.is_empty(), "console errors: {others:?}");
    let timings = r["timings"].as_array().unwrap();
    assert!(timings.len() >= 6, "{timings:?}");
    for t in timings {
        let beyond = t["beyond_run_ms"].as_f64().unwrap();
        eprintln!(
            "edit → shown: {:>7.1} ms total, {:>7.1} ms run, {:>6.1} ms beyond the run ({})",
            t["total_ms"].as_f64().unwrap(),
            t["run_ms"].as_f64().unwrap(),
            beyond,
            t["what"]
        );
    }
    drop(studio);
}
