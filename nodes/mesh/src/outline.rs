//! [`GuidedOutline`]: where stroke outlines run between pixel centres, from the owners' masks
//! upsampled to the painting's full resolution and guided by it.
//!
//! Every owner `l` of the relief (a stroke id, or 0 for the plate) has the hard mask
//! `[labels == l]` at the working size of the strokes. It is upsampled (nearest) to the size of
//! the full-resolution painting and filtered by the colour guided filter of thesis Eq. 5.5 (He
//! et al. 2013, [`relievo_nodes_segment::guided::ColorGuide`]) with that painting as guide:
//! the result `mₗ` is a soft mask whose edges follow the painting's own edges wherever the
//! painting has one, and a smooth blend of the hard mask where it has none. Since the guided
//! filter keeps constants and is linear, the masks of all owners sum to 1.
//!
//! The outline between owners `a` and `b` on a cell edge is where `mₐ − m_b` changes sign,
//! found by sampling it (bilinearly) once per full-resolution pixel along the edge and
//! interpolating linearly between the two samples around the sign change nearest the middle;
//! the middle when there is none.

use crate::surface::Outline;
use rayon::prelude::*;
use relievo_nodes_image::srgb::oetf;
use relievo_nodes_segment::guided::{ColorGuide, FilterScratch};
use relievo_types::Image;
use std::collections::BTreeMap;

/// One owner's soft mask over a box of the full-resolution painting.
struct Field {
    x0: usize,
    y0: usize,
    w: usize,
    h: usize,
    v: Vec<f32>,
}

impl Field {
    fn at(&self, x: usize, y: usize) -> f32 {
        if x < self.x0 || y < self.y0 || x >= self.x0 + self.w || y >= self.y0 + self.h {
            return 0.0;
        }
        self.v[(y - self.y0) * self.w + (x - self.x0)]
    }
}

/// Soft masks of every owner, guided by the full-resolution painting (see the module docs).
pub struct GuidedOutline {
    fields: BTreeMap<u32, Field>,
    /// Full-resolution pixels per working pixel, x and y.
    scale: [f32; 2],
    /// Full-resolution size.
    full: [usize; 2],
}

/// The guide planes: sRGB-encoded RGB in `[0, 1]`, interleaved (grey replicated).
fn guide_rgb(painting: &Image) -> Vec<f32> {
    let c = painting.channels();
    let enc = |v: f32| oetf(if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) });
    painting
        .as_slice()
        .chunks_exact(c)
        .flat_map(|p| {
            if c >= 3 {
                [enc(p[0]), enc(p[1]), enc(p[2])]
            } else {
                [enc(p[0]); 3]
            }
        })
        .collect()
}

impl GuidedOutline {
    /// The soft masks of the owners in `labels` (`width × height`, the working size), guided by
    /// `painting` (any size with the same aspect), with window radius `radius` working pixels
    /// (scaled to full-resolution pixels, at least 1) and regulariser `eps` (sRGB² units).
    ///
    /// # Panics
    /// When `labels` is not `width · height` long, a size is 0, or `eps` is not positive.
    #[must_use]
    pub fn new(
        labels: &[u32],
        width: usize,
        height: usize,
        painting: &Image,
        radius: f32,
        eps: f32,
    ) -> Self {
        assert_eq!(
            labels.len(),
            width * height,
            "labels are not width x height"
        );
        assert!(width > 0 && height > 0, "empty label map");
        let (fw, fh) = (painting.width(), painting.height());
        let scale = [fw as f32 / width as f32, fh as f32 / height as f32];
        let r = ((radius * (scale[0] + scale[1]) / 2.0).round() as usize).max(1);
        let guide = ColorGuide::new(&guide_rgb(painting), fw, fh, r, eps);
        // Owner boxes at the working size.
        let mut boxes: BTreeMap<u32, [usize; 4]> = BTreeMap::new();
        for y in 0..height {
            for x in 0..width {
                let b = boxes
                    .entry(labels[y * width + x])
                    .or_insert([x, y, x + 1, y + 1]);
                b[0] = b[0].min(x);
                b[1] = b[1].min(y);
                b[2] = b[2].max(x + 1);
                b[3] = b[3].max(y + 1);
            }
        }
        // The working pixel of each full-resolution column and row (nearest upsampling).
        let col: Vec<usize> = (0..fw)
            .map(|x| (((x as f32 + 0.5) / scale[0]) as usize).min(width - 1))
            .collect();
        let row: Vec<usize> = (0..fh)
            .map(|y| (((y as f32 + 0.5) / scale[1]) as usize).min(height - 1))
            .collect();
        let margin = 2 * r + 1;
        let fields: Vec<(u32, Field)> = boxes
            .into_iter()
            .collect::<Vec<_>>()
            .into_par_iter()
            .map_init(FilterScratch::default, |scratch, (l, b)| {
                let x0 = ((b[0] as f32 * scale[0]).floor() as usize).saturating_sub(margin);
                let y0 = ((b[1] as f32 * scale[1]).floor() as usize).saturating_sub(margin);
                let x1 = ((b[2] as f32 * scale[0]).ceil() as usize + margin).min(fw);
                let y1 = ((b[3] as f32 * scale[1]).ceil() as usize + margin).min(fh);
                let (w, h) = (x1 - x0, y1 - y0);
                let mut p = vec![0f32; w * h];
                for y in 0..h {
                    let lr = &labels[row[y0 + y] * width..(row[y0 + y] + 1) * width];
                    for x in 0..w {
                        if lr[col[x0 + x]] == l {
                            p[y * w + x] = 1.0;
                        }
                    }
                }
                let v = guide.filter_box_with(&p, [x0, y0, x1, y1], scratch);
                (l, Field { x0, y0, w, h, v })
            })
            .collect();
        GuidedOutline {
            fields: fields.into_iter().collect(),
            scale,
            full: [fw, fh],
        }
    }

    /// `m_l` at full-resolution coordinates `(x, y)` (pixel centres at `+0.5`), bilinear.
    fn value(&self, l: u32, x: f32, y: f32) -> f32 {
        let Some(f) = self.fields.get(&l) else {
            return 0.0;
        };
        let cx = (x - 0.5).clamp(0.0, (self.full[0] - 1) as f32);
        let cy = (y - 0.5).clamp(0.0, (self.full[1] - 1) as f32);
        let (ix, iy) = (cx.floor() as usize, cy.floor() as usize);
        let (fx, fy) = (cx - ix as f32, cy - iy as f32);
        let (jx, jy) = (
            (ix + 1).min(self.full[0] - 1),
            (iy + 1).min(self.full[1] - 1),
        );
        let top = f.at(ix, iy) * (1.0 - fx) + f.at(jx, iy) * fx;
        let bot = f.at(ix, jy) * (1.0 - fx) + f.at(jx, jy) * fx;
        top * (1.0 - fy) + bot * fy
    }

    fn diff(&self, a: u32, b: u32, p: [f32; 2]) -> f32 {
        let (x, y) = (p[0] * self.scale[0], p[1] * self.scale[1]);
        self.value(a, x, y) - self.value(b, x, y)
    }
}

impl Outline for GuidedOutline {
    fn crossing(&self, a: u32, b: u32, p: [f32; 2], q: [f32; 2]) -> f32 {
        let len = ((q[0] - p[0]) * self.scale[0]).hypot((q[1] - p[1]) * self.scale[1]);
        let n = (len.ceil() as usize).max(2);
        let f: Vec<f32> = (0..=n)
            .map(|k| {
                let t = k as f32 / n as f32;
                self.diff(a, b, [p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])])
            })
            .collect();
        let mut best: Option<f32> = None;
        for k in 0..n {
            let (f0, f1) = (f[k], f[k + 1]);
            if f0 > 0.0 && f1 <= 0.0 {
                let t = (k as f32 + f0 / (f0 - f1)) / n as f32;
                if best.is_none_or(|b| (t - 0.5).abs() < (b - 0.5).abs()) {
                    best = Some(t);
                }
            }
        }
        best.unwrap_or(0.5)
    }

    fn joins(&self, a: u32, b: u32, c: [f32; 2]) -> bool {
        let d = self.diff(a, b, c);
        d > 0.0 || (d == 0.0 && a < b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outline_follows_the_painting_edge_at_full_resolution() {
        // Working labels 8x1: owner 1 on x < 4, owner 2 on x ≥ 4. The painting at 4x the size
        // has its colour edge at full-resolution x = 14 (working x = 3.5), half a working
        // pixel left of the label boundary: the outline moves towards it.
        let labels: Vec<u32> = (0..8).map(|x| if x < 4 { 1 } else { 2 }).collect();
        let (fw, fh) = (32, 4);
        let mut px = Vec::new();
        for _ in 0..fh {
            for x in 0..fw {
                let v = if x < 14 { 0.9 } else { 0.05 };
                px.extend_from_slice(&[v, v, v]);
            }
        }
        let painting = Image::from_vec(fw, fh, 3, px).unwrap();
        let o = GuidedOutline::new(&labels, 8, 1, &painting, 1.0, 1e-4);
        // The edge between pixel centres 3.5 and 4.5 (working) crosses near x = 3.5, i.e.
        // t near 0 (clamped later by the surface), not the middle.
        let t = o.crossing(1, 2, [3.5, 0.5], [4.5, 0.5]);
        assert!(t < 0.25, "{t}");
        // Without a colour edge the outline stays in the middle.
        let flat = Image::filled(fw, fh, 3, 0.5);
        let o = GuidedOutline::new(&labels, 8, 1, &flat, 1.0, 1e-4);
        let t = o.crossing(1, 2, [3.5, 0.5], [4.5, 0.5]);
        assert!((t - 0.5).abs() < 0.05, "{t}");
        assert!(o.joins(1, 2, [3.0, 0.5]) && !o.joins(1, 2, [5.0, 0.5]));
    }
}
