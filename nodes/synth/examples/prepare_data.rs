//! Rebuilds the bundled data of this crate from the project's shared data folder:
//! `data/brushes/` (stroke alpha maps, downscaled) and the extra `data/paintings/` scenes.
//!
//! ```text
//! cargo run --release -p relievo-nodes-synth --example prepare_data -- SHARED_DATA REPO_DATA
//! ```
//!
//! - Brushes (`SHARED_DATA/brushes/{scanned-ink,oil}/*.png`, white = paint): decoded as data
//!   (no sRGB curve), scan noise removed (values at or below [`FLOOR`] become 0, the rest is
//!   stretched back to `[0, 1]`), cropped to the solidly painted pixels (alpha > 0.5) plus a
//!   [`MARGIN`]-pixel margin,
//!   reduced (triangle filter, in linear units) so the longer side is at most [`BRUSH_SIDE`]
//!   pixels, and written as 8-bit grey PNGs. Licence files are copied beside them.
//! - Paintings ([`PAINTINGS`]): decoded to linear RGB, reduced to at most [`PAINTING_SIDE`]
//!   pixels on the longer side and written as 8-bit sRGB PNGs named `STEM_small.png`.

use std::path::{Path, PathBuf};

use relievo_nodes_image::io::{
    self, BitDepth, ChannelMode, DecodeOptions, EncodeOptions, Transfer,
};
use relievo_nodes_image::resize::{self, Filter};
use relievo_types::Image;

/// Longest side of a bundled brush.
const BRUSH_SIDE: usize = 64;
/// Alpha at or below this is scan noise.
const FLOOR: f32 = 0.08;
/// Pixels kept around the solidly painted part (alpha > 0.5) when cropping; scan specks
/// farther out are dropped with the crop.
const MARGIN: usize = 3;
/// Longest side of a bundled painting.
const PAINTING_SIDE: usize = 256;
/// Paintings copied (file in `SHARED_DATA/paintings/`).
const PAINTINGS: [&str; 3] = [
    "starry_night_1024.jpg",
    "sunflowers_1889.jpg",
    "almond_blossom.jpg",
];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<PathBuf> = std::env::args_os().skip(1).map(PathBuf::from).collect();
    let [src, dst] = args.as_slice() else {
        return Err("usage: prepare_data SHARED_DATA REPO_DATA".into());
    };
    for (set, licences) in [
        ("scanned-ink", &["LICENSE"][..]),
        ("oil", &["LICENSE-CC0"][..]),
    ] {
        let from = src.join("brushes").join(set);
        let to = dst.join("brushes").join(set);
        std::fs::create_dir_all(&to)?;
        for l in licences {
            std::fs::copy(from.join(l), to.join(l))?;
        }
        let mut files: Vec<PathBuf> = std::fs::read_dir(&from)?
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|e| e == "png"))
            .collect();
        files.sort();
        for f in files {
            let out = brush(&f)?;
            let name = f.file_name().ok_or("no file name")?;
            let png = io::encode_png(
                &out,
                &EncodeOptions {
                    bit_depth: BitDepth::Eight,
                    transfer: Transfer::Linear,
                },
            )?;
            std::fs::write(to.join(name), &png)?;
            println!(
                "{} -> {}x{} ({} bytes)",
                f.display(),
                out.width(),
                out.height(),
                png.len()
            );
        }
    }
    for p in PAINTINGS {
        let img = io::load(
            &src.join("paintings").join(p),
            &DecodeOptions {
                channels: ChannelMode::Rgb,
                ..DecodeOptions::default()
            },
        )?;
        let (w, h) = resize::fit_size(img.width(), img.height(), PAINTING_SIDE);
        let small = resize::resize(&img, w, h, Filter::Triangle)?;
        let stem = Path::new(p).file_stem().ok_or("no stem")?.to_string_lossy();
        let stem = stem.trim_end_matches("_1024");
        std::fs::create_dir_all(dst.join("paintings"))?;
        let out = dst.join("paintings").join(format!("{stem}_small.png"));
        io::save_png(&small, &out, &EncodeOptions::default())?;
        println!("{p} -> {} ({w}x{h})", out.display());
    }
    Ok(())
}

/// One cleaned, cropped, reduced brush.
fn brush(path: &Path) -> Result<Image, Box<dyn std::error::Error>> {
    let img = io::load(
        path,
        &DecodeOptions {
            linearize: false,
            channels: ChannelMode::Gray,
            ..DecodeOptions::default()
        },
    )?;
    let (w, h) = (img.width(), img.height());
    if std::env::var_os("STATS").is_some() {
        let mut hist = [0usize; 20];
        for &v in img.as_slice() {
            hist[((v * 20.0) as usize).min(19)] += 1;
        }
        println!("{}: {hist:?}", path.display());
    }
    let a: Vec<f32> = img
        .as_slice()
        .iter()
        .map(|&v| ((v - FLOOR) / (1.0 - FLOOR)).clamp(0.0, 1.0))
        .collect();
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for y in 0..h {
        for x in 0..w {
            if a[y * w + x] > 0.5 {
                (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x + 1), y1.max(y + 1));
            }
        }
    }
    if x0 >= x1 {
        return Err(format!("{} is empty", path.display()).into());
    }
    let m = MARGIN;
    let (x0, y0, x1, y1) = (
        x0.saturating_sub(m),
        y0.saturating_sub(m),
        (x1 + m).min(w),
        (y1 + m).min(h),
    );
    let (cw, ch) = (x1 - x0, y1 - y0);
    let mut crop = Vec::with_capacity(cw * ch);
    for y in y0..y1 {
        crop.extend_from_slice(&a[y * w + x0..y * w + x1]);
    }
    let crop = Image::from_vec(cw, ch, 1, crop)?;
    let (nw, nh) = resize::fit_size(cw, ch, BRUSH_SIDE.min(cw.max(ch)));
    Ok(resize::resize(&crop, nw, nh, Filter::Triangle)?)
}
