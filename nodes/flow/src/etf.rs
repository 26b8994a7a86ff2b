//! Edge tangent flow (ETF), thesis Eq. 4.4 and 4.5 (Kang et al. 2007, Eq. 1–5).
//!
//! ```text
//! t_new(x) = (1/k) Σ_{y ∈ Ω(x)} φ(x, y) t_cur(y) w_s(x, y) w_m(x, y) w_d(x, y)     (4.4)
//!
//! w_s(x, y) = 1 if ‖x − y‖ < r, else 0                      (spatial, radially symmetric box)
//! w_m(x, y) = ½ (1 + tanh(η (ĝ(y) − ĝ(x))))                  (magnitude; the thesis: η = 1)
//! w_d(x, y) = |t_cur(x) · t_cur(y)|                          (direction)
//! φ(x, y)   = 1 if t_cur(x) · t_cur(y) > 0, else −1          (sign, 4.5)
//! ```
//!
//! `k` normalises `t_new` to unit length. The initial `t⁰(x)` is the Sobel gradient
//! `g = (g_x, g_y)` of the grey image rotated by 90°, `t⁰ = (−g_y, g_x) / |g|`, and `ĝ` is the
//! gradient magnitude normalised by its maximum over the image. `ĝ` stays fixed while `t` is
//! updated `iterations` times (3 by default, `r = 5`).
//!
//! Consequences of the formula as written, kept on purpose:
//!
//! - Where the image has no gradient, `t⁰ = 0`, so `w_d = 0` for every `y` and the tangent
//!   stays zero through all iterations (real paintings have some gradient almost everywhere,
//!   which is why the thesis sees flow on the background).
//! - The self term `y = x` contributes `½ t(x)` and every other term has a non-negative
//!   component along `t(x)`, so a non-zero tangent never cancels to zero.
//!
//! Implementation: pixels outside the image take no part (as if `t = 0` there). The sum
//! visits the offsets of the disc in a fixed order for every pixel, so the result does not
//! depend on the rayon thread count. Cost per iteration: `O(N · r²)`.

use crate::FlowError;
use crate::field::FlowField;
use rayon::prelude::*;
use relievo_types::Image;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of the edge tangent flow (Eq. 4.4), with the thesis' defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct EtfParams {
    /// Radius `r` of the neighbourhood `Ω(x)` in pixels: `y` takes part when `‖x − y‖ < r`
    /// (the box weight `w_s`). Thesis: 5. Allowed 1 to 32 (1: only `x` itself, no smoothing).
    #[schemars(range(min = 1, max = 32))]
    pub radius: u32,
    /// How many times `t` is updated by Eq. 4.4. Thesis: 3. Allowed 0 to 100 (0: the rotated,
    /// normalised Sobel gradient as it is).
    #[schemars(range(max = 100))]
    pub iterations: u32,
    /// Steepness `η` of the magnitude weight `w_m = ½(1 + tanh(η (ĝ(y) − ĝ(x))))`. The thesis
    /// writes the weight without it, i.e. `η = 1` (Kang 2007's default). Allowed 0 to 20.
    #[schemars(range(min = 0, max = 20))]
    pub eta: f32,
    /// Encode the linear luminance with the sRGB curve before taking the gradient, so the flow
    /// follows the grey values of the painting file as in the thesis. Off: linear luminance.
    pub srgb_encode: bool,
}

impl Default for EtfParams {
    fn default() -> Self {
        EtfParams {
            radius: 5,
            iterations: 3,
            eta: 1.0,
            srgb_encode: true,
        }
    }
}

impl EtfParams {
    /// Checks every field against its range (declared once, on the field, in the schema
    /// that also checks graph files).
    ///
    /// # Errors
    /// [`FlowError::Param`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), FlowError> {
        relievo_node::check_params(self).map_err(FlowError::from)
    }
}

/// The edge tangent flow of an image (Eq. 4.4), see the [module docs](self):
/// [`initial_flow`] followed by [`refine_flow`].
///
/// `gray` may have any channel count: colour is reduced to luminance first (alpha dropped).
///
/// # Errors
/// [`FlowError`] for NaN/infinite or huge samples and parameters out of range.
pub fn edge_tangent_flow(gray: &Image, params: &EtfParams) -> Result<FlowField, FlowError> {
    params.validate()?;
    refine_flow(&initial_flow(gray, params.srgb_encode)?, params)
}

/// The initial field `t⁰` of Eq. 4.4: the Sobel gradient `g` of the grey image turned by 90°
/// (`t⁰ = (−g_y, g_x) / |g|`, counter-clockwise in `x`-right/`y`-up axes; tangents are
/// sign-free, so the sense does not matter), zero where `g = 0`, with the normalised
/// magnitude `ĝ = |g| / max |g|` (Kang 2007: gradient magnitude normalised to `[0, 1]`).
///
/// `srgb_encode` as in [`EtfParams::srgb_encode`].
///
/// # Errors
/// [`FlowError`] for NaN/infinite or huge samples.
pub fn initial_flow(gray: &Image, srgb_encode: bool) -> Result<FlowField, FlowError> {
    Ok(relievo_nodes_image::gradient::initial_tangents(
        gray,
        srgb_encode,
    )?)
}

/// Applies the update of Eq. 4.4 `params.iterations` times to `field` (radius
/// `params.radius`, magnitude weight steepness `params.eta`; `srgb_encode` is not used).
/// The magnitudes `ĝ` are kept as they are.
///
/// Because `φ(x, y) w_d(x, y) t(y) = (t(x) · t(y)) t(y)`, flipping the sign of any input
/// tangents only flips the signs of the same output tangents: the flow is a field of lines.
///
/// # Errors
/// [`FlowError::Param`] for parameters out of range, [`FlowError::Field`] for a malformed
/// field.
pub fn refine_flow(field: &FlowField, params: &EtfParams) -> Result<FlowField, FlowError> {
    params.validate()?;
    field.validate()?;
    let (w, h) = (field.width, field.height);
    let magnitude = &field.magnitude;

    let r = params.radius as usize;
    let pad = r - 1;
    let pw = w + 2 * pad;
    let ph = h + 2 * pad;
    // Neighbourhood Ω(x): offsets with ‖d‖ < r (w_s = 1), in a fixed order.
    let ri = r as isize;
    let offsets: Vec<isize> = (-(ri - 1)..ri)
        .flat_map(|dy| (-(ri - 1)..ri).map(move |dx| (dx, dy)))
        .filter(|&(dx, dy)| dx * dx + dy * dy < ri * ri)
        .map(|(dx, dy)| dy * pw as isize + dx)
        .collect();

    // Padded copies: pixels outside the image have t = 0 and so weight w_d = 0.
    let mut t = vec![[0.0f32; 2]; pw * ph];
    // w_m = ½(1 + tanh(η(ĝ(y) − ĝ(x)))) = E(y) / (E(x) + E(y)) with E = exp(2η ĝ), an exact
    // identity; E is computed once per pixel instead of a tanh per pair. E ≤ e^40 fits f32.
    let mut e = vec![1.0f32; pw * ph];
    for y in 0..h {
        let row = (y + pad) * pw + pad;
        t[row..row + w].copy_from_slice(&field.tangent[y * w..(y + 1) * w]);
        for x in 0..w {
            e[row + x] = (2.0 * params.eta * magnitude[y * w + x]).exp();
        }
    }

    for _ in 0..params.iterations {
        let mut next = vec![[0.0f32; 2]; pw * ph];
        next.par_chunks_mut(pw)
            .enumerate()
            .skip(pad)
            .take(h)
            .for_each(|(py, out)| {
                for (px, o) in out.iter_mut().enumerate().skip(pad).take(w) {
                    *o = etf_pixel(&t, &e, py * pw + px, &offsets);
                }
            });
        t = next;
    }

    let mut tangent = Vec::with_capacity(w * h);
    for y in 0..h {
        let row = (y + pad) * pw + pad;
        tangent.extend_from_slice(&t[row..row + w]);
    }
    Ok(FlowField {
        width: w,
        height: h,
        tangent,
        magnitude: magnitude.clone(),
    })
}

/// One application of Eq. 4.4 at padded index `c`.
#[inline]
fn etf_pixel(t: &[[f32; 2]], e: &[f32], c: usize, offsets: &[isize]) -> [f32; 2] {
    let tx = t[c];
    if tx[0] == 0.0 && tx[1] == 0.0 {
        return [0.0, 0.0];
    }
    let ex = e[c];
    let (mut sx, mut sy) = (0.0f32, 0.0f32);
    for &o in offsets {
        let j = c.wrapping_add_signed(o);
        let ty = t[j];
        // φ(x, y) · w_d(x, y) = sign(d) · |d| = d, with d = t(x) · t(y) (and 0 when d = 0).
        let d = tx[0] * ty[0] + tx[1] * ty[1];
        if d == 0.0 {
            continue;
        }
        let ey = e[j];
        let wm = ey / (ex + ey);
        let k = wm * d;
        sx += k * ty[0];
        sy += k * ty[1];
    }
    normalize([sx, sy])
}

pub(crate) use relievo_nodes_image::gradient::normalize;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn disc_offsets_match_the_strict_inequality() {
        // r = 5: ‖d‖ < 5 holds for 69 integer offsets (x itself included).
        let img = Image::filled(12, 12, 1, 0.5);
        let f = edge_tangent_flow(&img, &EtfParams::default()).unwrap();
        assert!(f.tangent.iter().all(|t| *t == [0.0, 0.0]));
        let ri = 5isize;
        let n = (-(ri - 1)..ri)
            .flat_map(|dy| (-(ri - 1)..ri).map(move |dx| (dx, dy)))
            .filter(|&(dx, dy)| dx * dx + dy * dy < ri * ri)
            .count();
        assert_eq!(n, 69);
    }

    #[test]
    fn magnitude_weight_identity() {
        for (gy, gx) in [(0.0f32, 1.0f32), (0.3, 0.2), (1.0, 0.0), (0.5, 0.5)] {
            for eta in [0.0f32, 1.0, 3.0] {
                let tanh_form = 0.5 * (1.0 + (eta * (gy - gx)).tanh());
                let (ex, ey) = ((2.0 * eta * gx).exp(), (2.0 * eta * gy).exp());
                assert!((tanh_form - ey / (ex + ey)).abs() < 1e-6);
            }
        }
    }
}
