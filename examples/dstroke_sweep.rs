//! DStroke's segmentation swept on the stroke benchmark's sets, the edge net run once per
//! painting (its maps cached in `CACHE`, default `out/dstroke_sweep_edges/`).
//!
//! `cargo run --release --example dstroke_sweep -- SETS_DIR SIZE COUNT CONFIG...`
//!
//! `SETS_DIR` is `relievo bench-strokes`'s `out/bench-strokes/sets` (made by a bench run at
//! that size), each `CONFIG` is `name` or `name:key=value,key=value` over the keys below; it
//! prints, per config and set, mIoU / F1@0.5 (amodal regions, as the benchmark scores) and
//! the predicted / true stroke counts, and the mean time of each stage.
//!
//! Keys: `tb.threshold`, `tb.radii` (`2+1`), `tb.min_area`, `tb.color_step`, `tb.weak`,
//! `merge` (0/1), `merge.threshold`, `merge.min_share`, `merge.contrast`, `merge.split`, `merge.split_max`, `merge.band`, `background` (0/1),
//! `gaps` (0/1), `hard` (1: binary strokes instead of the guided filter), `edges=truth`
//! (the true label map's one-sided boundaries in place of the net).
use relievo_nodes_image::io::{ChannelMode, DecodeOptions, load};
use relievo_nodes_metrics::{Regions, evaluate_with};
use relievo_nodes_segment::{
    MergeParams, SoftParams, TrappedBallParams, edge_mask_hysteresis, fuse_color_edges,
    hard_strokes, merge_regions, soft_segment, trapped_ball,
};
use relievo_types::Image;
use std::path::{Path, PathBuf};
use std::time::Instant;

const SETS: [&str; 4] = [
    "calligraphy_distinct",
    "calligraphy_one_ink",
    "painted_distinct",
    "painted_similar",
];

struct Config {
    name: String,
    tb: TrappedBallParams,
    merge: MergeParams,
    soft: SoftParams,
    hard: bool,
    truth_edges: bool,
}

fn parse(spec: &str) -> Config {
    let (name, rest) = spec.split_once(':').unwrap_or((spec, ""));
    let mut c = Config {
        name: name.to_string(),
        tb: TrappedBallParams::default(),
        merge: MergeParams::default(),
        soft: SoftParams::default(),
        hard: false,
        truth_edges: false,
    };
    for kv in rest.split(',').filter(|s| !s.is_empty()) {
        let (k, v) = kv.split_once('=').expect("key=value");
        let f = || v.parse::<f32>().expect("number");
        let b = || v == "1" || v == "true";
        match k {
            "tb.threshold" => c.tb.threshold = f(),
            "tb.radii" => c.tb.radii = v.split('+').map(|s| s.parse().expect("radius")).collect(),
            "tb.min_area" => c.tb.min_area = v.parse().expect("min_area"),
            "tb.color_step" => c.tb.color_step = f(),
            "tb.weak" => c.tb.weak = f(),
            "merge" => c.merge.merge = b(),
            "merge.threshold" => c.merge.threshold = f(),
            "merge.min_share" => c.merge.min_share = f(),
            "merge.contrast" => c.merge.contrast = f(),
            "merge.color_step" => c.merge.color_step = f(),
            "merge.step_share" => c.merge.step_share = f(),
            "merge.split" => c.merge.split = f(),
            "merge.split_max" => c.merge.split_max = f(),
            "merge.band" => c.merge.band = v.parse().expect("band"),
            "background" => c.merge.background = b(),
            "gaps" => c.merge.gaps = b(),
            "soft.radius" => c.soft.radius = v.parse().expect("radius"),
            "hard" => c.hard = b(),
            "edges" => c.truth_edges = v == "truth",
            _ => panic!("unknown key {k}"),
        }
    }
    c
}

fn edges_of(cache: &Path, set: &str, i: usize, srgb: &Image) -> Image {
    let (w, h) = (srgb.width(), srgb.height());
    let file = cache.join(format!("{set}_{w}_{i:04}.f32"));
    if let Ok(bytes) = std::fs::read(&file)
        && bytes.len() == w * h * 4
    {
        let v = bytes
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        return Image::from_vec(w, h, 1, v).expect("edges");
    }
    let net = relievo_nodes_edgenet::nodes::bundled().expect("bundled weights");
    let p = net.predict(srgb.as_slice(), w, h).expect("predict");
    std::fs::create_dir_all(cache).expect("cache dir");
    let bytes: Vec<u8> = p.iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(&file, bytes).expect("cache write");
    Image::from_vec(w, h, 1, p).expect("edges")
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let root = PathBuf::from(&args[1]);
    let size: usize = args[2].parse().expect("SIZE");
    let count: usize = args[3].parse().expect("COUNT");
    let configs: Vec<Config> = args[4..].iter().map(|s| parse(s)).collect();
    let cache =
        PathBuf::from(std::env::var("CACHE").unwrap_or_else(|_| "out/dstroke_sweep_edges".into()));
    let only: Option<String> = std::env::var("SET").ok();
    let lin = DecodeOptions {
        channels: ChannelMode::Rgb,
        ..DecodeOptions::default()
    };
    let enc = DecodeOptions {
        linearize: false,
        channels: ChannelMode::Rgb,
        ..DecodeOptions::default()
    };
    // [config][set] -> (miou, f1, pred, true, n)
    let mut acc = vec![[[0.0f64; 5]; 4]; configs.len()];
    let mut times = vec![[0.0f64; 3]; configs.len()];
    for (s, set) in SETS.iter().enumerate() {
        if only.as_deref().is_some_and(|o| !set.starts_with(o)) {
            continue;
        }
        for i in 0..count {
            let d = root.join(format!("{set}_{size}/sample_{i:04}"));
            if !d.join("truth/manifest.json").is_file() {
                continue;
            }
            let truth =
                relievo_nodes_strokeset::folder::load_folder(&d.join("truth")).expect("truth");
            let painting = load(&d.join("painting.png"), &lin).expect("painting");
            let srgb = load(&d.join("painting.png"), &enc).expect("painting");
            let (w, h) = (painting.width(), painting.height());
            let edges = edges_of(&cache, set, i, &srgb);
            for (k, c) in configs.iter().enumerate() {
                let t0 = Instant::now();
                let mask = if c.truth_edges {
                    relievo_nodes_segment::one_sided_boundaries(&truth.labels, w, h)
                } else {
                    edge_mask_hysteresis(&edges, c.tb.threshold, c.tb.weak)
                };
                let mask = fuse_color_edges(&mask, &painting, c.tb.color_step);
                let labels = trapped_ball(&mask, w, h, &c.tb).expect("trapped ball");
                let t1 = Instant::now();
                let merged = merge_regions(&painting, &edges, &labels, &c.merge).expect("merge");
                let t2 = Instant::now();
                let pred = if c.hard {
                    hard_strokes(&painting, &merged).expect("hard")
                } else {
                    soft_segment(&painting, &merged, &c.soft).expect("soft")
                };
                let t3 = Instant::now();
                let m = evaluate_with(&pred, &truth, Regions::Amodal).expect("metrics");
                let a = &mut acc[k][s];
                a[0] += m.mean_iou;
                a[1] += m.f1_at_05;
                a[2] += m.n_pred as f64;
                a[3] += m.n_true as f64;
                a[4] += 1.0;
                times[k][0] += (t1 - t0).as_secs_f64();
                times[k][1] += (t2 - t1).as_secs_f64();
                times[k][2] += (t3 - t2).as_secs_f64();
                if std::env::var("VERBOSE").is_ok() {
                    println!(
                        "{} {set} {i}: {:.3} / {:.3} ({} / {})",
                        c.name, m.mean_iou, m.f1_at_05, m.n_pred, m.n_true
                    );
                }
                if let Ok(save) = std::env::var("SAVE") {
                    let out = PathBuf::from(save).join(&c.name).join(format!("{set}_{i}"));
                    relievo_nodes_strokeset::folder::save_folder_fs(&pred, &out).expect("save");
                }
            }
        }
    }
    for (k, c) in configs.iter().enumerate() {
        let n: f64 = acc[k].iter().map(|a| a[4]).sum();
        print!("{:<24}", c.name);
        for a in &acc[k] {
            if a[4] > 0.0 {
                print!(
                    " | {:.3} / {:.3} ({:5.1}/{:5.1})",
                    a[0] / a[4],
                    a[1] / a[4],
                    a[2] / a[4],
                    a[3] / a[4]
                );
            }
        }
        println!(
            " | tb {:.0} ms merge {:.0} ms soft {:.0} ms",
            1e3 * times[k][0] / n,
            1e3 * times[k][1] / n,
            1e3 * times[k][2] / n
        );
    }
}
