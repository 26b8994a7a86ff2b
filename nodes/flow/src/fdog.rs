//! Coherent lines by the flow-based difference of Gaussians (FDoG), thesis Eq. 4.7
//! (`l_c(x) = FDoG(x, t, I)`), as defined by Kang et al. 2007 (their Eq. 6–9):
//!
//! ```text
//! F(s)  = ∫_{−T}^{T} I(l_s(u)) f(u) du,      f(u) = G_σc(u) − ρ · G_σs(u),   σ_s = 1.6 σ_c
//! H(x)  = ∫_{−S}^{S} G_σm(s) F(s) ds
//! H̃(x) = 0 if H(x) < 0 and 1 + tanh(H(x)) < τ,  1 otherwise
//! ```
//!
//! `l_s` is the line through the point `c_x(s)` of the flow line through `x` in the gradient
//! direction (perpendicular to the tangent). `H̃ = 0` (black) marks a line pixel.
//!
//! Discretisation, following Kang's implementation where the paper leaves it open:
//!
//! - `F` is computed per pixel, with `2T + 1` bilinear samples 1 px apart along the pixel's own
//!   gradient direction, `T = ⌈3 σ_s⌉`; each Gaussian is normalised over those samples, so
//!   `F = Σ (G_σc(u)/ΣG_σc − ρ G_σs(u)/ΣG_σs) I(u)` (a constant image gives `(1 − ρ) I ≥ 0`:
//!   no lines). Where `t = 0` there is no gradient direction and `F = (1 − ρ) I(x)`.
//! - `H` accumulates `F`, sampled bilinearly, along the flow line traced from `x` in both
//!   directions for `S = ⌈3 σ_m⌉` steps of 1 px (see the tracing rules in the crate's `trace`
//!   module); the Gaussian is normalised over the points reached.
//! - The intensities are those of Kang's implementation: 8-bit grey values, i.e. the
//!   sRGB-encoded luminance times `intensity_scale = 255`. The threshold `1 + tanh(H) < τ`
//!   is not scale-free, so this matters: with `τ = 0.5` a pixel is a line where
//!   `H < atanh(−0.5) ≈ −0.549` grey levels.
//! - Iterated FDoG (Kang §4): for iteration 2 and later, the line pixels of the previous
//!   result are set to black (0) in the original image and the filter is applied again with
//!   the same flow field.

use crate::field::FlowField;
use crate::trace::{bilinear, trace};
use crate::{FlowError, gauss, prepare_grey};
use rayon::prelude::*;
use relievo_types::Image;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of the FDoG filter (Eq. 4.7, Kang 2007), with Kang's / the thesis' defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct FdogParams {
    /// `σ_c`: standard deviation in pixels of the centre Gaussian of the DoG across the flow;
    /// it sets the line width. Kang: 1. Allowed 0.1 to 20.
    #[schemars(range(min = 0.1, max = 20))]
    pub sigma_c: f32,
    /// `σ_s / σ_c`: the surround Gaussian's width relative to the centre's. Kang: 1.6 (the
    /// DoG then approximates a Laplacian of Gaussian). Allowed 1.01 to 10.
    #[schemars(range(min = 1.01, max = 10))]
    pub sigma_s_ratio: f32,
    /// `ρ`: weight of the surround Gaussian, `f = G_σc − ρ G_σs`; below 1 it keeps flat
    /// regions free of lines. Kang: 0.99. Allowed 0 to 1.
    #[schemars(range(min = 0, max = 1))]
    pub rho: f32,
    /// `σ_m`: standard deviation in pixels (arc length) of the Gaussian along the flow; larger
    /// values give longer, more coherent lines. Kang: 3. Allowed 0.1 to 20.
    #[schemars(range(min = 0.1, max = 20))]
    pub sigma_m: f32,
    /// `τ`: threshold of `H̃ = 0 if H < 0 and 1 + tanh(H) < τ`; larger values give more lines.
    /// Kang: 0.5. Allowed 0 to 1.
    #[schemars(range(min = 0, max = 1))]
    pub tau: f32,
    /// How many times the filter is applied, re-feeding the lines as black pixels of the
    /// original image (Kang's iterated FDoG). Default 1. Allowed 1 to 10.
    #[schemars(range(min = 1, max = 10))]
    pub iterations: u32,
    /// Intensity of white for the filter: the grey values are multiplied by this. Kang's
    /// implementation filters 8-bit values, so the default is 255; the threshold `τ` assumes
    /// it. Allowed 1e-3 to 1e6.
    #[schemars(range(min = 1e-3, max = 1e6))]
    pub intensity_scale: f32,
    /// Encode the linear luminance with the sRGB curve first, so the filter sees the grey
    /// values of the painting file (as in the thesis). Off: linear luminance.
    pub srgb_encode: bool,
}

impl Default for FdogParams {
    fn default() -> Self {
        FdogParams {
            sigma_c: 1.0,
            sigma_s_ratio: 1.6,
            rho: 0.99,
            sigma_m: 3.0,
            tau: 0.5,
            iterations: 1,
            intensity_scale: 255.0,
            srgb_encode: true,
        }
    }
}

impl FdogParams {
    /// Checks every field against its range (declared once, on the field, in the schema
    /// that also checks graph files).
    ///
    /// # Errors
    /// [`FlowError::Param`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), FlowError> {
        relievo_node::check_params(self).map_err(FlowError::from)
    }
}

/// The coherent lines of an image along a flow field (Eq. 4.7), see the [module docs](self).
///
/// `gray` may have any channel count (colour is reduced to luminance, alpha dropped); `flow`
/// must have its size (usually [`crate::edge_tangent_flow`] of the same image).
///
/// Returns a 1-channel [`Image`] with **1.0 on line pixels** (`H̃ = 0`) and 0.0 elsewhere;
/// [`lines_preview`] turns it into black lines on white.
///
/// # Errors
/// [`FlowError`] for NaN/infinite or huge samples, a malformed flow field or one of another
/// size, and parameters out of range.
pub fn coherent_lines(
    gray: &Image,
    flow: &FlowField,
    params: &FdogParams,
) -> Result<Image, FlowError> {
    params.validate()?;
    flow.validate()?;
    if (flow.width, flow.height) != (gray.width(), gray.height()) {
        return Err(FlowError::SizeMismatch {
            width: gray.width(),
            height: gray.height(),
            flow_width: flow.width,
            flow_height: flow.height,
        });
    }
    let g = prepare_grey(gray, params.srgb_encode, params.intensity_scale)?;
    let (w, h) = (g.w, g.h);

    // DoG kernel across the flow: f(u) = G_σc(u)/ΣG_σc − ρ G_σs(u)/ΣG_σs, u = −T..=T.
    let sigma_s = params.sigma_c * params.sigma_s_ratio;
    let half = (3.0 * sigma_s).ceil() as isize;
    let us: Vec<f32> = (-half..=half).map(|u| u as f32).collect();
    let gc: Vec<f32> = us.iter().map(|&u| gauss(u, params.sigma_c)).collect();
    let gs: Vec<f32> = us.iter().map(|&u| gauss(u, sigma_s)).collect();
    let (sc, ss) = (gc.iter().sum::<f32>(), gs.iter().sum::<f32>());
    let dog: Vec<(f32, f32)> = us
        .iter()
        .zip(gc.iter().zip(&gs))
        .map(|(&u, (&c, &s))| (u, c / sc - params.rho * s / ss))
        .collect();
    // Gaussian along the flow, index = steps from x.
    let steps = (3.0 * params.sigma_m).ceil() as usize;
    let gm: Vec<f32> = (0..=steps)
        .map(|k| gauss(k as f32, params.sigma_m))
        .collect();

    let mut input = g.data.clone();
    let mut lines = vec![false; w * h];
    for it in 0..params.iterations {
        if it > 0 {
            // Superimpose the black line pixels of the previous result on the original.
            for ((v, &orig), &l) in input.iter_mut().zip(&g.data).zip(&lines) {
                *v = if l { 0.0 } else { orig };
            }
        }
        let f = dog_across(&input, flow, &dog);
        lines = along_flow(&f, flow, &gm, params.tau);
    }
    let data = lines.iter().map(|&l| if l { 1.0 } else { 0.0 }).collect();
    Ok(Image::from_vec(w, h, 1, data).expect("same non-zero size as the input"))
}

/// `F` at every pixel: the DoG of `img` along the pixel's gradient direction.
fn dog_across(img: &[f32], flow: &FlowField, dog: &[(f32, f32)]) -> Vec<f32> {
    let (w, h) = (flow.width, flow.height);
    let dc: f32 = dog.iter().map(|&(_, k)| k).sum();
    let mut f = vec![0.0f32; w * h];
    f.par_chunks_mut(w).enumerate().for_each(|(y, out)| {
        for (x, o) in out.iter_mut().enumerate() {
            let t = flow.tangent[y * w + x];
            if t == [0.0, 0.0] {
                *o = dc * img[y * w + x];
                continue;
            }
            // Gradient direction: the tangent turned back by 90°.
            let n = [t[1], -t[0]];
            let mut acc = 0.0f32;
            for &(u, k) in dog {
                let v = bilinear(img, w, h, x as f32 + u * n[0], y as f32 + u * n[1]);
                acc += k * v;
            }
            *o = acc;
        }
    });
    f
}

/// `H` at every pixel, thresholded: `true` where `H < 0` and `1 + tanh(H) < τ`.
fn along_flow(f: &[f32], flow: &FlowField, gm: &[f32], tau: f32) -> Vec<bool> {
    let (w, h) = (flow.width, flow.height);
    let steps = gm.len() - 1;
    let mut lines = vec![false; w * h];
    lines.par_chunks_mut(w).enumerate().for_each(|(y, out)| {
        for (x, o) in out.iter_mut().enumerate() {
            let mut acc = gm[0] * f[y * w + x];
            let mut wsum = gm[0];
            for sign in [1.0f32, -1.0] {
                trace(flow, x, y, sign, steps, |k, px, py| {
                    acc += gm[k] * bilinear(f, w, h, px, py);
                    wsum += gm[k];
                });
            }
            let hx = acc / wsum;
            *o = hx < 0.0 && 1.0 + hx.tanh() < tau;
        }
    });
    lines
}

/// The picture of a `lines` image from [`coherent_lines`]: `1 − lines`, i.e. black (0.0)
/// lines on a white (1.0) background, 1 channel (`image.save` writes it as a PNG).
#[must_use]
pub fn lines_preview(lines: &Image) -> Image {
    let data = lines
        .as_slice()
        .iter()
        .map(|&v| (1.0 - v).clamp(0.0, 1.0))
        .collect();
    Image::from_vec(lines.width(), lines.height(), lines.channels(), data)
        .expect("same shape as the input")
}

/// The `lines` image of [`coherent_lines`] as a row-major mask (`index = y * width + x`):
/// `true` where the first channel is at least 0.5 (a line pixel, `H̃ = 0`), `false` elsewhere
/// (NaN included). This is `l_c` of Eq. 4.7, the mask that builds `L` in `E_edge` (Eq. 4.8).
#[must_use]
pub fn lines_mask(lines: &Image) -> Vec<bool> {
    let c = lines.channels().max(1);
    lines
        .as_slice()
        .chunks_exact(c)
        .map(|px| px[0] >= 0.5)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_ranges_checked() {
        assert!(FdogParams::default().validate().is_ok());
        let bad = [
            FdogParams {
                sigma_c: 0.0,
                ..FdogParams::default()
            },
            FdogParams {
                rho: f32::NAN,
                ..FdogParams::default()
            },
            FdogParams {
                iterations: 0,
                ..FdogParams::default()
            },
            FdogParams {
                tau: 2.0,
                ..FdogParams::default()
            },
        ];
        for p in bad {
            assert!(
                matches!(p.validate(), Err(FlowError::Param { .. })),
                "{p:?}"
            );
        }
    }

    #[test]
    fn lines_mask_reads_the_first_channel() {
        let img = Image::from_vec(3, 1, 2, vec![1.0, 0.0, 0.0, 1.0, f32::NAN, 0.0]).unwrap();
        assert_eq!(lines_mask(&img), [true, false, false]);
        let one = Image::from_vec(2, 2, 1, vec![0.0, 1.0, 0.49, 0.5]).unwrap();
        assert_eq!(lines_mask(&one), [false, true, false, true]);
    }

    #[test]
    fn flat_regions_have_positive_dog() {
        // (1 − ρ) I: the kernel's DC gain.
        let img = Image::filled(7, 7, 1, 1.0);
        let flow = FlowField::new(7, 7, vec![[0.0, 1.0]; 49], vec![0.5; 49]).unwrap();
        let p = FdogParams::default();
        let lines = coherent_lines(&img, &flow, &p).unwrap();
        assert!(lines.as_slice().iter().all(|&v| v == 0.0));
    }
}
