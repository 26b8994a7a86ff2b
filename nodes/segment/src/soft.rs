//! Soft segmentation (thesis §5.3, Eq. 5.5): each hard stroke region's binary mask `p`, filtered
//! by the guided filter with the painting as colour guide, is the stroke's soft opacity
//! `q = W(I) p`.

use crate::guided::{ColorGuide, FilterScratch};
use crate::trapped_ball::SegmentError;
use rayon::prelude::*;
use relievo_nodes_image::srgb::oetf;
use relievo_types::{Image, Stroke, StrokeSet};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Colour space of the guide image.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub enum GuideSpace {
    /// The painting's sRGB-encoded values in `[0, 1]` (what the thesis's code, reading 8-bit
    /// files, filtered with).
    #[default]
    Srgb,
    /// The painting's linear-light values as they are.
    Linear,
}

/// Parameters of `segment.soft_guided` and of `soft_segment`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct SoftParams {
    /// Guided filter window radius r (window 2r + 1): the width of the soft transition.
    /// On a painting whose longer side is `reference`, when that is above 0.
    #[schemars(range(max = 1024))]
    pub radius: u32,
    /// Guided filter regulariser ε on [0, 1] guide values squared: colour variance below it
    /// is smoothed over, above it the alpha follows the colour edges.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub eps: f32,
    /// Colour space of the guide.
    pub guide: GuideSpace,
    /// Opacities below this become 0 (the filter leaves small ripples around a stroke).
    #[schemars(range(min = 0, max = 1))]
    pub floor: f32,
    /// Reference side in pixels of `radius` (beyond the thesis; 0 = off: `radius` in pixels
    /// of any painting): the window radius is `radius · longer side / reference` (rounded, at
    /// least 1), so the soft transition is the same share of a stroke at any size.
    pub reference: u32,
}

impl Default for SoftParams {
    fn default() -> Self {
        SoftParams {
            radius: 4,
            eps: 1e-3,
            guide: GuideSpace::Srgb,
            floor: 1.0 / 255.0,
            reference: 0,
        }
    }
}

/// The guide planes of a painting: RGB interleaved (grey replicated, alpha dropped), clamped
/// to `[0, 1]`, in `space`. NaN becomes 0.
fn guide_rgb(painting: &Image, space: GuideSpace) -> Vec<f32> {
    let c = painting.channels();
    let enc = |v: f32| {
        let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
        match space {
            GuideSpace::Srgb => oetf(v),
            GuideSpace::Linear => v,
        }
    };
    painting
        .as_slice()
        .chunks_exact(c)
        .flat_map(|px| {
            if c >= 3 {
                [enc(px[0]), enc(px[1]), enc(px[2])]
            } else {
                [enc(px[0]); 3]
            }
        })
        .collect()
}

/// Per-label statistics: bounding box, pixel count and linear colour sum.
#[derive(Clone, Copy)]
struct RegionStats {
    bbox: [usize; 4],
    count: u64,
    color: [f64; 3],
}

/// Soft strokes from hard regions (thesis §5.3, Eq. 5.5).
///
/// For every label `l ≠ 0` of `labels` (row-major, `width · height` of the painting), the
/// binary mask `p = [labels == l]` is guided-filtered ([`ColorGuide`], He et al. 2013, colour
/// guide with the per-pixel 3×3 covariance inverse) with the painting as guide, inside the
/// region's bounding box grown by `2·radius` — where the full-image filter output is exactly
/// nonzero, so the result equals filtering the whole image. The output, clamped to `[0, 1]`
/// with values below `floor` set to 0, is the stroke's alpha, on the tight box of its nonzero
/// values (the region's box if there are none).
///
/// The stroke's id is the label, `layer` is 0 (one layer: DStroke has no paint order), and
/// its colour the mean painting colour over the region, averaged in linear light and
/// sRGB-encoded to 0–255. Strokes are in id order; `labels` is the set's label map as given
/// and `painting` the input. The guide's statistics are computed once; regions are filtered
/// in parallel, with the same result at any thread count.
///
/// # Errors
/// [`SegmentError::Shape`] when `labels` does not have the painting's size or the painting
/// is too large, [`SegmentError::Params`] when `eps` is not positive and finite or `floor`
/// is not in `[0, 1]`.
pub fn soft_segment(
    painting: &Image,
    labels: &[u32],
    p: &SoftParams,
) -> Result<StrokeSet, SegmentError> {
    let (w, h) = (painting.width(), painting.height());
    if labels.len() != w * h {
        return Err(SegmentError::Shape(format!(
            "the label map has {} pixels but the painting is {w}x{h}",
            labels.len()
        )));
    }
    let (Ok(w32), Ok(h32)) = (u32::try_from(w), u32::try_from(h)) else {
        return Err(SegmentError::Shape(format!("{w}x{h} is too large")));
    };
    if !(p.eps > 0.0 && p.eps.is_finite()) {
        return Err(SegmentError::Params(format!(
            "eps must be positive, got {}",
            p.eps
        )));
    }
    if !(0.0..=1.0).contains(&p.floor) {
        return Err(SegmentError::Params(format!(
            "floor must be in [0, 1], got {}",
            p.floor
        )));
    }
    let rgb = guide_rgb(painting, p.guide);
    // Region statistics in one pass.
    let max = labels.iter().copied().max().unwrap_or(0) as usize;
    let mut stats = vec![
        RegionStats {
            bbox: [usize::MAX, usize::MAX, 0, 0],
            count: 0,
            color: [0.0; 3],
        };
        max + 1
    ];
    let c = painting.channels();
    let px = painting.as_slice();
    for (i, &l) in labels.iter().enumerate() {
        if l == 0 {
            continue;
        }
        let (x, y) = (i % w, i / w);
        let s = &mut stats[l as usize];
        s.bbox = [
            s.bbox[0].min(x),
            s.bbox[1].min(y),
            s.bbox[2].max(x + 1),
            s.bbox[3].max(y + 1),
        ];
        s.count += 1;
        for k in 0..3 {
            let v = px[i * c + if c >= 3 { k } else { 0 }];
            s.color[k] += f64::from(if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) });
        }
    }
    let ids: Vec<u32> = (1..=max as u32)
        .filter(|&l| stats[l as usize].count > 0)
        .collect();
    let radius = crate::trapped_ball::px_at_size(p.radius, w.max(h), p.reference) as usize;
    let guide = ColorGuide::new(&rgb, w, h, radius, p.eps);
    let grow = 2 * radius;
    // Regions are many and mostly small: each rayon job reuses one filter scratch (its rows
    // of running sums) across its regions; the result does not depend on it.
    let strokes: Vec<Stroke> = ids
        .par_iter()
        .map_init(FilterScratch::default, |scratch, &l| {
            let s = stats[l as usize];
            let [rx0, ry0, rx1, ry1] = s.bbox;
            let bx = [
                rx0.saturating_sub(grow),
                ry0.saturating_sub(grow),
                (rx1 + grow).min(w),
                (ry1 + grow).min(h),
            ];
            let bw = bx[2] - bx[0];
            let mask: Vec<f32> = (bx[1]..bx[3])
                .flat_map(|y| (bx[0]..bx[2]).map(move |x| y * w + x))
                .map(|i| if labels[i] == l { 1.0 } else { 0.0 })
                .collect();
            let q = guide.filter_box_with(&mask, bx, scratch);
            let alpha: Vec<f32> = q
                .iter()
                .map(|&v| {
                    let a = v.clamp(0.0, 1.0);
                    if a < p.floor || a.is_nan() { 0.0 } else { a }
                })
                .collect();
            // Tight box of the nonzero alpha.
            let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
            for (k, &a) in alpha.iter().enumerate() {
                if a > 0.0 {
                    let (x, y) = (k % bw, k / bw);
                    x0 = x0.min(x);
                    y0 = y0.min(y);
                    x1 = x1.max(x + 1);
                    y1 = y1.max(y + 1);
                }
            }
            let (bbox, alpha) = if x0 == usize::MAX {
                (s.bbox, vec![0.0; (rx1 - rx0) * (ry1 - ry0)])
            } else {
                let cropped = (y0..y1)
                    .flat_map(|y| alpha[y * bw + x0..y * bw + x1].iter().copied())
                    .collect();
                ([bx[0] + x0, bx[1] + y0, bx[0] + x1, bx[1] + y1], cropped)
            };
            let n = s.count as f64;
            let color = s
                .color
                .map(|v| (oetf((v / n) as f32).clamp(0.0, 1.0) * 255.0).round() as u8);
            Stroke {
                id: l,
                layer: 0,
                color,
                bbox: bbox.map(|v| v as u32),
                alpha,
            }
        })
        .collect();
    let set = StrokeSet {
        width: w32,
        height: h32,
        strokes,
        labels: labels.to_vec(),
        painting: painting.clone(),
    };
    set.validate()
        .map_err(|e| SegmentError::Shape(e.to_string()))?;
    Ok(set)
}

/// Hard strokes from a label map: like [`soft_segment`] but each stroke's alpha is its binary
/// mask (1 on the region, 0 elsewhere in its bounding box). The baseline that soft
/// segmentation improves on.
///
/// # Errors
/// [`SegmentError::Shape`] when `labels` does not have the painting's size.
pub fn hard_strokes(painting: &Image, labels: &[u32]) -> Result<StrokeSet, SegmentError> {
    let p = SoftParams {
        radius: 0,
        floor: 0.5,
        ..SoftParams::default()
    };
    soft_segment(painting, labels, &p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_flat_halves_give_two_solid_strokes_with_their_colours() {
        let (w, h) = (20usize, 10usize);
        let mut data = Vec::new();
        let mut labels = Vec::new();
        for _y in 0..h {
            for x in 0..w {
                let left = x < 10;
                data.extend_from_slice(if left {
                    &[1.0, 0.0, 0.0]
                } else {
                    &[0.0, 0.0, 1.0]
                });
                labels.push(if left { 1 } else { 2 });
            }
        }
        let img = Image::from_vec(w, h, 3, data).unwrap();
        let set = soft_segment(&img, &labels, &SoftParams::default()).unwrap();
        assert_eq!(set.strokes.len(), 2);
        assert_eq!(set.strokes[0].color, [255, 0, 0]);
        assert_eq!(set.strokes[1].color, [0, 0, 255]);
        // The colour edge coincides with the label edge: the alphas stay (nearly) hard.
        for y in 0..h as u32 {
            for x in 0..w as u32 {
                let a = set.strokes[0].alpha_at(x, y);
                let want = if x < 10 { 1.0 } else { 0.0 };
                assert!((a - want).abs() < 0.02, "({x},{y}): {a}");
            }
        }
        assert!(soft_segment(&img, &labels[1..], &SoftParams::default()).is_err());
        let hard = hard_strokes(&img, &labels).unwrap();
        assert_eq!(hard.strokes[1].bbox, [10, 0, 20, 10]);
        assert!(hard.strokes[1].alpha.iter().all(|&a| a == 1.0));
    }

    #[test]
    fn the_soft_transition_is_the_same_share_of_the_painting_with_a_reference_side() {
        // A flat grey painting cut in halves: the guided filter smooths the mask over its
        // window, so the soft band is as wide as the window.
        let soft_band = |w: usize, reference: u32| {
            let h = 4;
            let img = Image::from_vec(w, h, 3, vec![0.5; w * h * 3]).unwrap();
            let labels: Vec<u32> = (0..w * h).map(|i| 1 + u32::from(i % w >= w / 2)).collect();
            let p = SoftParams {
                reference,
                ..SoftParams::default()
            };
            let set = soft_segment(&img, &labels, &p).unwrap();
            (0..w as u32)
                .filter(|&x| (0.02..0.98).contains(&set.strokes[0].alpha_at(x, 1)))
                .count()
        };
        let at_ref = soft_band(64, 64);
        assert!(at_ref > 2, "{at_ref}");
        assert_eq!(at_ref, soft_band(64, 0));
        let twice = soft_band(128, 64);
        assert!(twice.abs_diff(2 * at_ref) <= 1, "{at_ref} then {twice}");
        // In pixels the band keeps its width.
        assert!(soft_band(128, 0).abs_diff(at_ref) <= 1);
    }
}
