//! [`Regions`]: the extremal regions found on an image or on the layers of a painting, as a
//! cacheable graph value.

use relievo_value::{DecodeError, Reader, Value, Writer};

/// One extremal region as a region detector finds it (the output of LStroke's MSER,
/// `relievo_nodes_strokes::mser`), before it is wrapped into [`Regions`].
#[derive(Clone, Debug, PartialEq)]
pub struct Region {
    /// Row-major pixel indices `y * width + x`, sorted ascending.
    pub pixels: Vec<u32>,
    /// Threshold grey level: the region is the connected set of pixels with `I ≤ level`
    /// (dark) or `I ≥ level` (bright).
    pub level: u8,
    /// Stability value (OpenCV's variation for MSER, Eq. 4.11's γ for the modified MSER).
    pub variation: f32,
    /// True for a bright-on-dark region.
    pub bright: bool,
}

/// "Not from a layer" in [`RegionEntry::layer`].
pub const NO_LAYER: u32 = u32::MAX;

/// One region of a [`Regions`] value.
#[derive(Clone, Debug, PartialEq)]
pub struct RegionEntry {
    /// Row-major pixel indices `y * width + x`, sorted ascending, no duplicates.
    pub pixels: Vec<u32>,
    /// Index of the layer the region was found on, or [`NO_LAYER`].
    pub layer: u32,
    /// Its stability value (OpenCV variation, or Eq. 4.11's γ); lower is more stable.
    pub stability: f32,
}

/// Regions over an image of `width × height` pixels.
///
/// Encoding (version 1, little-endian): `width u32, height u32, count u64`, then per region
/// `layer u32, stability f32, pixels (u64 length + u32 each)`.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Regions {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// The regions, in the order they were found.
    pub regions: Vec<RegionEntry>,
}

impl Regions {
    /// Wraps [`Region`]s found on layer `layer` (or [`NO_LAYER`]).
    #[must_use]
    pub fn from_regions(width: u32, height: u32, layer: u32, found: Vec<Region>) -> Self {
        Regions {
            width,
            height,
            regions: found
                .into_iter()
                .map(|r| RegionEntry {
                    pixels: r.pixels,
                    layer,
                    stability: r.variation,
                })
                .collect(),
        }
    }
}

impl Value for Regions {
    const TYPE_NAME: &'static str = "Regions";
    const ENCODING_VERSION: u32 = 1;
    fn encode(&self, w: &mut Writer) {
        w.u32(self.width);
        w.u32(self.height);
        w.len(self.regions.len());
        for r in &self.regions {
            w.u32(r.layer);
            w.f32(r.stability);
            w.u32s(&r.pixels);
        }
    }
    fn decode(r: &mut Reader<'_>) -> Result<Self, DecodeError> {
        let width = r.u32()?;
        let height = r.u32()?;
        let n = r.len(16)?;
        let total = u64::from(width) * u64::from(height);
        let mut regions = Vec::with_capacity(n);
        for _ in 0..n {
            let layer = r.u32()?;
            let stability = r.f32()?;
            let pixels = r.u32s()?;
            if pixels.windows(2).any(|p| p[0] >= p[1])
                || pixels.last().is_some_and(|&p| u64::from(p) >= total)
            {
                return Err(DecodeError::new(
                    "region pixels are not sorted, unique indices inside the image",
                ));
            }
            regions.push(RegionEntry {
                pixels,
                layer,
                stability,
            });
        }
        Ok(Regions {
            width,
            height,
            regions,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use relievo_value::AnyValue;

    fn sample() -> Regions {
        Regions {
            width: 7,
            height: 5,
            regions: vec![
                RegionEntry {
                    pixels: vec![0, 1, 8, 34],
                    layer: 2,
                    stability: 0.125,
                },
                RegionEntry {
                    pixels: vec![],
                    layer: NO_LAYER,
                    stability: -0.5,
                },
            ],
        }
    }

    fn encode(v: &Regions) -> Vec<u8> {
        let mut w = Writer::new();
        v.encode(&mut w);
        w.into_bytes()
    }

    #[test]
    fn round_trip() {
        for v in [sample(), Regions::default()] {
            let bytes = encode(&v);
            let mut r = Reader::new(&bytes);
            assert_eq!(Regions::decode(&mut r).unwrap(), v);
            r.finish().unwrap();
            // Through the type-erased path the store uses, with a stable hash.
            let a = AnyValue::new(v.clone());
            assert_eq!(a.content_hash(), AnyValue::new(v).content_hash());
        }
    }

    #[test]
    fn rejects_bad_bytes() {
        let bytes = encode(&sample());
        for cut in 0..bytes.len() {
            assert!(Regions::decode(&mut Reader::new(&bytes[..cut])).is_err());
        }
        let mut bad = sample();
        bad.regions[0].pixels = vec![3, 2];
        assert!(Regions::decode(&mut Reader::new(&encode(&bad))).is_err());
        bad.regions[0].pixels = vec![35];
        assert!(Regions::decode(&mut Reader::new(&encode(&bad))).is_err());
    }

    #[test]
    fn from_regions_keeps_pixels_and_stability() {
        let r = Regions::from_regions(
            4,
            4,
            1,
            vec![Region {
                pixels: vec![5, 6],
                level: 9,
                variation: 0.25,
                bright: true,
            }],
        );
        assert_eq!(r.regions[0].pixels, vec![5, 6]);
        assert_eq!((r.regions[0].layer, r.regions[0].stability), (1, 0.25));
    }
}
