//! Contact sheets a person can look at: per sample a row of painting | truth | one panel per
//! graph, predicted regions coloured by the true stroke they are matched to (one-to-one at
//! IoU > 0.5, [`relievo_nodes_metrics::evaluate_matched`]) and unmatched ones grey.

use relievo_nodes_image::resize::{Filter, resize};
use relievo_nodes_metrics::{Cover, Regions};
use relievo_nodes_strokeset::overlay::overlay_color;
use relievo_types::{Image, StrokeSet};

use crate::paper::to_rgb;

/// Grey of unmatched predicted regions (linear).
pub const UNMATCHED: [f32; 3] = [0.25, 0.25, 0.25];

/// Gap between panels, pixels.
const GAP: usize = 4;

/// A panel: the painting faded to half white, each pixel of a region in `colour(id)` of the
/// topmost stroke (last in paint order) whose `regions` holds it, region borders darkened.
#[must_use]
pub fn panel(set: &StrokeSet, regions: Regions, colour: &dyn Fn(u32) -> [f32; 3]) -> Image {
    let (w, h) = (set.width as usize, set.height as usize);
    let cover = Cover::of(set, regions);
    let rank: std::collections::HashMap<u32, usize> = set
        .strokes
        .iter()
        .enumerate()
        .map(|(i, s)| (s.id, i))
        .collect();
    let top: Vec<u32> = (0..w * h)
        .map(|i| {
            cover
                .at(i)
                .iter()
                .copied()
                .max_by_key(|id| rank.get(id).copied().unwrap_or(0))
                .unwrap_or(0)
        })
        .collect();
    let base = to_rgb(&set.painting);
    let src = base.as_slice();
    let mut data = Vec::with_capacity(w * h * 3);
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let id = top[i];
            let border = id != 0
                && [(1isize, 0isize), (0, 1), (-1, 0), (0, -1)]
                    .iter()
                    .any(|&(dx, dy)| {
                        let (nx, ny) = (x as isize + dx, y as isize + dy);
                        nx >= 0
                            && ny >= 0
                            && (nx as usize) < w
                            && (ny as usize) < h
                            && top[ny as usize * w + nx as usize] != id
                    });
            let c = if id == 0 {
                [0, 1, 2].map(|k| 0.5 + 0.5 * src[i * 3 + k])
            } else if border {
                colour(id).map(|v| v * 0.3)
            } else {
                colour(id)
            };
            data.extend_from_slice(&c);
        }
    }
    Image::from_vec(w, h, 3, data).expect("sizes agree")
}

/// The truth panel: true strokes in their own colours ([`overlay_color`] of the id).
#[must_use]
pub fn truth_panel(truth: &StrokeSet) -> Image {
    panel(truth, Regions::Labels, &|id| overlay_color(id))
}

/// A prediction panel: predicted regions (`regions`) coloured as the true stroke they are
/// matched to (`matches`: predicted id → true id), unmatched ones [`UNMATCHED`].
#[must_use]
pub fn prediction_panel(pred: &StrokeSet, regions: Regions, matches: &[(u32, u32)]) -> Image {
    let m: std::collections::HashMap<u32, u32> = matches.iter().copied().collect();
    panel(pred, regions, &|id| {
        m.get(&id).map_or(UNMATCHED, |&t| overlay_color(t))
    })
}

/// Lays out rows of panels (each scaled to `cell` pixels high) on white, [`GAP`] apart.
#[must_use]
pub fn layout(rows: &[Vec<Image>], cell: usize) -> Image {
    let scaled: Vec<Vec<Image>> = rows
        .iter()
        .map(|r| {
            r.iter()
                .map(|img| {
                    let w = ((img.width() * cell) as f64 / img.height() as f64)
                        .round()
                        .max(1.0) as usize;
                    if (w, cell) == (img.width(), img.height()) {
                        to_rgb(img)
                    } else {
                        resize(&to_rgb(img), w, cell, Filter::Triangle)
                            .unwrap_or_else(|_| to_rgb(img))
                    }
                })
                .collect()
        })
        .collect();
    let width = scaled
        .iter()
        .map(|r| r.iter().map(|i| i.width() + GAP).sum::<usize>() + GAP)
        .max()
        .unwrap_or(1)
        .max(1);
    let height = (scaled.len() * (cell + GAP) + GAP).max(1);
    let mut data = vec![1.0f32; width * height * 3];
    for (ri, row) in scaled.iter().enumerate() {
        let y0 = GAP + ri * (cell + GAP);
        let mut x0 = GAP;
        for img in row {
            let src = img.as_slice();
            for y in 0..img.height() {
                let d = ((y0 + y) * width + x0) * 3;
                let s = y * img.width() * 3;
                data[d..d + img.width() * 3].copy_from_slice(&src[s..s + img.width() * 3]);
            }
            x0 += img.width() + GAP;
        }
    }
    Image::from_vec(width, height, 3, data).expect("sizes agree")
}
