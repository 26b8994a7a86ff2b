//! Training the edge net (thesis §5.2, Eq. 5.1–5.4): pix2pix's conditional GAN with an L1 term.
//!
//! Per step, on a batch of paintings `x` and true edge maps `y` (random crops, random
//! horizontal mirroring as in the thesis):
//!
//! - `D` step: minimise `½·[BCE(D(x, y), 1) + BCE(D(x, G(x)), 0)]` (Eq. 5.1, 5.3);
//! - `G` step: minimise `BCE(D(x, G(x)), 1) + λ·‖y − G(x)‖₁` (Eq. 5.2, 5.4; the usual
//!   non-saturating form of the generator's side of Eq. 5.1), λ = 100;
//!
//! both with Adam (lr 2·10⁻⁴, β₁ = 0.5, β₂ = 0.999). Every random choice (initial weights,
//! crops, mirroring, order, dropout) derives from the seed.

use std::fs;
use std::path::{Path, PathBuf};

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::store::ModuleRecord;
use burn::tensor::activation::softplus;
use burn::tensor::{Device, Tensor, TensorData};
use serde::{Deserialize, Serialize};

use crate::EdgeNetError;
use crate::net::{Discriminator, Generator, NetConfig};

/// Training hyper-parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainConfig {
    /// The networks.
    pub net: NetConfig,
    /// Side of the square training crops (a multiple of `2^levels`).
    pub crop: usize,
    /// Paintings per step (the thesis: 1).
    pub batch: usize,
    /// Adam learning rate (pix2pix: 2·10⁻⁴).
    pub lr: f64,
    /// Adam β₁ (pix2pix: 0.5).
    pub beta1: f32,
    /// λ of Eq. 5.4 (100).
    pub lambda_l1: f32,
    /// Class-balanced L1: edge and non-edge pixels each carry half the L1 term of a batch
    /// (per-pixel weights `0.5/p` on edges and `0.5/(1 − p)` elsewhere, `p` the batch's edge
    /// share). With the plain L1 of Eq. 5.2 the L1 optimum of a pixel is its median, and with
    /// edges on about a quarter of the pixels the generator collapsed to "no edge anywhere"
    /// (validation F-score 0 after 1000 steps, measured); balancing is the standard remedy
    /// for sparse edge targets (HED). `false` is Eq. 5.2 as printed.
    #[serde(default)]
    pub balanced_l1: bool,
    /// Seed of every random choice.
    pub seed: u64,
}

impl TrainConfig {
    /// The thesis's setting: full-size nets, 256² crops (the thesis trains on 256² images),
    /// batch 1.
    #[must_use]
    pub fn thesis(seed: u64) -> Self {
        Self {
            net: NetConfig::thesis(),
            crop: 256,
            batch: 1,
            lr: 2e-4,
            beta1: 0.5,
            lambda_l1: 100.0,
            balanced_l1: true,
            seed,
        }
    }
    /// The CPU default: [`NetConfig::cpu`], 128² crops, batch 4 (the same pixels per step as
    /// one 256² painting: more, cheaper updates for the same compute; edges are local).
    #[must_use]
    pub fn cpu(seed: u64) -> Self {
        Self {
            net: NetConfig::cpu(),
            crop: 128,
            batch: 4,
            lr: 2e-4,
            beta1: 0.5,
            lambda_l1: 100.0,
            balanced_l1: true,
            seed,
        }
    }

    /// Checks the sizes.
    ///
    /// # Errors
    /// [`EdgeNetError::Config`] naming the bad value.
    pub fn validate(&self) -> Result<(), EdgeNetError> {
        self.net.validate().map_err(EdgeNetError::Config)?;
        if self.crop == 0 || !self.crop.is_multiple_of(self.net.multiple()) {
            return Err(EdgeNetError::Config(format!(
                "crop must be a positive multiple of 2^levels = {}, got {}",
                self.net.multiple(),
                self.crop
            )));
        }
        if self.batch == 0 {
            return Err(EdgeNetError::Config("batch must be at least 1".into()));
        }
        if !(self.lr > 0.0 && self.lr.is_finite()) {
            return Err(EdgeNetError::Config(format!(
                "lr must be positive, got {}",
                self.lr
            )));
        }
        Ok(())
    }
}

/// One training pair: a painting and its stroke edge map, stored compactly (8-bit codes and
/// flags: thousands of pairs fit in memory) and fed to the nets in `[-1, 1]`.
#[derive(Clone, Debug)]
pub struct Pair {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Planar RGB (`3·w·h`), 8-bit sRGB codes (the net sees `code / 255 · 2 − 1`).
    pub painting: Vec<u8>,
    /// `w·h` flags, `true` on stroke edges (the net's target is 1 there, −1 elsewhere).
    pub edges: Vec<bool>,
}

impl Pair {
    /// The painting as interleaved sRGB in `[0, 1]` (what [`crate::EdgeNet::predict`]
    /// takes).
    #[must_use]
    pub fn interleaved(&self) -> Vec<f32> {
        let n = self.width * self.height;
        (0..3 * n)
            .map(|i| f32::from(self.painting[(i % 3) * n + i / 3]) / 255.0)
            .collect()
    }
}

/// A small deterministic generator (SplitMix64) for crops, mirroring and order.
#[derive(Clone, Debug)]
pub struct SplitMix(pub u64);
impl SplitMix {
    /// Seeded.
    #[must_use]
    pub fn new(seed: u64) -> Self {
        Self(seed ^ 0x5EED_ED6E_0000_0001)
    }
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        relievo_nodes_image::raster::rng::splitmix64(&mut self.0)
    }
    /// Uniform in `0..n` (`n > 0`).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// The losses of one step.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
pub struct Losses {
    /// Discriminator loss (BCE, averaged over real and fake).
    pub d: f32,
    /// Generator adversarial term.
    pub g_gan: f32,
    /// Generator L1 term, before λ.
    pub g_l1: f32,
}

/// What a checkpoint folder holds besides the weights.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TrainState {
    /// The configuration the run started with.
    pub config: TrainConfig,
    /// Steps done.
    pub step: u64,
    /// Epochs done (full passes over the training pairs).
    pub epoch: u64,
    /// Position inside the current epoch.
    pub cursor: usize,
    /// Validation records so far, one JSON object each.
    pub history: Vec<serde_json::Value>,
    /// State of the crop/mirror random stream, so a resumed run draws what the uninterrupted
    /// run would have.
    #[serde(default)]
    pub rng: u64,
}

/// Generator, discriminator and their optimisers, on an autodiff device.
///
/// burn's random generator is per process, so two trainers stepping at the same time in one
/// process draw from one stream: each is then still a valid run, but not a reproducible one.
pub struct Trainer {
    /// The training state.
    pub state: TrainState,
    g: Generator,
    d: Discriminator,
    opt_g: ModuleOptimizer,
    opt_d: ModuleOptimizer,
    device: Device,
    rng: SplitMix,
    order: Vec<usize>,
}

fn adam(config: &TrainConfig) -> ModuleOptimizer {
    AdamConfig::new()
        .with_beta_1(config.beta1)
        .with_beta_2(0.999)
        .with_epsilon(1e-8)
        .init()
}

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), EdgeNetError> {
    let tmp = path.with_extension("tmp");
    fs::write(&tmp, bytes).map_err(|e| EdgeNetError::io(&tmp, e))?;
    fs::rename(&tmp, path).map_err(|e| EdgeNetError::io(path, e))
}

fn save_record(record: ModuleRecord, path: &Path) -> Result<(), EdgeNetError> {
    let tmp = path.with_extension("tmp");
    record
        .save(&tmp)
        .map_err(|e| EdgeNetError::Record(path.to_owned(), e.to_string()))?;
    fs::rename(&tmp, path).map_err(|e| EdgeNetError::io(path, e))
}

fn load_record(path: &Path) -> Result<ModuleRecord, EdgeNetError> {
    ModuleRecord::load(path).map_err(|e| EdgeNetError::Record(path.to_owned(), e.to_string()))
}

impl Trainer {
    /// A fresh run.
    ///
    /// # Errors
    /// [`EdgeNetError::Config`] for a bad configuration.
    pub fn new(config: TrainConfig) -> Result<Self, EdgeNetError> {
        config.validate()?;
        let device = Device::flex().autodiff();
        device.seed(config.seed);
        // burn initialises parameters lazily, on first use, from the process's generator:
        // materialise them now, in traversal order, right after seeding, so the initial
        // weights depend on the seed alone.
        let g = Generator::new(&config.net, &device);
        let g = g.clone().load_record(g.into_record());
        let d = Discriminator::new(&config.net, &device);
        let d = d.clone().load_record(d.into_record());
        let (opt_g, opt_d) = (adam(&config), adam(&config));
        let rng = SplitMix::new(config.seed);
        Ok(Self {
            state: TrainState {
                config,
                step: 0,
                epoch: 0,
                cursor: 0,
                history: Vec::new(),
                rng: 0,
            },
            g,
            d,
            opt_g,
            opt_d,
            device,
            rng,
            order: Vec::new(),
        })
    }

    /// Resumes from a checkpoint folder written by [`Trainer::save`].
    ///
    /// # Errors
    /// [`EdgeNetError::Io`] / [`EdgeNetError::Record`] for missing or corrupt files.
    pub fn resume(dir: &Path) -> Result<Self, EdgeNetError> {
        let state_path = dir.join("state.json");
        let text = fs::read_to_string(&state_path).map_err(|e| EdgeNetError::io(&state_path, e))?;
        let state: TrainState = serde_json::from_str(&text)
            .map_err(|e| EdgeNetError::Record(state_path.clone(), e.to_string()))?;
        let mut t = Self::new(state.config.clone())?;
        t.g = t.g.load_record(load_record(&dir.join("generator.bpk"))?);
        t.d =
            t.d.load_record(load_record(&dir.join("discriminator.bpk"))?);
        t.opt_g = adam(&state.config)
            .load(dir.join("opt_g.bpk"))
            .map_err(|e| EdgeNetError::Record(dir.join("opt_g.bpk"), e.to_string()))?;
        t.opt_d = adam(&state.config)
            .load(dir.join("opt_d.bpk"))
            .map_err(|e| EdgeNetError::Record(dir.join("opt_d.bpk"), e.to_string()))?;
        t.rng = SplitMix(state.rng);
        t.state = state;
        Ok(t)
    }

    /// Writes the weights, optimiser states and [`TrainState`] to `dir` (each file replaced
    /// atomically, `state.json` last, so a killed run leaves the previous checkpoint usable).
    ///
    /// # Errors
    /// [`EdgeNetError::Io`] / [`EdgeNetError::Record`].
    pub fn save(&self, dir: &Path) -> Result<(), EdgeNetError> {
        fs::create_dir_all(dir).map_err(|e| EdgeNetError::io(dir, e))?;
        save_record(self.g.clone().into_record(), &dir.join("generator.bpk"))?;
        save_record(self.d.clone().into_record(), &dir.join("discriminator.bpk"))?;
        for (opt, name) in [(&self.opt_g, "opt_g.bpk"), (&self.opt_d, "opt_d.bpk")] {
            let path = dir.join(name);
            let tmp = path.with_extension("tmp");
            opt.save(&tmp)
                .map_err(|e| EdgeNetError::Record(path.clone(), e.to_string()))?;
            fs::rename(&tmp, &path).map_err(|e| EdgeNetError::io(&path, e))?;
        }
        let mut state = self.state.clone();
        state.rng = self.rng.0;
        let json = serde_json::to_vec_pretty(&state).expect("state serialises");
        write_atomic(&dir.join("state.json"), &json)
    }

    /// Starts the generator from trained weights (a `.bpk` of
    /// [`Trainer::save_generator`], f16 or f32) instead of random ones: fine-tuning. The
    /// discriminator and the optimisers start fresh.
    ///
    /// # Errors
    /// [`EdgeNetError::Weights`] when the bytes are not a generator of this configuration.
    pub fn init_generator(&mut self, bytes: &[u8]) -> Result<(), EdgeNetError> {
        let record = ModuleRecord::from_bytes(burn::tensor::Bytes::from_bytes_vec(bytes.to_vec()))
            .map_err(|e| EdgeNetError::Weights(e.to_string()))?
            .cast_to_module_dtype();
        let g = self.g.clone();
        self.g = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| g.load_record(record)))
            .map_err(|_| {
            EdgeNetError::Weights("the weights do not fit the network sizes".into())
        })?;
        Ok(())
    }

    /// Whether the next step starts a new epoch (every pair of the current one was used).
    #[must_use]
    pub fn at_epoch_end(&self, pairs: usize) -> bool {
        self.state.cursor >= pairs
    }

    /// The generator without autodiff, in inference mode (BatchNorm running statistics, no
    /// dropout).
    #[must_use]
    pub fn generator(&self) -> Generator {
        self.g.valid()
    }

    /// One optimisation step on a batch drawn from `pairs` (in a seeded shuffled order, epoch
    /// after epoch).
    ///
    /// # Panics
    /// If `pairs` is empty or a pair is smaller than the crop.
    pub fn step(&mut self, pairs: &[Pair]) -> Losses {
        assert!(!pairs.is_empty(), "no training pairs");
        let c = self.state.config.crop;
        let b = self.state.config.batch;
        let mut xs = Vec::with_capacity(b * 3 * c * c);
        let mut ys = Vec::with_capacity(b * c * c);
        for _ in 0..b {
            if self.state.cursor >= pairs.len() {
                self.state.epoch += 1;
                self.state.cursor = 0;
                self.order.clear();
            }
            if self.order.len() != pairs.len() {
                // A data set that grew between epochs starts a fresh order; after a resume
                // (no order yet) the epoch's order is re-derived and the cursor kept.
                if !self.order.is_empty() {
                    self.state.cursor = 0;
                }
                let mut order: Vec<usize> = (0..pairs.len()).collect();
                let mut r = SplitMix::new(self.state.config.seed ^ (self.state.epoch + 1));
                for i in (1..order.len()).rev() {
                    order.swap(i, r.below(i + 1));
                }
                self.order = order;
            }
            let p = &pairs[self.order[self.state.cursor]];
            self.state.cursor += 1;
            assert!(p.width >= c && p.height >= c, "pair smaller than the crop");
            let x0 = self.rng.below(p.width - c + 1);
            let y0 = self.rng.below(p.height - c + 1);
            let mirror = self.rng.next_u64() & 1 == 1;
            crop_into(p, x0, y0, c, mirror, &mut xs, &mut ys);
        }
        // Dropout draws from the device's generator: reseeded per step, so a resumed run
        // continues exactly.
        self.device
            .seed(self.state.config.seed ^ self.state.step.wrapping_mul(0x2545_F491_4F6C_DD1D));
        let ys_edge_share = ys.iter().filter(|&&v| v > 0.0).count() as f32 / ys.len() as f32;
        let x = Tensor::<4>::from_data(TensorData::new(xs, [b, 3, c, c]), &self.device);
        let y = Tensor::<4>::from_data(TensorData::new(ys, [b, 1, c, c]), &self.device);
        let lr = self.state.config.lr;

        let fake = self.g.forward(x.clone());
        // D step: real → 1, fake → 0. BCE with logits: −log σ(l) = softplus(−l),
        // −log(1 − σ(l)) = softplus(l).
        let real_logits = self.d.forward(x.clone(), y.clone());
        let fake_logits = self.d.forward(x.clone(), fake.clone().detach());
        let loss_d = (softplus(real_logits.neg(), 1.0).mean() + softplus(fake_logits, 1.0).mean())
            .mul_scalar(0.5);
        let d_value = scalar(&loss_d);
        let grads = GradientsParams::from_grads(loss_d.backward(), &self.d);
        self.d = self.opt_d.step(lr, self.d.clone(), grads);

        // G step: fool the updated D, stay near the truth in L1.
        let gan = softplus(self.d.forward(x, fake.clone()).neg(), 1.0).mean();
        let l1 = if self.state.config.balanced_l1 {
            let share = ys_edge_share.clamp(1e-3, 1.0 - 1e-3);
            // Per-pixel weights: 0.5/p on edges (y = 1), 0.5/(1 − p) elsewhere (y = −1).
            let (we, wn) = (0.5 / share, 0.5 / (1.0 - share));
            let weight = y
                .clone()
                .mul_scalar(0.5 * (we - wn))
                .add_scalar(0.5 * (we + wn));
            ((fake - y).abs() * weight).mean()
        } else {
            (fake - y).abs().mean()
        };
        let (g_gan, g_l1) = (scalar(&gan), scalar(&l1));
        let loss_g = gan + l1.mul_scalar(self.state.config.lambda_l1);
        let grads = GradientsParams::from_grads(loss_g.backward(), &self.g);
        self.g = self.opt_g.step(lr, self.g.clone(), grads);
        self.state.step += 1;
        Losses {
            d: d_value,
            g_gan,
            g_l1,
        }
    }
}

fn scalar(t: &Tensor<1>) -> f32 {
    t.clone()
        .into_data()
        .try_to_vec::<f32>()
        .expect("f32 tensor")[0]
}

fn crop_into(
    p: &Pair,
    x0: usize,
    y0: usize,
    c: usize,
    mirror: bool,
    xs: &mut Vec<f32>,
    ys: &mut Vec<f32>,
) {
    let (w, h) = (p.width, p.height);
    for ch in 0..3 {
        let plane = &p.painting[ch * w * h..(ch + 1) * w * h];
        for y in y0..y0 + c {
            for i in 0..c {
                let x = if mirror { x0 + c - 1 - i } else { x0 + i };
                xs.push(f32::from(plane[y * w + x]) / 255.0 * 2.0 - 1.0);
            }
        }
    }
    for y in y0..y0 + c {
        for i in 0..c {
            let x = if mirror { x0 + c - 1 - i } else { x0 + i };
            ys.push(if p.edges[y * w + x] { 1.0 } else { -1.0 });
        }
    }
}

/// Loads the training pairs of a `relievo synth` folder: every folder under it holding
/// `painting.png` and `edges.png` ([`sample_dirs`]), in path order.
///
/// # Errors
/// [`EdgeNetError::Io`] / [`EdgeNetError::Image`] naming the file; [`EdgeNetError::Config`]
/// when there is no sample.
pub fn load_pairs(dir: &Path) -> Result<Vec<Pair>, EdgeNetError> {
    let dirs = sample_dirs(dir)?;
    if dirs.is_empty() {
        return Err(EdgeNetError::Config(format!(
            "{}: no sample folders with painting.png and edges.png (make some with `relievo synth`)",
            dir.display()
        )));
    }
    use rayon::prelude::*;
    dirs.par_iter().map(|d| load_pair(d)).collect()
}

/// The sample folders under `dir`: every folder holding `painting.png` and `edges.png`, at
/// any depth (so a folder of data sets of several kinds is one data set), sorted by path.
///
/// # Errors
/// [`EdgeNetError::Io`] when `dir` cannot be read.
pub fn sample_dirs(dir: &Path) -> Result<Vec<PathBuf>, EdgeNetError> {
    sample_dirs_holding(dir, &["painting.png", "edges.png"])
}

/// The folders under `dir` (any depth, hidden ones skipped) that hold every file of `files`,
/// sorted by path; a matching folder is not searched further.
///
/// # Errors
/// [`EdgeNetError::Io`] when a folder cannot be read.
pub fn sample_dirs_holding(dir: &Path, files: &[&str]) -> Result<Vec<PathBuf>, EdgeNetError> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_owned()];
    while let Some(d) = stack.pop() {
        if files.iter().all(|f| d.join(f).is_file()) {
            out.push(d);
            continue;
        }
        let entries = fs::read_dir(&d).map_err(|e| EdgeNetError::io(&d, e))?;
        for e in entries.filter_map(Result::ok) {
            let p = e.path();
            let hidden = p
                .file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with('.'));
            if p.is_dir() && !hidden {
                stack.push(p);
            }
        }
    }
    out.sort();
    Ok(out)
}

/// Loads one sample folder's `painting.png` and `edges.png`.
///
/// # Errors
/// As [`load_pairs`]; also when the two images differ in size.
pub fn load_pair(dir: &Path) -> Result<Pair, EdgeNetError> {
    use relievo_nodes_image::io::{ChannelMode, DecodeOptions, load};
    let opts = DecodeOptions {
        linearize: false,
        channels: ChannelMode::Rgb,
        ..DecodeOptions::default()
    };
    let pp = dir.join("painting.png");
    let painting = load(&pp, &opts).map_err(|e| EdgeNetError::Image(e.to_string()))?;
    let gray = DecodeOptions {
        linearize: false,
        channels: ChannelMode::Gray,
        ..DecodeOptions::default()
    };
    let ep = dir.join("edges.png");
    let edges = load(&ep, &gray).map_err(|e| EdgeNetError::Image(e.to_string()))?;
    if (painting.width(), painting.height()) != (edges.width(), edges.height()) {
        return Err(EdgeNetError::Config(format!(
            "{}: painting and edges differ in size",
            dir.display()
        )));
    }
    let (w, h) = (painting.width(), painting.height());
    let src = painting.as_slice();
    let mut planar = vec![0u8; 3 * w * h];
    for i in 0..w * h {
        for c in 0..3 {
            planar[c * w * h + i] = (src[i * 3 + c].clamp(0.0, 1.0) * 255.0).round() as u8;
        }
    }
    let edges = edges.as_slice().iter().map(|&e| e > 0.5).collect();
    Ok(Pair {
        width: w,
        height: h,
        painting: planar,
        edges,
    })
}

impl Trainer {
    /// Saves only the inference generator (the shipped weights form) to `path`, its weights
    /// stored as f16 (half the size; they are widened back to f32 on load, and predictions
    /// move by less than 0.01 in probability — tested).
    ///
    /// # Errors
    /// [`EdgeNetError::Io`] / [`EdgeNetError::Record`].
    pub fn save_generator(&self, path: &Path) -> Result<(), EdgeNetError> {
        save_record(crate::predict::to_f16(self.generator()).into_record(), path)
    }
}
