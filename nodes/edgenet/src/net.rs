//! The pix2pix networks of thesis §5.2 (Fig. 5.7): a U-Net generator `G` that maps a painting
//! to its stroke edges, and a 70×70 PatchGAN discriminator `D` that tells true edge maps from
//! `G`'s.
//!
//! Generator: `levels` encoder blocks of 4×4 stride-2 convolutions, `C_k` = Conv-BatchNorm-
//! LeakyReLU(0.2) (no BatchNorm in the first block, as pix2pix), with `k` doubling from
//! `base_filters` up to `8·base_filters` (the thesis's C64-C128-C256-C512-C512-…); the decoder
//! mirrors it with 4×4 stride-2 transposed convolutions, `CD_k` = ConvT-BatchNorm-Dropout(0.5)-
//! ReLU in the three innermost decoder blocks and `C_k` = ConvT-BatchNorm-ReLU elsewhere, each
//! block's output concatenated with the encoder feature map of the same size (the skips), and a
//! final ConvT to one channel with tanh. Edge maps are in `[-1, 1]` (−1 = no edge).
//!
//! Discriminator (70×70 PatchGAN): C64-C128-C256-C512 on the painting concatenated with an edge
//! map (the first three stride 2, the last stride 1, no BatchNorm in the first), then a 4×4
//! convolution to one logit per patch. `D` outputs logits; the sigmoid of Eq. 5.1 is in the loss.

use burn::module::Module;
use burn::nn::conv::{Conv2d, Conv2dConfig, ConvTranspose2d, ConvTranspose2dConfig};
use burn::nn::{BatchNorm, BatchNormConfig, Dropout, DropoutConfig, PaddingConfig2d};
use burn::tensor::activation::{leaky_relu, relu, tanh};
use burn::tensor::{Device, Tensor};
use serde::{Deserialize, Serialize};

/// Size of the networks.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct NetConfig {
    /// Encoder (and decoder) blocks of the U-Net; the input side must be a multiple of
    /// `2^levels` (inference pads to it). The thesis uses 8 with 256² inputs (1×1 bottleneck).
    pub levels: usize,
    /// Filters of the first encoder block; they double per block up to 8× this.
    pub base_filters: usize,
    /// Filters of the discriminator's first block (doubling to 8×).
    pub disc_filters: usize,
    /// Dropout probability in the three innermost decoder blocks (pix2pix's noise `z`).
    pub dropout: f64,
}

impl NetConfig {
    /// The thesis's networks (§5.2): 8 levels, 64 base filters, 64 discriminator filters.
    #[must_use]
    pub fn thesis() -> Self {
        Self {
            levels: 8,
            base_filters: 64,
            disc_filters: 64,
            dropout: 0.5,
        }
    }

    /// The CPU default: 6 levels of 16 base filters (about 1.8 M generator parameters), and a
    /// 16-filter discriminator; it trains to a useful edge model on 2 cores in about an hour.
    #[must_use]
    pub fn cpu() -> Self {
        Self {
            levels: 6,
            base_filters: 16,
            disc_filters: 16,
            dropout: 0.5,
        }
    }

    /// The multiple every input side must be.
    #[must_use]
    pub fn multiple(&self) -> usize {
        1 << self.levels
    }

    fn filters(&self, level: usize) -> usize {
        self.base_filters << level.min(3)
    }

    /// Checks the sizes.
    ///
    /// # Errors
    /// A message when a size is out of range.
    pub fn validate(&self) -> Result<(), String> {
        if !(2..=10).contains(&self.levels) {
            return Err(format!("levels must be 2 to 10, got {}", self.levels));
        }
        if self.base_filters == 0 || self.base_filters > 256 {
            return Err(format!(
                "base_filters must be 1 to 256, got {}",
                self.base_filters
            ));
        }
        if self.disc_filters == 0 || self.disc_filters > 256 {
            return Err(format!(
                "disc_filters must be 1 to 256, got {}",
                self.disc_filters
            ));
        }
        if !(0.0..1.0).contains(&self.dropout) {
            return Err(format!("dropout must be in [0, 1), got {}", self.dropout));
        }
        Ok(())
    }
}

/// One encoder block `C_k`: 4×4 stride-2 convolution, BatchNorm (not in the first block),
/// LeakyReLU 0.2 (applied before the next block's convolution, as in pix2pix).
#[derive(Module, Debug)]
struct Down {
    conv: Conv2d,
    norm: Option<BatchNorm>,
}

/// One decoder block: 4×4 stride-2 transposed convolution, BatchNorm, optional dropout
/// (`CD_k`), ReLU before it.
#[derive(Module, Debug)]
struct Up {
    conv: ConvTranspose2d,
    norm: Option<BatchNorm>,
    dropout: Option<Dropout>,
}

fn conv4(cin: usize, cout: usize, stride: usize, bias: bool, device: &Device) -> Conv2d {
    Conv2dConfig::new([cin, cout], [4, 4])
        .with_stride([stride, stride])
        .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
        .with_bias(bias)
        .with_initializer(burn::nn::Initializer::Normal {
            mean: 0.0,
            std: 0.02,
        })
        .init(device)
}

fn convt4(cin: usize, cout: usize, bias: bool, device: &Device) -> ConvTranspose2d {
    ConvTranspose2dConfig::new([cin, cout], [4, 4])
        .with_stride([2, 2])
        .with_padding([1, 1])
        .with_bias(bias)
        .with_initializer(burn::nn::Initializer::Normal {
            mean: 0.0,
            std: 0.02,
        })
        .init(device)
}

/// The U-Net generator `G`.
#[derive(Module, Debug)]
pub struct Generator {
    down: Vec<Down>,
    up: Vec<Up>,
}

impl Generator {
    /// A freshly initialised generator (weights N(0, 0.02), as pix2pix).
    ///
    /// # Panics
    /// If `config` fails [`NetConfig::validate`].
    #[must_use]
    pub fn new(config: &NetConfig, device: &Device) -> Self {
        config.validate().expect("invalid network configuration");
        let n = config.levels;
        let mut down = Vec::with_capacity(n);
        let mut cin = 3;
        for level in 0..n {
            let cout = config.filters(level);
            let first = level == 0;
            // The innermost block has no BatchNorm either (1×1 maps at the thesis size).
            let norm = !(first || level == n - 1);
            down.push(Down {
                conv: conv4(cin, cout, 2, !norm, device),
                norm: norm.then(|| BatchNormConfig::new(cout).init(device)),
            });
            cin = cout;
        }
        // up[0] is the outermost block (to 1 channel); up[n-1] the innermost.
        let mut up = Vec::with_capacity(n);
        for level in 0..n {
            let cout = if level == 0 {
                1
            } else {
                config.filters(level - 1)
            };
            let inner = config.filters(level);
            // The innermost block sees the bottleneck alone; the others the concatenation of
            // the block below and the encoder's skip.
            let cin = if level == n - 1 { inner } else { 2 * inner };
            let outermost = level == 0;
            let dropout = level + 3 >= n && !outermost && config.dropout > 0.0;
            up.push(Up {
                conv: convt4(cin, cout, outermost, device),
                norm: (!outermost).then(|| BatchNormConfig::new(cout).init(device)),
                dropout: dropout.then(|| DropoutConfig::new(config.dropout).init()),
            });
        }
        Self { down, up }
    }

    /// `G(x)`: `[batch, 3, h, w]` paintings in `[-1, 1]` to `[batch, 1, h, w]` edge maps in
    /// `[-1, 1]`; `h` and `w` must be multiples of `2^levels`.
    #[must_use]
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let n = self.down.len();
        let mut skips = Vec::with_capacity(n);
        let mut h = x;
        for (i, block) in self.down.iter().enumerate() {
            if i > 0 {
                h = leaky_relu(h, 0.2);
            }
            h = block.conv.forward(h);
            if let Some(norm) = &block.norm {
                h = norm.forward(h);
            }
            skips.push(h.clone());
        }
        let mut h = skips.pop().expect("at least one level");
        for level in (0..n).rev() {
            if level < n - 1 {
                let skip = skips.pop().expect("one skip per level");
                h = Tensor::cat(vec![h, skip], 1);
            }
            let block = &self.up[level];
            h = block.conv.forward(relu(h));
            if let Some(norm) = &block.norm {
                h = norm.forward(h);
            }
            if let Some(dropout) = &block.dropout {
                h = dropout.forward(h);
            }
        }
        tanh(h)
    }
}

/// The 70×70 PatchGAN discriminator `D`.
#[derive(Module, Debug)]
pub struct Discriminator {
    blocks: Vec<Down>,
    out: Conv2d,
}

impl Discriminator {
    /// A freshly initialised discriminator.
    ///
    /// # Panics
    /// If `config` fails [`NetConfig::validate`].
    #[must_use]
    pub fn new(config: &NetConfig, device: &Device) -> Self {
        config.validate().expect("invalid network configuration");
        let f = config.disc_filters;
        let widths = [f, 2 * f, 4 * f, 8 * f];
        let mut blocks = Vec::with_capacity(4);
        let mut cin = 4;
        for (i, &cout) in widths.iter().enumerate() {
            let stride = if i < 3 { 2 } else { 1 };
            let norm = i > 0;
            blocks.push(Down {
                conv: conv4(cin, cout, stride, !norm, device),
                norm: norm.then(|| BatchNormConfig::new(cout).init(device)),
            });
            cin = cout;
        }
        Self {
            blocks,
            out: conv4(cin, 1, 1, true, device),
        }
    }

    /// `D(x, y)`: one logit per 70×70 patch for painting `x` (`[b, 3, h, w]`) and edge map `y`
    /// (`[b, 1, h, w]`).
    #[must_use]
    pub fn forward(&self, x: Tensor<4>, y: Tensor<4>) -> Tensor<4> {
        let mut h = Tensor::cat(vec![x, y], 1);
        for block in &self.blocks {
            h = block.conv.forward(h);
            if let Some(norm) = &block.norm {
                h = norm.forward(h);
            }
            h = leaky_relu(h, 0.2);
        }
        self.out.forward(h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::Distribution;

    #[test]
    fn generator_keeps_the_size_and_range() {
        let device = Device::flex();
        let cfg = NetConfig {
            levels: 4,
            base_filters: 4,
            disc_filters: 4,
            dropout: 0.5,
        };
        let g = Generator::new(&cfg, &device);
        let x = Tensor::<4>::random([2, 3, 32, 48], Distribution::Uniform(-1.0, 1.0), &device);
        let y = g.forward(x);
        assert_eq!(y.dims(), [2, 1, 32, 48]);
        let v: Vec<f32> = y.into_data().try_to_vec::<f32>().unwrap();
        assert!(v.iter().all(|&t| (-1.0..=1.0).contains(&t)));
    }

    #[test]
    fn discriminator_gives_one_logit_per_patch() {
        let device = Device::flex();
        let cfg = NetConfig {
            levels: 4,
            base_filters: 4,
            disc_filters: 4,
            dropout: 0.5,
        };
        let d = Discriminator::new(&cfg, &device);
        let x = Tensor::<4>::zeros([1, 3, 64, 64], &device);
        let y = Tensor::<4>::zeros([1, 1, 64, 64], &device);
        // 64 → 32 → 16 → 8 (stride 2) → 7 → 6 (4×4, stride 1, padding 1).
        assert_eq!(d.forward(x, y).dims(), [1, 1, 6, 6]);
    }

    #[test]
    fn cpu_generator_has_about_1_8_m_parameters() {
        let device = Device::flex();
        let g = Generator::new(&NetConfig::cpu(), &device);
        // By hand from the layer sizes: 1 829 681 weights, biases and BatchNorm γ/β, plus the
        // running mean and variance of the 720 BatchNorm channels.
        assert_eq!(g.num_params(), 1_829_681 + 2 * 720);
    }
}
