//! Tests of the plain functions over hand-made stroke sets; those of the inflation with
//! markup cues are in `cues`.

mod cues;

use crate::*;
use relievo_nodes_image::raster::rng::lcg64;
use relievo_types::{Image, Stroke, StrokeSet};

/// A `w×h` set with rectangular strokes `(id, [x0, y0, x1, y1], alpha)` in paint order; later
/// strokes own the pixels they cover.
pub(crate) fn rects(w: u32, h: u32, strokes: &[(u32, [u32; 4], f32)]) -> StrokeSet {
    let mut labels = vec![0; (w * h) as usize];
    let strokes = strokes
        .iter()
        .enumerate()
        .map(|(k, &(id, bbox, a))| {
            for y in bbox[1]..bbox[3] {
                for x in bbox[0]..bbox[2] {
                    labels[(y * w + x) as usize] = id;
                }
            }
            let n = ((bbox[2] - bbox[0]) * (bbox[3] - bbox[1])) as usize;
            Stroke {
                id,
                layer: k as u32,
                color: [100, 50, 20],
                bbox,
                alpha: vec![a; n],
            }
        })
        .collect();
    StrokeSet {
        width: w,
        height: h,
        strokes,
        labels,
        painting: Image::filled(w as usize, h as usize, 3, 0.5),
    }
}

#[test]
fn displacement_of_a_constant_stroke_is_slope_times_distance() {
    let set = rects(40, 30, &[(1, [5, 5, 35, 25], 0.5)]);
    let f = slope(0.5, 0.2, 0.05);
    assert!((f - 3.2f64.sqrt()).abs() < 1e-12);
    for order in [fmm::Order::First, fmm::Order::Second] {
        let d = displacement(
            &set,
            &DisplacementParams {
                order,
                ..Default::default()
            },
        )
        .unwrap();
        let v = d.as_slice();
        assert_eq!(d.channels(), 1);
        assert_eq!(v[0], 0.0);
        // Middle row, near the left edge: distance x − 4.5.
        for x in 5..12 {
            let h = f64::from(v[15 * 40 + x]);
            assert!((h - f * (x as f64 - 4.5)).abs() < 1e-3 * f, "x={x}: {h}");
        }
    }
}

#[test]
fn displacement_merges_strokes_by_label_and_rejects_bad_params() {
    let set = rects(
        30,
        20,
        &[(1, [2, 2, 20, 18], 1.0), (2, [10, 5, 28, 15], 0.25)],
    );
    let d = displacement(&set, &DisplacementParams::default()).unwrap();
    let v = d.as_slice();
    // Stroke 1's pixel at x=5 (3.5 px from its left side, far from stroke 2): slope √0.2.
    assert!((f64::from(v[10 * 30 + 5]) - 0.2f64.sqrt() * 3.5).abs() < 1e-3);
    // Stroke 2's boundary pixel: half a pixel at slope √(16 − 1 + 0.2).
    assert!((f64::from(v[10 * 30 + 10]) - 15.2f64.sqrt() * 0.5).abs() < 1e-3);
    for p in [
        DisplacementParams {
            delta: -1.0,
            ..Default::default()
        },
        DisplacementParams {
            alpha_min: 0.0,
            ..Default::default()
        },
        DisplacementParams {
            alpha_min: f64::NAN,
            ..Default::default()
        },
    ] {
        assert!(matches!(
            displacement(&set, &p),
            Err(ReliefError::Param { .. })
        ));
    }
    let mut bad = set.clone();
    bad.labels.pop();
    assert!(matches!(
        displacement(&bad, &DisplacementParams::default()),
        Err(ReliefError::Strokes(_))
    ));
}

#[test]
fn inflated_strip_has_a_semicircular_cross_section() {
    // 21 pixels across (w = 22 between the zero lines), 240 long.
    let (len, n) = (240usize, 21usize);
    let set = rects(
        len as u32 + 4,
        n as u32 + 4,
        &[(1, [2, 2, len as u32 + 2, n as u32 + 2], 1.0)],
    );
    let z = inflation(&set, &InflateParams::default()).unwrap();
    let v = z.as_slice();
    let w = (n + 1) as f64;
    let x = len / 2 + 2;
    let mut err: f64 = 0.0;
    for s in 1..=n {
        let got = f64::from(v[(s + 1) * (len + 4) + x]);
        let want = (s as f64 * (w - s as f64)).sqrt();
        err = err.max((got - want).abs());
    }
    assert!(err / (w / 2.0) < 0.02, "L∞ error {err} of peak {}", w / 2.0);
    let peak = f64::from(v[(n / 2 + 2) * (len + 4) + x]);
    assert!((peak - w / 2.0).abs() < 0.02 * w / 2.0);
    // Scale and background.
    let z2 = inflation(
        &set,
        &InflateParams {
            height_scale: 2.0,
            ..Default::default()
        },
    )
    .unwrap();
    assert!((z2.as_slice()[(n / 2 + 2) * (len + 4) + x] - 2.0 * peak as f32).abs() < 1e-4);
    assert_eq!(v[0], 0.0);
    assert!(
        inflation(
            &set,
            &InflateParams {
                height_scale: -1.0,
                ..Default::default()
            }
        )
        .is_err()
    );
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let set = rects(
        64,
        48,
        &[
            (1, [2, 2, 40, 40], 0.7),
            (2, [20, 10, 60, 45], 0.3),
            (3, [30, 5, 50, 20], 0.9),
        ],
    );
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                (
                    displacement(&set, &DisplacementParams::default()).unwrap(),
                    inflation(&set, &InflateParams::default()).unwrap(),
                )
            })
    };
    assert_eq!(run(1), run(4));
}

#[test]
fn compose_stacks_a_later_stroke_over_an_earlier_one() {
    let set = rects(
        60,
        50,
        &[(1, [4, 4, 56, 46], 1.0), (2, [20, 15, 40, 35], 0.8)],
    );
    let inf = inflation(&set, &InflateParams::default()).unwrap();
    let dis = displacement(&set, &DisplacementParams::default()).unwrap();
    let p = ComposeParams {
        depth_mm: 12.0,
        width_mm: 120.0,
        ..Default::default()
    };
    let stroke_z = |r: &relievo_types::Relief| {
        let (mut top1, mut min2) = (0.0f32, f32::MAX);
        for (i, (&l, &z)) in r.labels.iter().zip(&r.z_mm).enumerate() {
            match l {
                0 => assert_eq!(z, 0.0, "background at {i}"),
                1 => top1 = top1.max(z),
                _ => min2 = min2.min(z),
            }
        }
        (top1, min2)
    };
    // Front (default): stroke 2 is one level up, its base a step in front of stroke 1's.
    let (r, info) = compose_with_info(&set, &inf, &dis, &p).unwrap();
    assert!((r.max_z() - 12.0).abs() < 1e-3, "{}", r.max_z());
    assert!((r.mm_per_px - 2.0).abs() < 1e-6);
    assert_eq!(info.depth, [0, 1]);
    assert_eq!(info.step_mm, 0.5);
    assert_eq!(info.base_mm, [0.0, 0.5]);
    let (_, min2) = stroke_z(&r);
    assert!(min2 > 0.5);
    // Both surfaces start at their base: stroke 2's edge is a step in front of stroke 1's.
    for y in 15..35 {
        assert!(r.z_mm[y * 60 + 20] > 0.5 && r.z_mm[y * 60 + 19] < r.z_mm[y * 60 + 20] + 12.0);
    }
    // Above: stroke 2 lies entirely above stroke 1.
    let above = ComposeParams {
        stacking: Stacking::Above,
        ..p.clone()
    };
    let r = compose(&set, &inf, &dis, &above).unwrap();
    assert!((r.max_z() - 12.0).abs() < 1e-3, "{}", r.max_z());
    let (top1, min2) = stroke_z(&r);
    assert!(
        min2 > top1 + 0.49,
        "stroke 2 from {min2} mm, stroke 1 up to {top1} mm"
    );
    // A step too large for the depth is lowered to stack_fraction · depth_mm per level.
    for stacking in [Stacking::Front, Stacking::Above] {
        let big = ComposeParams {
            layer_step_mm: 20.0,
            stacking,
            ..p.clone()
        };
        let (r, info) = compose_with_info(&set, &inf, &dis, &big).unwrap();
        assert_eq!(info.step_mm, 6.0);
        assert!((r.max_z() - 12.0).abs() < 1e-3);
    }
    for bad in [
        ComposeParams {
            depth_mm: 0.0,
            ..p.clone()
        },
        ComposeParams {
            stack_fraction: 1.0,
            ..p.clone()
        },
        ComposeParams {
            layer_step_mm: f64::NAN,
            ..p.clone()
        },
    ] {
        assert!(matches!(
            compose(&set, &inf, &dis, &bad),
            Err(ReliefError::Param { .. })
        ));
    }
    let small = Image::filled(3, 3, 1, 0.0);
    assert!(compose(&set, &small, &dis, &p).is_err());
}

/// `n` soft discs at pseudo-random places on a `size²` painting, in paint order: each owns the
/// pixels within its radius `r` not covered by a later disc, and its opacity falls from 1 at the
/// centre to 0 at `1.6 r` (a soft halo over its neighbours, as painted strokes have).
pub(crate) fn random_discs(size: u32, n: usize, seed: u64) -> StrokeSet {
    let mut state = seed;
    let mut rnd = move || (lcg64(&mut state) >> 33) as f64 / (1u64 << 31) as f64;
    let mut labels = vec![0u32; (size * size) as usize];
    let mut strokes = Vec::new();
    for k in 0..n {
        let (cx, cy) = (rnd() * f64::from(size), rnd() * f64::from(size));
        let r = 4.0 + rnd() * f64::from(size) / 12.0;
        let x0 = (cx - 1.6 * r).floor().max(0.0) as u32;
        let y0 = (cy - 1.6 * r).floor().max(0.0) as u32;
        let x1 = ((cx + 1.6 * r).ceil() as u32 + 1).min(size);
        let y1 = ((cy + 1.6 * r).ceil() as u32 + 1).min(size);
        let mut alpha = Vec::new();
        for y in y0..y1 {
            for x in x0..x1 {
                let d = (f64::from(x) - cx).hypot(f64::from(y) - cy) / r;
                alpha.push((1.0 - d / 1.6).max(0.0) as f32);
                if d < 1.0 {
                    labels[(y * size + x) as usize] = k as u32 + 1;
                }
            }
        }
        strokes.push(Stroke {
            id: k as u32 + 1,
            layer: 0,
            color: [120, 80, 40],
            bbox: [x0, y0, x1, y1],
            alpha,
        });
    }
    StrokeSet {
        width: size,
        height: size,
        strokes,
        labels,
        painting: Image::filled(size as usize, size as usize, 3, 0.5),
    }
}

#[test]
fn compose_fits_300_overlapping_strokes_with_the_default_step() {
    let set = random_discs(128, 300, 7);
    let inf = inflation(&set, &InflateParams::default()).unwrap();
    let dis = displacement(&set, &DisplacementParams::default()).unwrap();
    let p = ComposeParams::default();
    let (r, info) = compose_with_info(&set, &inf, &dis, &p).unwrap();
    let d_max = *info.depth.iter().max().unwrap();
    eprintln!(
        "300 strokes: overlap depth up to {d_max}, step {} mm, scale {} mm/px",
        info.step_mm, info.scale
    );
    // A fixed 0.5 mm per level would need d_max · 0.5 mm, far over the 10 mm depth.
    assert!(
        f64::from(d_max) * p.layer_step_mm > p.depth_mm,
        "d_max = {d_max}"
    );
    assert!((info.step_mm - p.stack_fraction * p.depth_mm / f64::from(d_max)).abs() < 1e-12);
    assert!(
        (r.max_z() - p.depth_mm as f32).abs() < 1e-3,
        "{}",
        r.max_z()
    );
    let k = info.scale;
    assert!(k > 0.0);
    // The surfaces keep at least half the depth: the tallest stroke spans ≥ 5 mm of its own.
    let smax = set
        .labels
        .iter()
        .zip(inf.as_slice().iter().zip(dis.as_slice()))
        .map(|(&l, (&a, &b))| {
            if l > 0 {
                f64::from(a) + 0.25 * f64::from(b)
            } else {
                0.0
            }
        })
        .fold(0.0, f64::max);
    assert!(k * smax >= 0.5 * p.depth_mm - 1e-9);
    let index: std::collections::HashMap<u32, usize> = set
        .strokes
        .iter()
        .enumerate()
        .map(|(k, s)| (s.id, k))
        .collect();
    for (i, (&l, &z)) in r.labels.iter().zip(&r.z_mm).enumerate() {
        if l == 0 {
            assert_eq!(z, 0.0, "background at {i}");
        } else {
            assert!(z > 0.0 && z <= p.depth_mm as f32 + 1e-4);
            // Every pixel of a stroke is in front of the base of all strokes it covers.
            let s = index[&l];
            assert!(f64::from(z) >= info.base_mm[s] - 1e-6);
        }
    }
    // Overlap depth follows the chain: a stroke is one level over the deepest it covers.
    let (w, mut checked) = (set.width, 0);
    for (i, &l) in set.labels.iter().enumerate() {
        let Some(&s) = index.get(&l) else { continue };
        let (x, y) = (i as u32 % w, i as u32 / w);
        for (j, t) in set.strokes.iter().enumerate().take(s) {
            if f64::from(t.alpha_at(x, y)) >= p.overlap_alpha {
                assert!(info.depth[s] > info.depth[j]);
                assert!(info.base_mm[s] >= info.base_mm[j] + info.step_mm - 1e-9);
                checked += 1;
            }
        }
    }
    assert!(checked > 1000);
    // Above fits too (its surfaces are flatter).
    let above = ComposeParams {
        stacking: Stacking::Above,
        ..p
    };
    let r2 = compose(&set, &inf, &dis, &above).unwrap();
    assert!((r2.max_z() - 10.0).abs() < 1e-3);
}
