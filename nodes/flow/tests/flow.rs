//! Behaviour of the edge tangent flow and the coherent lines on small synthetic images.

use relievo_nodes_flow::{
    EtfParams, FdogParams, FlowError, FlowField, coherent_lines, edge_tangent_flow, flow_preview,
    initial_flow, lines_mask, lines_preview, refine_flow,
};
use relievo_types::Image;
use relievo_value::{AnyValue, ValueType, decode_stream};
use std::path::PathBuf;

/// A deterministic value in `[-1, 1)` per integer.
fn noise(i: usize) -> f32 {
    use relievo_nodes_image::raster::rng::{GOLDEN_GAMMA, splitmix_mix};
    let z = splitmix_mix((i as u64).wrapping_mul(GOLDEN_GAMMA) ^ 0x1234_5678);
    (z >> 40) as f32 / (1u64 << 23) as f32 - 1.0
}

fn image(w: usize, h: usize, f: impl Fn(usize, usize) -> f32) -> Image {
    Image::from_vec(w, h, 1, (0..w * h).map(|i| f(i % w, i / w)).collect()).unwrap()
}

/// Coverage of pixel (x, y) by the disc, 8×8 supersampled.
fn disc_coverage(x: usize, y: usize, cx: f32, cy: f32, r: f32) -> f32 {
    const S: usize = 8;
    let mut n = 0;
    for sy in 0..S {
        for sx in 0..S {
            let px = x as f32 - 0.5 + (sx as f32 + 0.5) / S as f32;
            let py = y as f32 - 0.5 + (sy as f32 + 0.5) / S as f32;
            if (px - cx).hypot(py - cy) < r {
                n += 1;
            }
        }
    }
    n as f32 / (S * S) as f32
}

fn square_image(w: usize, lo: usize, hi: usize) -> Image {
    image(w, w, |x, y| {
        if (lo..hi).contains(&x) && (lo..hi).contains(&y) {
            0.0
        } else {
            1.0
        }
    })
}

#[test]
fn etf_on_a_vertical_step_edge_is_vertical() {
    let img = image(32, 24, |x, _| if x < 16 { 0.1 } else { 0.9 });
    let f = edge_tangent_flow(&img, &EtfParams::default()).unwrap();
    let mut along_edge = 0;
    for y in 0..24 {
        for x in 0..32 {
            let t = f.tangent_at(x, y);
            if (15..=16).contains(&x) {
                along_edge += 1;
                assert!(t[1].abs() > 0.99, "({x}, {y}): {t:?}");
                assert_eq!(f.magnitude[y * 32 + x], 1.0);
            } else {
                // No gradient: no tangent (Eq. 4.4 keeps zero tangents zero).
                assert_eq!(t, [0.0, 0.0], "({x}, {y})");
            }
        }
    }
    assert_eq!(along_edge, 48);
}

/// Mean and worst `|cos|` between the tangents and the radial direction from `(cx, cy)`
/// (the true gradient direction of a radially symmetric image), over the pixels at distance
/// `d` from the centre where `keep(d)`.
fn radial_cos(f: &FlowField, cx: f32, cy: f32, keep: impl Fn(f32) -> bool) -> (f32, f32, usize) {
    let (mut sum, mut worst, mut n) = (0.0f32, 0.0f32, 0);
    for y in 0..f.height {
        for x in 0..f.width {
            let (dx, dy) = (x as f32 - cx, y as f32 - cy);
            let d = dx.hypot(dy);
            if keep(d) {
                let t = f.tangent_at(x, y);
                assert!(t != [0.0, 0.0], "({x}, {y}) has no tangent");
                let c = (t[0] * dx + t[1] * dy).abs() / d;
                sum += c;
                worst = worst.max(c);
                n += 1;
            }
        }
    }
    (sum / n as f32, worst, n)
}

#[test]
fn etf_on_a_disc_is_perpendicular_to_the_gradient() {
    // A dark disc with a soft (logistic, about 2 px wide) rim. With a rim as sharp as an
    // anti-aliased pixel edge the staircase of the raster itself tilts the Sobel gradients
    // by a few degrees; the tolerance for that case is looser (mean < 0.05).
    let (cx, cy, r) = (32.3f32, 31.6f32, 20.0f32);
    let soft = image(64, 64, |x, y| {
        let d = (x as f32 - cx).hypot(y as f32 - cy);
        0.8 - 0.6 / (1.0 + (1.7 * (d - r)).exp())
    });
    let f = edge_tangent_flow(&soft, &EtfParams::default()).unwrap();
    let (mean, worst, n) = radial_cos(&f, cx, cy, |d| (d - r).abs() < 1.0);
    assert!(n > 200, "{n} boundary pixels");
    assert!(mean < 0.015, "mean |cos(t, ∇I)| = {mean}");
    assert!(worst < 0.03, "worst |cos(t, ∇I)| = {worst}");

    let sharp = image(64, 64, |x, y| 0.8 - 0.6 * disc_coverage(x, y, cx, cy, r));
    let f = edge_tangent_flow(&sharp, &EtfParams::default()).unwrap();
    let (mean, worst, _) = radial_cos(&f, cx, cy, |d| (d - r).abs() < 1.0);
    assert!(mean < 0.05, "sharp rim: mean |cos(t, ∇I)| = {mean}");
    assert!(worst < 0.1, "sharp rim: worst |cos(t, ∇I)| = {worst}");
}

/// Noisy concentric rings: `0.5 + 0.35 sin(2π d / 10)` plus noise.
fn rings(w: usize, cx: f32, cy: f32) -> Image {
    image(w, w, |x, y| {
        let d = (x as f32 - cx).hypot(y as f32 - cy);
        0.5 + 0.35 * (std::f32::consts::TAU * d / 10.0).sin() + 0.08 * noise(y * w + x)
    })
}

/// Mean `1 − |t(x) · t(x')|` over horizontally and vertically adjacent pixel pairs in the
/// interior `[m, size − m)`: 0 for a perfectly smooth line field.
fn roughness(f: &FlowField, m: usize) -> f32 {
    let (mut sum, mut n) = (0.0f32, 0);
    for y in m..f.height - m {
        for x in m..f.width - m {
            let t = f.tangent_at(x, y);
            for u in [f.tangent_at(x + 1, y), f.tangent_at(x, y + 1)] {
                sum += 1.0 - (t[0] * u[0] + t[1] * u[1]).abs();
                n += 1;
            }
        }
    }
    sum / n as f32
}

#[test]
fn etf_iterations_make_noisy_rings_smoother_and_closer_to_perpendicular() {
    let (w, cx, cy) = (72, 35.7f32, 36.2f32);
    let img = rings(w, cx, cy);
    let flow = |iterations| {
        edge_tangent_flow(
            &img,
            &EtfParams {
                iterations,
                ..EtfParams::default()
            },
        )
        .unwrap()
    };
    let (f0, f1, f3) = (flow(0), flow(1), flow(3));
    let ring_zone = |d: f32| (6.0..30.0).contains(&d);
    let (c0, c1, c3) = (
        radial_cos(&f0, cx, cy, ring_zone).0,
        radial_cos(&f1, cx, cy, ring_zone).0,
        radial_cos(&f3, cx, cy, ring_zone).0,
    );
    assert!(c1 < c0 && c3 < 0.6 * c0, "mean |cos| {c0} → {c1} → {c3}");
    assert!(c3 < 0.1, "mean |cos| after 3 iterations {c3}");
    let (r0, r1, r3) = (roughness(&f0, 6), roughness(&f1, 6), roughness(&f3, 6));
    assert!(
        r1 < r0 && r3 < r1 && r3 < 0.5 * r0,
        "roughness {r0} → {r1} → {r3}"
    );
}

#[test]
fn etf_ignores_the_signs_of_the_tangents() {
    // φ (Eq. 4.5) makes t and −t the same line: flipping any initial tangents flips exactly
    // the same output tangents and changes nothing else, bit for bit.
    let img = rings(40, 19.4, 20.3);
    let t0 = initial_flow(&img, true).unwrap();
    let mut flipped = t0.clone();
    let flip: Vec<bool> = (0..t0.tangent.len())
        .map(|i| noise(7 * i + 3) < 0.0)
        .collect();
    for (t, &f) in flipped.tangent.iter_mut().zip(&flip) {
        if f {
            *t = [-t[0], -t[1]];
        }
    }
    let p = EtfParams::default();
    let (a, b) = (
        refine_flow(&t0, &p).unwrap(),
        refine_flow(&flipped, &p).unwrap(),
    );
    assert_eq!(a.magnitude, b.magnitude);
    let mut nonzero = 0;
    for ((s, t), &f) in a.tangent.iter().zip(&b.tangent).zip(&flip) {
        let expect = if f { [-s[0], -s[1]] } else { *s };
        assert_eq!(*t, expect);
        nonzero += usize::from(*s != [0.0, 0.0]);
    }
    assert!(nonzero > 1000 && flip.iter().filter(|&&f| f).count() > 500);
    // And edge_tangent_flow is initial_flow followed by refine_flow.
    assert_eq!(edge_tangent_flow(&img, &p).unwrap(), a);
}

/// Mean angle (radians) between the tangents in columns `cols` and the vertical.
fn mean_deviation(f: &FlowField, cols: std::ops::RangeInclusive<usize>) -> f32 {
    let mut sum = 0.0;
    let mut n = 0;
    for y in 4..f.height - 4 {
        for x in cols.clone() {
            let t = f.tangent_at(x, y);
            sum += t[0].abs().min(1.0).asin();
            n += 1;
        }
    }
    sum / n as f32
}

#[test]
fn etf_iterations_smooth_a_noisy_edge() {
    let img = image(48, 48, |x, y| {
        let base = if x < 24 { 0.25 } else { 0.75 };
        base + 0.12 * noise(y * 48 + x)
    });
    let dev = |iterations| {
        let p = EtfParams {
            iterations,
            ..EtfParams::default()
        };
        mean_deviation(&edge_tangent_flow(&img, &p).unwrap(), 23..=24)
    };
    let (d0, d1, d3) = (dev(0), dev(1), dev(3));
    // The first update does most of the work; later ones stay at the noise floor.
    assert!(
        d1 < 0.5 * d0 && d3 < 0.5 * d0,
        "deviation {d0} → {d1} → {d3}"
    );
}

/// Euclidean distance transform by brute force (small images only).
fn near(set: &[(usize, usize)], x: usize, y: usize, r: f32) -> bool {
    set.iter()
        .any(|&(a, b)| (a as f32 - x as f32).hypot(b as f32 - y as f32) <= r)
}

#[test]
fn fdog_lines_trace_a_square() {
    let (w, lo, hi) = (48, 14, 34);
    let img = square_image(w, lo, hi);
    let flow = edge_tangent_flow(&img, &EtfParams::default()).unwrap();
    let lines = coherent_lines(&img, &flow, &FdogParams::default()).unwrap();
    assert_eq!((lines.width(), lines.height(), lines.channels()), (w, w, 1));
    assert!(lines.as_slice().iter().all(|&v| v == 0.0 || v == 1.0));
    let inside = |x: usize, y: usize| (lo..hi).contains(&x) && (lo..hi).contains(&y);
    // Boundary: square pixels with a 4-neighbour outside it.
    let mut boundary = vec![];
    let mut line_px = vec![];
    for y in 0..w {
        for x in 0..w {
            if inside(x, y)
                && (!inside(x - 1, y)
                    || !inside(x + 1, y)
                    || !inside(x, y - 1)
                    || !inside(x, y + 1))
            {
                boundary.push((x, y));
            }
            if lines.as_slice()[y * w + x] == 1.0 {
                line_px.push((x, y));
            }
        }
    }
    let covered = boundary
        .iter()
        .filter(|&&(x, y)| near(&line_px, x, y, 2.0))
        .count();
    let stray = line_px
        .iter()
        .filter(|&&(x, y)| !near(&boundary, x, y, 2.0))
        .count();
    assert!(
        covered as f32 >= 0.9 * boundary.len() as f32,
        "{covered} of {} boundary pixels have a line within 2 px",
        boundary.len()
    );
    assert!(
        stray as f32 <= 0.05 * line_px.len() as f32,
        "{stray} of {} line pixels are farther than 2 px",
        line_px.len()
    );
}

#[test]
fn fdog_lines_lie_on_a_step_edge() {
    // Vertical step between columns 19 and 20 (dark left). Kang's FDoG draws the line on the
    // dark side of the edge, within a pixel or two of it, along its whole length.
    let (w, h, edge) = (40usize, 32usize, 20usize);
    let img = image(w, h, |x, _| if x < edge { 0.15 } else { 0.85 });
    let flow = edge_tangent_flow(&img, &EtfParams::default()).unwrap();
    let mask = lines_mask(&coherent_lines(&img, &flow, &FdogParams::default()).unwrap());
    let mut far = 0;
    for y in 0..h {
        let row: Vec<usize> = (0..w).filter(|&x| mask[y * w + x]).collect();
        assert!(!row.is_empty(), "row {y} has no line");
        // Distance from pixel centre x to the edge at x = edge − ½.
        far += row
            .iter()
            .filter(|&&x| (x as f32 - (edge as f32 - 0.5)).abs() > 2.0)
            .count();
        assert!(row.len() <= 3, "row {y}: line pixels {row:?}");
    }
    assert_eq!(far, 0, "{far} line pixels farther than 2 px from the edge");
}

#[test]
fn smoke_on_a_bundled_painting() {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data/paintings/irises_small.png");
    let img = relievo_nodes_image::io::load(&path, &Default::default()).unwrap();
    let flow = edge_tangent_flow(&img, &EtfParams::default()).unwrap();
    flow.validate().unwrap();
    assert_eq!(flow.size(), (img.width(), img.height()));
    let nonzero = flow.tangents().iter().filter(|t| **t != [0.0, 0.0]).count();
    assert!(
        nonzero as f32 > 0.9 * flow.tangents().len() as f32,
        "{nonzero} tangents"
    );
    let lines = coherent_lines(&img, &flow, &FdogParams::default()).unwrap();
    let mask = lines_mask(&lines);
    let frac = mask.iter().filter(|&&l| l).count() as f32 / mask.len() as f32;
    // A painting has lines, but is not mostly lines.
    assert!((0.01..0.4).contains(&frac), "line fraction {frac}");
    let preview = flow_preview(&flow);
    assert_eq!((preview.width(), preview.height()), flow.size());
    if let Some(dir) = std::env::var_os("FLOW_SMOKE_OUT") {
        let dir = PathBuf::from(dir);
        let o = relievo_nodes_image::io::EncodeOptions::default();
        relievo_nodes_image::io::save_png(&lines_preview(&lines), &dir.join("lines.png"), &o)
            .unwrap();
        relievo_nodes_image::io::save_png(&preview, &dir.join("flow.png"), &o).unwrap();
    }
}

#[test]
fn fdog_on_constant_images_draws_nothing() {
    for (c, v) in [(1, 0.0), (1, 0.5), (1, 1.0), (3, 0.3), (4, 0.7)] {
        let img = Image::filled(20, 15, c, v);
        let flow = edge_tangent_flow(&img, &EtfParams::default()).unwrap();
        assert!(flow.tangent.iter().all(|t| *t == [0.0, 0.0]));
        assert!(flow.magnitude.iter().all(|m| *m == 0.0));
        let lines = coherent_lines(&img, &flow, &FdogParams::default()).unwrap();
        assert!(lines.as_slice().iter().all(|&l| l == 0.0), "{c} ch, {v}");
        assert!(lines_preview(&lines).as_slice().iter().all(|&p| p == 1.0));
    }
    // Also along an arbitrary (non-zero) flow: the DoG of a constant is (1 − ρ) I ≥ 0.
    let img = Image::filled(9, 9, 1, 0.4);
    let t: Vec<[f32; 2]> = (0..81)
        .map(|i| {
            let a = i as f32 * 0.7;
            [a.cos(), a.sin()]
        })
        .collect();
    let flow = FlowField::new(9, 9, t, vec![0.5; 81]).unwrap();
    let lines = coherent_lines(&img, &flow, &FdogParams::default()).unwrap();
    assert!(lines.as_slice().iter().all(|&l| l == 0.0));
}

#[test]
fn iterated_fdog_keeps_and_extends_lines() {
    let img = square_image(40, 12, 28);
    let flow = edge_tangent_flow(&img, &EtfParams::default()).unwrap();
    let one = coherent_lines(&img, &flow, &FdogParams::default()).unwrap();
    let three = coherent_lines(
        &img,
        &flow,
        &FdogParams {
            iterations: 3,
            ..FdogParams::default()
        },
    )
    .unwrap();
    let count = |i: &Image| i.as_slice().iter().filter(|&&v| v == 1.0).count();
    assert!(
        count(&three) >= count(&one),
        "{} vs {}",
        count(&three),
        count(&one)
    );
}

fn test_painting(w: usize, h: usize) -> Image {
    image(w, h, |x, y| {
        let (fx, fy) = (x as f32, y as f32);
        let mut v = 0.85;
        v -= 0.6 * disc_coverage(x, y, 0.3 * w as f32, 0.4 * h as f32, 0.22 * h as f32);
        if (fx - 0.7 * w as f32).abs() < 0.15 * w as f32
            && (fy - 0.6 * h as f32).abs() < 0.2 * h as f32
        {
            v = 0.2;
        }
        // A diagonal brush stroke.
        let d = (fx - fy * 0.8 - 0.1 * w as f32).abs();
        if d < 2.5 {
            v *= 0.3;
        }
        v + 0.03 * noise(y * w + x)
    })
}

#[test]
fn identical_bytes_with_one_and_two_threads() {
    let img = test_painting(64, 48);
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let flow = edge_tangent_flow(&img, &EtfParams::default()).unwrap();
            let lines = coherent_lines(
                &img,
                &flow,
                &FdogParams {
                    iterations: 2,
                    ..FdogParams::default()
                },
            )
            .unwrap();
            let preview = flow_preview(&flow);
            (
                AnyValue::new(flow).to_stream(),
                AnyValue::new(lines).to_stream(),
                AnyValue::new(preview).to_stream(),
            )
        })
    };
    let a = run(1);
    assert_eq!(a, run(2));
    assert_eq!(a, run(3));
}

#[test]
fn flow_field_value_round_trips() {
    let flow = edge_tangent_flow(&test_painting(20, 16), &EtfParams::default()).unwrap();
    let stream = AnyValue::new(flow.clone()).to_stream();
    let back = decode_stream(&ValueType::of::<FlowField>(), &stream).unwrap();
    assert_eq!(back.downcast_ref::<FlowField>(), Some(&flow));
}

#[test]
fn bad_input_gives_errors_or_defined_output() {
    // NaN and infinite samples.
    let mut data = vec![0.5f32; 16];
    data[5] = f32::NAN;
    let nan = Image::from_vec(4, 4, 1, data.clone()).unwrap();
    assert!(matches!(
        edge_tangent_flow(&nan, &EtfParams::default()),
        Err(FlowError::NonFinite { x: 1, y: 1, .. })
    ));
    data[5] = f32::INFINITY;
    let inf = Image::from_vec(4, 4, 1, data.clone()).unwrap();
    assert!(edge_tangent_flow(&inf, &EtfParams::default()).is_err());
    let ok = Image::filled(4, 4, 1, 0.5);
    let flow = edge_tangent_flow(&ok, &EtfParams::default()).unwrap();
    assert!(coherent_lines(&inf, &flow, &FdogParams::default()).is_err());
    data[5] = 1e30;
    let huge = Image::from_vec(4, 4, 1, data).unwrap();
    let linear = EtfParams {
        srgb_encode: false,
        ..EtfParams::default()
    };
    assert!(matches!(
        edge_tangent_flow(&huge, &linear),
        Err(FlowError::OutOfRange { .. })
    ));

    // 1×1 and one-pixel-wide images.
    for (w, h) in [(1, 1), (1, 7), (7, 1), (2, 2)] {
        let img = image(w, h, |x, y| ((x + y) % 2) as f32);
        let flow = edge_tangent_flow(&img, &EtfParams::default()).unwrap();
        flow.validate().unwrap();
        let lines = coherent_lines(&img, &flow, &FdogParams::default()).unwrap();
        assert_eq!((lines.width(), lines.height()), (w, h));
        assert_eq!(flow_preview(&flow).width(), w);
    }
    let one = Image::filled(1, 1, 3, 0.2);
    let flow = edge_tangent_flow(&one, &EtfParams::default()).unwrap();
    assert_eq!(flow.tangent, [[0.0, 0.0]]);

    // Parameters out of range.
    for p in [
        EtfParams {
            radius: 0,
            ..EtfParams::default()
        },
        EtfParams {
            eta: f32::NAN,
            ..EtfParams::default()
        },
        EtfParams {
            iterations: 1000,
            ..EtfParams::default()
        },
    ] {
        assert!(matches!(
            edge_tangent_flow(&ok, &p),
            Err(FlowError::Param { .. })
        ));
    }
    // Radius 1: Ω(x) = {x}, an identity update.
    let img = test_painting(16, 16);
    let p0 = EtfParams {
        iterations: 0,
        ..EtfParams::default()
    };
    let p1 = EtfParams {
        radius: 1,
        ..EtfParams::default()
    };
    let (a, b) = (
        edge_tangent_flow(&img, &p0).unwrap(),
        edge_tangent_flow(&img, &p1).unwrap(),
    );
    assert_eq!(a.magnitude, b.magnitude);
    for (s, t) in a.tangent.iter().zip(&b.tangent) {
        assert!((s[0] - t[0]).abs() < 1e-6 && (s[1] - t[1]).abs() < 1e-6);
    }

    // Malformed or mismatched flow fields.
    let bad = FlowField {
        width: 4,
        height: 4,
        tangent: vec![[0.0, 0.0]; 3],
        magnitude: vec![0.0; 16],
    };
    assert!(matches!(
        coherent_lines(&ok, &bad, &FdogParams::default()),
        Err(FlowError::Field(_))
    ));
    let empty = FlowField {
        width: 0,
        height: 0,
        tangent: vec![],
        magnitude: vec![],
    };
    assert!(coherent_lines(&ok, &empty, &FdogParams::default()).is_err());
    let other = edge_tangent_flow(&Image::filled(5, 4, 1, 0.0), &EtfParams::default()).unwrap();
    assert!(matches!(
        coherent_lines(&ok, &other, &FdogParams::default()),
        Err(FlowError::SizeMismatch { .. })
    ));
}

#[test]
fn golden_coherent_lines() {
    let img = test_painting(64, 48);
    let flow = edge_tangent_flow(&img, &EtfParams::default()).unwrap();
    let lines = coherent_lines(&img, &flow, &FdogParams::default()).unwrap();
    let preview = lines_preview(&lines);
    let bytes: Vec<u8> = preview
        .as_slice()
        .iter()
        .map(|&v| if v >= 0.5 { 255 } else { 0 })
        .collect();
    let actual = image::GrayImage::from_raw(64, 48, bytes).unwrap();
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden/coherent_lines.png");
    if std::env::var_os("REGENERATE").is_some() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        actual.save(&path).unwrap();
    }
    let expected = image::open(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (run with REGENERATE=1)", path.display()))
        .to_luma8();
    assert_eq!(expected.dimensions(), actual.dimensions());
    let diff = expected
        .pixels()
        .zip(actual.pixels())
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(
        diff,
        0,
        "{diff} pixels differ from {} (REGENERATE=1 rewrites it)",
        path.display()
    );
}
