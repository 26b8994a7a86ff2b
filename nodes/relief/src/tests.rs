//! Tests of the plain functions over hand-made stroke sets.

use crate::*;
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
    let z2 = inflation(&set, &InflateParams { height_scale: 2.0 }).unwrap();
    assert!((z2.as_slice()[(n / 2 + 2) * (len + 4) + x] - 2.0 * peak as f32).abs() < 1e-4);
    assert_eq!(v[0], 0.0);
    assert!(inflation(&set, &InflateParams { height_scale: -1.0 }).is_err());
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
    let r = compose(&set, &inf, &dis, &p).unwrap();
    assert!((r.max_z() - 12.0).abs() < 1e-3, "{}", r.max_z());
    assert!((r.mm_per_px - 2.0).abs() < 1e-6);
    let (mut top1, mut min2) = (0.0f32, f32::MAX);
    for (i, (&l, &z)) in r.labels.iter().zip(&r.z_mm).enumerate() {
        match l {
            0 => assert_eq!(z, 0.0, "background at {i}"),
            1 => top1 = top1.max(z),
            _ => min2 = min2.min(z),
        }
    }
    assert!(
        min2 > top1,
        "stroke 2 from {min2} mm, stroke 1 up to {top1} mm"
    );
    assert!(
        compose(
            &set,
            &inf,
            &dis,
            &ComposeParams {
                depth_mm: 0.0,
                ..p.clone()
            }
        )
        .is_err()
    );
    assert!(
        compose(
            &set,
            &inf,
            &dis,
            &ComposeParams {
                layer_step_mm: 20.0,
                ..p.clone()
            }
        )
        .is_err()
    );
    let small = Image::filled(3, 3, 1, 0.0);
    assert!(compose(&set, &small, &dis, &p).is_err());
}
