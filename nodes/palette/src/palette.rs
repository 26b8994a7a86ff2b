//! [`Palette`]: the layer colours of a painting, in layer order.

use relievo_value::{DecodeError, Reader, Value, Writer};

/// The palette of a single-colour-layer decomposition (Tan et al. 2016; thesis §4.1.1).
///
/// `colors[0]` is the opaque background layer, `colors[1]` the first layer painted over it,
/// and so on (the order the layer solver composites in, "over" from the bottom up). Colours
/// are sRGB-encoded, `[0, 1]`: the hull is built and simplified in sRGB-encoded space, as in
/// Tan et al.; [`Palette::linear`] gives them in linear light.
#[derive(Clone, Debug, PartialEq)]
pub struct Palette {
    /// Colours in layer order, background first, sRGB-encoded `[0, 1]`.
    pub colors: Vec<[f32; 3]>,
    /// RMS, over all pixels, of the distance of a pixel's colour outside the convex hull of
    /// `colors`, in sRGB `[0, 1]` units: 0 when every colour is a convex combination of the
    /// palette; above 0 where the palette was clipped to the RGB cube (or, rarely, where a
    /// collapse had to give up containment to reach the requested size).
    pub rms_outside: f32,
    /// Volume of the convex hull of `colors` (sRGB `[0, 1]³` units; the cube has volume 1).
    pub hull_volume: f32,
}

impl Palette {
    /// The colours in layer order, background first, sRGB-encoded `[0, 1]`: what the layer
    /// solver takes.
    #[must_use]
    pub fn colors(&self) -> &[[f32; 3]] {
        &self.colors
    }

    /// Number of colours (layers).
    #[must_use]
    pub fn len(&self) -> usize {
        self.colors.len()
    }

    /// Whether the palette has no colours (never, for a palette made by this crate).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.colors.is_empty()
    }

    /// The background (opaque bottom layer) colour, sRGB `[0, 1]`: `colors()[0]`.
    ///
    /// # Panics
    /// On an empty palette.
    #[must_use]
    pub fn background(&self) -> [f32; 3] {
        self.colors[0]
    }

    /// The colours in layer order in linear light (exact sRGB EOTF).
    #[must_use]
    pub fn linear(&self) -> Vec<[f32; 3]> {
        self.colors
            .iter()
            .map(|c| c.map(relievo_nodes_image::srgb::eotf))
            .collect()
    }

    /// The colours in layer order as 8-bit sRGB codes (rounded).
    #[must_use]
    pub fn to_u8(&self) -> Vec<[u8; 3]> {
        self.colors
            .iter()
            .map(|c| c.map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u8))
            .collect()
    }
}

impl Value for Palette {
    const TYPE_NAME: &'static str = "Palette";
    const ENCODING_VERSION: u32 = 2;
    /// Colours as a flat `f32` list (r, g, b per layer, background first), then
    /// `rms_outside` and `hull_volume`.
    fn encode(&self, w: &mut Writer) {
        let flat: Vec<f32> = self.colors.iter().flatten().copied().collect();
        w.f32s(&flat);
        w.f32(self.rms_outside);
        w.f32(self.hull_volume);
    }
    fn decode(r: &mut Reader<'_>) -> Result<Self, DecodeError> {
        let flat = r.f32s()?;
        if flat.len() % 3 != 0 {
            return Err(DecodeError::new("palette colours are not RGB triples"));
        }
        let colors = flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        let rms_outside = r.f32()?;
        let hull_volume = r.f32()?;
        Ok(Palette {
            colors,
            rms_outside,
            hull_volume,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use relievo_value::{AnyValue, ValueType, decode_stream};

    fn sample() -> Palette {
        Palette {
            colors: vec![[1.0, 1.0, 1.0], [0.0, 0.5, 1.0]],
            rms_outside: 0.001,
            hull_volume: 0.0,
        }
    }

    #[test]
    fn encoding_round_trips() {
        let p = sample();
        let v = AnyValue::new(p.clone());
        let back = decode_stream(&ValueType::of::<Palette>(), &v.to_stream()).unwrap();
        assert_eq!(back.downcast_ref::<Palette>(), Some(&p));
    }

    #[test]
    fn background_is_the_first_colour() {
        let p = sample();
        assert_eq!(p.background(), [1.0; 3]);
        assert_eq!(p.colors()[1], [0.0, 0.5, 1.0]);
        assert_eq!(p.to_u8(), [[255; 3], [0, 128, 255]]);
        assert!((p.linear()[1][1] - 0.214_041).abs() < 1e-5);
    }

    #[test]
    fn ragged_colour_bytes_are_rejected() {
        let mut w = Writer::new();
        w.f32s(&[0.0, 1.0]);
        w.f32(0.0);
        w.f32(0.0);
        let mut s = relievo_value::stream_header(Palette::TYPE_NAME, Palette::ENCODING_VERSION);
        s.extend_from_slice(&w.into_bytes());
        assert!(decode_stream(&ValueType::of::<Palette>(), &s).is_err());
    }
}
