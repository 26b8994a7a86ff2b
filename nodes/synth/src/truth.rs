//! Everything Algorithm 2 derives from the kept strokes, replayed in paint order: the canvas
//! `C` (line 8), the hard labels, the height map `H` (lines 14–15) and the edge map `E`
//! (lines 12–13).
//!
//! Replaying, rather than keeping what the painting loop accumulated, lets geometric
//! augmentation warp the strokes and get every map from the warped strokes exactly.

use crate::paint::{over, srgb_to_linear};
use crate::stroke::RawStroke;

/// Alpha above which a stroke owns a pixel (its hard mask).
pub const HARD_ALPHA: f32 = 0.5;

/// The maps of a replay.
pub(crate) struct Replay {
    /// Linear RGB, `w·h·3`.
    pub canvas: Vec<f32>,
    /// 0 = no stroke, else index + 1 of the topmost stroke with alpha > 0.5.
    pub labels: Vec<u32>,
    /// Height, in stroke thicknesses.
    pub height: Vec<f32>,
}

/// Composites `strokes` in order over a white canvas (`C = α·colour + (1 − α)·C`, linear
/// light), assigns each pixel to the topmost stroke whose alpha there exceeds
/// [`HARD_ALPHA`], and builds the height map: for each stroke, the heights inside its hard
/// mask `S` are set to their mean (`H[S] = Avg(H[S])`), then its alpha is added as its
/// thickness (`H = H + ST`, `ST = SA`).
#[cfg(test)]
pub(crate) fn replay(strokes: &[RawStroke], w: usize, h: usize) -> Replay {
    replay_marked(strokes, w, h, &vec![true; strokes.len()])
}

/// `replay` where only the strokes with `marked[k]` are in the label map (the others are
/// composited and add height but own no pixel: strokes pruned from the truth). A textured
/// stroke is composited with its painting opacity ([`RawStroke::paint_alpha`]); its shape
/// alone gives labels and heights.
pub(crate) fn replay_marked(strokes: &[RawStroke], w: usize, h: usize, marked: &[bool]) -> Replay {
    let n = w * h;
    let mut canvas = vec![1.0f32; n * 3];
    let mut labels = vec![0u32; n];
    let mut height = vec![0.0f32; n];
    for (k, s) in strokes.iter().enumerate() {
        let col = s.color.map(srgb_to_linear);
        let [x0, y0, x1, y1] = s.bbox;
        let bw = x1 - x0;
        let (mut sum, mut count) = (0.0f64, 0usize);
        for y in y0..y1 {
            for x in x0..x1 {
                let a = s.alpha[(y - y0) * bw + (x - x0)];
                if a > HARD_ALPHA {
                    sum += f64::from(height[y * w + x]);
                    count += 1;
                }
            }
        }
        let mean = if count > 0 {
            (sum / count as f64) as f32
        } else {
            0.0
        };
        let id = u32::try_from(k + 1).unwrap_or(u32::MAX);
        let pa = s.paint_alpha();
        for y in y0..y1 {
            for x in x0..x1 {
                let j = (y - y0) * bw + (x - x0);
                let a = s.alpha[j];
                if a <= 0.0 {
                    continue;
                }
                let i = y * w + x;
                for c in 0..3 {
                    canvas[i * 3 + c] = over(canvas[i * 3 + c], col[c], pa[j]);
                }
                if a > HARD_ALPHA {
                    if marked[k] {
                        labels[i] = id;
                    }
                    height[i] = mean;
                }
                height[i] += a;
            }
        }
    }
    Replay {
        canvas,
        labels,
        height,
    }
}

/// Which strokes a person would mark: strokes whose visible share of their hard region
/// (alpha > [`HARD_ALPHA`]) is under `min_visible` are unmarked, the least visible half of
/// them per round, the shares measured again after each round (unmarking a stroke can only
/// uncover others), until every marked stroke is visible enough. Strokes with no hard pixel
/// are unmarked when `min_visible > 0`.
pub(crate) fn marked_strokes(
    strokes: &[RawStroke],
    w: usize,
    h: usize,
    min_visible: f32,
) -> Vec<bool> {
    let mut marked = vec![true; strokes.len()];
    if min_visible <= 0.0 {
        return marked;
    }
    loop {
        let labels = replay_marked(strokes, w, h, &marked).labels;
        let mut low: Vec<(f64, usize)> = Vec::new();
        for (k, s) in strokes.iter().enumerate() {
            if !marked[k] {
                continue;
            }
            let [x0, y0, x1, y1] = s.bbox;
            let bw = x1 - x0;
            let (mut all, mut seen) = (0u64, 0u64);
            for y in y0..y1 {
                for x in x0..x1 {
                    if s.alpha[(y - y0) * bw + (x - x0)] > HARD_ALPHA {
                        all += 1;
                        seen += u64::from(labels[y * w + x] as usize == k + 1);
                    }
                }
            }
            let share = if all == 0 {
                0.0
            } else {
                seen as f64 / all as f64
            };
            if share < f64::from(min_visible) {
                low.push((share, k));
            }
        }
        if low.is_empty() {
            return marked;
        }
        low.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let take = low.len().div_ceil(2);
        for &(_, k) in &low[..take] {
            marked[k] = false;
        }
    }
}

/// The edge map: 1 on every labelled pixel that has a 4-neighbour with another label
/// (another stroke or no stroke), else 0. These are the boundaries of the strokes' visible
/// hard masks: a boundary covered by a later stroke is gone from the label map, which is the
/// "remove the overlapped edge on E" of line 13. The image border is not an edge.
pub fn edges(labels: &[u32], w: usize, h: usize) -> Vec<f32> {
    let mut e = vec![0.0f32; w * h];
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let l = labels[i];
            if l == 0 {
                continue;
            }
            let differs = (x > 0 && labels[i - 1] != l)
                || (x + 1 < w && labels[i + 1] != l)
                || (y > 0 && labels[i - w] != l)
                || (y + 1 < h && labels[i + w] != l);
            if differs {
                e[i] = 1.0;
            }
        }
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 4×1 canvas; stroke 1 (black) over x 0..3, stroke 2 (white) over x 2..4 with alpha
    /// 1 then 0.4.
    fn two() -> Vec<RawStroke> {
        vec![
            RawStroke {
                bbox: [0, 0, 3, 1],
                alpha: vec![1.0, 1.0, 1.0],
                color: [0, 0, 0],
                paint: None,
            },
            RawStroke {
                bbox: [2, 0, 4, 1],
                alpha: vec![1.0, 0.4],
                color: [255, 255, 255],
                paint: None,
            },
        ]
    }

    #[test]
    fn labels_name_the_topmost_solid_stroke() {
        assert_eq!(replay(&two(), 4, 1).labels, vec![1, 1, 2, 0]);
    }

    #[test]
    fn the_canvas_is_the_strokes_over_white() {
        let r = replay(&two(), 4, 1);
        assert_eq!(&r.canvas[..3], &[0.0, 0.0, 0.0]);
        assert_eq!(&r.canvas[6..9], &[1.0, 1.0, 1.0]);
        assert_eq!(&r.canvas[9..12], &[1.0, 1.0, 1.0]);
    }

    #[test]
    fn heights_are_flattened_under_a_stroke_then_raised_by_its_alpha() {
        // Stroke 1 gives 1 on x 0..3; stroke 2 flattens its hard mask (x 2: mean 1), then
        // adds its alpha (Algorithm 2 line 15).
        assert_eq!(replay(&two(), 4, 1).height, vec![1.0, 1.0, 2.0, 0.4]);
    }

    #[test]
    fn edges_are_the_visible_label_boundaries() {
        let r = replay(&two(), 4, 1);
        assert_eq!(edges(&r.labels, 4, 1), vec![0.0, 1.0, 1.0, 0.0]);
    }

    #[test]
    fn an_edge_covered_by_a_later_stroke_is_removed() {
        // Stroke 2 covers all of stroke 1: stroke 1's boundary is gone (line 13).
        let s = vec![
            RawStroke {
                bbox: [1, 1, 3, 3],
                alpha: vec![1.0; 4],
                color: [0, 0, 0],
                paint: None,
            },
            RawStroke {
                bbox: [0, 0, 4, 4],
                alpha: vec![1.0; 16],
                color: [9, 9, 9],
                paint: None,
            },
        ];
        let r = replay(&s, 4, 4);
        assert!(r.labels.iter().all(|&l| l == 2));
        assert!(edges(&r.labels, 4, 4).iter().all(|&e| e == 0.0));
    }
}
