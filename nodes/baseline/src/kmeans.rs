//! Colour k-means + connected components, the naive stroke floor.
//!
//! 1. **Colours** are 8-bit sRGB codes as reals (`[0, 255]³`), closer to how different
//!    colours look than linear light.
//! 2. **k-means** (Lloyd) on the colour histogram (5 bits a channel: each occupied bin is its
//!    pixels' mean colour, weighted by their count — the same fixed point as on the pixels
//!    up to the binning, at a fraction of the cost). Seeding is deterministic, the
//!    expectation of k-means++: the first centre is the heaviest bin, each next one the bin
//!    that maximises `count · d²` to the nearest centre so far. Then [`KmeansCcParams::iterations`]
//!    Lloyd rounds at most (stopping when no centre moves), ties to the lower index. Finally
//!    every pixel goes to its nearest centre by its own colour.
//! 3. **Paper**: the paper (or canvas) colour is the dominant colour of the image border —
//!    the mean colour of the heaviest histogram bin over the border band (the outer
//!    [`KmeansCcParams::border`] share of the shorter side, at least one pixel). The cluster
//!    whose centre is nearest to it is dropped.
//! 4. **Strokes**: each 8-connected component of each remaining cluster; components smaller
//!    than [`KmeansCcParams::min_area`] of the image are dropped. One stroke per component,
//!    binary alpha, its mean colour; ids in cluster order, then by first pixel.

use relievo_nodes_image::raster::{Connectivity, Grid, label_components};
use relievo_nodes_image::srgb;
use relievo_types::{Image, StrokeSet};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of [`kmeans_cc`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct KmeansCcParams {
    /// Number of colour clusters.
    pub k: usize,
    /// Components with fewer pixels than this share of the image are dropped (0.0003 =
    /// 0.03 %).
    pub min_area: f64,
    /// Width of the border band the paper colour is taken from, as a share of the image's
    /// shorter side (at least one pixel).
    pub border: f64,
    /// Most Lloyd iterations.
    pub iterations: usize,
}

impl Default for KmeansCcParams {
    fn default() -> Self {
        KmeansCcParams {
            k: 6,
            min_area: 0.0003,
            border: 0.02,
            iterations: 50,
        }
    }
}

/// Why [`kmeans_cc`] cannot run.
#[derive(Debug, thiserror::Error)]
pub enum KmeansError {
    /// A parameter is out of range.
    #[error("invalid parameter: {0}")]
    Params(String),
    /// More strokes than a label map can name.
    #[error("stroke set: {0}")]
    Strokes(String),
}

const BITS: u32 = 5;

fn bin_of(c: [f32; 3]) -> usize {
    let q = |v: f32| ((v.clamp(0.0, 255.0) as u32) >> (8 - BITS)) as usize;
    (q(c[0]) << (2 * BITS)) | (q(c[1]) << BITS) | q(c[2])
}

fn d2(a: [f32; 3], b: [f32; 3]) -> f32 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
}

/// Weighted colour histogram: occupied bins as (mean colour, count), in bin order.
fn histogram(colours: impl Iterator<Item = [f32; 3]>) -> Vec<([f32; 3], f64)> {
    let mut sum = vec![[0.0f64; 4]; 1 << (3 * BITS)];
    for c in colours {
        let s = &mut sum[bin_of(c)];
        for k in 0..3 {
            s[k] += f64::from(c[k]);
        }
        s[3] += 1.0;
    }
    sum.into_iter()
        .filter(|s| s[3] > 0.0)
        .map(|s| ([0, 1, 2].map(|k| (s[k] / s[3]) as f32), s[3]))
        .collect()
}

fn nearest(centres: &[[f32; 3]], c: [f32; 3]) -> usize {
    let mut best = (f32::INFINITY, 0);
    for (i, &m) in centres.iter().enumerate() {
        let d = d2(m, c);
        if d < best.0 {
            best = (d, i);
        }
    }
    best.1
}

/// k-means of weighted colours (see the [module documentation](self)): at most `k` centres
/// (fewer when there are fewer distinct colours), deterministic.
#[must_use]
pub fn kmeans(points: &[([f32; 3], f64)], k: usize, iterations: usize) -> Vec<[f32; 3]> {
    if points.is_empty() || k == 0 {
        return Vec::new();
    }
    let heaviest = points
        .iter()
        .enumerate()
        .fold(
            (0, f64::MIN),
            |b, (i, p)| if p.1 > b.1 { (i, p.1) } else { b },
        )
        .0;
    let mut centres = vec![points[heaviest].0];
    let mut dist: Vec<f64> = points
        .iter()
        .map(|p| f64::from(d2(p.0, centres[0])))
        .collect();
    while centres.len() < k {
        let (mut bi, mut bv) = (usize::MAX, 0.0f64);
        for (i, p) in points.iter().enumerate() {
            let v = p.1 * dist[i];
            if v > bv {
                (bi, bv) = (i, v);
            }
        }
        if bi == usize::MAX {
            break;
        }
        let c = points[bi].0;
        centres.push(c);
        for (i, p) in points.iter().enumerate() {
            dist[i] = dist[i].min(f64::from(d2(p.0, c)));
        }
    }
    for _ in 0..iterations {
        let mut acc = vec![[0.0f64; 4]; centres.len()];
        for p in points {
            let a = &mut acc[nearest(&centres, p.0)];
            for (s, &v) in a.iter_mut().zip(&p.0) {
                *s += f64::from(v) * p.1;
            }
            a[3] += p.1;
        }
        let next: Vec<[f32; 3]> = acc
            .iter()
            .zip(&centres)
            .map(|(a, &old)| {
                if a[3] > 0.0 {
                    [0, 1, 2].map(|c| (a[c] / a[3]) as f32)
                } else {
                    old
                }
            })
            .collect();
        if next == centres {
            break;
        }
        centres = next;
    }
    centres
}

/// 8-bit sRGB codes (as reals) of each pixel of a linear image (grey replicated).
fn codes(img: &Image) -> Vec<[f32; 3]> {
    let c = img.channels();
    img.as_slice()
        .chunks_exact(c)
        .map(|p| {
            let rgb = if c >= 3 {
                [p[0], p[1], p[2]]
            } else {
                [p[0]; 3]
            };
            rgb.map(|v| srgb::oetf(if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) }) * 255.0)
        })
        .collect()
}

/// The dominant colour of the image border (8-bit sRGB codes as reals): the mean colour of
/// the heaviest 5-bit histogram bin over the outer band of width `share` × the shorter side
/// (at least one pixel).
#[must_use]
pub fn border_colour(img: &Image, share: f64) -> [f32; 3] {
    let (w, h) = (img.width(), img.height());
    let band = ((w.min(h) as f64 * share).round() as usize).max(1);
    let px = codes(img);
    let hist = histogram((0..w * h).filter_map(|i| {
        let (x, y) = (i % w, i / w);
        (x < band || y < band || x + band >= w || y + band >= h).then_some(px[i])
    }));
    hist.iter()
        .fold(([0.0; 3], f64::MIN), |b, p| if p.1 > b.1 { *p } else { b })
        .0
}

/// The naive stroke floor of `painting` (see the [module documentation](self)).
///
/// # Errors
/// [`KmeansError::Params`] for `k = 0`, a `min_area` or `border` outside `[0, 1]`.
pub fn kmeans_cc(painting: &Image, p: &KmeansCcParams) -> Result<StrokeSet, KmeansError> {
    if p.k == 0 {
        return Err(KmeansError::Params("k must be at least 1".into()));
    }
    if !(0.0..=1.0).contains(&p.min_area) || !(0.0..=1.0).contains(&p.border) {
        return Err(KmeansError::Params(format!(
            "min_area and border must be in [0, 1], not {} and {}",
            p.min_area, p.border
        )));
    }
    let (w, h) = (painting.width(), painting.height());
    let px = codes(painting);
    let centres = kmeans(&histogram(px.iter().copied()), p.k, p.iterations);
    let paper = nearest(&centres, border_colour(painting, p.border));
    let cluster: Vec<usize> = px.iter().map(|&c| nearest(&centres, c)).collect();
    let min_px = (p.min_area * (w * h) as f64).ceil() as usize;
    let mut labels = vec![0u32; w * h];
    let mut next = 0u32;
    for c in 0..centres.len() {
        if c == paper {
            continue;
        }
        let mask: Vec<bool> = cluster.iter().map(|&k| k == c).collect();
        let grid = Grid::new(&mask, w, h).expect("one cluster per pixel");
        for comp in label_components(grid, Connectivity::Eight).pixel_lists() {
            if comp.len() < min_px {
                continue;
            }
            next += 1;
            for i in comp {
                labels[i] = next;
            }
        }
    }
    relievo_nodes_segment::hard_strokes(painting, &labels)
        .map_err(|e| KmeansError::Strokes(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Off-white paper with two dark squares of one colour and a red bar, plus one stray
    /// dark pixel.
    fn painting() -> Image {
        let (w, h) = (40usize, 30usize);
        let mut data = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let c: [f32; 3] = if (5..12).contains(&x) && (5..12).contains(&y)
                    || (20..27).contains(&x) && (5..12).contains(&y)
                    || (x, y) == (35, 25)
                {
                    [0.02, 0.02, 0.03]
                } else if (5..30).contains(&x) && (18..22).contains(&y) {
                    [0.6, 0.05, 0.03]
                } else {
                    [0.85, 0.82, 0.75]
                };
                data.extend_from_slice(&c);
            }
        }
        Image::from_vec(w, h, 3, data).unwrap()
    }

    #[test]
    fn components_of_clusters_become_strokes_paper_and_specks_do_not() {
        let img = painting();
        let set = kmeans_cc(
            &img,
            &KmeansCcParams {
                k: 3,
                ..KmeansCcParams::default()
            },
        )
        .unwrap();
        // Two dark squares and the bar; the paper is dropped; the stray pixel (1 px) is
        // above 0.03 % of 1200 px = 0.36 px, so it stays with min_area default...
        let areas = set.areas();
        let mut sorted = areas.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, vec![1, 49, 49, 100], "{areas:?}");
        // ... and goes with a larger min_area.
        let set = kmeans_cc(
            &img,
            &KmeansCcParams {
                k: 3,
                min_area: 0.002,
                ..KmeansCcParams::default()
            },
        )
        .unwrap();
        assert_eq!(set.strokes.len(), 3);
        // Binary alphas, colours of their regions.
        for s in &set.strokes {
            assert!(s.alpha.iter().all(|&a| a == 0.0 || a == 1.0));
        }
        assert!(
            set.strokes
                .iter()
                .any(|s| s.color[0] > 150 && s.color[1] < 90)
        );
        // No label on the paper.
        assert_eq!(set.labels[0], 0);
        set.validate().unwrap();
    }

    #[test]
    fn deterministic_and_degenerate_inputs_do_not_fail() {
        let img = painting();
        let p = KmeansCcParams::default();
        assert_eq!(kmeans_cc(&img, &p).unwrap(), kmeans_cc(&img, &p).unwrap());
        // A blank sheet: one colour, the paper's: no stroke.
        let blank = Image::filled(10, 10, 3, 0.8);
        assert!(kmeans_cc(&blank, &p).unwrap().strokes.is_empty());
        // Grey input works.
        let grey = Image::filled(4, 4, 1, 0.2);
        assert!(kmeans_cc(&grey, &p).is_ok());
        assert!(kmeans_cc(&img, &KmeansCcParams { k: 0, ..p.clone() }).is_err());
        assert!(kmeans_cc(&img, &KmeansCcParams { min_area: 2.0, ..p }).is_err());
    }

    #[test]
    fn border_colour_is_the_dominant_border_colour() {
        let c = border_colour(&painting(), 0.02);
        let paper = srgb::oetf(0.85) * 255.0;
        assert!((c[0] - paper).abs() < 1.0, "{c:?}");
    }

    #[test]
    fn kmeans_finds_separated_clusters() {
        let pts = vec![
            ([10.0, 10.0, 10.0], 5.0),
            ([12.0, 10.0, 10.0], 5.0),
            ([200.0, 10.0, 10.0], 3.0),
            ([202.0, 12.0, 10.0], 3.0),
        ];
        let mut c = kmeans(&pts, 2, 10);
        c.sort_by(|a, b| a[0].total_cmp(&b[0]));
        assert!(
            (c[0][0] - 11.0).abs() < 1e-4 && (c[1][0] - 201.0).abs() < 1e-4,
            "{c:?}"
        );
        assert_eq!(kmeans(&pts[..1], 4, 10).len(), 1);
    }
}
