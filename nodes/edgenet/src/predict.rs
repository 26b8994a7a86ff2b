//! Inference: a painting of any size → its stroke edge probability map.

use burn::module::Module;
use burn::store::ModuleRecord;
use burn::tensor::{Bytes, Device, Tensor, TensorData};
use serde::{Deserialize, Serialize};

use relievo_nodes_image::srgb::oetf;
use relievo_types::Image;

use crate::EdgeNetError;
use crate::net::{Generator, NetConfig};

/// A trained generator with its configuration, on the plain (no autodiff) CPU device.
#[derive(Debug)]
pub struct EdgeNet {
    /// The network sizes the weights are for.
    pub config: NetConfig,
    generator: Generator,
    device: Device,
}

/// The JSON sidecar of a weights file: the network sizes (and, for the record, how they were
/// trained).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct WeightsInfo {
    /// The network sizes.
    pub net: NetConfig,
    /// Free-form training record (command, data seed, steps, validation figures).
    #[serde(default)]
    pub training: serde_json::Value,
}

impl EdgeNet {
    /// Wraps a generator (e.g. [`crate::Trainer::generator`]).
    #[must_use]
    pub fn from_generator(config: NetConfig, generator: Generator) -> Self {
        let device = Device::flex();
        Self {
            config,
            generator: generator.to_device(&device).valid(),
            device,
        }
    }

    /// Loads weights written by [`crate::Trainer::save_generator`] (burnpack bytes) for the
    /// networks `config` describes.
    ///
    /// # Errors
    /// [`EdgeNetError::Config`] for a bad configuration; [`EdgeNetError::Weights`] when the
    /// bytes are not a generator of that configuration.
    pub fn from_bytes(config: NetConfig, bytes: &[u8]) -> Result<Self, EdgeNetError> {
        config.validate().map_err(EdgeNetError::Config)?;
        let record = ModuleRecord::from_bytes(Bytes::from_bytes_vec(bytes.to_vec()))
            .map_err(|e| EdgeNetError::Weights(e.to_string()))?
            .cast_to_module_dtype();
        let device = Device::flex();
        let generator = Generator::new(&config, &device);
        let generator = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            generator.load_record(record)
        }))
        .map_err(|_| EdgeNetError::Weights("the weights do not fit the network sizes".into()))?;
        Ok(Self {
            config,
            generator: generator.valid(),
            device,
        })
    }

    /// The stroke edge probability of every pixel: `(G(x) + 1) / 2` for the painting `x`
    /// given as interleaved sRGB-encoded RGB in `[0, 1]`, `width·height·3` values. The input
    /// is padded by reflection to a multiple of `2^levels` and the output cropped back.
    ///
    /// # Errors
    /// [`EdgeNetError::Config`] when the sizes do not match or the image is empty.
    pub fn predict(
        &self,
        srgb: &[f32],
        width: usize,
        height: usize,
    ) -> Result<Vec<f32>, EdgeNetError> {
        if width == 0 || height == 0 || srgb.len() != width * height * 3 {
            return Err(EdgeNetError::Config(format!(
                "expected {width}x{height} RGB samples ({}), got {}",
                width * height * 3,
                srgb.len()
            )));
        }
        let m = self.config.multiple();
        let pw = width.div_ceil(m) * m;
        let ph = height.div_ceil(m) * m;
        let mut planar = vec![0.0f32; 3 * pw * ph];
        for y in 0..ph {
            let sy = reflect(y, height);
            for x in 0..pw {
                let sx = reflect(x, width);
                let s = (sy * width + sx) * 3;
                for c in 0..3 {
                    planar[c * pw * ph + y * pw + x] = srgb[s + c].clamp(0.0, 1.0) * 2.0 - 1.0;
                }
            }
        }
        let x = Tensor::<4>::from_data(TensorData::new(planar, [1, 3, ph, pw]), &self.device);
        let y: Vec<f32> = self
            .generator
            .forward(x)
            .into_data()
            .try_to_vec::<f32>()
            .map_err(|e| EdgeNetError::Weights(format!("{e:?}")))?;
        let mut out = Vec::with_capacity(width * height);
        for row in 0..height {
            out.extend(
                y[row * pw..row * pw + width]
                    .iter()
                    .map(|&v| ((v + 1.0) * 0.5).clamp(0.0, 1.0)),
            );
        }
        Ok(out)
    }
}

/// The size a painting of `width × height` is seen at by the net for a working side of
/// `side` pixels: the longer side brought to `side`, the aspect kept (each side at least 1).
/// `side` of 0, or a painting whose longer side is not above it, keeps the painting's size.
#[must_use]
pub fn working_size(width: usize, height: usize, side: u32) -> (usize, usize) {
    let long = width.max(height);
    let side = side as usize;
    if side == 0 || long <= side {
        return (width, height);
    }
    let fit = |v: usize| ((v * side + long / 2) / long).max(1);
    (fit(width), fit(height))
}

impl EdgeNet {
    /// [`EdgeNet::predict`] of a linear-RGB painting (alpha, if any, ignored) seen at a
    /// working side of `side` pixels ([`working_size`]): a larger painting is reduced in
    /// linear light (tent filter, area-like), the net run at the working size, and its
    /// probability map enlarged back to the painting's size (bilinear). The net was trained
    /// on 256-pixel paintings: run at 512 px it sees brush texture at twice the scale it
    /// learned and marks it as edges. `side` of 0 runs the net at the painting's own size.
    ///
    /// # Errors
    /// [`EdgeNetError::Config`] for a painting of fewer than 3 channels or an empty one.
    pub fn predict_image(&self, painting: &Image, side: u32) -> Result<Image, EdgeNetError> {
        use relievo_nodes_image::resize::{Filter, resize};
        let (w, h, c) = (painting.width(), painting.height(), painting.channels());
        if c < 3 {
            return Err(EdgeNetError::Config(format!(
                "the edge net needs an RGB painting, got {c} channel(s)"
            )));
        }
        let (sw, sh) = working_size(w, h, side);
        let small;
        let seen = if (sw, sh) == (w, h) {
            painting
        } else {
            small = resize(painting, sw, sh, Filter::Triangle)
                .map_err(|e| EdgeNetError::Config(e.to_string()))?;
            &small
        };
        let sc = seen.channels();
        let mut srgb = Vec::with_capacity(sw * sh * 3);
        for px in seen.as_slice().chunks_exact(sc) {
            srgb.extend(px[..3].iter().map(|&v| oetf(v.clamp(0.0, 1.0))));
        }
        let prob = Image::from_vec(sw, sh, 1, self.predict(&srgb, sw, sh)?)
            .map_err(|e| EdgeNetError::Config(e.to_string()))?;
        if (sw, sh) == (w, h) {
            return Ok(prob);
        }
        resize(&prob, w, h, Filter::Triangle).map_err(|e| EdgeNetError::Config(e.to_string()))
    }
}

struct ToF16;
impl burn::module::ModuleMapper for ToF16 {
    fn map_float<const D: usize>(
        &mut self,
        param: burn::module::Param<Tensor<D>>,
    ) -> burn::module::Param<Tensor<D>> {
        param.map(|t| t.cast(burn::tensor::DType::F16))
    }
}

/// The generator with its float parameters cast to f16 (for storing).
pub(crate) fn to_f16(g: Generator) -> Generator {
    g.map(&mut ToF16)
}

/// Mirror index `i` into `0..n` (`n > 0`), without repeating the edge sample.
fn reflect(i: usize, n: usize) -> usize {
    if n == 1 {
        return 0;
    }
    let period = 2 * (n - 1);
    let k = i % period;
    if k < n { k } else { period - k }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reflection_stays_inside() {
        assert_eq!(
            (0..7).map(|i| reflect(i, 4)).collect::<Vec<_>>(),
            [0, 1, 2, 3, 2, 1, 0]
        );
        assert_eq!(reflect(5, 1), 0);
    }

    #[test]
    fn working_size_brings_the_longer_side_to_the_working_side() {
        assert_eq!(working_size(512, 512, 256), (256, 256));
        assert_eq!(working_size(512, 384, 256), (256, 192));
        assert_eq!(working_size(300, 1000, 256), (77, 256));
        assert_eq!(working_size(2000, 1, 256), (256, 1));
        // Not enlarged, and 0 keeps the size.
        assert_eq!(working_size(200, 100, 256), (200, 100));
        assert_eq!(working_size(256, 256, 256), (256, 256));
        assert_eq!(working_size(512, 512, 0), (512, 512));
    }

    #[test]
    fn a_painting_at_twice_the_working_side_gets_the_enlarged_map_of_its_reduction() {
        let net = crate::nodes::bundled().unwrap();
        // Flat paints in 8-pixel cells at 64 px; the same painting at 128 px (each pixel 2×2).
        let (w, h) = (64usize, 48usize);
        let paint = |x: usize, y: usize| {
            let k = (x / 8 + 3 * (y / 8)) % 5;
            [0.1 + 0.2 * k as f32, 0.8 - 0.15 * k as f32, 0.3]
        };
        let small: Vec<f32> = (0..w * h).flat_map(|i| paint(i % w, i / w)).collect();
        let big: Vec<f32> = (0..4 * w * h)
            .flat_map(|i| paint((i % (2 * w)) / 2, (i / (2 * w)) / 2))
            .collect();
        let small = Image::from_vec(w, h, 3, small).unwrap();
        let big = Image::from_vec(2 * w, 2 * h, 3, big).unwrap();
        let at_small = net.predict_image(&small, 0).unwrap();
        let at_big = net.predict_image(&big, 64).unwrap();
        assert_eq!(
            (at_big.width(), at_big.height(), at_big.channels()),
            (128, 96, 1)
        );
        // The reduction of the 2× painting is the painting, softened by a pixel at the cells'
        // boundaries (the tent filter's support): the enlarged map's 2×2 block means follow
        // the small painting's map, and its edges (above 0.5) lie where the small map's do.
        let b = at_big.as_slice();
        let (mut diff, mut both, mut either) = (0.0f32, 0usize, 0usize);
        for y in 0..h {
            for x in 0..w {
                let m = (b[2 * y * 128 + 2 * x]
                    + b[2 * y * 128 + 2 * x + 1]
                    + b[(2 * y + 1) * 128 + 2 * x]
                    + b[(2 * y + 1) * 128 + 2 * x + 1])
                    / 4.0;
                let v = at_small.as_slice()[y * w + x];
                diff += (m - v).abs();
                both += usize::from(m > 0.5 && v > 0.5);
                either += usize::from(m > 0.5 || v > 0.5);
            }
        }
        let mean = diff / (w * h) as f32;
        let iou = both as f32 / either.max(1) as f32;
        assert!(mean < 0.15 && iou > 0.8, "mean {mean}, edge IoU {iou}");
        // At the painting's own size (side 0 or a side not below it) it is the plain predict.
        let native = net.predict_image(&big, 0).unwrap();
        assert_eq!(native, net.predict_image(&big, 128).unwrap());
        assert!(
            net.predict_image(&Image::from_vec(4, 4, 1, vec![0.5; 16]).unwrap(), 0)
                .is_err()
        );
    }
}
