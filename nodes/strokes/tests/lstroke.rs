//! LStroke end to end on synthetic paintings with known strokes (issue: LStroke part 2):
//! palette → ETF → coherent lines → layers (Eq. 4.9) → modified MSER → stroke set, scored with
//! the thesis §4.3 valid and detection rates; and the modified MSER against plain MSER on the
//! layers' intensity.

use relievo_nodes_flow::{EtfParams, FdogParams, coherent_lines, edge_tangent_flow, lines_mask};
use relievo_nodes_image::srgb::{eotf, oetf};
use relievo_nodes_layers::{SolveInput, SolveParams, search_order, solve};
use relievo_nodes_metrics::evaluate;
use relievo_nodes_palette::{HullParams, PaletteSize, hull_palette};
use relievo_nodes_strokes::{
    CoherentMserParams, CollectParams, MserParams, Polarity, Regions, collect, mser, mser_coherent,
};
use relievo_types::{Image, Stroke, StrokeSet};

const SIZE: usize = 128;
/// Four distinct paint colours (sRGB) on a white ground.
const COLOURS: [[f32; 3]; 4] = [
    [0.85, 0.12, 0.1],
    [0.1, 0.55, 0.2],
    [0.12, 0.2, 0.8],
    [0.95, 0.78, 0.1],
];

/// A capsule stroke: centre, direction angle, half length, half width; opacity 0.9 inside and a
/// 1.5 px soft rim.
fn capsule(cx: f32, cy: f32, angle: f32, half_len: f32, half_w: f32) -> Vec<f32> {
    let (c, s) = (angle.cos(), angle.sin());
    (0..SIZE * SIZE)
        .map(|q| {
            let (x, y) = ((q % SIZE) as f32 + 0.5 - cx, (q / SIZE) as f32 + 0.5 - cy);
            let along = (x * c + y * s).clamp(-half_len, half_len);
            let (px, py) = (x - along * c, y - along * s);
            let d = (px * px + py * py).sqrt() - half_w;
            0.9 * (0.5 - d / 1.5).clamp(0.0, 1.0)
        })
        .collect()
}

/// Paints strokes (colour index, alpha map) in order over white; returns the painting (linear
/// light) and the true stroke set.
fn paint(strokes: &[(usize, Vec<f32>)]) -> (Image, StrokeSet) {
    let mut canvas = vec![[1.0f32; 3]; SIZE * SIZE];
    let mut labels = vec![0u32; SIZE * SIZE];
    let mut truth = Vec::new();
    for (k, (ci, a)) in strokes.iter().enumerate() {
        let col = COLOURS[*ci];
        for q in 0..SIZE * SIZE {
            for c in 0..3 {
                canvas[q][c] = a[q] * col[c] + (1.0 - a[q]) * canvas[q][c];
            }
            if a[q] > 0.5 {
                labels[q] = k as u32 + 1;
            }
        }
        let (mut x0, mut y0, mut x1, mut y1) = (SIZE, SIZE, 0, 0);
        for q in (0..SIZE * SIZE).filter(|&q| a[q] > 0.0) {
            let (x, y) = (q % SIZE, q / SIZE);
            (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x + 1), y1.max(y + 1));
        }
        let alpha = (y0..y1)
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .map(|(x, y)| a[y * SIZE + x])
            .collect();
        truth.push(Stroke {
            id: k as u32 + 1,
            layer: k as u32,
            color: col.map(|v| (v * 255.0).round() as u8),
            bbox: [x0 as u32, y0 as u32, x1 as u32, y1 as u32],
            alpha,
        });
    }
    let data: Vec<f32> = canvas.iter().flat_map(|p| p.map(eotf)).collect();
    let painting = Image::from_vec(SIZE, SIZE, 3, data).unwrap();
    let set = StrokeSet {
        width: SIZE as u32,
        height: SIZE as u32,
        strokes: truth,
        labels,
        painting: painting.clone(),
    };
    set.validate().unwrap();
    (painting, set)
}

/// LStroke's pipeline with its defaults; also returns the layers and lines for comparisons.
fn lstroke(painting: &Image) -> (StrokeSet, Vec<[f32; 3]>, Vec<f32>, Vec<bool>) {
    let palette = hull_palette(
        painting,
        &HullParams {
            size: PaletteSize::Fixed(5),
            ..HullParams::default()
        },
    )
    .unwrap();
    let flow = edge_tangent_flow(painting, &EtfParams::default()).unwrap();
    let lines = lines_mask(&coherent_lines(painting, &flow, &FdogParams::default()).unwrap());
    let px: Vec<[f32; 3]> = painting
        .as_slice()
        .chunks_exact(3)
        .map(|p| [oetf(p[0]), oetf(p[1]), oetf(p[2])])
        .collect();
    let given = SolveInput {
        width: SIZE,
        height: SIZE,
        image: &px,
        palette: palette.colors(),
        flow: Some(flow.tangents()),
        lines: Some(&lines),
    };
    let params = SolveParams::default();
    let order = search_order(&given, &params, 48, 4).unwrap();
    let colors: Vec<[f32; 3]> = order.iter().map(|&i| palette.colors()[i]).collect();
    let out = solve(
        &SolveInput {
            palette: &colors,
            ..given
        },
        &params,
    )
    .unwrap();
    let m = colors.len() - 1;
    let mut regions = Regions {
        width: SIZE as u32,
        height: SIZE as u32,
        regions: Vec::new(),
    };
    for layer in 1..=m {
        let opacity: Vec<f32> = (0..SIZE * SIZE)
            .map(|q| out.alphas[q * m + layer - 1])
            .collect();
        let found =
            mser_coherent(&opacity, &lines, SIZE, SIZE, &CoherentMserParams::default()).unwrap();
        regions
            .regions
            .extend(Regions::from_regions(SIZE as u32, SIZE as u32, layer as u32, found).regions);
    }
    let alphas = out.alphas.clone();
    let alpha = |layer: usize, q: usize| {
        if layer == 0 {
            1.0
        } else {
            alphas[q * m + layer - 1]
        }
    };
    let set = collect(
        &regions,
        &colors,
        alpha,
        painting,
        &CollectParams::default(),
    )
    .unwrap();
    (set, colors, out.alphas, lines)
}

fn separate_strokes() -> Vec<(usize, Vec<f32>)> {
    let mut v = Vec::new();
    for (k, (cx, cy, ang)) in [
        (28.0, 24.0, 0.3),
        (92.0, 26.0, -0.4),
        (30.0, 66.0, 1.2),
        (94.0, 64.0, 0.9),
        (34.0, 104.0, -0.2),
        (92.0, 104.0, 0.2),
    ]
    .into_iter()
    .enumerate()
    {
        v.push((k % 4, capsule(cx, cy, ang, 18.0, 7.0)));
    }
    v
}

fn overlapping_strokes() -> Vec<(usize, Vec<f32>)> {
    // Each pair crosses a stroke of another colour.
    vec![
        (0, capsule(40.0, 36.0, 0.0, 26.0, 8.0)),
        (1, capsule(52.0, 40.0, 1.4, 22.0, 7.0)),
        (2, capsule(88.0, 86.0, 0.5, 24.0, 8.0)),
        (3, capsule(80.0, 96.0, -0.9, 20.0, 7.0)),
        (1, capsule(30.0, 98.0, 0.2, 16.0, 6.0)),
        (2, capsule(100.0, 30.0, -0.3, 16.0, 6.0)),
    ]
}

#[test]
fn lstroke_finds_separate_strokes() {
    let (painting, truth) = paint(&separate_strokes());
    let (pred, ..) = lstroke(&painting);
    let m = evaluate(&pred, &truth).unwrap();
    eprintln!(
        "separate: {} predicted of {}: valid {:.2} detection {:.2} mIoU {:.2}",
        m.n_pred, m.n_true, m.valid_rate, m.detection_rate, m.mean_iou
    );
    assert!(m.valid_rate >= 0.8 && m.detection_rate >= 0.8, "{m:?}");
}

#[test]
fn lstroke_finds_overlapping_strokes() {
    let (painting, truth) = paint(&overlapping_strokes());
    let (pred, ..) = lstroke(&painting);
    let m = evaluate(&pred, &truth).unwrap();
    eprintln!(
        "overlapping: {} predicted of {}: valid {:.2} detection {:.2} mIoU {:.2}",
        m.n_pred, m.n_true, m.valid_rate, m.detection_rate, m.mean_iou
    );
    assert!(m.valid_rate >= 0.8 && m.detection_rate >= 0.8, "{m:?}");
}

#[test]
fn modified_mser_over_segments_less_than_plain_mser_on_layer_intensity() {
    // On the same layers: plain MSER on each layer's intensity (thesis §4.2: the layer's colour
    // composited over the background by its opacity) against the modified MSER on its opacity.
    // Count, per true stroke, the regions lying mostly (> 80 %) inside it.
    let (painting, truth) = paint(&overlapping_strokes());
    let (_, colors, alphas, lines) = lstroke(&painting);
    let m = colors.len() - 1;
    let true_label = &truth.labels;
    let fragments = |regions: &[Vec<u32>]| -> usize {
        let mut per = vec![0usize; truth.strokes.len() + 1];
        for r in regions {
            let mut counts = vec![0usize; truth.strokes.len() + 1];
            for &q in r {
                counts[true_label[q as usize] as usize] += 1;
            }
            if let Some((id, &c)) = counts.iter().enumerate().skip(1).max_by_key(|(_, c)| **c)
                && c as f64 > 0.8 * r.len() as f64
            {
                per[id] += 1;
            }
        }
        per.iter().skip(1).map(|&k| k.saturating_sub(1)).sum()
    };
    let (mut plain, mut modified) = (Vec::new(), Vec::new());
    for layer in 1..=m {
        let opacity: Vec<f32> = (0..SIZE * SIZE)
            .map(|q| alphas[q * m + layer - 1])
            .collect();
        let gray: Vec<u8> = opacity
            .iter()
            .map(|&a| {
                let c: Vec<f32> = (0..3)
                    .map(|k| a * colors[layer][k] + (1.0 - a) * colors[0][k])
                    .collect();
                ((0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2]) * 255.0).round() as u8
            })
            .collect();
        plain.extend(
            mser(
                &gray,
                SIZE,
                SIZE,
                &MserParams {
                    polarity: Polarity::Both,
                    ..MserParams::default()
                },
            )
            .unwrap()
            .into_iter()
            .map(|r| r.pixels),
        );
        modified.extend(
            mser_coherent(&opacity, &lines, SIZE, SIZE, &CoherentMserParams::default())
                .unwrap()
                .into_iter()
                .map(|r| r.pixels),
        );
    }
    let (fp, fm) = (fragments(&plain), fragments(&modified));
    eprintln!("extra regions per true stroke: plain MSER {fp}, modified {fm}");
    assert!(fm < fp, "modified {fm} vs plain {fp}");
}
