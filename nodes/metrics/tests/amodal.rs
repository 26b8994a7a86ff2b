//! The amodal region mode of the stroke metrics (`Regions::Amodal`) on hand-made cases.

use relievo_nodes_metrics::{Regions, evaluate_matched, evaluate_with};
use relievo_types::{Image, Stroke, StrokeSet};

/// A set whose strokes are given as full-image opacity grids (`#` = 1, `o` = 0.4, `.` = 0),
/// in paint order with ids 1, 2, …; the label map is the topmost stroke above 0.5.
fn set(strokes: &[[&str; 4]]) -> StrokeSet {
    let (w, h) = (strokes[0][0].len(), 4usize);
    let mut labels = vec![0u32; w * h];
    let strokes: Vec<Stroke> = strokes
        .iter()
        .enumerate()
        .map(|(k, rows)| {
            let alpha: Vec<f32> = rows
                .iter()
                .flat_map(|r| {
                    r.chars().map(|c| match c {
                        '#' => 1.0,
                        'o' => 0.4,
                        _ => 0.0,
                    })
                })
                .collect();
            for (i, &a) in alpha.iter().enumerate() {
                if a > 0.5 {
                    labels[i] = k as u32 + 1;
                }
            }
            Stroke {
                id: k as u32 + 1,
                layer: 0,
                color: [0, 0, 0],
                bbox: [0, 0, w as u32, h as u32],
                alpha,
            }
        })
        .collect();
    let s = StrokeSet {
        width: w as u32,
        height: h as u32,
        strokes,
        labels,
        painting: Image::filled(w, h, 3, 0.5),
    };
    s.validate().unwrap();
    s
}

/// A horizontal bar under a vertical one: they cross in one 2x2 square.
const BAR_H: [&str; 4] = ["......", "######", "######", "......"];
const BAR_V: [&str; 4] = ["..##..", "..##..", "..##..", "..##.."];

/// A set holding each stroke's *visible* part only (its label pixels), opaque.
fn visible_only(s: &StrokeSet) -> StrokeSet {
    let mut out = s.clone();
    for st in &mut out.strokes {
        for (i, a) in st.alpha.iter_mut().enumerate() {
            *a = if s.labels[i] == st.id { 1.0 } else { 0.0 };
        }
    }
    out
}

#[test]
fn full_strokes_match_themselves_in_both_modes() {
    let t = set(&[BAR_H, BAR_V]);
    for mode in [Regions::Labels, Regions::Amodal] {
        let m = evaluate_with(&t, &t, mode).unwrap();
        assert_eq!(
            (m.mean_iou, m.f1_at_05, m.valid_rate, m.detection_rate),
            (1.0, 1.0, 1.0, 1.0)
        );
    }
}

#[test]
fn a_hidden_part_counts_against_visible_only_predictions() {
    let t = set(&[BAR_H, BAR_V]);
    let p = visible_only(&t);
    // Label mode: the prediction has the same labels, so it is perfect.
    let m = evaluate_with(&p, &t, Regions::Labels).unwrap();
    assert_eq!(m.mean_iou, 1.0);
    // Amodal: the horizontal bar (12 px) is predicted without its hidden 2x2 square (8 px):
    // IoU 8/12; the vertical bar is whole.
    let m = evaluate_with(&p, &t, Regions::Amodal).unwrap();
    assert!(
        (m.mean_iou - (8.0 / 12.0 + 1.0) / 2.0).abs() < 1e-12,
        "{m:?}"
    );
    assert_eq!(m.f1_at_05, 1.0, "8/12 is still above 0.5");
    // The crossing square lies in both true strokes: a prediction of just it is inside two
    // true strokes (C_i. = 2), so it is not valid, and it detects both.
    let cross = set(&[["......", "..##..", "..##..", "......"]]);
    let m = evaluate_with(&cross, &t, Regions::Amodal).unwrap();
    assert_eq!((m.valid_rate, m.detection_rate), (0.0, 1.0));
    // In label mode the square belongs to the vertical bar alone: valid.
    let m = evaluate_with(&cross, &t, Regions::Labels).unwrap();
    assert_eq!((m.valid_rate, m.detection_rate), (1.0, 0.5));
}

#[test]
fn faint_soft_alpha_shrinks_a_stroke() {
    let t = set(&[BAR_H]);
    // The prediction's label map gives it the whole bar, but its opacity is only 0.4 on the
    // right half: in amodal mode its region is the left half.
    let mut p = set(&[["......", "###ooo", "###ooo", "......"]]);
    p.labels = t.labels.clone();
    p.validate().unwrap();
    let m = evaluate_with(&p, &t, Regions::Labels).unwrap();
    assert_eq!(m.mean_iou, 1.0);
    let m = evaluate_with(&p, &t, Regions::Amodal).unwrap();
    assert!((m.mean_iou - 0.5).abs() < 1e-12, "{m:?}");
    assert_eq!(m.f1_at_05, 0.0);
    // All faint: no region at all, so no predicted stroke.
    let mut p = set(&[["......", "oooooo", "oooooo", "......"]]);
    p.labels = t.labels.clone();
    let m = evaluate_with(&p, &t, Regions::Amodal).unwrap();
    assert_eq!((m.n_pred, m.mean_iou), (0, 0.0));
}

#[test]
fn label_pixels_outside_the_box_count() {
    let t = set(&[BAR_H]);
    // Stroke 1's box is the left half (opaque); its labels also name the right half, where
    // its PNG has no pixel: those count too.
    let p = StrokeSet {
        width: 6,
        height: 4,
        strokes: vec![Stroke {
            id: 1,
            layer: 0,
            color: [0, 0, 0],
            bbox: [0, 1, 3, 3],
            alpha: vec![1.0; 6],
        }],
        labels: t.labels.clone(),
        painting: Image::filled(6, 4, 3, 0.5),
    };
    p.validate().unwrap();
    let m = evaluate_with(&p, &t, Regions::Amodal).unwrap();
    assert_eq!(m.mean_iou, 1.0);
}

#[test]
fn matching_is_one_to_one_greedy_by_iou() {
    // Two true strokes that overlap almost wholly: A = rows 1-2, B = the same less a pixel.
    let t = set(&[
        ["......", "######", "######", "......"],
        ["......", "#####.", "######", "......"],
    ]);
    // One prediction equal to A: IoU 1 with A, 11/12 with B. Only one match, the better.
    let p = set(&[["......", "######", "######", "......"]]);
    let (m, pairs) = evaluate_matched(&p, &t, Regions::Amodal).unwrap();
    assert_eq!(pairs, vec![(1, 1)]);
    assert_eq!((m.precision_at_05, m.recall_at_05), (1.0, 0.5));
    assert!((m.f1_at_05 - 2.0 / 3.0).abs() < 1e-12);
    // mIoU: A has IoU 1, B 11/12 (the one prediction is the best match of both).
    assert!((m.mean_iou - (1.0 + 11.0 / 12.0) / 2.0).abs() < 1e-12);
}

#[test]
fn a_region_over_the_paper_is_just_a_bad_prediction() {
    let t = set(&[BAR_H, BAR_V]);
    let mut p = visible_only(&t);
    // Add a stroke over the whole image (the paper), under the others: it is not valid and
    // matches nothing.
    let all = set(&[["######", "######", "######", "######"]]);
    let mut paper = all.strokes[0].clone();
    paper.id = 3;
    p.strokes.insert(0, paper);
    let m = evaluate_with(&p, &t, Regions::Amodal).unwrap();
    assert_eq!(m.n_pred, 3);
    assert!((m.valid_rate - 2.0 / 3.0).abs() < 1e-12, "{m:?}");
    assert!((m.precision_at_05 - 2.0 / 3.0).abs() < 1e-12);
    assert_eq!(m.recall_at_05, 1.0);
}
