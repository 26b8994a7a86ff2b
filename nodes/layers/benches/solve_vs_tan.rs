//! The layer solve side by side with Tan, Lien & Gingold's published code on the bench
//! paintings (`data/bench/tan2016_reference.json`: their palette, RMSE and solve time on a
//! 2-core machine like this one). Every case runs in its own child process, so that its peak
//! memory (VmHWM) is its own.
//!
//! `cargo bench -p relievo-nodes-layers --bench solve_vs_tan` — prints one row per case: our
//! time, theirs, the ratio, both RMSEs (0–255), our peak resident memory. Eq. 4.3 weights
//! (375 / 1 / 10) with Tan's palette and order; then 5-layer solves with our palette at 512 px,
//! in the order `layers.solve` searches by default (the search's time in its own column).

use relievo_nodes_image::io::{ChannelMode, DecodeOptions, load};
use relievo_nodes_layers::{SolveInput, SolveParams, Weights, search_order, solve};
use relievo_nodes_palette::{HullParams, PaletteSize, hull_palette};
use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

struct Case {
    image: String,
    n: usize,
    /// Tan's palette, or `None`: ours with `n` colours.
    palette: Option<Vec<[f32; 3]>>,
    tan_rmse: Option<f64>,
    tan_seconds: Option<f64>,
}

fn bench_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data/bench")
}

fn cases() -> Vec<Case> {
    let refs: serde_json::Value = serde_json::from_slice(
        &std::fs::read(bench_dir().join("tan2016_reference.json")).expect("reference file"),
    )
    .expect("reference JSON");
    let mut out: Vec<Case> = refs
        .as_array()
        .expect("a list")
        .iter()
        .filter(|r| !r["palette_background_first"].is_null())
        .map(|r| Case {
            image: r["image"].as_str().expect("image").to_owned(),
            n: r["n"].as_u64().expect("n") as usize,
            palette: Some(
                r["palette_background_first"]
                    .as_array()
                    .expect("palette")
                    .iter()
                    .map(|c| [0, 1, 2].map(|k| (c[k].as_f64().expect("number") / 255.0) as f32))
                    .collect(),
            ),
            tan_rmse: r["rmse_0_255"].as_f64(),
            tan_seconds: r["solve_seconds"].as_f64(),
        })
        .collect();
    for image in [
        "sunflowers_512.png",
        "starry_night_512.png",
        "sakai_flowers_512.png",
    ] {
        out.push(Case {
            image: image.to_owned(),
            n: 5,
            palette: None,
            tan_rmse: None,
            tan_seconds: None,
        });
    }
    out
}

/// Child: runs one case, prints `seconds rmse peak_kib`.
fn run_case(c: &Case) {
    let path = bench_dir().join(&c.image);
    let srgb = load(
        &path,
        &DecodeOptions {
            linearize: false,
            channels: ChannelMode::Rgb,
            ..DecodeOptions::default()
        },
    )
    .expect("bench painting");
    let px: Vec<[f32; 3]> = srgb
        .as_slice()
        .chunks_exact(3)
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    let palette = match &c.palette {
        Some(p) => p.clone(),
        None => {
            let linear = load(
                &path,
                &DecodeOptions {
                    channels: ChannelMode::Rgb,
                    ..DecodeOptions::default()
                },
            )
            .expect("bench painting");
            hull_palette(
                &linear,
                &HullParams {
                    size: PaletteSize::Fixed(c.n as u32),
                    ..HullParams::default()
                },
            )
            .expect("palette")
            .colors()
            .to_vec()
        }
    };
    let input = SolveInput {
        width: srgb.width(),
        height: srgb.height(),
        image: &px,
        palette: &palette,
        flow: None,
        lines: None,
    };
    let mut params = SolveParams::with_weights(Weights::EQ_4_3);
    // Overrides for tuning runs: RELIEVO_BENCH_MAX_EVALS, RELIEVO_BENCH_MEMORY.
    if let Some(v) = std::env::var("RELIEVO_BENCH_MAX_EVALS")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        params.max_evals = v;
    }
    if let Some(v) = std::env::var("RELIEVO_BENCH_MEMORY")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        params.memory = v;
    }
    // With our palette, `layers.solve` first searches the layer order (its default): time it
    // apart from the solve.
    let t = Instant::now();
    let order: Vec<usize> = if c.palette.is_none() {
        search_order(&input, &params, 48, 4).expect("order search")
    } else {
        (0..palette.len()).collect()
    };
    let search = if c.palette.is_none() {
        t.elapsed().as_secs_f64()
    } else {
        0.0
    };
    let ordered: Vec<[f32; 3]> = order.iter().map(|&i| palette[i]).collect();
    let input = SolveInput {
        palette: &ordered,
        ..input
    };
    let t = Instant::now();
    let out = solve(&input, &params).expect("solve");
    let secs = t.elapsed().as_secs_f64();
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let peak = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        .unwrap_or(0);
    println!("{secs} {} {peak} {search}", out.rmse_255);
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let all = cases();
    if let Some(i) = args
        .iter()
        .position(|a| a == "--case")
        .and_then(|p| args.get(p + 1))
        .and_then(|s| s.parse::<usize>().ok())
    {
        run_case(&all[i]);
        return;
    }
    let filter = args
        .iter()
        .skip(1)
        .find(|a| !a.starts_with('-'))
        .cloned()
        .unwrap_or_default();
    let threads = std::env::var("RAYON_NUM_THREADS").unwrap_or_else(|_| "all cores".into());
    println!("layers.solve (Eq. 4.3) vs Tan et al. 2016, rayon threads: {threads}");
    println!(
        "{:<24} {:>2} {:>8} {:>9} {:>8} {:>8} {:>9} {:>9} {:>9} {:>9}",
        "image",
        "n",
        "palette",
        "ours s",
        "Tan s",
        "speedup",
        "our RMSE",
        "Tan RMSE",
        "peak MiB",
        "order s"
    );
    let exe = std::env::current_exe().expect("own path");
    for (i, c) in all.iter().enumerate() {
        if !c.image.contains(&filter) {
            continue;
        }
        let out = Command::new(&exe)
            .args(["--case", &i.to_string()])
            .output()
            .expect("child runs");
        let text = String::from_utf8_lossy(&out.stdout);
        let v: Vec<f64> = text
            .split_whitespace()
            .filter_map(|s| s.parse().ok())
            .collect();
        if v.len() != 4 {
            println!(
                "{:<24} {:>2} failed: {}",
                c.image,
                c.n,
                String::from_utf8_lossy(&out.stderr)
            );
            continue;
        }
        let fmt =
            |x: Option<f64>, p: usize| x.map_or_else(|| "-".to_owned(), |x| format!("{x:.p$}"));
        println!(
            "{:<24} {:>2} {:>8} {:>9.3} {:>8} {:>8} {:>9.3} {:>9} {:>9.1} {:>9}",
            c.image,
            c.n,
            if c.palette.is_some() { "Tan's" } else { "ours" },
            v[0],
            fmt(c.tan_seconds, 1),
            c.tan_seconds
                .map_or_else(|| "-".to_owned(), |t| format!("{:.0}x", t / v[0])),
            v[1],
            fmt(c.tan_rmse, 3),
            v[2] / 1024.0,
            if c.palette.is_some() {
                "-".to_owned()
            } else {
                format!("{:.3}", v[3])
            }
        );
    }
}
