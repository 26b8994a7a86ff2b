//! Brush-stroke completion (thesis §4.1.5): patch-based inpainting of layer opacities.

use relievo_nodes_layers::{InpaintError, InpaintParams, LayerStack, inpaint};

/// A 48×40 stack of two layers with periodic opacities: vertical stripes of period 8 in
/// layer 1, diagonal bands of period 10 at opacity 0.6 in layer 2.
fn stripes() -> LayerStack {
    let (w, h) = (48, 40);
    let mut alphas = Vec::with_capacity(w * h * 2);
    for y in 0..h {
        for x in 0..w {
            alphas.push(if (x / 4) % 2 == 0 { 1.0 } else { 0.0 });
            alphas.push(if (x + y) % 10 < 4 { 0.6 } else { 0.0 });
        }
    }
    LayerStack {
        width: w,
        height: h,
        palette: vec![[1.0; 3], [0.8, 0.1, 0.1], [0.1, 0.2, 0.8]],
        alphas,
    }
}

/// A square hole of side `s` with its top-left corner at (`x0`, `y0`).
fn hole(stack: &LayerStack, x0: usize, y0: usize, s: usize) -> Vec<bool> {
    (0..stack.width * stack.height)
        .map(|p| {
            let (x, y) = (p % stack.width, p / stack.width);
            (x0..x0 + s).contains(&x) && (y0..y0 + s).contains(&y)
        })
        .collect()
}

#[test]
fn a_square_hole_in_a_periodic_pattern_is_restored() {
    let truth = stripes();
    let mask = hole(&truth, 18, 14, 12);
    let mut damaged = truth.clone();
    for (p, &g) in mask.iter().enumerate() {
        if g {
            damaged.alphas[p * 2] = 0.5;
            damaged.alphas[p * 2 + 1] = 1.0;
        }
    }
    let (out, report) = inpaint(&damaged, Some(&mask), &InpaintParams::default()).unwrap();
    assert_eq!(report.gap_pixels, 144);
    assert!(report.dictionary > 0 && report.fill_steps > 0);
    let mut err = 0.0f64;
    for (p, &g) in mask.iter().enumerate() {
        if g {
            for i in 0..2 {
                err += f64::from((out.alphas[p * 2 + i] - truth.alphas[p * 2 + i]).abs());
            }
        } else {
            assert_eq!(
                out.alphas[p * 2..p * 2 + 2],
                damaged.alphas[p * 2..p * 2 + 2]
            );
        }
    }
    let mae = err / (2.0 * 144.0);
    assert!(mae < 0.1, "mean abs error in the hole {mae}");
    assert_eq!(out.palette, truth.palette);
}

#[test]
fn without_a_mask_or_with_an_empty_one_the_stack_is_unchanged() {
    let s = stripes();
    let (out, _) = inpaint(&s, None, &InpaintParams::default()).unwrap();
    assert_eq!(out, s);
    let empty = vec![false; s.width * s.height];
    let (out, report) = inpaint(&s, Some(&empty), &InpaintParams::default()).unwrap();
    assert_eq!(out, s);
    assert_eq!(report.gap_pixels, 0);
}

#[test]
fn bad_masks_and_parameters_are_errors() {
    let s = stripes();
    let short = vec![true; 10];
    assert!(matches!(
        inpaint(&s, Some(&short), &InpaintParams::default()),
        Err(InpaintError::MaskSize { mask: 10, .. })
    ));
    let all = vec![true; s.width * s.height];
    assert!(matches!(
        inpaint(&s, Some(&all), &InpaintParams::default()),
        Err(InpaintError::NoDictionary { .. })
    ));
    let mask = hole(&s, 2, 2, 4);
    for p in [
        InpaintParams {
            patch_radius: 0,
            ..InpaintParams::default()
        },
        InpaintParams {
            sigma: f64::NAN,
            ..InpaintParams::default()
        },
        InpaintParams {
            stride: 0,
            ..InpaintParams::default()
        },
        InpaintParams {
            patch_radius: 40,
            ..InpaintParams::default()
        },
    ] {
        assert!(inpaint(&s, Some(&mask), &p).is_err(), "{p:?}");
    }
    let broken = LayerStack {
        alphas: vec![0.0; 3],
        ..s.clone()
    };
    assert!(inpaint(&broken, Some(&mask), &InpaintParams::default()).is_err());
}

#[test]
fn the_fill_does_not_depend_on_the_thread_count() {
    let s = stripes();
    let mut mask = hole(&s, 10, 8, 9);
    mask[30 * s.width + 40] = true;
    let run = |t| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .unwrap();
        pool.install(|| inpaint(&s, Some(&mask), &InpaintParams::default()).unwrap())
    };
    let (a, ra) = run(1);
    let (b, rb) = run(2);
    assert_eq!(ra, rb);
    assert_eq!(
        a.alphas.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        b.alphas.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
}
