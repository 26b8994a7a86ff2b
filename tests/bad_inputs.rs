//! A corpus of bad inputs run through the real binary, `check` and `run`: broken and hostile
//! graph files, every node's parameters at and beyond their declared bounds, broken and hostile
//! images, and bad command lines. For every case: the exit code is 0, 1 or 2 (never a panic,
//! an abort or a signal), it finishes within 60 s, stderr stays small, and every failure names
//! the file or the node.

mod common;
#[path = "common/png.rs"]
mod png;

use common::repo;
use serde_json::Value as Json;
use std::io::Read;
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_relievo");
const LIMIT: Duration = Duration::from_secs(60);

/// What a case must end with.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Expect {
    /// Exit 0.
    Ok,
    /// Exit 1: a node failed (it must be named).
    NodeFails,
    /// Exit 2: bad input (the file, node or argument must be named).
    Refused,
    /// 0, 1 or 2.
    Any,
}

struct Case {
    name: String,
    args: Vec<String>,
    expect: Expect,
    /// Text the output must contain (the file, node or parameter named).
    names: Vec<String>,
}

fn case(name: &str, args: &[&str], expect: Expect, names: &[&str]) -> Case {
    Case {
        name: name.to_string(),
        args: args.iter().map(ToString::to_string).collect(),
        expect,
        names: names.iter().map(ToString::to_string).collect(),
    }
}

struct Outcome {
    code: Option<i32>,
    stdout: String,
    stderr: String,
    stderr_len: usize,
    wall: Duration,
    timed_out: bool,
}

fn run_case(dir: &Path, c: &Case) -> Outcome {
    let t0 = Instant::now();
    let mut child = Command::new(BIN)
        .args(&c.args)
        .current_dir(dir)
        .env_remove("RELIEVO_CACHE")
        .env_remove("RELIEVO_FAULT_SLOW_WRITE_MS")
        .env("RUST_BACKTRACE", "0")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn relievo");
    let read = |mut r: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut v = Vec::new();
            let _ = r.read_to_end(&mut v);
            v
        })
    };
    let out = read(Box::new(child.stdout.take().unwrap()));
    let err = read(Box::new(child.stderr.take().unwrap()));
    let mut timed_out = false;
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t0.elapsed() > LIMIT {
            timed_out = true;
            let _ = child.kill();
            break child.wait().unwrap();
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let stdout = out.join().unwrap();
    let stderr = err.join().unwrap();
    Outcome {
        code: status.code(),
        stdout: String::from_utf8_lossy(&stdout).into_owned(),
        stderr_len: stderr.len(),
        stderr: String::from_utf8_lossy(&stderr[..stderr.len().min(200_000)]).into_owned(),
        wall: t0.elapsed(),
        timed_out,
    }
}

/// Problems with one outcome (empty: it passed).
fn judge(c: &Case, o: &Outcome) -> Vec<String> {
    let mut bad = Vec::new();
    let all = format!("{}{}", o.stdout, o.stderr);
    if o.timed_out {
        bad.push(format!("ran past {} s", LIMIT.as_secs()));
    }
    match o.code {
        None => bad.push("killed by a signal (abort or crash)".into()),
        Some(c) if !(0..=2).contains(&c) => bad.push(format!("exit code {c}")),
        _ => {}
    }
    for sign in [
        "panicked",
        "overflowed its stack",
        "memory allocation of",
        "RUST_BACKTRACE",
    ] {
        if all.contains(sign) {
            bad.push(format!("output contains `{sign}`"));
        }
    }
    if o.stderr_len > 64 * 1024 {
        bad.push(format!("{} bytes on stderr", o.stderr_len));
    }
    let want = match c.expect {
        Expect::Ok => Some(0),
        Expect::NodeFails => Some(1),
        Expect::Refused => Some(2),
        Expect::Any => None,
    };
    if let (Some(w), Some(got)) = (want, o.code)
        && w != got
    {
        bad.push(format!("exit {got}, expected {w}"));
    }
    if o.code.is_some_and(|c| c != 0) {
        for n in &c.names {
            if !all.contains(n.as_str()) {
                bad.push(format!("the output does not name `{n}`"));
            }
        }
        if o.code == Some(1)
            && c.args.first().is_some_and(|a| a == "run")
            && !all.contains("FAILED")
        {
            bad.push("exit 1 without a FAILED node line".into());
        }
    }
    bad
}

/// Runs every case on two threads; panics listing every failure.
fn run_all(dir: &Path, cases: &[Case]) {
    let next = AtomicUsize::new(0);
    let failures = Mutex::new(Vec::new());
    let slowest = Mutex::new((Duration::ZERO, String::new()));
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(c) = cases.get(i) else { break };
                    let o = run_case(dir, c);
                    let bad = judge(c, &o);
                    {
                        let mut sl = slowest.lock().unwrap();
                        if o.wall > sl.0 {
                            *sl = (o.wall, c.name.clone());
                        }
                    }
                    if !bad.is_empty() {
                        let tail: String = o.stderr.chars().take(1500).collect();
                        failures.lock().unwrap().push(format!(
                            "[{}] relievo {}\n  {}\n  stderr: {tail}",
                            c.name,
                            c.args.join(" ").chars().take(200).collect::<String>(),
                            bad.join("; ")
                        ));
                    }
                }
            });
        }
    });
    let failures = failures.into_inner().unwrap();
    let (t, name) = slowest.into_inner().unwrap();
    eprintln!(
        "{} cases, {} failed; slowest {name} {:.1} s",
        cases.len(),
        failures.len(),
        t.as_secs_f64()
    );
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

/// The corpus folder: a tiny painting, broken and hostile images, a stroke-set folder.
fn corpus_dir() -> tempfile::TempDir {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    std::fs::copy(repo().join("tests/fixtures/tiny.png"), d.join("tiny.png")).unwrap();
    let good = std::fs::read(d.join("tiny.png")).unwrap();
    let img = |name: &str, bytes: &[u8]| std::fs::write(d.join("img").join(name), bytes).unwrap();
    std::fs::create_dir_all(d.join("img")).unwrap();
    img("truncated.png", &good[..good.len() / 2]);
    img("header_only.png", &good[..8]);
    img("empty.png", b"");
    img("text.png", b"this is not an image\n");
    img(
        "huge_declared.png",
        &png::png(100_000, 100_000, 2, 8, &[0; 300], None),
    );
    img(
        "wide_declared.png",
        &png::png(u32::MAX, 1, 0, 8, &[0; 16], None),
    );
    img("zero.png", &png::png(0, 0, 2, 8, &[], None));
    img("zero_width.png", &png::png(0, 5, 2, 8, &[], None));
    img("rgb16.png", &png::gradient(9, 7, 2, 16));
    img("rgba16.png", &png::gradient(9, 7, 6, 16));
    img("gray16.png", &png::gradient(9, 7, 0, 16));
    img("palette.png", &png::gradient(9, 7, 3, 8));
    img("gray_alpha.png", &png::gradient(9, 7, 4, 8));
    img("gray_alpha16.png", &png::gradient(9, 7, 4, 16));
    img("one_pixel.png", &png::gradient(1, 1, 2, 8));
    img("bad_crc.png", &{
        let mut b = png::gradient(9, 7, 2, 8);
        let n = b.len();
        b[n - 20] ^= 0xff;
        b
    });
    img("short_idat.png", &png::png(64, 64, 2, 8, &[7; 50], None));
    img(
        "bad_palette_index.png",
        &png::png(4, 4, 3, 8, &[200; 16], Some(&[1, 2, 3])),
    );
    img(
        "jpeg_truncated.jpg",
        b"\xff\xd8\xff\xe0\x00\x10JFIF\x00\x01",
    );
    std::fs::create_dir_all(d.join("img/a_directory.png")).unwrap();
    // A stroke set for nodes that take one.
    let (w, h) = (12u32, 8u32);
    let labels: Vec<u32> = (0..w * h).map(|i| if i % w < 6 { 1 } else { 2 }).collect();
    let set = relievo_types::StrokeSet {
        width: w,
        height: h,
        strokes: [1u32, 2]
            .iter()
            .map(|&id| relievo_types::Stroke {
                id,
                layer: id - 1,
                color: [40 * id as u8, 90, 20],
                bbox: [0, 0, w, h],
                alpha: labels
                    .iter()
                    .map(|&l| if l == id { 1.0 } else { 0.0 })
                    .collect(),
            })
            .collect(),
        labels,
        painting: relievo_types::Image::filled(w as usize, h as usize, 3, 0.4),
    };
    relievo_nodes_strokes::folder::save_folder_fs(&set, &d.join("strokes")).unwrap();
    std::fs::create_dir_all(d.join("broken_strokes")).unwrap();
    std::fs::write(d.join("broken_strokes/manifest.json"), b"{\"width\": 3,").unwrap();
    std::fs::create_dir_all(d.join("g")).unwrap();
    t
}

/// Writes graph text (or bytes) as `g/<name>.ron` and returns that path.
fn graph(dir: &Path, name: &str, text: impl AsRef<[u8]>) -> String {
    let p = format!("g/{name}.ron");
    std::fs::write(dir.join(&p), text).unwrap();
    p
}

const TINY: &str = r#"Graph(nodes: {
    "painting": (kind: "image.load", params: (path: "../tiny.png")),
    "small": (kind: "image.resize", params: (max_side: 6), inputs: {"image": "painting.image"}),
    "save": (kind: "image.save", params: (path: "../out/tiny/small.png"), inputs: {"image": "small.image"}),
})"#;

/// A one-node graph around `node` (a `"id": (kind: …)` entry) reading the tiny painting.
fn with_painting(node: &str) -> String {
    format!(
        "Graph(nodes: {{\n    \"painting\": (kind: \"image.load\", params: (path: \"../tiny.png\")),\n    {node},\n}})"
    )
}

fn load_image(path: &str) -> String {
    format!(
        "Graph(nodes: {{\n    \"img\": (kind: \"image.load\", params: (path: \"{path}\")),\n    \"save\": (kind: \"image.save\", params: (path: \"../out/img/{}.png\"), inputs: {{\"image\": \"img.image\"}}),\n}})",
        path.replace(['.', '/'], "_")
    )
}

/// Broken and hostile graph files: syntax, structure, references, parameters, images.
fn graph_cases(d: &Path) -> Vec<Case> {
    let mut cases = Vec::new();
    let mut both = |name: &str, text: Vec<u8>, expect: Expect, names: &[&str]| {
        let p = graph(d, name, &text);
        let mut n: Vec<&str> = names.to_vec();
        n.push(&p);
        let check_expect = if expect == Expect::NodeFails {
            Expect::Ok
        } else {
            expect
        };
        let check_names: Vec<&str> = if check_expect == Expect::Ok {
            vec![]
        } else {
            n.clone()
        };
        cases.push(case(
            &format!("{name} (check)"),
            &["check", &p],
            check_expect,
            &check_names,
        ));
        cases.push(case(
            &format!("{name} (run)"),
            &["run", &p, "--quiet", "--cache", "cache"],
            expect,
            &n,
        ));
    };
    use Expect::*;
    let s = |x: &str| x.as_bytes().to_vec();
    let deep = |open: &str, close: &str, n: usize| {
        format!(
            "Graph(nodes: {{\"a\": (kind: \"image.load\", params: (path: {}\"x\"{}))}})",
            open.repeat(n),
            close.repeat(n)
        )
    };
    // Syntax and encoding.
    both("empty", s(""), Refused, &["expected a value"]);
    both("blank", s("  \n\t\n"), Refused, &[]);
    both(
        "bom_valid",
        [b"\xef\xbb\xbf".as_slice(), TINY.as_bytes()].concat(),
        Ok,
        &[],
    );
    both("bom_only", s("\u{feff}"), Refused, &[]);
    both("foo_struct", s("Foo(nodes: {})"), Refused, &["Graph("]);
    both("anonymous_struct", s("(nodes: {})"), Refused, &["Graph("]);
    both("no_nodes", s("Graph()"), Refused, &["no `nodes`"]);
    both("empty_nodes", s("Graph(nodes: {})"), Ok, &[]);
    both("a_list", s("[1, 2, 3]"), Refused, &["Graph("]);
    both(
        "nested_parens_10000",
        s(&format!("{}1{}", "(".repeat(10_000), ")".repeat(10_000))),
        Refused,
        &["nest"],
    );
    both(
        "nested_lists_100000",
        s(&"[".repeat(100_000)),
        Refused,
        &["nest"],
    );
    both(
        "nested_some_5000",
        s(&"Some(".repeat(5_000)),
        Refused,
        &["nest"],
    );
    both(
        "nested_in_params",
        s(&deep("[", "]", 300)),
        Refused,
        &["nest"],
    );
    both(
        "nested_ok_in_params",
        s(&deep("[", "]", 20)),
        Refused,
        &["node `a`"],
    );
    both(
        "unterminated_string_eof",
        s("Graph(nodes: {\"a"),
        Refused,
        &["unterminated string"],
    );
    both(
        "missing_quote",
        s(
            "Graph(nodes: {\n  \"p\": (kind: \"image.load\", params: (path: \"../tiny.png)),\n  \"q\": (kind: \"image.gray\", inputs: {\"image\": \"p.image\"}),\n})",
        ),
        Refused,
        &["unterminated string"],
    );
    both(
        "unterminated_comment",
        s("Graph(nodes: {}) /* x"),
        Refused,
        &["unterminated block comment"],
    );
    both(
        "unterminated_raw",
        s("Graph(description: r#\"x, nodes: {})"),
        Refused,
        &["unterminated raw string"],
    );
    both(
        "invalid_utf8",
        b"Graph(nodes: {\"\xff\xfe\": (kind: \"image.gray\")})".to_vec(),
        Refused,
        &["not UTF-8", ":1:16"],
    );
    both("nul_bytes", b"Graph(\0nodes: {})".to_vec(), Refused, &[]);
    both(
        "huge_int",
        s(
            "Graph(nodes: {\"a\": (kind: \"image.resize\", params: (width: 999999999999999999999999999999999999999999))})",
        ),
        Refused,
        &[],
    );
    both(
        "huge_float",
        s("Graph(nodes: {\"a\": (kind: \"flow.etf\", params: (eta: 1e400))})"),
        Refused,
        &["node `a`"],
    );
    both(
        "hex_no_digits",
        s("Graph(nodes: {\"a\": (kind: \"image.resize\", params: (width: 0x))})"),
        Refused,
        &[],
    );
    both(
        "bad_escape",
        s("Graph(description: \"\\q\", nodes: {})"),
        Refused,
        &["escape"],
    );
    both(
        "bad_unicode_escape",
        s("Graph(description: \"\\u{110000}\", nodes: {})"),
        Refused,
        &["unicode"],
    );
    both(
        "duplicate_field",
        s("Graph(nodes: {}, nodes: {})"),
        Refused,
        &["twice"],
    );
    both(
        "duplicate_id",
        s("Graph(nodes: {\"a\": (kind: \"image.gray\"), \"a\": (kind: \"image.gray\")})"),
        Refused,
        &["used twice"],
    );
    both(
        "trailing_text",
        s("Graph(nodes: {}) Graph(nodes: {})"),
        Refused,
        &["after the value"],
    );
    both(
        "unknown_graph_field",
        s("Graph(nodse: {})"),
        Refused,
        &["did you mean `nodes`"],
    );
    both(
        "nodes_not_a_map",
        s("Graph(nodes: [1, 2])"),
        Refused,
        &["`nodes` must be a map"],
    );
    both(
        "id_with_dot",
        s("Graph(nodes: {\"a.b\": (kind: \"image.gray\")})"),
        Refused,
        &["not a valid node id"],
    );
    both(
        "huge_id",
        s(&format!(
            "Graph(nodes: {{\"{}\": (kind: \"image.load\")}})",
            "x".repeat(100_000)
        )),
        Refused,
        &[],
    );
    both(
        "no_kind",
        s("Graph(nodes: {\"a\": (params: ())})"),
        Refused,
        &["node `a`", "no `kind`"],
    );
    both(
        "kind_not_string",
        s("Graph(nodes: {\"a\": (kind: 3)})"),
        Refused,
        &["node `a`"],
    );
    both(
        "unknown_kind",
        s("Graph(nodes: {\"a\": (kind: \"image.lod\")})"),
        Refused,
        &["node `a`", "image.load"],
    );
    both("unknown_param", with_painting("\"r\": (kind: \"image.resize\", params: (max_sid: 3), inputs: {\"image\": \"painting.image\"})").into_bytes(), Refused, &["node `r`", "max_side"]);
    both("ill_typed_param", with_painting("\"r\": (kind: \"image.resize\", params: (max_side: \"big\"), inputs: {\"image\": \"painting.image\"})").into_bytes(), Refused, &["node `r`"]);
    both(
        "params_not_struct",
        with_painting(
            "\"r\": (kind: \"image.resize\", params: 3, inputs: {\"image\": \"painting.image\"})",
        )
        .into_bytes(),
        Refused,
        &["node `r`"],
    );
    both(
        "inputs_not_map",
        with_painting("\"g\": (kind: \"image.gray\", inputs: [1])").into_bytes(),
        Refused,
        &["node `g`"],
    );
    both(
        "unknown_port",
        with_painting("\"g\": (kind: \"image.gray\", inputs: {\"imag\": \"painting.image\"})")
            .into_bytes(),
        Refused,
        &["node `g`", "image"],
    );
    both(
        "ref_without_dot",
        with_painting("\"g\": (kind: \"image.gray\", inputs: {\"image\": \"painting\"})")
            .into_bytes(),
        Refused,
        &["node `g`"],
    );
    both(
        "ref_unknown_node",
        with_painting("\"g\": (kind: \"image.gray\", inputs: {\"image\": \"paintng.image\"})")
            .into_bytes(),
        Refused,
        &["node `g`", "painting"],
    );
    both(
        "ref_unknown_output",
        with_painting("\"g\": (kind: \"image.gray\", inputs: {\"image\": \"painting.img\"})")
            .into_bytes(),
        Refused,
        &["node `g`"],
    );
    both("type_mismatch", with_painting("\"f\": (kind: \"flow.coherent_lines\", inputs: {\"image\": \"painting.image\", \"flow\": \"painting.image\"})").into_bytes(), Refused, &["node `f`", "type mismatch"]);
    both(
        "missing_input",
        s("Graph(nodes: {\"g\": (kind: \"image.gray\")})"),
        Refused,
        &["node `g`", "not connected"],
    );
    both(
        "cycle",
        s(
            "Graph(nodes: {\"a\": (kind: \"image.gray\", inputs: {\"image\": \"b.image\"}), \"b\": (kind: \"image.gray\", inputs: {\"image\": \"a.image\"})})",
        ),
        Refused,
        &["cycle"],
    );
    both(
        "self_loop",
        s("Graph(nodes: {\"a\": (kind: \"image.gray\", inputs: {\"image\": \"a.image\"})})"),
        Refused,
        &["cycle"],
    );
    both(
        "long_line_10mb",
        s(&format!(
            "Graph(nodes: {{}}, description: \"{}\" oops)",
            "x".repeat(10_000_000)
        )),
        Refused,
        &["expected"],
    );
    both("two_writers_one_file", s(&TINY.replace("\"save\"", "\"save2\": (kind: \"image.save\", params: (path: \"../out/tiny/small.png\"), inputs: {\"image\": \"small.image\"}),\n    \"save\"")), Refused, &["writes too"]);
    both(
        "write_inside_stroke_folder",
        s(r#"Graph(nodes: {
    "in": (kind: "strokes.load", params: (dir: "../strokes")),
    "save_strokes": (kind: "strokes.save", params: (dir: "../out/s"), inputs: {"strokes": "in.strokes"}),
    "overlay": (kind: "image.save", params: (path: "../out/s/extra.png"), inputs: {"image": "img.image"}),
    "img": (kind: "image.load", params: (path: "../tiny.png")),
})"#),
        Refused,
        &["node `overlay`", "replaces as a whole"],
    );
    // Parameters the issue found accepted or aborting.
    let resize = |p: &str| {
        with_painting(&format!("\"r\": (kind: \"image.resize\", params: ({p}), inputs: {{\"image\": \"painting.image\"}})")).into_bytes()
    };
    both(
        "resize_max_side_0",
        resize("max_side: 0"),
        Refused,
        &["node `r`", "max_side"],
    );
    both(
        "resize_max_side_1e9",
        resize("max_side: 1000000000"),
        Refused,
        &["node `r`", "max_side"],
    );
    both(
        "resize_width_0",
        resize("width: 0"),
        Refused,
        &["node `r`", "width"],
    );
    both(
        "resize_scale_nan",
        resize("scale: NaN"),
        Refused,
        &["node `r`", "scale", "finite"],
    );
    both(
        "resize_scale_inf",
        resize("scale: inf"),
        Refused,
        &["node `r`", "scale"],
    );
    both(
        "resize_scale_neg",
        resize("scale: -1.0"),
        Refused,
        &["node `r`", "scale"],
    );
    both(
        "resize_scale_0",
        resize("scale: 0.0"),
        Refused,
        &["node `r`", "scale"],
    );
    both(
        "resize_100k_squared",
        resize("width: 100000, height: 100000"),
        NodeFails,
        &["r ", "width: 100000, height: 100000", "limit"],
    );
    both(
        "resize_scale_1e6",
        resize("scale: 1000000.0"),
        NodeFails,
        &["r ", "scale: 1000000", "limit"],
    );
    both(
        "resize_width_1e9",
        resize("width: 1000000000"),
        Refused,
        &["node `r`", "width"],
    );
    both(
        "resize_width_2_28",
        resize("width: 268435456"),
        NodeFails,
        &["r ", "width: 268435456", "limit"],
    );
    both(
        "resize_tall_intermediate",
        resize("width: 1, height: 200000000"),
        NodeFails,
        &["r ", "limit"],
    );
    both(
        "resize_two_modes",
        resize("max_side: 4, scale: 2.0"),
        NodeFails,
        &["r ", "exactly one"],
    );
    both(
        "resize_no_mode",
        resize(""),
        NodeFails,
        &["r ", "exactly one"],
    );
    both("save_bit_depth_12", with_painting("\"s\": (kind: \"image.save\", params: (path: \"../out/x.png\", bit_depth: 12), inputs: {\"image\": \"painting.image\"})").into_bytes(), Refused, &["node `s`", "bit_depth", "8 or 16"]);
    both(
        "save_no_path",
        with_painting("\"s\": (kind: \"image.save\", inputs: {\"image\": \"painting.image\"})")
            .into_bytes(),
        Refused,
        &["node `s`", "path"],
    );
    both(
        "load_no_path",
        s("Graph(nodes: {\"l\": (kind: \"image.load\")})"),
        Refused,
        &["node `l`", "path"],
    );
    both("etf_radius_1000", with_painting("\"f\": (kind: \"flow.etf\", params: (radius: 1000), inputs: {\"image\": \"painting.image\"})").into_bytes(), Refused, &["node `f`", "radius"]);
    both("etf_radius_overflow", with_painting("\"f\": (kind: \"flow.etf\", params: (radius: 99999999999), inputs: {\"image\": \"painting.image\"})").into_bytes(), Refused, &["node `f`"]);
    both("etf_eta_f32_overflow", with_painting("\"f\": (kind: \"flow.etf\", params: (eta: 1e39), inputs: {\"image\": \"painting.image\"})").into_bytes(), Refused, &["node `f`", "eta"]);
    let solve = |p: &str| {
        with_painting(&format!("\"pal\": (kind: \"palette.hull\", inputs: {{\"image\": \"painting.image\"}}),\n    \"solve\": (kind: \"layers.solve\", params: ({p}), inputs: {{\"image\": \"painting.image\", \"palette\": \"pal.palette\"}})")).into_bytes()
    };
    both(
        "solve_nan_weight_max_evals_0",
        solve("w_polynomial: NaN, max_evals: 0, w_flow: 0, w_edge: 0"),
        Refused,
        &["node `solve`", "w_polynomial"],
    );
    both(
        "solve_max_evals_0",
        solve("max_evals: 0, w_flow: 0, w_edge: 0"),
        Refused,
        &["node `solve`", "max_evals"],
    );
    both(
        "solve_memory_huge",
        solve("memory: 1000000000, w_flow: 0, w_edge: 0"),
        Refused,
        &["node `solve`", "memory"],
    );
    both(
        "solve_alpha_2",
        solve("initial_alpha: 2.0, w_flow: 0, w_edge: 0"),
        Refused,
        &["node `solve`", "initial_alpha"],
    );
    both(
        "solve_needs_flow",
        solve(""),
        NodeFails,
        &["solve ", "flow"],
    );
    both(
        "solve_ok_eq_4_3",
        solve("w_spatial: 10, w_flow: 0, w_edge: 0, max_evals: 20"),
        Ok,
        &[],
    );
    both("grow_nan_in_nested_solve", with_painting("\"pal\": (kind: \"palette.hull\", inputs: {\"image\": \"painting.image\"}),\n    \"grow\": (kind: \"layers.grow_palette\", params: (solve: (w_opaque: NaN)), inputs: {\"image\": \"painting.image\", \"palette\": \"pal.palette\"})").into_bytes(), Refused, &["node `grow`", "solve.w_opaque"]);
    both("trapped_ball_no_radii", with_painting("\"t\": (kind: \"segment.trapped_ball\", params: (radii: []), inputs: {\"edges\": \"painting.image\"})").into_bytes(), Refused, &["node `t`", "radii"]);
    both("trapped_ball_radius_huge", with_painting("\"t\": (kind: \"segment.trapped_ball\", params: (radii: [8, 100000]), inputs: {\"edges\": \"painting.image\"})").into_bytes(), Refused, &["node `t`", "radii[1]"]);
    both(
        "preview_size_huge",
        s("Graph(nodes: {\"p\": (kind: \"render.preview\", params: (size: 100000))})"),
        Refused,
        &["node `p`", "size"],
    );
    both(
        "mesh_step_0",
        s("Graph(nodes: {\"m\": (kind: \"mesh.build\", params: (step: 0))})"),
        Refused,
        &["node `m`", "step"],
    );
    both(
        "synth_stroke_size",
        s(
            "Graph(nodes: {\"s\": (kind: \"synth.paint\", params: (paint: (stroke_size: [0.0, 10.0])))})",
        ),
        Refused,
        &["node `s`", "stroke_size"],
    );
    both(
        "compose_stack_fraction_1",
        s("Graph(nodes: {\"c\": (kind: \"relief.compose\", params: (stack_fraction: 1.0))})"),
        Refused,
        &["node `c`", "stack_fraction"],
    );
    both(
        "mser_delta_0",
        s("Graph(nodes: {\"m\": (kind: \"strokes.mser\", params: (delta: 0))})"),
        Refused,
        &["node `m`", "delta"],
    );
    both(
        "stl_base_negative",
        s(
            "Graph(nodes: {\"s\": (kind: \"mesh.save_stl\", params: (path: \"x.stl\", base_mm: -1))})",
        ),
        Refused,
        &["node `s`", "base_mm"],
    );
    // Images: missing, broken, hostile, and unusual but valid.
    for (file, expect, names) in [
        ("../missing.png", NodeFails, vec!["img ", "missing.png"]),
        (
            "../img/a_directory.png",
            NodeFails,
            vec!["img ", "a_directory.png"],
        ),
        (
            "../img/truncated.png",
            NodeFails,
            vec!["img ", "truncated.png"],
        ),
        (
            "../img/header_only.png",
            NodeFails,
            vec!["img ", "header_only.png"],
        ),
        ("../img/empty.png", NodeFails, vec!["img ", "empty.png"]),
        ("../img/text.png", NodeFails, vec!["img ", "text.png"]),
        (
            "../img/huge_declared.png",
            NodeFails,
            vec!["img ", "huge_declared.png"],
        ),
        (
            "../img/wide_declared.png",
            NodeFails,
            vec!["img ", "wide_declared.png"],
        ),
        ("../img/zero.png", NodeFails, vec!["img ", "zero.png"]),
        (
            "../img/zero_width.png",
            NodeFails,
            vec!["img ", "zero_width.png"],
        ),
        ("../img/bad_crc.png", NodeFails, vec!["img ", "bad_crc.png"]),
        (
            "../img/short_idat.png",
            NodeFails,
            vec!["img ", "short_idat.png"],
        ),
        ("../img/bad_palette_index.png", Any, vec![]),
        (
            "../img/jpeg_truncated.jpg",
            NodeFails,
            vec!["img ", "jpeg_truncated.jpg"],
        ),
        ("../img/rgb16.png", Ok, vec![]),
        ("../img/rgba16.png", Ok, vec![]),
        ("../img/gray16.png", Ok, vec![]),
        ("../img/palette.png", Ok, vec![]),
        ("../img/gray_alpha.png", Ok, vec![]),
        ("../img/gray_alpha16.png", Ok, vec![]),
        ("../img/one_pixel.png", Ok, vec![]),
    ] {
        let name = format!(
            "image_{}",
            Path::new(file).file_stem().unwrap().to_string_lossy()
        );
        both(&name, load_image(file).into_bytes(), expect, &names);
    }
    both(
        "strokes_load_missing",
        s("Graph(nodes: {\"l\": (kind: \"strokes.load\", params: (dir: \"../nowhere\"))})"),
        NodeFails,
        &["l ", "nowhere"],
    );
    both(
        "strokes_load_broken",
        s("Graph(nodes: {\"l\": (kind: \"strokes.load\", params: (dir: \"../broken_strokes\"))})"),
        NodeFails,
        &["l ", "manifest.json"],
    );
    both("save_onto_directory", with_painting("\"s\": (kind: \"image.save\", params: (path: \"../img/a_directory.png\"), inputs: {\"image\": \"painting.image\"})").into_bytes(), NodeFails, &["s ", "a_directory.png"]);
    both("save_under_a_file", with_painting("\"s\": (kind: \"image.save\", params: (path: \"../tiny.png/x.png\"), inputs: {\"image\": \"painting.image\"})").into_bytes(), NodeFails, &["s ", "x.png"]);
    both(
        "strokes_save_onto_file",
        s(
            "Graph(nodes: {\"l\": (kind: \"strokes.load\", params: (dir: \"../strokes\")), \"s\": (kind: \"strokes.save\", params: (dir: \"../tiny.png\"), inputs: {\"strokes\": \"l.strokes\"})})",
        ),
        NodeFails,
        &["s ", "tiny.png"],
    );
    both("valid_tiny", s(TINY), Ok, &[]);
    cases
}

/// Bad command lines.
fn command_cases(d: &Path) -> Vec<Case> {
    let g = graph(d, "cmd", TINY);
    let g = g.as_str();
    let deep = format!("small.max_side={}", "[".repeat(10_000));
    let huge_set = format!("small.max_side={}", "9".repeat(100_000));
    use Expect::*;
    vec![
        case("no_args", &[], Refused, &["Usage"]),
        case("unknown_command", &["frobnicate"], Refused, &["frobnicate"]),
        case("run_without_graph", &["run"], Refused, &["GRAPH"]),
        case(
            "run_missing_file",
            &["run", "nope.ron"],
            Refused,
            &["nope.ron"],
        ),
        case("run_a_directory", &["run", "img"], Refused, &["img"]),
        case(
            "check_a_png",
            &["check", "tiny.png"],
            Refused,
            &["tiny.png"],
        ),
        case(
            "jobs_5000",
            &["run", g, "--jobs", "5000", "--cache", "cache_jobs"],
            Ok,
            &[],
        ),
        case(
            "jobs_negative",
            &["run", g, "--jobs", "-1"],
            Refused,
            &["'-1'"],
        ),
        case(
            "jobs_word",
            &["run", g, "--jobs", "many"],
            Refused,
            &["--jobs"],
        ),
        case(
            "jobs_overflow",
            &["run", g, "--jobs", "99999999999999999999999"],
            Refused,
            &["--jobs"],
        ),
        case(
            "set_without_equals",
            &["run", g, "--set", "small.max_side"],
            Refused,
            &["small.max_side"],
        ),
        case(
            "set_without_dot",
            &["run", g, "--set", "max_side=3"],
            Refused,
            &["max_side=3"],
        ),
        case(
            "set_unknown_node",
            &["run", g, "--set", "smal.max_side=3"],
            Refused,
            &["smal", "small"],
        ),
        case(
            "set_unknown_param",
            &["run", g, "--set", "small.max_sid=3"],
            Refused,
            &["max_side"],
        ),
        case(
            "set_zero",
            &["run", g, "--set", "small.max_side=0"],
            Refused,
            &["--set", "max_side"],
        ),
        case(
            "set_nan",
            &[
                "check",
                g,
                "--set",
                "small.scale=NaN",
                "--set",
                "small.max_side=None",
            ],
            Refused,
            &["--set", "scale"],
        ),
        case(
            "set_deep",
            &["check", g, "--set", &deep],
            Refused,
            &["--set"],
        ),
        case(
            "set_huge_number",
            &["check", g, "--set", &huge_set],
            Refused,
            &["--set"],
        ),
        case(
            "set_empty_path",
            &["check", g, "--set", "save.path="],
            Refused,
            &["save", "path"],
        ),
        case(
            "target_unknown",
            &["run", g, "--target", "smal"],
            Refused,
            &["smal", "small"],
        ),
        case(
            "cache_under_a_file",
            &["run", g, "--cache", "tiny.png/cache"],
            Refused,
            &["tiny.png"],
        ),
        case(
            "nodes_unknown",
            &["nodes", "image.lod"],
            Refused,
            &["image.load"],
        ),
        case(
            "nodes_huge_name",
            &["nodes", &"x".repeat(100_000)],
            Refused,
            &["unknown node kind"],
        ),
        case(
            "gc_bad_size",
            &["cache", "gc", "--max-size", "lots", "--cache", "cache_gc"],
            Refused,
            &["--max-size"],
        ),
        case(
            "gc_huge_size",
            &["cache", "gc", "--max-size", "1e99TB", "--cache", "cache_gc"],
            Any,
            &[],
        ),
        case(
            "gc_missing_size",
            &["cache", "gc"],
            Refused,
            &["--max-size"],
        ),
        case(
            "stats_cache_is_a_file",
            &["cache", "stats", "--cache", "tiny.png"],
            Any,
            &["tiny.png"],
        ),
        case(
            "eval_missing",
            &["eval", "nope_pred", "nope_truth"],
            Refused,
            &["nope_"],
        ),
        case(
            "eval_broken",
            &["eval", "broken_strokes", "strokes"],
            Refused,
            &["manifest.json"],
        ),
        case(
            "watch_missing_graph",
            &["watch", "nope.ron", "--max-passes", "1"],
            Any,
            &["nope.ron"],
        ),
        case("synth_bad_count", &["synth", "--help"], Ok, &[]),
        case(
            "train_edges_no_data",
            &["train-edges", "--data", "nowhere", "--out", "w"],
            Any,
            &["nowhere"],
        ),
    ]
}

#[test]
fn bad_graph_files_and_command_lines_never_crash() {
    let t = corpus_dir();
    let mut cases = graph_cases(t.path());
    let graphs = cases.len() / 2;
    cases.extend(command_cases(t.path()));
    assert!(graphs >= 91, "{graphs} graph files");
    assert!(cases.len() - 2 * graphs >= 28);
    run_all(t.path(), &cases);
}

/// For every node kind, every parameter with a declared bound, at the bound (accepted by
/// `check`; `run` may fail the node but not crash) and beyond it (refused by `check`, naming
/// the node and the parameter). Inputs come from a prelude that makes one value of each port
/// type from the tiny painting.
#[test]
fn every_parameter_at_and_beyond_its_bounds() {
    let t = corpus_dir();
    let registry = relievo::registry();
    // (id, kind, params): producers of every input type, wired by type in order.
    let prelude: &[(&str, &str, &str)] = &[
        (
            "p_img",
            "image.load",
            "(path: \"../tiny.png\", channels: Rgb)",
        ),
        ("p_flow", "flow.etf", "()"),
        ("p_lines", "flow.coherent_lines", "()"),
        ("p_pal", "palette.hull", "()"),
        ("p_layers", "layers.solve", "(max_evals: 20, order: Given)"),
        ("p_strokes", "strokes.load", "(dir: \"../strokes\")"),
        ("p_regions", "strokes.mser", "()"),
        ("p_disp", "relief.displacement", "()"),
        ("p_infl", "relief.inflate", "()"),
        ("p_relief", "relief.compose", "()"),
        ("p_mesh", "mesh.build", "()"),
    ];
    let mut made: Vec<(String, &'static str, relievo::node::ValueType)> = Vec::new();
    let mut prelude_text = String::new();
    let wire = |kind: &relievo::node::NodeKind,
                made: &[(String, &'static str, relievo::node::ValueType)]|
     -> String {
        let mut inputs = Vec::new();
        for p in &kind.inputs {
            let same: Vec<_> = made.iter().filter(|(_, _, ty)| *ty == p.ty).collect();
            let pick = same
                .iter()
                .find(|(_, port, _)| *port == p.name)
                .or_else(|| same.first());
            match pick {
                Some((id, port, _)) => inputs.push(format!("\"{}\": \"{id}.{port}\"", p.name)),
                None => assert!(
                    p.optional,
                    "no prelude node makes {} for {}",
                    p.ty.name, kind.kind
                ),
            }
        }
        inputs.join(", ")
    };
    for (id, kind_name, params) in prelude {
        let kind = registry.get(kind_name).unwrap();
        prelude_text.push_str(&format!(
            "    \"{id}\": (kind: \"{kind_name}\", params: {params}, inputs: {{{}}}),\n",
            wire(kind, &made)
        ));
        for o in &kind.outputs {
            made.push(((*id).to_string(), o.name, o.ty));
        }
    }
    let mut cases = Vec::new();
    let mut n = 0;
    for kind in registry.kinds() {
        let schema = &kind.params_schema;
        let Some(props) = schema.get("properties").and_then(Json::as_object) else {
            continue;
        };
        for (param, sub) in props {
            for (value, ok) in bound_values(sub, &kind.default_params().json()[param]) {
                n += 1;
                let id = format!("t{n}");
                // Required paths get a harmless value so only `param` is at its bound.
                let mut fields = vec![format!("{param}: {value}")];
                for spec in &kind.params {
                    if spec.name != *param && spec.constraint.contains("non-empty") {
                        fields.push(format!(
                            "{}: \"../out/bounds/{id}_{}\"",
                            spec.name, spec.name
                        ));
                    }
                }
                let text = format!(
                    "Graph(nodes: {{\n{prelude_text}    \"{id}\": (kind: \"{}\", params: ({}), inputs: {{{}}}),\n}})",
                    kind.kind,
                    fields.join(", "),
                    wire(kind, &made)
                );
                let p = graph(t.path(), &id, text);
                let label = format!("{} {param}: {value}", kind.kind);
                if ok {
                    cases.push(case(
                        &format!("{label} (check)"),
                        &["check", &p],
                        Expect::Ok,
                        &[],
                    ));
                    cases.push(case(
                        &format!("{label} (run)"),
                        &[
                            "run",
                            &p,
                            "--quiet",
                            "--cache",
                            "cache_bounds",
                            "--target",
                            &id,
                            "--no-record",
                        ],
                        Expect::Any,
                        &[&id],
                    ));
                } else {
                    cases.push(case(
                        &format!("{label} (check)"),
                        &["check", &p],
                        Expect::Refused,
                        &[&p, &format!("node `{id}`"), param],
                    ));
                }
            }
        }
    }
    assert!(cases.len() > 100, "{} bound cases", cases.len());
    run_all(t.path(), &cases);
}

/// RON values at and beyond the bounds a parameter's schema declares: (value, allowed).
fn bound_values(schema: &Json, default: &Json) -> Vec<(String, bool)> {
    let mut out = Vec::new();
    let get = |k: &str| schema.get(k).and_then(Json::as_f64);
    let is_float = schema
        .get("format")
        .and_then(Json::as_str)
        .is_some_and(|f| f == "float" || f == "double");
    let num = |x: f64| {
        if is_float {
            format!("{x:?}")
        } else {
            format!("{}", x as i128)
        }
    };
    let step = |x: f64| {
        if is_float {
            x.abs().max(1.0) * 1e-3
        } else {
            1.0
        }
    };
    let listed = schema.get("enum").is_some();
    if let Some(lo) = get("minimum").filter(|_| !listed) {
        out.push((num(lo), true));
        out.push((num(lo - step(lo)), false));
    }
    if let Some(hi) = get("maximum").filter(|_| !listed) {
        out.push((num(hi), true));
        out.push((num(hi + step(hi)), false));
    }
    if let Some(lo) = get("exclusiveMinimum") {
        out.push((num(lo), false));
        out.push((num(lo + step(lo)), true));
    }
    if let Some(hi) = get("exclusiveMaximum") {
        out.push((num(hi), false));
        out.push((num(hi - step(hi)), true));
    }
    if let Some(allowed) = schema.get("enum").and_then(Json::as_array)
        && allowed.iter().all(Json::is_number)
    {
        for a in allowed {
            out.push((a.to_string(), true));
        }
        out.push(("12345".into(), false));
    }
    if is_float && out.is_empty() && schema.get("type").is_some() {
        out.push(("NaN".into(), false));
        out.push(("-inf".into(), false));
    }
    // Lists: the bounds of their items, and of their length.
    if let Some(items) = schema.get("items") {
        let len = default.as_array().map_or(1, Vec::len).max(1);
        for (v, ok) in bound_values(items, &Json::Null) {
            out.push((format!("[{}]", vec![v; len].join(", ")), ok));
        }
        if let Some(lo) = schema.get("minItems").and_then(Json::as_u64)
            && lo > 0
            && schema.get("maxItems").and_then(Json::as_u64) != Some(lo)
        {
            out.push(("[]".into(), false));
        }
    }
    out
}
