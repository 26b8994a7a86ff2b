//! LStroke's stroke stage, diagnosed on saved layers: for every sample folder under `DIAG`
//! (each holding `layers/` from `layers.save`, `lines.png` from the graph's `save_lines`, and
//! `truth/`, the true stroke set), runs region variants on the same layers and prints the mean
//! amodal scores (valid, detection, mIoU, F1@0.5, strokes predicted / true) of each:
//!
//! - `probe`: every layer's opacity > 0.5, cut into 8-connected components (under 20 px
//!   dropped), upper layers over lower — the probe of the layers alone;
//! - each `VARIANT` given: `key=value` pairs, comma-separated, over the defaults of
//!   `strokes.mser_coherent` (`Valleys`) and `strokes.collect` (`Grow`): `p` (persistence),
//!   `seed` (seed area, fraction), `lines` (0/1, lines at the minimum for the seeds), `flood`
//!   (0/1, lines in the watershed), `cross` (0/1, crossing split), `bend` (degrees), `level`,
//!   `soft`, `min` (min stroke, fraction), `bottom` (ground share: 0 = the bottom layer is
//!   always the ground).
//!
//! `cargo run --release --example lstroke_diag -- DIAG [VARIANT ...]`
use relievo_nodes_image::io::{ChannelMode, DecodeOptions, load};
use relievo_nodes_metrics::{Regions as Mode, StrokeMetrics, evaluate_with};
use relievo_nodes_strokes::crossing::CrossingParams;
use relievo_nodes_strokes::{
    ExtentParams, GrownParams, RegionEntry, Regions, SeedParams, bottom_is_ground, bottom_visible,
    collect_grown, load_folder, persistence_seeds, with_lines,
};
use relievo_types::{Image, StrokeSet};
use std::path::{Path, PathBuf};

struct Sample {
    name: String,
    w: usize,
    h: usize,
    palette: Vec<[f32; 3]>,
    alphas: Vec<Vec<f32>>,
    lines: Vec<bool>,
    painting: Image,
    truth: StrokeSet,
}

fn load_sample(dir: &Path) -> Option<Sample> {
    let grey = DecodeOptions {
        linearize: false,
        channels: ChannelMode::Gray,
        ..DecodeOptions::default()
    };
    let rgba = DecodeOptions {
        linearize: false,
        channels: ChannelMode::Rgba,
        ..DecodeOptions::default()
    };
    let truth = load_folder(&dir.join("truth")).ok()?;
    let mut palette = Vec::new();
    let mut alphas = Vec::new();
    for i in 0.. {
        let Ok(l) = load(&dir.join(format!("layers/layer_{i}.png")), &rgba) else {
            break;
        };
        let s = l.as_slice();
        // The layer colour is sRGB-encoded in its RGB (linearize off).
        palette.push([s[0], s[1], s[2]]);
        if i > 0 {
            let a = load(&dir.join(format!("layers/alpha_{i}.png")), &grey).ok()?;
            alphas.push(a.as_slice().to_vec());
        } else {
            alphas.push(vec![1.0; l.width() * l.height()]);
        }
    }
    let lines = load(&dir.join("lines.png"), &grey).ok()?;
    // lines.png is the preview: black lines on white.
    let lines: Vec<bool> = lines.as_slice().iter().map(|&v| v < 0.5).collect();
    Some(Sample {
        name: dir.file_name()?.to_string_lossy().into_owned(),
        w: truth.width as usize,
        h: truth.height as usize,
        palette,
        alphas,
        lines,
        painting: truth.painting.clone(),
        truth,
    })
}

#[derive(Clone, Copy)]
struct Variant {
    p: f32,
    seed: f64,
    lines: bool,
    flood: bool,
    cross: bool,
    bend: f32,
    minlen: f32,
    minpx: f32,
    spur: f32,
    level: f32,
    soft: f32,
    min: f64,
    bottom: f64,
}

impl Variant {
    fn parse(s: &str) -> Variant {
        let mut v = Variant {
            p: 0.15,
            seed: 2e-4,
            lines: true,
            flood: true,
            cross: false,
            bend: 40.0,
            minlen: 3.0,
            minpx: 0.0,
            spur: 1.5,
            level: 0.5,
            soft: 0.1,
            min: 3e-4,
            bottom: 0.0,
        };
        for kv in s.split(',').filter(|t| !t.is_empty()) {
            let (k, val) = kv.split_once('=').expect("key=value");
            let f: f64 = val.parse().expect("number");
            match k {
                "p" => v.p = f as f32,
                "seed" => v.seed = f,
                "lines" => v.lines = f != 0.0,
                "flood" => v.flood = f != 0.0,
                "cross" => v.cross = f != 0.0,
                "bend" => v.bend = f as f32,
                "minlen" => v.minlen = f as f32,
                "minpx" => v.minpx = f as f32,
                "spur" => v.spur = f as f32,
                "level" => v.level = f as f32,
                "soft" => v.soft = f as f32,
                "min" => v.min = f,
                "bottom" => v.bottom = f,
                _ => panic!("unknown key {k}"),
            }
        }
        v
    }
}

fn run_variant(s: &Sample, v: &Variant) -> StrokeSet {
    let (w, h) = (s.w, s.h);
    let n = w * h;
    let mut regions = Regions {
        width: w as u32,
        height: h as u32,
        regions: Vec::new(),
    };
    let sp = SeedParams {
        extent: v.level,
        persistence: v.p,
        seed_area: ((v.seed * n as f64).round() as usize).max(1),
        isolated_area: 0,
    };
    let m = s.palette.len() - 1;
    let stacked: Vec<f32> = (0..n)
        .flat_map(|q| (1..=m).map(move |l| (l, q)))
        .map(|(l, q)| s.alphas[l][q])
        .collect();
    let bottom = bottom_visible(&stacked, m);
    let first = usize::from(bottom_is_ground(&bottom, v.level, v.bottom));
    let layer_alpha = |l: usize| if l == 0 { &bottom } else { &s.alphas[l] };
    for layer in first..s.palette.len() {
        let flood = with_lines(layer_alpha(layer), v.lines.then_some(&s.lines[..]));
        for pixels in persistence_seeds(&flood, w, h, &sp) {
            regions.regions.push(RegionEntry {
                pixels,
                layer: layer as u32,
                stability: 0.0,
            });
        }
    }
    let p = GrownParams {
        extent: ExtentParams {
            extent: v.level,
            soft: v.soft,
            rim: (0.01 * w.max(h) as f64).round() as usize,
        },
        min_area: ((v.min * n as f64).round() as usize).max(1),
        max_area: n / 2,
        crossings: v.cross.then(|| CrossingParams {
            max_bend: v.bend,
            min_length: v.minlen,
            min_pixels: v.minpx * w.max(h) as f32,
            spur: v.spur,
            ..CrossingParams::default()
        }),
        shape: None,
        merge: None,
        join: None,
    };
    collect_grown(
        &regions,
        &s.palette,
        |l, q| layer_alpha(l)[q],
        v.flood.then_some(&s.lines[..]),
        &s.painting,
        &p,
    )
    .expect("collect")
}

/// The probe: per layer, α > 0.5 in 8-connected components of 20 px or more.
fn probe(s: &Sample) -> StrokeSet {
    let (w, h) = (s.w, s.h);
    let mut regions = Regions {
        width: w as u32,
        height: h as u32,
        regions: Vec::new(),
    };
    for layer in 1..s.palette.len() {
        let a = &s.alphas[layer];
        let mask: Vec<bool> = a.iter().map(|&v| v > 0.5).collect();
        for comp in relievo_nodes_layers::line_components(&mask, w, h) {
            if comp.len() >= 20 {
                let mut px: Vec<u32> = comp.iter().map(|&q| q as u32).collect();
                px.sort_unstable();
                regions.regions.push(RegionEntry {
                    pixels: px,
                    layer: layer as u32,
                    stability: 0.0,
                });
            }
        }
    }
    let p = GrownParams {
        extent: ExtentParams {
            extent: 0.5,
            soft: 1.0,
            rim: 0,
        },
        min_area: 20,
        max_area: w * h,
        crossings: None,
        shape: None,
        merge: None,
        join: None,
    };
    collect_grown(
        &regions,
        &s.palette,
        |l, q| s.alphas[l][q],
        None,
        &s.painting,
        &p,
    )
    .expect("collect")
}

fn mean(ms: &[StrokeMetrics]) -> String {
    let n = ms.len().max(1) as f64;
    let m = |f: fn(&StrokeMetrics) -> f64| ms.iter().map(f).sum::<f64>() / n;
    format!(
        "valid {:.3} det {:.3} mIoU {:.3} F1 {:.3}  strokes {:.1} / {:.1}",
        m(|x| x.valid_rate),
        m(|x| x.detection_rate),
        m(|x| x.mean_iou),
        m(|x| x.f1_at_05),
        m(|x| x.n_pred as f64),
        m(|x| x.n_true as f64)
    )
}

fn main() {
    let mut args = std::env::args().skip(1);
    let root = PathBuf::from(args.next().expect("usage: lstroke_diag DIAG [VARIANT ...]"));
    let variants: Vec<String> = args.collect();
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&root)
        .expect("DIAG")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.join("truth").exists())
        .collect();
    dirs.sort();
    let samples: Vec<Sample> = dirs.iter().filter_map(|d| load_sample(d)).collect();
    let verbose = std::env::var_os("VERBOSE").is_some();
    let score = |label: &str, f: &dyn Fn(&Sample) -> StrokeSet| {
        let ms: Vec<StrokeMetrics> = samples
            .iter()
            .map(|s| {
                let pred = f(s);
                if let Some(dir) = std::env::var_os("SAVE") {
                    let d = PathBuf::from(dir).join(label).join(&s.name);
                    relievo_nodes_strokes::save_folder_fs(&pred, &d).expect("save");
                }
                let m = evaluate_with(&pred, &s.truth, Mode::Amodal).expect("evaluate");
                if verbose {
                    println!(
                        "  {label} {}: mIoU {:.3} F1 {:.3} n {} m {}",
                        s.name, m.mean_iou, m.f1_at_05, m.n_pred, m.n_true
                    );
                }
                m
            })
            .collect();
        println!("{label:<40} {}", mean(&ms));
    };
    println!(
        "{} samples, {} layers in the first",
        samples.len(),
        samples.first().map_or(0, |s| s.palette.len())
    );
    score("probe", &probe);
    for v in &variants {
        let var = Variant::parse(v);
        score(v, &|s| run_variant(s, &var));
    }
}
