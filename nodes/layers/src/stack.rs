//! [`LayerStack`]: the result of the layer decomposition, as a cacheable value.

use crate::composite::composite_pixel;
use relievo_nodes_image::srgb::eotf;
use relievo_types::Image;
use relievo_value::{DecodeError, Reader, Value, Writer};

/// Single-colour layers over an opaque background (thesis §4.1.2): layer `0` is the background
/// (opacity 1 everywhere), layer `i ≥ 1` has colour `palette[i]` and a per-pixel opacity.
#[derive(Clone, Debug, PartialEq)]
pub struct LayerStack {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Layer colours in compositing order, background first; sRGB-encoded `[0, 1]`.
    pub palette: Vec<[f32; 3]>,
    /// Opacities of layers `1..n`, pixel-major: `n − 1` values per pixel, each in `[0, 1]`.
    pub alphas: Vec<f32>,
}

impl LayerStack {
    /// Number of layers, the background included.
    #[must_use]
    pub fn len(&self) -> usize {
        self.palette.len()
    }

    /// Whether there are no layers (never, for a stack made by [`crate::solve`]).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.palette.is_empty()
    }

    /// The opacity map of layer `i`, row-major (`i = 0`: the opaque background, all ones).
    ///
    /// # Panics
    /// When `i` is not below [`LayerStack::len`].
    #[must_use]
    pub fn alpha(&self, i: usize) -> Vec<f32> {
        assert!(i < self.len(), "layer {i} of {}", self.len());
        let n = self.width * self.height;
        if i == 0 {
            return vec![1.0; n];
        }
        let m = self.len() - 1;
        (0..n).map(|p| self.alphas[p * m + i - 1]).collect()
    }

    /// Layer `i` as a linear-light RGBA image (its colour, straight alpha = its opacity).
    ///
    /// # Panics
    /// When `i` is not below [`LayerStack::len`].
    #[must_use]
    pub fn rgba(&self, i: usize) -> Image {
        let col = self.palette[i].map(eotf);
        let a = self.alpha(i);
        let data: Vec<f32> = a
            .iter()
            .flat_map(|&a| [col[0], col[1], col[2], a])
            .collect();
        Image::from_vec(self.width, self.height, 4, data).expect("sizes agree")
    }

    /// The opacity of layer `i` as a one-channel image (for viewing: white = opaque).
    ///
    /// # Panics
    /// When `i` is not below [`LayerStack::len`].
    #[must_use]
    pub fn alpha_image(&self, i: usize) -> Image {
        Image::from_vec(self.width, self.height, 1, self.alpha(i)).expect("sizes agree")
    }

    /// The composite of all layers (Eq. 4.2), sRGB-encoded `[0, 1]`, row-major.
    #[must_use]
    pub fn composite_srgb(&self) -> Vec<[f32; 3]> {
        let m = self.len() - 1;
        (0..self.width * self.height)
            .map(|p| composite_pixel(&self.palette, &self.alphas[p * m..(p + 1) * m]))
            .collect()
    }
}

impl Value for LayerStack {
    const TYPE_NAME: &'static str = "LayerStack";
    const ENCODING_VERSION: u32 = 1;
    /// Width, height, the palette as a flat `f32` list, then the opacities.
    fn encode(&self, w: &mut Writer) {
        w.u64(self.width as u64);
        w.u64(self.height as u64);
        let flat: Vec<f32> = self.palette.iter().flatten().copied().collect();
        w.f32s(&flat);
        w.f32s(&self.alphas);
    }
    fn decode(r: &mut Reader<'_>) -> Result<Self, DecodeError> {
        let width = usize::try_from(r.u64()?).map_err(|_| DecodeError::new("width"))?;
        let height = usize::try_from(r.u64()?).map_err(|_| DecodeError::new("height"))?;
        let flat = r.f32s()?;
        let alphas = r.f32s()?;
        if flat.len() % 3 != 0 || flat.len() < 3 {
            return Err(DecodeError::new("palette is not RGB triples"));
        }
        let palette: Vec<[f32; 3]> = flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        let m = palette.len() - 1;
        if width.checked_mul(height).and_then(|n| n.checked_mul(m)) != Some(alphas.len()) {
            return Err(DecodeError::new(
                "opacity count does not fit the size and palette",
            ));
        }
        Ok(LayerStack {
            width,
            height,
            palette,
            alphas,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stack() -> LayerStack {
        LayerStack {
            width: 2,
            height: 1,
            palette: vec![[1.0, 1.0, 1.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
            alphas: vec![0.5, 0.0, 1.0, 0.25],
        }
    }

    #[test]
    fn value_round_trips() {
        let s = stack();
        let v = relievo_value::AnyValue::new(s.clone());
        let back = relievo_value::decode_stream(
            &relievo_value::ValueType::of::<LayerStack>(),
            &v.to_stream(),
        )
        .unwrap();
        assert_eq!(back.downcast_ref::<LayerStack>(), Some(&s));
    }

    #[test]
    fn alpha_maps_and_background() {
        let s = stack();
        assert_eq!(s.alpha(0), vec![1.0, 1.0]);
        assert_eq!(s.alpha(1), vec![0.5, 1.0]);
        assert_eq!(s.alpha(2), vec![0.0, 0.25]);
        assert_eq!(s.composite_srgb()[0], [1.0, 0.5, 0.5]);
    }
}
