//! Inference: a painting of any size → its stroke edge probability map.

use burn::module::Module;
use burn::store::ModuleRecord;
use burn::tensor::{Bytes, Device, Tensor, TensorData};
use serde::{Deserialize, Serialize};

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
}
