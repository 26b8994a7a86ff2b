//! Algorithm 1 (thesis §4.1.4): palette growth from isolated shared regions.

use relievo_nodes_layers::{GrowParams, SolveInput, SolveParams, StopReason, grow_palette};

const WHITE: [f32; 3] = [1.0, 1.0, 1.0];
const RED: [f32; 3] = [0.85, 0.1, 0.1];
const GREEN: [f32; 3] = [0.1, 0.6, 0.2];
const BLUE: [f32; 3] = [0.1, 0.2, 0.8];
const YELLOW: [f32; 3] = [0.95, 0.8, 0.1];
/// Inside the hull of the others (about red and blue mixed), so a decomposition without it
/// explains it by stacking the red and blue layers: a shared region in no red or blue stroke.
const PURPLE: [f32; 3] = [0.45, 0.12, 0.5];

/// A 48×40 painting: opaque rectangular strokes of `colors` on white.
fn painting(colors: &[[f32; 3]]) -> (usize, usize, Vec<[f32; 3]>) {
    let (w, h) = (48, 40);
    let shapes: [(usize, usize, usize, usize); 5] = [
        (2, 2, 20, 12),
        (26, 3, 45, 13),
        (3, 18, 18, 36),
        (24, 20, 44, 28),
        (22, 31, 46, 38),
    ];
    let mut img = vec![WHITE; w * h];
    for (&c, &(x0, y0, x1, y1)) in colors.iter().zip(&shapes) {
        for y in y0..y1 {
            for x in x0..x1 {
                img[y * w + x] = c;
            }
        }
    }
    (w, h, img)
}

fn params() -> SolveParams {
    SolveParams {
        max_evals: 200,
        ..SolveParams::with_weights(relievo_nodes_layers::Weights::EQ_4_3)
    }
}

#[test]
fn a_missing_fifth_colour_is_added() {
    let (w, h, img) = painting(&[RED, GREEN, BLUE, YELLOW, PURPLE]);
    let palette = [WHITE, RED, GREEN, BLUE, YELLOW];
    let input = SolveInput {
        width: w,
        height: h,
        image: &img,
        palette: &palette,
        flow: None,
        lines: None,
    };
    let out = grow_palette(&input, &params(), &GrowParams::default()).unwrap();
    assert_eq!(out.steps.len(), 1, "{:?}", out.steps);
    let c = out.steps[0].color;
    let d = (0..3)
        .map(|k| (c[k] - PURPLE[k]).powi(2))
        .sum::<f32>()
        .sqrt();
    assert!(d < 0.1, "added {c:?}, missing {PURPLE:?}");
    assert_eq!(out.stack.len(), 6);
    assert!(out.steps[0].rmse_after <= out.steps[0].rmse_before);
    assert_eq!(out.stop, StopReason::NoIsolatedRegion);
}

#[test]
fn a_painting_with_exactly_the_palette_gets_no_colour() {
    let (w, h, img) = painting(&[RED, GREEN, BLUE, YELLOW]);
    let palette = [WHITE, RED, GREEN, BLUE, YELLOW];
    let input = SolveInput {
        width: w,
        height: h,
        image: &img,
        palette: &palette,
        flow: None,
        lines: None,
    };
    let out = grow_palette(&input, &params(), &GrowParams::default()).unwrap();
    assert!(out.steps.is_empty(), "{:?}", out.steps);
    assert_eq!(out.stop, StopReason::NoIsolatedRegion);
    assert_eq!(out.stack.palette, palette.to_vec());
}

#[test]
fn a_stroke_glazed_over_another_is_shared_but_merged_and_adds_no_colour() {
    // Blue at 60 % opacity over part of the red stroke: the overlap has visible opacity in
    // both layers (a shared region), but it is merged into both strokes, so not isolated.
    let (w, h, mut img) = painting(&[RED, GREEN, BLUE, YELLOW]);
    for y in 6..16 {
        for x in 12..30 {
            let p = y * w + x;
            for c in 0..3 {
                img[p][c] = 0.6 * BLUE[c] + 0.4 * img[p][c];
            }
        }
    }
    let palette = [WHITE, RED, GREEN, BLUE, YELLOW];
    let input = SolveInput {
        width: w,
        height: h,
        image: &img,
        palette: &palette,
        flow: None,
        lines: None,
    };
    let out = grow_palette(&input, &params(), &GrowParams::default()).unwrap();
    let m = palette.len() - 1;
    let regions = relievo_nodes_layers::shared_regions(&out.stack.alphas, m, w, h, 0.25, 0.5);
    // The glaze over red (8×6 px, layers 1 and 3) and over green (4×7 px, layers 2 and 3).
    let over_red = regions
        .iter()
        .find(|r| r.layers == [1, 3])
        .expect("glaze over red");
    assert_eq!(over_red.pixels.len(), 48);
    assert_eq!(over_red.merged_into, vec![1, 3]);
    assert!(regions.iter().all(|r| !r.isolated), "{regions:?}");
    assert!(out.steps.is_empty(), "{:?}", out.steps);
}

#[test]
fn growth_does_not_depend_on_the_thread_count() {
    let (w, h, img) = painting(&[RED, GREEN, BLUE, YELLOW, PURPLE]);
    let palette = [WHITE, RED, GREEN, BLUE, YELLOW];
    let input = SolveInput {
        width: w,
        height: h,
        image: &img,
        palette: &palette,
        flow: None,
        lines: None,
    };
    let run = |t| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .unwrap();
        pool.install(|| grow_palette(&input, &params(), &GrowParams::default()).unwrap())
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.steps, b.steps);
    assert_eq!(a.stack, b.stack);
}
