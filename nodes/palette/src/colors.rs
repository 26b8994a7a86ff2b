//! [`ColorSet`]: the distinct 8-bit sRGB colours of an image, with pixel counts.

use crate::PaletteError;
use crate::hull::Hull;
use rayon::prelude::*;
use relievo_types::Image;
use std::sync::OnceLock;

/// Colours per run in [`ColorSet::outside_distances`]'s box test.
const RUN: usize = 32;

/// sRGB EOTF in `f64` (encoded `[0, 1]` → linear).
pub(crate) fn srgb_to_linear(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear-light thresholds between consecutive 8-bit sRGB codes: code `k` holds the linear
/// values in `[T[k-1], T[k])` with `T[k] = eotf((k + 0.5) / 255)`.
fn thresholds() -> &'static [f64; 255] {
    static T: OnceLock<[f64; 255]> = OnceLock::new();
    T.get_or_init(|| std::array::from_fn(|k| srgb_to_linear((k as f64 + 0.5) / 255.0)))
}

/// Linear sample → 8-bit sRGB code, `round(255 · oetf(clamp(l, 0, 1)))` (NaN → 0).
#[must_use]
pub fn srgb_code(l: f32) -> u8 {
    let l = f64::from(l);
    // partition_point is at most 255: the table has 255 entries.
    thresholds().partition_point(|&t| t <= l) as u8
}

/// The distinct colours of an image, quantised to 8-bit sRGB codes.
///
/// Colours are stored sRGB-encoded in `[0, 1]` (`code / 255`), sorted by code, with the
/// number of pixels of each. Grey images (1 or 2 channels) give grey colours `(g, g, g)`;
/// pixels whose alpha rounds to 0 in 8 bits are left out.
#[derive(Clone, Debug, PartialEq)]
pub struct ColorSet {
    /// Distinct colours, sRGB-encoded `[0, 1]`.
    pub colors: Vec<[f64; 3]>,
    /// Pixels of each colour.
    pub counts: Vec<u32>,
}

impl ColorSet {
    /// Collects and deduplicates the colours of `img` (linear-light samples).
    ///
    /// # Errors
    /// [`PaletteError::NoColours`] when every pixel is transparent.
    pub fn from_image(img: &Image) -> Result<ColorSet, PaletteError> {
        let c = img.channels();
        let data = img.as_slice();
        let alpha_min = 0.5 / 255.0;
        let mut codes: Vec<u32> = data
            .par_chunks(c)
            .filter(|px| !img.has_alpha() || px[c - 1] >= alpha_min)
            .map(|px| {
                let (r, g, b) = if c >= 3 {
                    (srgb_code(px[0]), srgb_code(px[1]), srgb_code(px[2]))
                } else {
                    let g = srgb_code(px[0]);
                    (g, g, g)
                };
                (u32::from(r) << 16) | (u32::from(g) << 8) | u32::from(b)
            })
            .collect();
        if codes.is_empty() {
            return Err(PaletteError::NoColours);
        }
        codes.par_sort_unstable();
        let mut colors = Vec::new();
        let mut counts: Vec<u32> = Vec::new();
        let mut last = None;
        for k in codes {
            if last == Some(k) {
                *counts.last_mut().expect("a colour was pushed") += 1;
            } else {
                last = Some(k);
                colors.push([16, 8, 0].map(|s| f64::from((k >> s) & 0xff) / 255.0));
                counts.push(1);
            }
        }
        Ok(ColorSet { colors, counts })
    }

    /// Number of pixels counted.
    #[must_use]
    pub fn pixels(&self) -> u64 {
        self.counts.iter().map(|&c| u64::from(c)).sum()
    }

    /// The most common colour, at a coarse scale: the pixel-weighted mean colour of the
    /// fullest cell of a 16 × 16 × 16 grid over the sRGB cube (exact 8-bit colours are too
    /// noisy in a painting to have a meaningful mode).
    #[must_use]
    pub fn dominant(&self) -> [f64; 3] {
        let cell = |p: &[f64; 3]| {
            let q = p.map(|c| ((c * 255.0).round() as usize) >> 4);
            (q[0] << 8) | (q[1] << 4) | q[2]
        };
        let mut hist = vec![0u64; 4096];
        for (p, &n) in self.colors.iter().zip(&self.counts) {
            hist[cell(p)] += u64::from(n);
        }
        let best = (0..4096)
            .max_by_key(|&i| (hist[i], usize::MAX - i))
            .unwrap_or(0);
        let mut sum = [0.0; 3];
        let mut w = 0.0;
        for (p, &n) in self.colors.iter().zip(&self.counts) {
            if cell(p) == best {
                let n = f64::from(n);
                for k in 0..3 {
                    sum[k] += p[k] * n;
                }
                w += n;
            }
        }
        sum.map(|s| s / w.max(1.0))
    }

    /// The largest distance from a vertex of `hull` to its nearest colour of the set (sRGB
    /// `[0, 1]` units; the vertices clamped to the RGB cube first): how far the palette
    /// reaches beyond what was painted.
    #[must_use]
    pub fn farthest_vertex(&self, hull: &Hull) -> f64 {
        hull.vertices()
            .iter()
            .map(|v| self.nearest_distance(*v))
            .fold(0.0, f64::max)
    }

    /// The distance from `v` (clamped to the RGB cube) to its nearest colour of the set (sRGB
    /// `[0, 1]` units); infinite for an empty set.
    #[must_use]
    pub fn nearest_distance(&self, v: [f64; 3]) -> f64 {
        let v = v.map(|c| c.clamp(0.0, 1.0));
        self.colors
            .par_iter()
            .map(|p| {
                let d = [p[0] - v[0], p[1] - v[1], p[2] - v[2]];
                d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
            })
            .reduce(|| f64::INFINITY, f64::min)
            .sqrt()
    }

    /// [`Hull::outside_distance`] of every colour, in colour order.
    ///
    /// The colours are sorted by code, so a run of [`RUN`] consecutive ones fills a thin box
    /// of the RGB cube; a run whose bounding box lies inside the hull (a margin far above
    /// rounding) is all zeros without a per-colour test: the same values as testing every
    /// colour, for a fraction of the work (most of a painting's colours are deep inside its
    /// palette's hull).
    fn outside_distances(&self, hull: &Hull) -> Vec<f64> {
        let mut d = vec![0.0; self.colors.len()];
        d.par_chunks_mut(RUN)
            .zip(self.colors.par_chunks(RUN))
            .for_each(|(out, run)| {
                let mut lo = [f64::INFINITY; 3];
                let mut hi = [f64::NEG_INFINITY; 3];
                for p in run {
                    for k in 0..3 {
                        lo[k] = lo[k].min(p[k]);
                        hi[k] = hi[k].max(p[k]);
                    }
                }
                let cut = hull.planes_cut_by_box(lo, hi, 1e-9);
                if cut.as_ref().is_some_and(Vec::is_empty) {
                    return;
                }
                for (o, p) in out.iter_mut().zip(run) {
                    // Inside the planes the box cuts, inside all: 0, as the full test says.
                    let outside = cut.as_ref().is_none_or(|cut| {
                        cut.iter()
                            .any(|q| q[0] * p[0] + q[1] * p[1] + q[2] * p[2] - q[3] > 0.0)
                    });
                    if outside {
                        *o = hull.outside_distance(*p);
                    }
                }
            });
        d
    }

    /// A grid index of the colours for repeated [`ColorSet::nearest_distance`] queries.
    #[must_use]
    pub(crate) fn nearest_index(&self) -> NearestIndex {
        NearestIndex::new(self)
    }

    /// The pixel-weighted `q`-quantile (`q` in `[0, 1]`) of the distances of the pixels
    /// outside `hull` (0 inside), sRGB `[0, 1]` units: unlike the RMS, it sees a colour that
    /// few pixels have but that the hull leaves far outside.
    #[must_use]
    pub fn outside_quantile(&self, hull: &Hull, q: f64) -> f64 {
        let mut d: Vec<(f64, u32)> = self
            .outside_distances(hull)
            .into_iter()
            .zip(self.counts.iter().copied())
            .collect();
        d.sort_by(|a, b| a.0.total_cmp(&b.0));
        let target = (q.clamp(0.0, 1.0) * self.pixels() as f64).ceil() as u64;
        let mut acc = 0u64;
        for (dist, n) in d {
            acc += u64::from(n);
            if acc >= target {
                return dist;
            }
        }
        0.0
    }

    /// Root mean square, over all pixels, of their distance outside `hull` (0 for a pixel
    /// inside), in sRGB `[0, 1]` units: `sqrt(Σ_c n_c d(c, hull)² / Σ_c n_c)` over the
    /// distinct colours `c` with pixel counts `n_c`.
    ///
    /// The distances are computed in parallel but summed in colour order, so the result does
    /// not depend on the number of threads.
    #[must_use]
    pub fn rms_outside(&self, hull: &Hull) -> f64 {
        let d2: Vec<f64> = self
            .outside_distances(hull)
            .into_iter()
            .zip(&self.counts)
            .map(|(d, &n)| d * d * f64::from(n))
            .collect();
        let sum: f64 = d2.iter().sum();
        (sum / self.pixels().max(1) as f64).sqrt()
    }
}

/// The colours of a [`ColorSet`] in the cells of a 16³ grid over the sRGB cube, each cell with
/// its colours' bounding box: a nearest-colour query measures only the cells whose box is
/// nearer than the best colour so far, and gives exactly [`ColorSet::nearest_distance`] (the
/// same squared distances, and a minimum does not depend on the order it is taken in).
pub(crate) struct NearestIndex {
    /// Per non-empty cell: its colours' bounding box (lower, upper corner) and the colours.
    cells: Vec<Cell>,
}

/// A grid cell of [`NearestIndex`]: its colours' bounding box (lower, upper corner) and the
/// colours.
type Cell = ([f64; 3], [f64; 3], Vec<[f64; 3]>);

impl NearestIndex {
    fn new(set: &ColorSet) -> NearestIndex {
        let mut grid: Vec<Vec<[f64; 3]>> = vec![Vec::new(); 4096];
        for p in &set.colors {
            let q = p.map(|c| ((c.clamp(0.0, 1.0) * 255.0).round() as usize).min(255) >> 4);
            grid[(q[0] << 8) | (q[1] << 4) | q[2]].push(*p);
        }
        let cells = grid
            .into_iter()
            .filter(|c| !c.is_empty())
            .map(|c| {
                let mut lo = [f64::INFINITY; 3];
                let mut hi = [f64::NEG_INFINITY; 3];
                for p in &c {
                    for k in 0..3 {
                        lo[k] = lo[k].min(p[k]);
                        hi[k] = hi[k].max(p[k]);
                    }
                }
                (lo, hi, c)
            })
            .collect();
        NearestIndex { cells }
    }

    /// [`ColorSet::nearest_distance`] of `v`, exactly.
    pub(crate) fn nearest_distance(&self, v: [f64; 3]) -> f64 {
        let v = v.map(|c| c.clamp(0.0, 1.0));
        let mut order: Vec<(f64, usize)> = self
            .cells
            .iter()
            .enumerate()
            .map(|(i, (lo, hi, _))| {
                let g: f64 = (0..3)
                    .map(|k| {
                        let e = (lo[k] - v[k]).max(v[k] - hi[k]).max(0.0);
                        e * e
                    })
                    .sum();
                (g, i)
            })
            .collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut best = f64::INFINITY;
        for (g, i) in order {
            // A margin far above rounding: a cell this near may still hold the minimum.
            if g * (1.0 - 1e-9) > best {
                break;
            }
            for p in &self.cells[i].2 {
                let d = [p[0] - v[0], p[1] - v[1], p[2] - v[2]];
                best = best.min(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            }
        }
        best.sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use relievo_nodes_image::raster::rng::lcg64;

    #[test]
    fn the_grid_index_finds_the_same_nearest_colour() {
        let mut seed = 99u64;
        let mut rnd = || (lcg64(&mut seed) >> 11) as f64 / (1u64 << 53) as f64;
        let mut codes: Vec<[u8; 3]> = (0..3000)
            .map(|_| [0; 3].map(|_: u8| (rnd() * 255.0) as u8))
            .collect();
        codes.sort_unstable();
        codes.dedup();
        let set = ColorSet {
            colors: codes
                .iter()
                .map(|c| c.map(|x| f64::from(x) / 255.0))
                .collect(),
            counts: vec![1; codes.len()],
        };
        let index = set.nearest_index();
        for _ in 0..500 {
            let v = [0; 3].map(|_: u8| 1.6 * rnd() - 0.3);
            assert_eq!(
                index.nearest_distance(v).to_bits(),
                set.nearest_distance(v).to_bits()
            );
        }
    }

    #[test]
    fn every_8_bit_code_round_trips() {
        for k in 0..=255u8 {
            let l = relievo_nodes_image::srgb::eotf(f32::from(k) / 255.0);
            assert_eq!(srgb_code(l), k);
        }
        assert_eq!(srgb_code(f32::NAN), 0);
        assert_eq!(srgb_code(-1.0), 0);
        assert_eq!(srgb_code(7.0), 255);
    }

    #[test]
    fn colours_are_deduplicated_and_alpha_zero_skipped() {
        let img = Image::from_vec(
            3,
            1,
            4,
            vec![1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0],
        )
        .unwrap();
        let s = ColorSet::from_image(&img).unwrap();
        assert_eq!(s.colors, [[1.0, 0.0, 0.0]]);
        assert_eq!(s.counts, [2]);
        let grey = Image::from_vec(2, 1, 1, vec![0.0, 1.0]).unwrap();
        let s = ColorSet::from_image(&grey).unwrap();
        assert_eq!(s.colors, [[0.0; 3], [1.0; 3]]);
        let clear = Image::filled(2, 2, 2, 0.0);
        assert!(matches!(
            ColorSet::from_image(&clear),
            Err(PaletteError::NoColours)
        ));
    }
}
