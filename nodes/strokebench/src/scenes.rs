//! Reference images for the painter: procedural scenes and crops of public-domain paintings,
//! posterised to a palette — well-separated colours, or a narrow ramp of near neighbours.
//!
//! Posterising is by luminance: the blurred reference's luminance is cut at its quantiles
//! into as many bands as the palette has colours, so each palette colour paints one band.
//! References are made at [`PLAN`] pixels whatever size the painting is rendered at.

use relievo_nodes_image::io::{self, ChannelMode, DecodeOptions};
use relievo_nodes_image::resize::{Filter, resize};
use relievo_nodes_image::srgb;
use relievo_types::Image;

use crate::noise::Noise;
use crate::rng::Rng;

/// Side of the reference images, in pixels: the painter plans its strokes at this size and
/// renders them at any size.
pub const PLAN: usize = 256;

/// The painting crops shipped in `data/strokebench/crops/` (public domain, see the licence
/// there), compiled in: `(name, PNG bytes)`, 128×128 each (enlarged to [`PLAN`] on use).
pub const CROPS: &[(&str, &[u8])] = &[
    (
        "almond_blossom",
        include_bytes!("../../../data/strokebench/crops/almond_blossom.png"),
    ),
    (
        "cafe_terrace",
        include_bytes!("../../../data/strokebench/crops/cafe_terrace.png"),
    ),
    (
        "irises",
        include_bytes!("../../../data/strokebench/crops/irises.png"),
    ),
    (
        "monet_water_lilies",
        include_bytes!("../../../data/strokebench/crops/monet_water_lilies.png"),
    ),
    (
        "munch_scream",
        include_bytes!("../../../data/strokebench/crops/munch_scream.png"),
    ),
    (
        "sakai_flowers",
        include_bytes!("../../../data/strokebench/crops/sakai_flowers.png"),
    ),
    (
        "self_portrait",
        include_bytes!("../../../data/strokebench/crops/self_portrait.png"),
    ),
    (
        "starry_night",
        include_bytes!("../../../data/strokebench/crops/starry_night.png"),
    ),
    (
        "sunflowers",
        include_bytes!("../../../data/strokebench/crops/sunflowers.png"),
    ),
    (
        "turner_minotaur",
        include_bytes!("../../../data/strokebench/crops/turner_minotaur.png"),
    ),
    (
        "wheatfield_crows",
        include_bytes!("../../../data/strokebench/crops/wheatfield_crows.png"),
    ),
    (
        "yellow_house",
        include_bytes!("../../../data/strokebench/crops/yellow_house.png"),
    ),
];

/// Which palette a painting is posterised to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PaletteKind {
    /// 4–7 colours at least [`MIN_DISTINCT_DISTANCE`] apart (RGB, 8-bit sRGB).
    Distinct,
    /// 4–7 colours on a line in RGB, neighbours 7–11 units apart.
    Ramp,
}

/// Least RGB distance between two colours of a distinct palette.
pub const MIN_DISTINCT_DISTANCE: f32 = 90.0;

/// A palette of `kind`, ordered for posterising (band `i` gets colour `i`; bands go from dark
/// to light): 8-bit sRGB.
#[must_use]
pub fn palette(kind: PaletteKind, rng: &mut Rng) -> Vec<[u8; 3]> {
    let k = rng.range(4, 7);
    match kind {
        PaletteKind::Distinct => loop {
            let mut cols: Vec<[f32; 3]> = Vec::new();
            let mut tries = 0;
            while cols.len() < k && tries < 2000 {
                tries += 1;
                let c = [
                    rng.uniform(10.0, 245.0),
                    rng.uniform(10.0, 245.0),
                    rng.uniform(10.0, 245.0),
                ];
                if cols
                    .iter()
                    .all(|d| dist(&c, d) >= MIN_DISTINCT_DISTANCE + 1.0)
                {
                    cols.push(c);
                }
            }
            if cols.len() == k {
                // Random band order: the colour of a band is unrelated to its brightness.
                rng.shuffle(&mut cols);
                return cols.iter().map(|c| c.map(|v| v.round() as u8)).collect();
            }
        },
        PaletteKind::Ramp => loop {
            // A direction mostly along grey (a brightness ramp) with a random tint.
            let mut d = [
                1.0 + rng.uniform(-0.6, 0.6),
                1.0 + rng.uniform(-0.6, 0.6),
                1.0 + rng.uniform(-0.6, 0.6),
            ];
            let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            d = d.map(|v| v / n);
            let start = [
                rng.uniform(40.0, 170.0),
                rng.uniform(40.0, 170.0),
                rng.uniform(40.0, 170.0),
            ];
            let mut cols = vec![start.map(f32::round)];
            for _ in 1..k {
                let step = rng.uniform(7.5, 10.5);
                let last = *cols.last().expect("one colour");
                cols.push([0, 1, 2].map(|c| (last[c] + step * d[c]).round()));
            }
            let ok = cols
                .iter()
                .all(|c| c.iter().all(|v| (0.0..=255.0).contains(v)))
                && cols
                    .windows(2)
                    .all(|w| (7.0..=11.0).contains(&dist(&w[0], &w[1])));
            if ok {
                return cols.iter().map(|c| c.map(|v| v as u8)).collect();
            }
        },
    }
}

/// Euclidean distance of two RGB colours.
#[must_use]
pub fn dist(a: &[f32; 3], b: &[f32; 3]) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// A reference: per pixel the palette index of its band, and a smooth luminance (for stroke
/// directions), both [`PLAN`]×[`PLAN`].
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    /// The palette, 8-bit sRGB.
    pub palette: Vec<[u8; 3]>,
    /// Palette index per pixel, row-major.
    pub index: Vec<u8>,
    /// Luminance of the blurred source, in `[0, 1]`, row-major.
    pub luminance: Vec<f32>,
    /// Where it came from (`procedural`, or the crop's name).
    pub source: String,
}

/// A scene shape: colour, centre, radii, rotation, whether it is a band.
type Shape = ([f32; 3], [f32; 2], [f32; 2], f32, bool);

/// A procedural scene (sRGB values in `[0, 1]`, [`PLAN`]²): a tilted gradient, 3–7 soft
/// blobs and bands of random colours, and low-frequency colour noise.
#[must_use]
pub fn procedural(rng: &mut Rng) -> Vec<[f32; 3]> {
    let n = PLAN;
    let mut col = || [rng.f32(), rng.f32(), rng.f32()];
    let (c0, c1) = (col(), col());
    let ang = rng.uniform(0.0, std::f32::consts::TAU);
    let (ga, gb) = (ang.cos(), ang.sin());
    let shapes: Vec<Shape> = (0..rng.range(3, 7))
        .map(|_| {
            (
                [rng.f32(), rng.f32(), rng.f32()],
                [rng.uniform(0.1, 0.9), rng.uniform(0.1, 0.9)],
                [rng.uniform(0.08, 0.35), rng.uniform(0.08, 0.35)],
                rng.uniform(0.0, std::f32::consts::PI),
                rng.chance(0.3),
            )
        })
        .collect();
    let noise = Noise::new(rng.next_u64());
    let mut out = Vec::with_capacity(n * n);
    for y in 0..n {
        for x in 0..n {
            let (u, v) = ((x as f32 + 0.5) / n as f32, (y as f32 + 0.5) / n as f32);
            let g = (((u - 0.5) * ga + (v - 0.5) * gb) + 0.5).clamp(0.0, 1.0);
            let mut c = [0, 1, 2].map(|i| c0[i] + (c1[i] - c0[i]) * g);
            for (sc, centre, radii, rot, band) in &shapes {
                let (dx, dy) = (u - centre[0], v - centre[1]);
                let (a, b) = (
                    dx * rot.cos() + dy * rot.sin(),
                    -dx * rot.sin() + dy * rot.cos(),
                );
                let r = if *band {
                    (b / radii[1] + 0.3 * (a * 9.0).sin()).abs()
                } else {
                    ((a / radii[0]).powi(2) + (b / radii[1]).powi(2)).sqrt()
                };
                let m = (1.0 - r).clamp(0.0, 1.0).powf(0.5);
                for i in 0..3 {
                    c[i] += (sc[i] - c[i]) * m;
                }
            }
            let w = noise.fbm(u * 4.0, v * 4.0, 3) - 0.5;
            out.push(c.map(|v| (v + 0.25 * w).clamp(0.0, 1.0)));
        }
    }
    out
}

/// Shipped crop `i` (modulo their number), enlarged to [`PLAN`]² (bilinear), sRGB values in
/// `[0, 1]`.
///
/// # Panics
/// Never for the shipped crops (a test decodes them all).
#[must_use]
pub fn crop(i: usize) -> Vec<[f32; 3]> {
    let (_, bytes) = CROPS[i % CROPS.len()];
    let img = io::decode(
        bytes,
        &DecodeOptions {
            linearize: false,
            channels: ChannelMode::Rgb,
            ..DecodeOptions::default()
        },
    )
    .expect("shipped crops decode");
    let img = resize(&img, PLAN, PLAN, Filter::Triangle).expect("non-zero size");
    img.as_slice()
        .chunks_exact(3)
        .map(|p| [p[0], p[1], p[2]].map(|v| v.clamp(0.0, 1.0)))
        .collect()
}

/// Separable Gaussian blur of a scalar field (`n`×`n`), clamped edges.
#[must_use]
pub fn blur(field: &[f32], n: usize, sigma: f32) -> Vec<f32> {
    if sigma <= 0.0 {
        return field.to_vec();
    }
    let r = (3.0 * sigma).ceil() as isize;
    let k: Vec<f32> = (-r..=r)
        .map(|i| (-(i * i) as f32 / (2.0 * sigma * sigma)).exp())
        .collect();
    let norm: f32 = k.iter().sum();
    let pass = |src: &[f32], horizontal: bool| -> Vec<f32> {
        let mut out = vec![0.0; src.len()];
        for y in 0..n {
            for x in 0..n {
                let mut s = 0.0;
                for (j, &kv) in k.iter().enumerate() {
                    let o = j as isize - r;
                    let (xx, yy) = if horizontal {
                        ((x as isize + o).clamp(0, n as isize - 1) as usize, y)
                    } else {
                        (x, (y as isize + o).clamp(0, n as isize - 1) as usize)
                    };
                    s += kv * src[yy * n + xx];
                }
                out[y * n + x] = s / norm;
            }
        }
        out
    };
    pass(&pass(field, true), false)
}

/// The reference of a painting: `source` (sRGB values, [`PLAN`]²) blurred a little and cut
/// into luminance bands at its quantiles, one band per colour of `palette`.
#[must_use]
pub fn posterise(source: &[[f32; 3]], palette: Vec<[u8; 3]>, name: String) -> Reference {
    let n = PLAN;
    let lum: Vec<f32> = source
        .iter()
        .map(|c| {
            let lin = c.map(srgb::eotf);
            srgb::oetf(0.2126 * lin[0] + 0.7152 * lin[1] + 0.0722 * lin[2])
        })
        .collect();
    let smooth = blur(&lum, n, 2.0);
    let mut sorted = smooth.clone();
    sorted.sort_by(f32::total_cmp);
    let k = palette.len();
    let cuts: Vec<f32> = (1..k).map(|i| sorted[i * sorted.len() / k]).collect();
    let index = smooth
        .iter()
        .map(|&v| cuts.iter().filter(|&&c| v >= c).count() as u8)
        .collect();
    Reference {
        palette,
        index,
        luminance: smooth,
        source: name,
    }
}

/// A light sRGB image of a reference (each pixel its palette colour), for people.
#[must_use]
pub fn preview(r: &Reference) -> Image {
    let data = r
        .index
        .iter()
        .flat_map(|&i| r.palette[usize::from(i)].map(|c| srgb::eotf(f32::from(c) / 255.0)))
        .collect();
    Image::from_vec(PLAN, PLAN, 3, data).expect("PLAN² pixels")
}
