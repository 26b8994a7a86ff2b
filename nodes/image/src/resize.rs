//! Resampling images to a new size, in linear light, with alpha premultiplied.

use image::imageops::{self, FilterType};
use image::{ImageBuffer, Luma, LumaA, Pixel, Rgb, Rgba};
use relievo_types::Image;
use thiserror::Error;

/// The reconstruction filter of [`resize`] (the `image` crate's kernels).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Filter {
    /// Nearest neighbour: no new values, blocky.
    Nearest,
    /// Linear (tent) filter, support 1 (bilinear when enlarging, area-like when reducing).
    Triangle,
    /// Catmull–Rom cubic, support 2: sharp, slight overshoot.
    CatmullRom,
    /// Gaussian, support 3: smooth, no overshoot.
    Gaussian,
    /// Lanczos windowed sinc, support 3: sharpest, some ringing.
    Lanczos3,
}

impl Filter {
    fn to_image(self) -> FilterType {
        match self {
            Filter::Nearest => FilterType::Nearest,
            Filter::Triangle => FilterType::Triangle,
            Filter::CatmullRom => FilterType::CatmullRom,
            Filter::Gaussian => FilterType::Gaussian,
            Filter::Lanczos3 => FilterType::Lanczos3,
        }
    }
}

/// A resize that cannot be done.
#[derive(Debug, Clone, Error, PartialEq, Eq)]
pub enum ResizeError {
    /// The target width or height is zero.
    #[error("cannot resize to zero size ({width}x{height})")]
    ZeroSize {
        /// Target width.
        width: usize,
        /// Target height.
        height: usize,
    },
    /// A source or target dimension does not fit in `u32`.
    #[error("image dimension too large to resample ({width}x{height})")]
    TooLarge {
        /// Offending width.
        width: usize,
        /// Offending height.
        height: usize,
    },
}

/// Resamples `img` to `width × height` pixels with `filter` (separable: vertical then
/// horizontal pass, filter support widened by the scale factor when reducing, so reduction
/// averages rather than aliases).
///
/// - **Linear light**: the samples are already linear, so filtering averages light
///   intensities, as physically correct (averaging sRGB codes would darken edges).
/// - **Alpha**: colour is multiplied by alpha before filtering and divided by the filtered
///   alpha after. Filtering straight colour would let the (meaningless) colour of fully
///   transparent pixels bleed into visible ones — typically a dark halo from the black of
///   transparent regions. Output pixels with alpha 0 get colour 0. Alpha itself is clamped
///   to `[0, 1]`.
/// - **Range**: the result of each channel is clamped to the union of `[0, 1]` and the
///   finite range that channel had in the input, so overshooting filters (Catmull–Rom,
///   Lanczos) cannot ring beyond the input's values. Data outside `[0, 1]` (e.g. height maps)
///   is kept (the `image` crate's `f32` resampler clamps to `[0, 1]`; such channels are mapped
///   affinely into it and back, which is exact up to rounding since the filters are linear
///   with unit gain). Infinities are clamped to the finite range; NaNs spread to neighbours.
/// - Resizing to the current size returns the image unchanged.
///
/// # Errors
/// [`ResizeError::ZeroSize`] when `width` or `height` is 0; [`ResizeError::TooLarge`] when
/// a dimension exceeds `u32::MAX`.
pub fn resize(
    img: &Image,
    width: usize,
    height: usize,
    filter: Filter,
) -> Result<Image, ResizeError> {
    if width == 0 || height == 0 {
        return Err(ResizeError::ZeroSize { width, height });
    }
    let dims = |w: usize, h: usize| match (u32::try_from(w), u32::try_from(h)) {
        (Ok(w), Ok(h)) => Ok((w, h)),
        _ => Err(ResizeError::TooLarge {
            width: w,
            height: h,
        }),
    };
    let (nw, nh) = dims(width, height)?;
    let (sw, sh) = dims(img.width(), img.height())?;
    if (width, height) == (img.width(), img.height()) {
        return Ok(img.clone());
    }

    let c = img.channels();
    let alpha = img.has_alpha();
    let nc = if alpha { c - 1 } else { c };
    let src = img.as_slice();

    // Per colour channel: the range results are clamped to, and the affine map into [0, 1].
    let mut lo = [0.0f32; 4];
    let mut hi = [1.0f32; 4];
    for p in src.chunks_exact(c) {
        for k in 0..nc {
            if p[k].is_finite() {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
    }
    for k in 0..nc {
        // A span beyond f32 (e.g. -3e38..3e38) cannot be mapped: keep the resampler's [0, 1].
        if !(hi[k] - lo[k]).is_finite() {
            (lo[k], hi[k]) = (0.0, 1.0);
        }
    }
    // Identity (exact) for data already in [0, 1].
    let maps: Vec<Option<(f32, f32)>> = (0..nc)
        .map(|k| (lo[k] < 0.0 || hi[k] > 1.0).then(|| (lo[k], hi[k] - lo[k])))
        .collect();

    let mut work = src.to_vec();
    for p in work.chunks_exact_mut(c) {
        let a = if alpha {
            let a = p[c - 1];
            let a = if a.is_nan() { 0.0 } else { a.clamp(0.0, 1.0) };
            p[c - 1] = a;
            a
        } else {
            1.0
        };
        for k in 0..nc {
            let mut v = p[k].clamp(lo[k], hi[k]);
            if alpha {
                // Premultiplied values stay within [lo, hi] because lo <= 0 <= a <= 1 <= hi.
                v *= a;
            }
            if let Some((l, s)) = maps[k] {
                v = (v - l) / s;
            }
            p[k] = v;
        }
    }

    let ft = filter.to_image();
    let mut out = match c {
        1 => run::<Luma<f32>>(work, sw, sh, nw, nh, ft),
        2 => run::<LumaA<f32>>(work, sw, sh, nw, nh, ft),
        3 => run::<Rgb<f32>>(work, sw, sh, nw, nh, ft),
        _ => run::<Rgba<f32>>(work, sw, sh, nw, nh, ft),
    };

    for p in out.chunks_exact_mut(c) {
        let a = if alpha { p[c - 1] } else { 1.0 };
        for k in 0..nc {
            let mut v = p[k];
            if let Some((l, s)) = maps[k] {
                v = l + v * s;
            }
            if alpha {
                v = if a > 0.0 { v / a } else { 0.0 };
            }
            p[k] = v.clamp(lo[k], hi[k]);
        }
    }
    Ok(Image::from_vec(width, height, c, out).expect("non-zero size, same channels"))
}

/// Resizes interleaved `f32` samples as an `image` buffer of pixel type `P`.
fn run<P>(data: Vec<f32>, sw: u32, sh: u32, nw: u32, nh: u32, ft: FilterType) -> Vec<f32>
where
    P: Pixel<Subpixel = f32> + 'static,
{
    let buf: ImageBuffer<P, Vec<f32>> =
        ImageBuffer::from_raw(sw, sh, data).expect("buffer length matches the image");
    imageops::resize(&buf, nw, nh, ft).into_raw()
}

/// The size that scales `width × height` so that its longer side is `max_side`, keeping the
/// aspect ratio: the shorter side is `round(short × max_side / long)`, at least 1. Enlarges
/// as well as reduces (take `min` with the current size to only reduce).
///
/// Degenerate inputs are treated as 1: a zero `width`, `height` or `max_side` counts as 1.
#[must_use]
pub fn fit_size(width: usize, height: usize, max_side: usize) -> (usize, usize) {
    let (w, h, m) = (width.max(1), height.max(1), max_side.max(1));
    let scaled = |short: usize, long: usize| -> usize {
        // Round half up, in u128 so the product cannot overflow.
        let (s, l, m) = (short as u128, long as u128, m as u128);
        let v = (2 * s * m + l) / (2 * l);
        usize::try_from(v).unwrap_or(usize::MAX).max(1)
    };
    if w >= h {
        (m, scaled(h, w))
    } else {
        (scaled(w, h), m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FILTERS: [Filter; 5] = [
        Filter::Nearest,
        Filter::Triangle,
        Filter::CatmullRom,
        Filter::Gaussian,
        Filter::Lanczos3,
    ];

    #[test]
    fn constant_image_stays_constant() {
        for c in 1..=4 {
            let img = Image::filled(9, 7, c, 0.3);
            for f in FILTERS {
                for (w, h) in [(4, 3), (20, 15), (9, 2)] {
                    let out = resize(&img, w, h, f).unwrap();
                    assert_eq!((out.width(), out.height(), out.channels()), (w, h, c));
                    for &v in out.as_slice() {
                        assert!((v - 0.3).abs() < 1e-6, "{f:?} {c}ch {w}x{h}: {v}");
                    }
                }
            }
        }
    }

    #[test]
    fn out_of_range_data_is_not_clamped_to_unit_range() {
        for value in [5.0f32, -2.0] {
            let img = Image::filled(6, 6, 1, value);
            for f in FILTERS {
                let out = resize(&img, 3, 4, f).unwrap();
                for &v in out.as_slice() {
                    assert!((v - value).abs() < 1e-5, "{f:?}: {v} vs {value}");
                }
            }
        }
    }

    #[test]
    fn halving_a_checker_with_triangle_gives_the_mean() {
        let img = Image::from_vec(2, 2, 1, vec![0.0, 1.0, 1.0, 0.0]).unwrap();
        let out = resize(&img, 1, 1, Filter::Triangle).unwrap();
        assert!((out.as_slice()[0] - 0.5).abs() < 1e-6);
    }

    #[test]
    fn premultiplied_alpha_keeps_colour_pure_next_to_transparent_black() {
        // Opaque red beside transparent black: straight filtering would mix in black.
        let img = Image::from_vec(2, 1, 4, vec![1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
        for f in FILTERS {
            for (w, h) in [(7, 1), (5, 3), (1, 1)] {
                let out = resize(&img, w, h, f).unwrap();
                let mut seen = 0;
                for p in out.as_slice().chunks_exact(4) {
                    if p[3] > 0.0 {
                        seen += 1;
                        assert!((p[0] - 1.0).abs() < 1e-5, "{f:?} {w}x{h}: {p:?}");
                        assert!(p[1].abs() < 1e-6 && p[2].abs() < 1e-6, "{f:?}: {p:?}");
                    } else {
                        assert_eq!(&p[..3], &[0.0, 0.0, 0.0]);
                    }
                }
                assert!(seen > 0 || f == Filter::Nearest, "{f:?} {w}x{h}");
            }
        }
    }

    #[test]
    fn overshooting_filters_stay_within_the_input_range() {
        let data: Vec<f32> = (0..16).map(|i| if i % 8 < 4 { 0.0 } else { 1.0 }).collect();
        let img = Image::from_vec(8, 2, 1, data).unwrap();
        for f in [Filter::CatmullRom, Filter::Lanczos3] {
            let out = resize(&img, 29, 3, f).unwrap();
            assert!(out.as_slice().iter().all(|v| (0.0..=1.0).contains(v)));
        }
    }

    #[test]
    fn zero_target_size_is_an_error() {
        let img = Image::filled(2, 2, 3, 0.5);
        assert_eq!(
            resize(&img, 0, 5, Filter::Triangle),
            Err(ResizeError::ZeroSize {
                width: 0,
                height: 5
            })
        );
        assert!(resize(&img, 5, 0, Filter::Triangle).is_err());
    }

    #[test]
    fn same_size_returns_the_image_unchanged() {
        let img = Image::from_vec(2, 1, 2, vec![0.7, 0.0, 0.2, 1.0]).unwrap();
        assert_eq!(resize(&img, 2, 1, Filter::Lanczos3).unwrap(), img);
    }

    #[test]
    fn nearest_picks_source_samples() {
        let img = Image::from_vec(2, 1, 1, vec![0.25, 0.75]).unwrap();
        let out = resize(&img, 4, 1, Filter::Nearest).unwrap();
        assert_eq!(out.as_slice(), &[0.25, 0.25, 0.75, 0.75]);
    }

    #[test]
    fn fit_size_scales_the_longer_side() {
        assert_eq!(fit_size(400, 200, 100), (100, 50));
        assert_eq!(fit_size(200, 400, 100), (50, 100));
        assert_eq!(fit_size(10, 5, 20), (20, 10));
        assert_eq!(fit_size(7, 7, 3), (3, 3));
    }

    #[test]
    fn fit_size_rounds_to_nearest() {
        assert_eq!(fit_size(3, 2, 4), (4, 3)); // 2.67 → 3
        assert_eq!(fit_size(3, 1, 4), (4, 1)); // 1.33 → 1
        assert_eq!(fit_size(4, 1, 2), (2, 1)); // 0.5 → 1 (half up)
    }

    #[test]
    fn fit_size_is_at_least_one() {
        assert_eq!(fit_size(3, 1000, 10), (1, 10));
        assert_eq!(fit_size(0, 0, 0), (1, 1));
        assert_eq!(fit_size(usize::MAX, 1, usize::MAX), (usize::MAX, 1));
    }
}
