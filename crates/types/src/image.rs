//! [`Image`]: a linear-light, straight-alpha f32 image.

use ndarray::{Array3, ArrayView2, ArrayView3};
use relievo_value::{DecodeError, Reader, Value, Writer};
use thiserror::Error;

/// A raster image of `f32` samples in **linear light** (not sRGB-encoded), with straight
/// (non-premultiplied) alpha when there is an alpha channel.
///
/// Samples are stored as an `ndarray` of shape `(height, width, channels)` in standard
/// (row-major, channels interleaved) layout. `channels` is 1 (grey), 2 (grey + alpha),
/// 3 (RGB) or 4 (RGBA). Nominal range is `[0, 1]`; values outside are allowed (e.g. HDR or
/// signed intermediate data) and are clamped only when saved to an 8/16-bit file.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pixels: Array3<f32>,
}

/// An image that cannot be built from the given data.
#[derive(Debug, Clone, Error, PartialEq, Eq)]
pub enum ImageError {
    /// The channel count is not 1–4.
    #[error("images have 1 to 4 channels, got {0}")]
    Channels(usize),
    /// The data length does not match `width * height * channels`.
    #[error("expected {expected} samples for {width}x{height}x{channels}, got {got}")]
    Length {
        /// Width in pixels.
        width: usize,
        /// Height in pixels.
        height: usize,
        /// Channel count.
        channels: usize,
        /// Expected sample count.
        expected: usize,
        /// Actual sample count.
        got: usize,
    },
    /// Zero width or height.
    #[error("image has zero size ({width}x{height})")]
    Empty {
        /// Width in pixels.
        width: usize,
        /// Height in pixels.
        height: usize,
    },
}

impl Image {
    /// Wraps an array of shape `(height, width, channels)`.
    ///
    /// # Errors
    /// [`ImageError`] when the channel count is not 1–4 or the image is empty.
    pub fn from_array(pixels: Array3<f32>) -> Result<Self, ImageError> {
        let (h, w, c) = pixels.dim();
        if !(1..=4).contains(&c) {
            return Err(ImageError::Channels(c));
        }
        if h == 0 || w == 0 {
            return Err(ImageError::Empty {
                width: w,
                height: h,
            });
        }
        let pixels = if pixels.is_standard_layout() {
            pixels
        } else {
            pixels.as_standard_layout().to_owned()
        };
        Ok(Image { pixels })
    }

    /// Builds an image from interleaved row-major samples.
    ///
    /// # Errors
    /// [`ImageError`] when the sizes do not match.
    pub fn from_vec(
        width: usize,
        height: usize,
        channels: usize,
        data: Vec<f32>,
    ) -> Result<Self, ImageError> {
        if !(1..=4).contains(&channels) {
            return Err(ImageError::Channels(channels));
        }
        let expected = width * height * channels;
        if data.len() != expected {
            return Err(ImageError::Length {
                width,
                height,
                channels,
                expected,
                got: data.len(),
            });
        }
        let a =
            Array3::from_shape_vec((height, width, channels), data).expect("length checked above");
        Image::from_array(a)
    }

    /// An image filled with `value`.
    ///
    /// # Panics
    /// When `channels` is not 1–4 or a dimension is zero.
    #[must_use]
    pub fn filled(width: usize, height: usize, channels: usize, value: f32) -> Self {
        Image::from_array(Array3::from_elem((height, width, channels), value))
            .expect("valid dimensions")
    }

    /// Width in pixels.
    #[must_use]
    pub fn width(&self) -> usize {
        self.pixels.dim().1
    }
    /// Height in pixels.
    #[must_use]
    pub fn height(&self) -> usize {
        self.pixels.dim().0
    }
    /// Channels per pixel (1–4).
    #[must_use]
    pub fn channels(&self) -> usize {
        self.pixels.dim().2
    }
    /// Whether the last channel is alpha (2 or 4 channels).
    #[must_use]
    pub fn has_alpha(&self) -> bool {
        matches!(self.channels(), 2 | 4)
    }
    /// The samples, shape `(height, width, channels)`.
    #[must_use]
    pub fn view(&self) -> ArrayView3<'_, f32> {
        self.pixels.view()
    }
    /// One channel as a `(height, width)` view.
    ///
    /// # Panics
    /// When `c >= channels()`.
    #[must_use]
    pub fn channel(&self, c: usize) -> ArrayView2<'_, f32> {
        self.pixels.index_axis(ndarray::Axis(2), c)
    }
    /// The samples as an owned array.
    #[must_use]
    pub fn into_array(self) -> Array3<f32> {
        self.pixels
    }
    /// The samples as a flat interleaved slice.
    #[must_use]
    pub fn as_slice(&self) -> &[f32] {
        self.pixels
            .as_slice()
            .expect("images are kept in standard layout")
    }
}

impl Value for Image {
    const TYPE_NAME: &'static str = "Image";
    const ENCODING_VERSION: u32 = 1;
    fn encode(&self, w: &mut Writer) {
        w.u32(u32::try_from(self.width()).expect("width fits u32"));
        w.u32(u32::try_from(self.height()).expect("height fits u32"));
        w.u8(u8::try_from(self.channels()).expect("1-4 channels"));
        w.f32s(self.as_slice());
    }
    fn decode(r: &mut Reader<'_>) -> Result<Self, DecodeError> {
        let w = r.u32()? as usize;
        let h = r.u32()? as usize;
        let c = usize::from(r.u8()?);
        let data = r.f32s()?;
        Image::from_vec(w, h, c, data).map_err(|e| DecodeError::new(e.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use relievo_value::{AnyValue, ValueType, decode_stream};

    #[test]
    fn encoding_round_trips() {
        let img = Image::from_vec(3, 2, 4, (0..24).map(|i| i as f32 / 7.0).collect()).unwrap();
        let v = AnyValue::new(img.clone());
        let back = decode_stream(&ValueType::of::<Image>(), &v.to_stream()).unwrap();
        assert_eq!(back.downcast_ref::<Image>(), Some(&img));
    }

    #[test]
    fn bad_shapes_are_errors_not_panics() {
        assert!(matches!(
            Image::from_vec(2, 2, 5, vec![0.0; 20]),
            Err(ImageError::Channels(5))
        ));
        assert!(matches!(
            Image::from_vec(2, 2, 3, vec![0.0; 11]),
            Err(ImageError::Length { .. })
        ));
        assert!(matches!(
            Image::from_vec(0, 2, 3, vec![]),
            Err(ImageError::Empty { .. })
        ));
    }

    #[test]
    fn non_standard_layout_is_normalised() {
        let a = Array3::<f32>::zeros((2, 3, 1));
        let t = a.permuted_axes([1, 0, 2]);
        let img = Image::from_array(t).unwrap();
        assert_eq!((img.width(), img.height()), (2, 3));
        assert_eq!(img.as_slice().len(), 6);
    }
}
