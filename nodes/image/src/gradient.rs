//! Image gradients: the grey samples filters work on, the Sobel gradient, and the initial
//! tangent field `t⁰` of the edge tangent flow (thesis Eq. 4.4; Kang et al. 2007).
//!
//! Shared by the edge tangent flow (`nodes/flow`, which refines `t⁰` by Eq. 4.4) and DStroke's
//! region merging (`nodes/segment`, which reads the tangents across region borders), so that
//! neither family compiles the other.

use crate::raster::Grid;
use rayon::prelude::*;
use relievo_types::{FlowField, Image};
use thiserror::Error;

/// Largest absolute grey sample (after sRGB encoding and scaling) [`grey_samples`] accepts;
/// keeps every intermediate sum of the filters finite in `f32`.
pub const MAX_SAMPLE: f32 = 1e15;

/// A grey sample the filters cannot take.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum GreyError {
    /// An input sample is NaN or infinite.
    #[error("grey sample at ({x}, {y}) is {value}, not a finite number")]
    NonFinite {
        /// Column.
        x: usize,
        /// Row.
        y: usize,
        /// The sample.
        value: f32,
    },
    /// An input sample is finite but too large to filter (see [`MAX_SAMPLE`]).
    #[error("grey sample at ({x}, {y}) is {value}, beyond ±{MAX_SAMPLE}")]
    OutOfRange {
        /// Column.
        x: usize,
        /// Row.
        y: usize,
        /// The sample (after encoding and scaling).
        value: f32,
    },
}

/// The grey samples of `img`, row-major: its luminance ([`crate::gray::gray`]), sRGB-encoded
/// ([`crate::srgb::oetf`]) when `srgb_encode` (so filters see the grey values of the painting
/// file), times `scale`; checked finite and within [`MAX_SAMPLE`].
///
/// # Errors
/// [`GreyError`] naming the first bad pixel.
pub fn grey_samples(img: &Image, srgb_encode: bool, scale: f32) -> Result<Vec<f32>, GreyError> {
    let g = crate::gray::gray(img);
    let w = g.width();
    let mut data = g.as_slice().to_vec();
    for (i, v) in data.iter_mut().enumerate() {
        if !v.is_finite() {
            return Err(GreyError::NonFinite {
                x: i % w,
                y: i / w,
                value: *v,
            });
        }
        if srgb_encode {
            *v = crate::srgb::oetf(*v);
        }
        *v *= scale;
        if v.abs() > MAX_SAMPLE {
            return Err(GreyError::OutOfRange {
                x: i % w,
                y: i / w,
                value: *v,
            });
        }
    }
    Ok(data)
}

/// `v / |v|`, or zero for a zero or non-finite length.
#[must_use]
pub fn normalize(v: [f32; 2]) -> [f32; 2] {
    let n = v[0].hypot(v[1]);
    if n > 0.0 && n.is_finite() {
        [v[0] / n, v[1] / n]
    } else {
        [0.0, 0.0]
    }
}

/// The Sobel gradient `g = (g_x, g_y)` of a raster (each kernel divided by 8, so a unit ramp
/// has slope 1; borders replicated) and its magnitude `|g|`. The one Sobel of relievo (the
/// raster toolkit's [`crate::raster::sobel`]).
#[must_use]
pub fn sobel(img: Grid<'_, f32>) -> (Vec<[f32; 2]>, Vec<f32>) {
    let (w, h) = (img.width(), img.height());
    let img = img.as_slice();
    let mut grad = vec![[0.0f32; 2]; w * h];
    grad.par_chunks_mut(w.max(1))
        .enumerate()
        .for_each(|(y, out)| {
            let ym = y.saturating_sub(1);
            let yp = (y + 1).min(h - 1);
            let (r0, r1, r2) = (&img[ym * w..][..w], &img[y * w..][..w], &img[yp * w..][..w]);
            for (x, o) in out.iter_mut().enumerate() {
                let xm = x.saturating_sub(1);
                let xp = (x + 1).min(w - 1);
                let gx = (r0[xp] + 2.0 * r1[xp] + r2[xp]) - (r0[xm] + 2.0 * r1[xm] + r2[xm]);
                let gy = (r2[xm] + 2.0 * r2[x] + r2[xp]) - (r0[xm] + 2.0 * r0[x] + r0[xp]);
                *o = [gx / 8.0, gy / 8.0];
            }
        });
    let mag = grad.par_iter().map(|g| g[0].hypot(g[1])).collect();
    (grad, mag)
}

/// The initial field `t⁰` of Eq. 4.4: the Sobel gradient `g` of the grey image
/// ([`grey_samples`] with `srgb_encode`, scale 1) turned by 90° (`t⁰ = (−g_y, g_x) / |g|`,
/// counter-clockwise in `x`-right/`y`-up axes; tangents are sign-free, so the sense does not
/// matter), zero where `g = 0`, with the normalised magnitude `ĝ = |g| / max |g|` (Kang 2007:
/// gradient magnitude normalised to `[0, 1]`).
///
/// # Errors
/// [`GreyError`] for NaN/infinite or huge samples.
pub fn initial_tangents(gray: &Image, srgb_encode: bool) -> Result<FlowField, GreyError> {
    let data = grey_samples(gray, srgb_encode, 1.0)?;
    let (w, h) = (gray.width(), gray.height());
    let (grad, mag) = sobel(Grid::new(&data, w, h).expect("grey samples are w x h"));
    let max = mag.iter().fold(0.0f32, |a, &b| a.max(b));
    let magnitude: Vec<f32> = if max > 0.0 {
        mag.iter().map(|&m| (m / max).min(1.0)).collect()
    } else {
        vec![0.0; w * h]
    };
    let tangent: Vec<[f32; 2]> = grad
        .iter()
        .zip(&mag)
        .map(|(&[gx, gy], &m)| {
            if m > 0.0 {
                normalize([-gy, gx])
            } else {
                [0.0, 0.0]
            }
        })
        .collect();
    Ok(FlowField {
        width: w,
        height: h,
        tangent,
        magnitude,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sobel_of_a_ramp() {
        let img: Vec<f32> = (0..20).map(|i| (i % 5) as f32).collect();
        let (g, m) = sobel(Grid::new(&img, 5, 4).unwrap());
        assert_eq!(g[7], [1.0, 0.0]);
        assert_eq!(m[7], 1.0);
        // Replicated border: half the slope at the edge columns.
        assert_eq!(g[5], [0.5, 0.0]);
    }

    #[test]
    fn tangents_run_along_the_edge() {
        // A vertical step: the gradient points along x, the tangent along y.
        let px = (0..24).map(|i| if i % 6 < 3 { 0.0 } else { 1.0 }).collect();
        let img = Image::from_vec(6, 4, 1, px).unwrap();
        let f = initial_tangents(&img, false).unwrap();
        let t = f.tangent[2 * 6 + 2];
        assert!(
            t[0].abs() < 1e-6 && (t[1].abs() - 1.0).abs() < 1e-6,
            "{t:?}"
        );
        assert_eq!(f.magnitude[2 * 6 + 2], 1.0);
        assert_eq!(f.tangent[0], [0.0, 0.0]);
    }

    #[test]
    fn bad_samples_name_their_pixel() {
        let img = Image::from_vec(3, 2, 1, vec![0.5, 0.5, 0.5, 0.5, f32::NAN, 0.5]).unwrap();
        assert!(matches!(
            grey_samples(&img, true, 1.0),
            Err(GreyError::NonFinite { x: 1, y: 1, .. })
        ));
    }
}
