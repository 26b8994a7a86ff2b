//! Edge tangent flow and coherent lines for relievo (thesis §4.1.3 "Modified Layer
//! Decomposition", after Kang, Lee and Chui, *Coherent Line Drawing*, NPAR 2007 — the
//! thesis' reference \[31\]).
//!
//! - [`edge_tangent_flow`] (node `flow.etf`) builds the edge tangent flow field `t` of
//!   **Eq. 4.4** from the Sobel gradient of the grey image, with the weights `w_s`, `w_m`,
//!   `w_d` and the sign function `φ` of **Eq. 4.5**. Its result feeds `E_flow` (**Eq. 4.6**).
//! - [`coherent_lines`] (node `flow.coherent_lines`) computes the coherent lines
//!   `l_c(x) = FDoG(x, t, I)` of **Eq. 4.7**: a difference of Gaussians across the flow,
//!   accumulated along the flow and thresholded to a binary image. The lines feed
//!   `E_edge` (**Eq. 4.8**).
//! - [`flow_preview`] draws a flow field for people (line integral convolution).
//!
//! # For consumers (the layer solver)
//!
//! - [`FlowField::tangents`]: per-pixel tangents `[t_x, t_y]`, unit or zero, row-major
//!   (`index = y * width + x`), as `&[[f32; 2]]`; [`FlowField::magnitudes`]: `ĝ` in `[0, 1]`.
//! - [`lines_mask`]: the `lines` image of [`coherent_lines`] as a row-major `Vec<bool>`,
//!   `true` on a coherent-line pixel.
//!
//! # Conventions
//!
//! - Pixel coordinates: `x` to the right, `y` **down**, pixel centres at integer coordinates.
//!   Vectors are `[x, y]`.
//! - Input images are relievo [`Image`]s (linear light). Colour input is reduced to
//!   luminance with [`relievo_nodes_image::gray::gray`]; by default the luminance is then
//!   sRGB-encoded ([`relievo_nodes_image::srgb::oetf`]) so that the filters see the grey
//!   values of the painting file, as in the thesis and Kang's implementation
//!   (`srgb_encode` turns this off).
//! - **Lines are 1.0**: the `lines` image is 1 channel, `1.0` on a line pixel (Kang's black
//!   `H̃ = 0`) and `0.0` elsewhere, i.e. a mask of the lines. The `preview` image is the
//!   picture people expect: `1.0` (white) background with `0.0` (black) lines.
//! - Every filter is computed per output pixel from its inputs alone, in a fixed order,
//!   in parallel over rows with rayon: results are bit-identical at any thread count.
//!
//! Bad input (NaN or infinite samples, inconsistent flow fields, parameters out of range)
//! gives a [`FlowError`], never a panic. 1×1 images are fine (no gradient, no lines).

#![deny(missing_docs)]

pub mod etf;
pub mod fdog;
pub mod nodes;
pub mod preview;
mod trace;

pub use etf::{EtfParams, edge_tangent_flow, initial_flow, refine_flow};
pub use fdog::{FdogParams, coherent_lines, lines_mask, lines_preview};
pub use nodes::register;
pub use preview::flow_preview;
/// The flow field value lives in `relievo-types` (DStroke and the layer solver read it too);
/// re-exported at its old path.
pub use relievo_types::flow as field;
pub use relievo_types::flow::{FieldError, FlowField};

use relievo_nodes_image::gradient::GreyError;
use relievo_types::Image;
use thiserror::Error;

/// Largest absolute grey sample (after sRGB encoding and scaling) the filters accept; keeps
/// every intermediate sum finite in `f32`.
pub const MAX_SAMPLE: f32 = relievo_nodes_image::gradient::MAX_SAMPLE;

/// Why a flow computation failed.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum FlowError {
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
    /// A parameter is outside its allowed range.
    #[error("parameter `{name}` {message}")]
    Param {
        /// The parameter's field name.
        name: String,
        /// What is wrong, e.g. "must be ≤ 32, not 40".
        message: String,
    },
    /// The flow field is malformed.
    #[error(transparent)]
    Field(#[from] FieldError),
    /// The flow field and the image have different sizes.
    #[error("flow field is {flow_width}x{flow_height} but the image is {width}x{height}")]
    SizeMismatch {
        /// Image width.
        width: usize,
        /// Image height.
        height: usize,
        /// Flow field width.
        flow_width: usize,
        /// Flow field height.
        flow_height: usize,
    },
}

impl From<relievo_node::ParamError> for FlowError {
    fn from(e: relievo_node::ParamError) -> Self {
        let name = e.param.unwrap_or_default();
        // The message names the parameter first (`\`radius\` must be …`); keep the rest.
        let message = e
            .message
            .strip_prefix(&format!("`{name}` "))
            .unwrap_or(&e.message)
            .to_string();
        FlowError::Param { name, message }
    }
}

/// A one-channel grey raster, row-major.
pub(crate) struct Grey {
    pub w: usize,
    pub h: usize,
    pub data: Vec<f32>,
}

/// The grey samples the filters work on: [`relievo_nodes_image::gradient::grey_samples`].
pub(crate) fn prepare_grey(img: &Image, srgb_encode: bool, scale: f32) -> Result<Grey, FlowError> {
    let data = relievo_nodes_image::gradient::grey_samples(img, srgb_encode, scale)?;
    Ok(Grey {
        w: img.width(),
        h: img.height(),
        data,
    })
}

impl From<GreyError> for FlowError {
    fn from(e: GreyError) -> Self {
        match e {
            GreyError::NonFinite { x, y, value } => FlowError::NonFinite { x, y, value },
            GreyError::OutOfRange { x, y, value } => FlowError::OutOfRange { x, y, value },
        }
    }
}

/// Unnormalised Gaussian `exp(−s² / 2σ²)`.
pub(crate) fn gauss(s: f32, sigma: f32) -> f32 {
    (-(s * s) / (2.0 * sigma * sigma)).exp()
}
