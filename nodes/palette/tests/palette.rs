//! Properties of `hull_palette` on the bench paintings and on degenerate images.

use relievo_nodes_image::io::{self, ChannelMode, DecodeOptions};
use relievo_nodes_palette::{
    ColorSet, Hull, HullParams, LayerOrder, Palette, PaletteError, PaletteSize, hull_palette,
    srgb_code,
};
use relievo_types::Image;
use relievo_value::AnyValue;
use std::path::PathBuf;

const PAINTINGS_256: [&str; 3] = [
    "sakai_flowers_256.png",
    "starry_night_256.png",
    "sunflowers_256.png",
];

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/bench")
        .join(name)
}

fn load(name: &str) -> Image {
    let opts = DecodeOptions {
        channels: ChannelMode::Rgb,
        ..DecodeOptions::default()
    };
    io::load(&data(name), &opts).unwrap()
}

fn fixed(n: u32) -> HullParams {
    HullParams {
        size: PaletteSize::Fixed(n),
        ..HullParams::default()
    }
}

fn hull_of(p: &Palette) -> Hull {
    let pts: Vec<[f64; 3]> = p.colors().iter().map(|c| c.map(f64::from)).collect();
    Hull::from_points(&pts).unwrap()
}

/// Every pixel's 8-bit sRGB colour, `[0, 1]`, straight from the image.
fn pixel_colours(img: &Image) -> Vec<[f64; 3]> {
    img.as_slice()
        .chunks(3)
        .map(|px| [0, 1, 2].map(|k| f64::from(srgb_code(px[k])) / 255.0))
        .collect()
}

fn rms_outside(img: &Image, hull: &Hull) -> f64 {
    let px = pixel_colours(img);
    let s: f64 = px.iter().map(|p| hull.outside_distance(*p).powi(2)).sum();
    (s / px.len() as f64).sqrt()
}

#[test]
fn unclipped_palette_contains_every_pixel_colour() {
    for name in PAINTINGS_256 {
        let img = load(name);
        for n in [4, 6] {
            let p = hull_palette(
                &img,
                &HullParams {
                    clip: false,
                    ..fixed(n)
                },
            )
            .unwrap();
            let h = hull_of(&p);
            let worst = pixel_colours(&img)
                .iter()
                .map(|c| h.outside_distance(*c))
                .fold(0.0, f64::max);
            assert!(worst < 1e-5, "{name} n={n}: a colour {worst} outside");
            assert!(p.rms_outside < 1e-6, "{name} n={n}: {}", p.rms_outside);
        }
    }
}

#[test]
fn reported_rms_outside_matches_a_per_pixel_computation() {
    // Starry Night's simplified hull leaves the cube, so clipping leaves colours outside.
    for name in PAINTINGS_256 {
        let img = load(name);
        for n in [4, 5] {
            let p = hull_palette(&img, &fixed(n)).unwrap();
            let direct = rms_outside(&img, &hull_of(&p));
            assert!(
                (f64::from(p.rms_outside) - direct).abs() < 1e-6,
                "{name} n={n}: reported {} vs {direct}",
                p.rms_outside
            );
        }
    }
}

#[test]
fn clipped_palette_lies_in_the_rgb_cube() {
    let p = hull_palette(&load("starry_night_256.png"), &fixed(6)).unwrap();
    assert!(p.colors().iter().flatten().all(|c| (0.0..=1.0).contains(c)));
}

#[test]
fn palette_has_n_colours() {
    for name in PAINTINGS_256 {
        let img = load(name);
        for n in 4..=8 {
            let p = hull_palette(&img, &fixed(n)).unwrap();
            assert_eq!(p.len(), n as usize, "{name} n={n}: {:?}", p.to_u8());
        }
    }
}

#[derive(serde::Deserialize)]
struct TanEntry {
    image: String,
    n: u32,
    palette_background_first: Option<Vec<[f64; 3]>>,
}

/// The reconstruction quality a palette allows: how far the pixels lie outside its hull
/// (0 = every pixel is a convex combination of the palette), and how big the hull is (a
/// smaller hull leaves the layers more distinct). Compared with Tan et al.'s palettes for
/// the same image and n.
#[test]
fn palette_is_as_tight_as_tan_2016() {
    let json = std::fs::read_to_string(data("tan2016_reference.json")).unwrap();
    let entries: Vec<TanEntry> = serde_json::from_str(&json).unwrap();
    let mut compared = 0;
    for e in &entries {
        let Some(tan) = &e.palette_background_first else {
            continue;
        };
        let img = load(&e.image);
        let tan_pts: Vec<[f64; 3]> = tan.iter().map(|c| c.map(|x| x / 255.0)).collect();
        let tan_hull = Hull::from_points(&tan_pts).unwrap();
        let tan_rms = rms_outside(&img, &tan_hull);
        let ours = hull_palette(&img, &fixed(e.n)).unwrap();
        let ours_hull = hull_of(&ours);
        let our_rms = rms_outside(&img, &ours_hull);
        println!(
            "{} n={}: RMS outside ours {:.3}/255 Tan {:.3}/255; volume ours {:.4} Tan {:.4}",
            e.image,
            e.n,
            our_rms * 255.0,
            tan_rms * 255.0,
            ours_hull.volume(),
            tan_hull.volume()
        );
        assert!(
            our_rms <= tan_rms + 1.0 / 255.0,
            "{} n={}: ours {our_rms} vs Tan {tan_rms}",
            e.image,
            e.n
        );
        assert!(
            ours_hull.volume() <= 1.25 * tan_hull.volume(),
            "{} n={}: volume ours {} vs Tan {}",
            e.image,
            e.n,
            ours_hull.volume(),
            tan_hull.volume()
        );
        compared += 1;
    }
    assert!(compared >= 10);
}

#[test]
fn auto_size_stops_before_the_threshold_is_exceeded() {
    let threshold = 2.0 / 255.0;
    // The RMS rule alone (`auto_reach` off): with it on, Auto may also stop earlier, before a
    // palette colour leaves the painting's colours. The hull alone (`modes` off: the colour
    // modes are added to the simplified hull afterwards; `auto_palette_has_a_colour_per_paint_of_a_ramp`).
    let auto = HullParams {
        size: PaletteSize::Auto(threshold),
        auto_reach: 0.0,
        modes: 0.0,
        ..HullParams::default()
    };
    for name in PAINTINGS_256 {
        let img = load(name);
        let p = hull_palette(&img, &auto).unwrap();
        let n = p.len() as u32;
        println!(
            "{name}: auto n = {n}, RMS outside {:.3}/255",
            p.rms_outside * 255.0
        );
        assert!((4..=auto.auto_max).contains(&n), "{name}: n = {n}");
        assert!(f64::from(p.rms_outside) <= threshold, "{name}");
        // It is the palette of that size, and one collapse further is over the threshold.
        assert_eq!(hull_palette(&img, &fixed(n)).unwrap(), p, "{name}");
        let fewer = hull_palette(&img, &fixed(n - 1)).unwrap();
        assert!(f64::from(fewer.rms_outside) > threshold, "{name}");
    }
}

#[test]
fn palette_does_not_depend_on_the_thread_count() {
    let img = load("starry_night_256.png");
    let run = |threads: usize, params: &HullParams| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let p = pool.install(|| hull_palette(&img, params).unwrap());
        AnyValue::new(p).to_stream()
    };
    for params in [
        fixed(5),
        HullParams {
            size: PaletteSize::Auto(2.0 / 255.0),
            ..HullParams::default()
        },
    ] {
        assert_eq!(run(1, &params), run(2, &params));
    }
}

/// A `w × h` RGB image (linear light) of the given 8-bit sRGB colours, repeated.
fn image_of(w: usize, h: usize, colours: &[[u8; 3]]) -> Image {
    let data = (0..w * h)
        .flat_map(|i| {
            colours[i % colours.len()]
                .map(|c| relievo_nodes_image::srgb::eotf(f32::from(c) / 255.0))
        })
        .collect();
    Image::from_vec(w, h, 3, data).unwrap()
}

#[test]
fn default_order_puts_the_most_common_colour_first_then_lighter_layers() {
    // Mostly mid blue, and a few pixels of red, white, black and yellow.
    let mut colours = vec![[40, 60, 200]; 20];
    colours.extend([[200, 30, 30], [255, 255, 255], [0, 0, 0], [230, 220, 20]]);
    let p = hull_palette(&image_of(24, 4, &colours), &fixed(5)).unwrap();
    let u8s = p.to_u8();
    assert_eq!(u8s[0], [40, 60, 200]);
    assert_eq!(
        &u8s[1..],
        [[255, 255, 255], [230, 220, 20], [200, 30, 30], [0, 0, 0]]
    );
    let dark = hull_palette(
        &image_of(24, 4, &colours),
        &HullParams {
            order: LayerOrder::DarkFirst,
            ..fixed(5)
        },
    )
    .unwrap();
    assert_eq!(dark.to_u8()[0], [0, 0, 0]);
}

#[test]
fn auto_palette_has_a_colour_per_paint_of_a_ramp() {
    // Five paints on a narrow ramp (9 units apart: all but its ends inside the hull), each on a
    // fifth of the pixels with ±1 noise, on off-white paper; the hull alone gives the ramp's
    // ends (and the paper), the modes every paint.
    let paints: Vec<[u8; 3]> = (0..5u8)
        .map(|i| [100 + 9 * i, 70 + 6 * i, 60 + 5 * i])
        .collect();
    let mut colours = Vec::new();
    for p in &paints {
        for d in [0u8, 1, 2, 0, 1] {
            colours.push([p[0] + d / 2, p[1] + d % 2, p[2]]);
        }
    }
    colours.extend([[240, 236, 226]; 5]);
    let img = image_of(30, 30, &colours);
    let hull_only = hull_palette(
        &img,
        &HullParams {
            modes: 0.0,
            ..HullParams::default()
        },
    )
    .unwrap();
    assert!(hull_only.len() <= 4, "{:?}", hull_only.to_u8());
    let p = hull_palette(&img, &HullParams::default()).unwrap();
    let got = p.to_u8();
    assert_eq!(got.len(), 6, "{got:?}");
    for paint in paints.iter().chain([&[240, 236, 226]]) {
        let near = got
            .iter()
            .any(|c| (0..3).all(|k| c[k].abs_diff(paint[k]) <= 2));
        assert!(near, "{paint:?} not in {got:?}");
    }
}

#[test]
fn single_colour_image_gives_one_colour() {
    for (w, h) in [(1, 1), (5, 3)] {
        let p = hull_palette(&image_of(w, h, &[[10, 200, 30]]), &fixed(6)).unwrap();
        assert_eq!(p.to_u8(), [[10, 200, 30]]);
        // The colour itself, up to the f32 rounding of the hull vertex.
        assert!(p.rms_outside < 1e-6);
    }
}

#[test]
fn two_colour_image_gives_a_segment() {
    let p = hull_palette(&image_of(4, 4, &[[255, 0, 0], [0, 0, 255]]), &fixed(6)).unwrap();
    let mut c = p.to_u8();
    c.sort_unstable();
    assert_eq!(c, [[0, 0, 255], [255, 0, 0]]);
    assert!(p.rms_outside < 1e-6);
}

#[test]
fn nan_pixels_do_not_panic() {
    // NaN samples quantise to code 0 (as the PNG encoder writes them).
    let img = image_of(2, 2, &[[255, 0, 0], [0, 255, 0], [0, 0, 255], [9, 9, 9]]);
    let mut data = img.as_slice().to_vec();
    data[4] = f32::NAN;
    let img = Image::from_vec(2, 2, 3, data).unwrap();
    let p = hull_palette(&img, &fixed(4)).unwrap();
    assert!(p.colors().iter().flatten().all(|c| c.is_finite()));
    // Non-finite colours given directly are an error.
    let bad = ColorSet {
        colors: vec![[f64::NAN, 0.0, 0.0]],
        counts: vec![1],
    };
    assert_eq!(
        relievo_nodes_palette::palette_of_colors(&bad, &fixed(4)),
        Err(PaletteError::NonFinite)
    );
}

#[test]
fn fewer_than_four_colours_for_a_colourful_image_is_an_error() {
    let e = hull_palette(&load("sunflowers_256.png"), &fixed(3)).unwrap_err();
    assert!(matches!(e, PaletteError::TooSmall { n: 3, .. }), "{e}");
}
