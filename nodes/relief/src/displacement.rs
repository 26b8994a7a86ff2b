//! `relief.displacement`: the per-stroke displacement map of thesis Eq. 6.3.

use crate::error::ReliefError;
use crate::fmm::{Order, travel_time};
use crate::regions::{merge, regions};
use rayon::prelude::*;
use relievo_types::{Image, StrokeSet};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of [`displacement`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct DisplacementParams {
    /// Δ of Eq. 6.3, the inflation added under the square root (≥ 0; thesis default 0.2).
    #[schemars(range(min = 0))]
    pub delta: f64,
    /// Opacities are clamped to `[alpha_min, 1]` before Eq. 6.3 (in (0, 1]; keeps the slope
    /// finite where a stroke is transparent).
    #[schemars(extend("exclusiveMinimum" = 0), range(max = 1))]
    pub alpha_min: f64,
    /// Upwind order of the fast marching.
    pub order: Order,
}

impl Default for DisplacementParams {
    fn default() -> Self {
        DisplacementParams {
            delta: 0.2,
            alpha_min: 0.05,
            order: Order::Second,
        }
    }
}

impl DisplacementParams {
    fn check(&self) -> Result<(), ReliefError> {
        if !(self.delta.is_finite() && self.delta >= 0.0) {
            return Err(ReliefError::param(
                "delta",
                format!("must be finite and ≥ 0, got {}", self.delta),
            ));
        }
        if !(self.alpha_min > 0.0 && self.alpha_min <= 1.0) {
            return Err(ReliefError::param(
                "alpha_min",
                format!("must be in (0, 1], got {}", self.alpha_min),
            ));
        }
        Ok(())
    }
}

/// The slope of Eq. 6.3, `|∇h| = √(1/α² − 1 + Δ)`, with `α` clamped to `[alpha_min, 1]`.
#[must_use]
pub fn slope(alpha: f64, delta: f64, alpha_min: f64) -> f64 {
    let a = if alpha.is_nan() {
        alpha_min
    } else {
        alpha.clamp(alpha_min, 1.0)
    };
    (1.0 / (a * a) - 1.0 + delta).max(0.0).sqrt()
}

/// Displacement of one hard mask (row-major `width · height`, `true` inside) with per-pixel
/// opacity `alpha`: the solution of Eq. 6.3,
///
/// `|∇h(x)| = √(1/α(x)² − 1 + Δ)` inside the mask, `h = 0` on its boundary,
///
/// by fast marching. The boundary is the contour between mask and non-mask pixels (half a pixel
/// outside the outermost mask pixels); the grid edge counts as outside. Heights are in pixels;
/// 0 outside the mask.
///
/// # Errors
/// [`ReliefError`] for bad parameters or slice lengths.
pub fn displace_mask(
    width: usize,
    height: usize,
    mask: &[bool],
    alpha: &[f32],
    params: &DisplacementParams,
) -> Result<Vec<f64>, ReliefError> {
    params.check()?;
    let n = width * height;
    if mask.len() != n || alpha.len() != n {
        return Err(ReliefError::Input(format!(
            "mask and alpha need {n} values, got {} and {}",
            mask.len(),
            alpha.len()
        )));
    }
    // Pad by one pixel so the grid edge is outside.
    let (pw, ph) = (width + 2, height + 2);
    let mut pmask = vec![false; pw * ph];
    let mut f = vec![0.0; pw * ph];
    for y in 0..height {
        for x in 0..width {
            let p = (y + 1) * pw + x + 1;
            pmask[p] = mask[y * width + x];
            f[p] = slope(
                f64::from(alpha[y * width + x]),
                params.delta,
                params.alpha_min,
            );
        }
    }
    let h = march(pw, ph, &pmask, &f, params.order)?;
    let mut out = vec![0.0; n];
    for y in 0..height {
        for x in 0..width {
            out[y * width + x] = h[(y + 1) * pw + x + 1];
        }
    }
    Ok(out)
}

/// Fast marching inside `mask` from its boundary (φ = ±½ across it); 0 outside.
fn march(
    w: usize,
    h: usize,
    mask: &[bool],
    f: &[f64],
    order: Order,
) -> Result<Vec<f64>, ReliefError> {
    let phi: Vec<f64> = mask.iter().map(|&m| if m { 0.5 } else { -0.5 }).collect();
    let mut t = travel_time(w, h, &phi, f, Some(mask), order)?;
    for v in &mut t {
        if !v.is_finite() {
            *v = 0.0;
        }
    }
    Ok(t)
}

/// The painting's displacement map: [`displace_mask`] on every stroke's hard mask
/// (`labels == id`) with the stroke's soft opacity, merged by the label map. 1 channel, heights
/// in pixels, 0 on the background. Strokes are solved in parallel and merged in stroke order.
///
/// # Errors
/// [`ReliefError`] for an invalid stroke set or bad parameters.
pub fn displacement(set: &StrokeSet, params: &DisplacementParams) -> Result<Image, ReliefError> {
    params.check()?;
    set.validate()?;
    let (w, h) = (set.width as usize, set.height as usize);
    let regions = regions(set);
    let values = regions
        .par_iter()
        .zip(&set.strokes)
        .map(|(r, s)| {
            let f: Vec<f64> = (0..r.w * r.h)
                .map(|c| {
                    let x = r.x0 + (c % r.w) as i64;
                    let y = r.y0 + (c / r.w) as i64;
                    let a = if x < 0 || y < 0 {
                        0.0
                    } else {
                        s.alpha_at(x as u32, y as u32)
                    };
                    slope(f64::from(a), params.delta, params.alpha_min)
                })
                .collect();
            march(r.w, r.h, &r.mask, &f, params.order)
        })
        .collect::<Result<Vec<_>, _>>()?;
    Image::from_vec(w, h, 1, merge(w, h, &regions, &values))
        .map_err(|e| ReliefError::Input(e.to_string()))
}
