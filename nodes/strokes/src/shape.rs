//! Splitting a large stroke of one layer by its shape: where several strokes of one colour
//! touch or overlap, their union is one region of the layer's extent with no opacity valley
//! between them, but its outline still shows the strokes as bulges joined by necks.
//!
//! The split is the classic distance-map watershed, with markers chosen at the region's own
//! scale:
//!
//! 1. `d(q)`: the exact Euclidean distance from each pixel of the region to the nearest pixel
//!    outside it (the local half width; [`relievo_nodes_image::raster::distance_transform`]).
//! 2. **Markers**: the h-maxima of `d` with `h` *relative to the maximum's own height*: a
//!    maximum of height `p` that meets a higher one at a saddle of height `s` is a marker when
//!    `p − s ≥ depth · p` (its dynamic is at least `depth` of its half width). A disc joined to
//!    another by a neck of half width `r` has dynamic `R − r`; a wiggle or a crossing of one
//!    stroke of half width `r` has a dynamic of a fraction of `r`, so it is not a marker.
//!    Relative depths are absolute depths of `ln d`, so this is [`persistence_seeds`] on
//!    `ln d` (normalised into `[0, 1]`); a bulge smaller than half of `min_part` pixels above
//!    its saddle is no marker.
//! 3. **Watershed** on `−d` from the markers ([`grow_to_extent`]): pixels are taken in order
//!    of decreasing `d`, so part boundaries lie on the necks.
//! 4. The split is kept only if every part is stroke-like: at least `min_part` pixels, and
//!    a half width at least `min_width_ratio` of the widest part's. Otherwise the region
//!    stays whole.
//!
//! The caller gives every size in pixels of the painting it scaled (`strokes.collect` takes
//! fractions of the painting).

use crate::crossing::Crop;
use crate::extent::{ExtentParams, SeedParams, grow_to_extent, persistence_seeds};
use relievo_nodes_image::raster::{Grid, distance_transform};

/// Parameters of [`split_by_shape`], in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeParams {
    /// Regions with at most this many pixels are left whole.
    pub min_region: usize,
    /// Least dynamic of a marker, as a fraction of its own half width (`0 < depth < 1`).
    pub depth: f32,
    /// Least size of every part of a kept split, in pixels.
    pub min_part: usize,
    /// Least half width of every part of a kept split, as a fraction of the widest part's
    /// (`0`: any). Strokes of one brush have about one width; a stroke pressed harder at its
    /// head is one stroke.
    pub min_width_ratio: f32,
}

/// The parts of the region `pixels` (sorted row-major indices of a `width`-wide image): the
/// region itself when it is small, has one marker, or a part would not be stroke-like
/// (module documentation). Parts are sorted pixel lists, in order of their first pixel.
#[must_use]
pub fn split_by_shape(pixels: &[u32], width: usize, p: &ShapeParams) -> Vec<Vec<u32>> {
    let whole = || vec![pixels.to_vec()];
    if pixels.len() <= p.min_region.max(1) || width == 0 || !(p.depth > 0.0 && p.depth < 1.0) {
        return whole();
    }
    // The region in its bounding box, with a one-pixel margin of outside around it.
    let crop = Crop::new(pixels, width);
    let (bw, bh) = (crop.w, crop.h);
    let local = |q: u32| crop.to_local(q, width);
    let inside = &crop.mask;
    let outside: Vec<bool> = inside.iter().map(|&i| !i).collect();
    let d2 = distance_transform(Grid::new(&outside, bw, bh).expect("sizes agree"));
    // ln d normalised into (0, 1]: inside pixels have d ≥ 1, so ln d ≥ 0; a small offset
    // keeps the rim (d = 1) inside the flooding's extent.
    let max_d2 = pixels
        .iter()
        .map(|&q| d2[local(q)])
        .max()
        .unwrap_or(1)
        .max(1);
    let span = 0.5 * (max_d2 as f64).ln() + 1.0;
    let field: Vec<f32> = (0..bw * bh)
        .map(|i| {
            if inside[i] {
                ((0.5 * (d2[i].max(1) as f64).ln() + 0.5) / span) as f32
            } else {
                0.0
            }
        })
        .collect();
    // p − s ≥ depth·p ⟺ ln p − ln s ≥ −ln(1 − depth).
    let persistence = (-(1.0 - f64::from(p.depth)).ln() / span) as f32;
    let seeds = persistence_seeds(
        &field,
        bw,
        bh,
        &SeedParams {
            extent: 0.0,
            persistence,
            // A bulge smaller than half a part is no stroke of its own (and would veto the
            // split below): not a marker.
            seed_area: (p.min_part / 2).max(1),
        },
    );
    if seeds.len() < 2 {
        return whole();
    }
    let mask: Vec<f32> = inside.iter().map(|&i| f32::from(u8::from(i))).collect();
    let grown = grow_to_extent(
        &mask,
        &field,
        &seeds,
        bw,
        bh,
        &ExtentParams {
            extent: 0.5,
            soft: 1.0,
            rim: 0,
        },
    );
    if grown.len() < 2 || grown.iter().any(|s| s.hard.len() < p.min_part.max(1)) {
        return whole();
    }
    let half_width = |s: &crate::extent::LayerStroke| {
        (s.hard.iter().map(|&l| d2[l as usize]).max().unwrap_or(0) as f64).sqrt()
    };
    let widths: Vec<f64> = grown.iter().map(half_width).collect();
    let widest = widths.iter().copied().fold(0.0, f64::max);
    if widths
        .iter()
        .any(|&r| r < f64::from(p.min_width_ratio) * widest)
    {
        return whole();
    }
    let mut parts: Vec<Vec<u32>> = grown
        .into_iter()
        .map(|s| {
            let mut v: Vec<u32> = s
                .hard
                .iter()
                .map(|&l| crop.to_image(l as usize, width))
                .collect();
            v.sort_unstable();
            v
        })
        .collect();
    parts.sort_by(|a, b| a.first().cmp(&b.first()));
    parts
}

#[cfg(test)]
mod tests {
    use super::*;

    fn raster(w: usize, h: usize, f: impl Fn(f64, f64) -> bool) -> Vec<u32> {
        (0..w * h)
            .filter(|&q| f((q % w) as f64 + 0.5, (q / w) as f64 + 0.5))
            .map(|q| q as u32)
            .collect()
    }

    fn params(n: usize) -> ShapeParams {
        ShapeParams {
            min_region: n / 200,
            depth: 0.4,
            min_part: n / 500,
            min_width_ratio: 0.0,
        }
    }

    #[test]
    fn two_discs_joined_by_a_thin_neck_are_two_parts() {
        for side in [64usize, 128, 256] {
            let s = side as f64;
            let (r, neck) = (0.18 * s, 0.03 * s);
            let pixels = raster(side, side, |x, y| {
                let d1 = ((x - 0.28 * s).powi(2) + (y - 0.5 * s).powi(2)).sqrt();
                let d2 = ((x - 0.72 * s).powi(2) + (y - 0.5 * s).powi(2)).sqrt();
                d1 < r || d2 < r || ((y - 0.5 * s).abs() < neck && x > 0.28 * s && x < 0.72 * s)
            });
            let parts = split_by_shape(&pixels, side, &params(side * side));
            assert_eq!(parts.len(), 2, "{side} px");
            // Each part holds one disc's centre, and the parts cover the region exactly.
            let centre = |cx: f64| ((0.5 * s) as usize * side + (cx * s) as usize) as u32;
            assert!(parts[0].binary_search(&centre(0.28)).is_ok());
            assert!(parts[1].binary_search(&centre(0.72)).is_ok());
            let mut all: Vec<u32> = parts.concat();
            all.sort_unstable();
            assert_eq!(all, pixels);
            // The cut is on the neck: the parts are about equal.
            let (a, b) = (parts[0].len() as f64, parts[1].len() as f64);
            assert!((a - b).abs() < 0.1 * (a + b), "{a} vs {b}");
        }
    }

    #[test]
    fn a_thin_tail_off_a_wide_head_is_kept_whole_by_the_width_ratio() {
        let side = 128usize;
        let s = side as f64;
        // A disc of radius 0.2·side with a bar of half width 0.05·side: widths 1 : 4.
        let pixels = raster(side, side, |x, y| {
            ((x - 0.3 * s).powi(2) + (y - 0.5 * s).powi(2)).sqrt() < 0.2 * s
                || ((y - 0.5 * s).abs() < 0.05 * s && x > 0.3 * s && x < 0.95 * s)
                || ((x - 0.85 * s).powi(2) + (y - 0.5 * s).powi(2)).sqrt() < 0.1 * s
        });
        let mut p = params(side * side);
        assert_eq!(split_by_shape(&pixels, side, &p).len(), 2);
        p.min_width_ratio = 0.6;
        assert_eq!(split_by_shape(&pixels, side, &p).len(), 1);
    }

    #[test]
    fn one_curved_elongated_stroke_is_not_split() {
        for side in [64usize, 128, 256] {
            let s = side as f64;
            // A ring arc of half width 0.05·side with a wiggling centre radius, over 270°.
            let pixels = raster(side, side, |x, y| {
                let (dx, dy) = (x - 0.5 * s, y - 0.5 * s);
                let t = dy.atan2(dx);
                let rad = (dx * dx + dy * dy).sqrt();
                let centre = 0.32 * s * (1.0 + 0.06 * (5.0 * t).sin());
                t < 0.75 * std::f64::consts::PI && (rad - centre).abs() < 0.05 * s
            });
            assert!(pixels.len() > side * side / 50);
            let parts = split_by_shape(&pixels, side, &params(side * side));
            assert_eq!(
                parts.len(),
                1,
                "{side} px: {:?}",
                parts.iter().map(Vec::len).collect::<Vec<_>>()
            );
            assert_eq!(parts[0], pixels);
        }
    }

    #[test]
    fn a_crossing_of_two_bars_is_not_shattered_into_its_arms() {
        // Two bars of equal half width crossing: the centre's half width is larger, but by
        // less than the depth; the split must leave one region (the crossing split handles it).
        let side = 128usize;
        let s = side as f64;
        let pixels = raster(side, side, |x, y| {
            ((y - 0.5 * s).abs() < 0.05 * s && (x - 0.5 * s).abs() < 0.4 * s)
                || ((x - 0.5 * s).abs() < 0.05 * s && (y - 0.5 * s).abs() < 0.4 * s)
        });
        assert_eq!(split_by_shape(&pixels, side, &params(side * side)).len(), 1);
    }

    #[test]
    fn small_regions_and_tiny_parts_stay_whole() {
        let side = 64usize;
        let s = side as f64;
        let pixels = raster(side, side, |x, y| {
            let d1 = ((x - 0.3 * s).powi(2) + (y - 0.5 * s).powi(2)).sqrt();
            let d2 = ((x - 0.7 * s).powi(2) + (y - 0.5 * s).powi(2)).sqrt();
            d1 < 0.15 * s
                || d2 < 0.15 * s
                || ((y - 0.5 * s).abs() < 1.0 && x > 0.3 * s && x < 0.7 * s)
        });
        let mut p = params(side * side);
        p.min_region = pixels.len();
        assert_eq!(split_by_shape(&pixels, side, &p).len(), 1);
        p.min_region = 0;
        assert_eq!(split_by_shape(&pixels, side, &p).len(), 2);
        p.min_part = pixels.len() / 2 + 1;
        assert_eq!(split_by_shape(&pixels, side, &p).len(), 1);
    }
}
