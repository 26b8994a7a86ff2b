//! Per-stroke hard-mask regions cropped from the label map.

use relievo_types::StrokeSet;
use std::collections::HashMap;

/// A stroke's hard mask (`labels == id`) on a crop of the painting that has one pixel of
/// padding around the mask's bounding box (so every mask pixel has four neighbours in the
/// crop; padding and crop pixels outside the painting are outside the mask).
#[derive(Clone, Debug)]
pub(crate) struct Region {
    /// Painting x of crop column 0 (may be −1).
    pub x0: i64,
    /// Painting y of crop row 0 (may be −1).
    pub y0: i64,
    /// Crop width.
    pub w: usize,
    /// Crop height.
    pub h: usize,
    /// Row-major crop mask.
    pub mask: Vec<bool>,
}

impl Region {
    /// Painting pixel index of crop pixel `c`, if it is in the painting.
    pub fn painting_index(&self, c: usize, width: usize, height: usize) -> Option<usize> {
        let x = self.x0 + (c % self.w) as i64;
        let y = self.y0 + (c / self.w) as i64;
        (x >= 0 && y >= 0 && (x as usize) < width && (y as usize) < height)
            .then(|| y as usize * width + x as usize)
    }
}

/// The region of every stroke, in stroke order (an empty mask gives a 0×0 region).
pub(crate) fn regions(set: &StrokeSet) -> Vec<Region> {
    let w = set.width as usize;
    let index: HashMap<u32, usize> = set
        .strokes
        .iter()
        .enumerate()
        .map(|(k, s)| (s.id, k))
        .collect();
    let mut boxes = vec![[usize::MAX, usize::MAX, 0, 0]; set.strokes.len()];
    for (i, &l) in set.labels.iter().enumerate() {
        if let Some(&k) = index.get(&l) {
            let (x, y) = (i % w, i / w);
            let b = &mut boxes[k];
            b[0] = b[0].min(x);
            b[1] = b[1].min(y);
            b[2] = b[2].max(x + 1);
            b[3] = b[3].max(y + 1);
        }
    }
    set.strokes
        .iter()
        .zip(boxes)
        .map(|(s, [bx0, by0, bx1, by1])| {
            if bx0 == usize::MAX {
                return Region {
                    x0: 0,
                    y0: 0,
                    w: 0,
                    h: 0,
                    mask: Vec::new(),
                };
            }
            let (cw, ch) = (bx1 - bx0 + 2, by1 - by0 + 2);
            let mut mask = vec![false; cw * ch];
            for y in by0..by1 {
                for x in bx0..bx1 {
                    if set.labels[y * w + x] == s.id {
                        mask[(y - by0 + 1) * cw + (x - bx0 + 1)] = true;
                    }
                }
            }
            Region {
                x0: bx0 as i64 - 1,
                y0: by0 as i64 - 1,
                w: cw,
                h: ch,
                mask,
            }
        })
        .collect()
}

/// Writes each region's values (`values[k]` on region `k`'s crop) at its mask pixels into one
/// `width · height` map (0 elsewhere). Regions are disjoint, so the order does not matter; they
/// are merged in stroke order anyway.
pub(crate) fn merge(
    width: usize,
    height: usize,
    regions: &[Region],
    values: &[Vec<f64>],
) -> Vec<f32> {
    let mut out = vec![0.0f32; width * height];
    for (r, v) in regions.iter().zip(values) {
        for (c, &inside) in r.mask.iter().enumerate() {
            if inside && let Some(i) = r.painting_index(c, width, height) {
                out[i] = v[c] as f32;
            }
        }
    }
    out
}
