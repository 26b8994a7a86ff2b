//! A kept stroke of the synthetic painter and the buffer helpers that both the painter
//! ([`crate::paint`]) and the augmentation ([`crate::augment`]) apply to it.

use std::sync::OnceLock;

/// A kept stroke: its box `[x0, y0, x1, y1)` in canvas pixels, its alpha (its shape) over
/// the box (multiples of 1/255), its sRGB colour and, for a textured stroke, the opacity it
/// paints with (shape × texture, same box), which only the canvas sees.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct RawStroke {
    pub bbox: [usize; 4],
    pub alpha: Vec<f32>,
    pub color: [u8; 3],
    pub paint: Option<Vec<f32>>,
}

impl RawStroke {
    /// The opacity composited onto the canvas.
    pub fn paint_alpha(&self) -> &[f32] {
        self.paint.as_deref().unwrap_or(&self.alpha)
    }
}

/// Alpha quantised to `k / 255` (computed in f64, as 8- and 16-bit PNG decoding does).
fn alpha_lut() -> &'static [f32; 256] {
    static LUT: OnceLock<[f32; 256]> = OnceLock::new();
    LUT.get_or_init(|| std::array::from_fn(|k| (k as f64 / 255.0) as f32))
}

/// Quantises an opacity to a multiple of 1/255 (so that 8- and 16-bit files hold it exactly).
#[inline]
pub(crate) fn quantise_alpha(a: f32) -> f32 {
    let k = (a.clamp(0.0, 1.0) * 255.0).round() as usize;
    alpha_lut()[k.min(255)]
}

/// The part `inner` of a row-major buffer over box `outer`.
pub(crate) fn crop(buf: &[f32], outer: [usize; 4], inner: [usize; 4]) -> ([usize; 4], Vec<f32>) {
    if outer == inner {
        return (inner, buf.to_vec());
    }
    let ow = outer[2] - outer[0];
    let mut out = Vec::with_capacity((inner[2] - inner[0]) * (inner[3] - inner[1]));
    for y in inner[1]..inner[3] {
        let row = (y - outer[1]) * ow;
        out.extend_from_slice(&buf[row + inner[0] - outer[0]..row + inner[2] - outer[0]]);
    }
    (inner, out)
}
