//! `relievo train-edges --data DIR --out DIR`: trains the DStroke edge net (thesis §5.2) on a
//! `relievo synth` data set, with a progress bar, periodic validation on held-out samples
//! (edge precision/recall/F-score, and the stroke mIoU and F1@0.5 through trapped-ball
//! segmentation against the samples' true strokes), checkpoints and resume.
//!
//! The output folder is a checkpoint (`generator.bpk`, `discriminator.bpk`, `opt_g.bpk`,
//! `opt_d.bpk`, `state.json`, replaced atomically, `state.json` last) plus the shipped form
//! of the result: `edges.bpk` (the inference generator) and `edges.json` (its network sizes
//! and how it was trained), which `edges.predict` loads with `weights: "DIR/edges.bpk"`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use relievo_nodes_edgenet::{EdgeNet, Pair, TrainConfig, Trainer, WeightsInfo, load_pairs};

/// Which network sizes to train.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum NetSize {
    /// The CPU default: 6 levels, 16 base filters, batch 4.
    Cpu,
    /// The thesis: 8 levels, 64 base filters, batch 1.
    Thesis,
}

/// Arguments of `train-edges`.
#[derive(Args, Debug, Clone)]
pub struct TrainArgs {
    /// Training data: a `relievo synth` folder (one sub-folder per sample).
    #[arg(long, value_name = "DIR")]
    pub data: PathBuf,
    /// Held-out validation samples (another `relievo synth` folder, made with another seed).
    #[arg(long, value_name = "DIR")]
    pub val: Option<PathBuf>,
    /// Checkpoint and output folder.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Network sizes.
    #[arg(long, value_enum, default_value_t = NetSize::Cpu)]
    pub net: NetSize,
    /// Epochs (full passes over the training data) to reach, counting those of a resumed run.
    #[arg(long, default_value_t = 1)]
    pub epochs: u64,
    /// Stop after this many minutes of training (0 = no limit); a checkpoint is written.
    #[arg(long, default_value_t = 0.0)]
    pub minutes: f64,
    /// Paintings per step (default: the configuration's).
    #[arg(long)]
    pub batch: Option<usize>,
    /// Seed of the weights, crops, mirroring, order and dropout.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Validate (and checkpoint) every N steps.
    #[arg(long, default_value_t = 250)]
    pub val_every: u64,
    /// Plain L1 (Eq. 5.2 as printed) instead of the class-balanced L1 (see
    /// `TrainConfig::balanced_l1`).
    #[arg(long)]
    pub plain_l1: bool,
    /// Continue the run checkpointed in `--out`.
    #[arg(long)]
    pub resume: bool,
    /// Start a fresh run's generator from these weights (an `edges.bpk` with its `.json`
    /// beside it, e.g. `nodes/edgenet/weights/edges_cpu.bpk`): fine-tuning. Ignored when
    /// resuming.
    #[arg(long, value_name = "WEIGHTS")]
    pub init: Option<PathBuf>,
    /// Worker threads (0 = one per core).
    #[arg(long, short = 'j', default_value_t = 0)]
    pub jobs: usize,
    /// No progress bar.
    #[arg(long, short = 'q')]
    pub quiet: bool,
}

/// Edge quality on held-out samples: [`relievo_nodes_metrics::edges`] (the `metrics.edges`
/// node's score) pooled over the samples, edges where the probability exceeds 0.5.
pub use relievo_nodes_metrics::EdgeScore;

/// The [`EdgeScore`] of `net` on `pairs`.
///
/// # Errors
/// When inference fails.
pub fn edge_score(net: &EdgeNet, pairs: &[Pair]) -> Result<EdgeScore, String> {
    let mut counts = relievo_nodes_metrics::EdgeCounts::default();
    for p in pairs {
        let (w, h) = (p.width, p.height);
        let prob = net
            .predict(&interleaved(p), w, h)
            .map_err(|e| e.to_string())?;
        let pred: Vec<bool> = prob.iter().map(|&v| v > 0.5).collect();
        counts
            .add(&pred, &p.edges, w, h)
            .map_err(|e| e.to_string())?;
    }
    Ok(counts.score())
}

/// Loads the true stroke sets of the validation folders, in [`load_pairs`]' order (`None` for
/// a folder without one).
fn load_val_truth(dir: &Path) -> Vec<Option<relievo_types::StrokeSet>> {
    let dirs = relievo_nodes_edgenet::train::sample_dirs(dir).unwrap_or_default();
    dirs.iter()
        .map(|d| relievo_nodes_strokes::load_folder(d).ok())
        .collect()
}

/// Mean stroke IoU and F1 at IoU 0.5 of the net's edges through trapped-ball segmentation
/// (default parameters; hard regions, which is all the mIoU looks at) on the samples with a
/// true stroke set.
///
/// # Errors
/// When inference or segmentation fails.
pub fn stroke_score(
    net: &EdgeNet,
    pairs: &[Pair],
    truth: &[Option<relievo_types::StrokeSet>],
) -> Result<Option<(f64, f64)>, String> {
    use relievo_nodes_segment::{TrappedBallParams, edge_mask, hard_strokes, trapped_ball};
    let (mut miou, mut f1, mut n) = (0.0, 0.0, 0usize);
    for (p, t) in pairs.iter().zip(truth) {
        let Some(t) = t else { continue };
        let (w, h) = (p.width, p.height);
        let prob = net
            .predict(&interleaved(p), w, h)
            .map_err(|e| e.to_string())?;
        let edges = relievo_types::Image::from_vec(w, h, 1, prob).map_err(|e| e.to_string())?;
        let labels = trapped_ball(&edge_mask(&edges, 0.5), w, h, &TrappedBallParams::default())
            .map_err(|e| e.to_string())?;
        let pred = hard_strokes(&t.painting, &labels).map_err(|e| e.to_string())?;
        let m =
            relievo_nodes_metrics::evaluate_with(&pred, t, relievo_nodes_metrics::Regions::Amodal)
                .map_err(|e| e.to_string())?;
        miou += m.mean_iou;
        f1 += m.f1_at_05;
        n += 1;
    }
    Ok((n > 0).then(|| (miou / n as f64, f1 / n as f64)))
}

/// A pair's painting as interleaved sRGB in `[0, 1]` (what [`EdgeNet::predict`] takes).
#[must_use]
pub fn interleaved(p: &Pair) -> Vec<f32> {
    p.interleaved()
}

fn count_samples(dir: &Path) -> Result<usize, relievo_nodes_edgenet::EdgeNetError> {
    Ok(relievo_nodes_edgenet::train::sample_dirs(dir)?.len())
}

fn write_weights(
    t: &Trainer,
    out: &Path,
    args: &TrainArgs,
    last: &serde_json::Value,
) -> Result<(), String> {
    t.save_generator(&out.join("edges.bpk"))
        .map_err(|e| e.to_string())?;
    let info = WeightsInfo {
        net: t.state.config.net.clone(),
        training: serde_json::json!({
            "command": std::env::args().collect::<Vec<_>>().join(" "),
            "data": args.data.display().to_string(),
            "val": args.val.as_ref().map(|v| v.display().to_string()),
            "config": &t.state.config,
            "steps": t.state.step,
            "epochs_done": t.state.epoch,
            "last_validation": last,
        }),
    };
    let json = serde_json::to_vec_pretty(&info).expect("serialises");
    std::fs::write(out.join("edges.json"), json).map_err(|e| format!("{}: {e}", out.display()))
}

/// Runs `train-edges`; returns the process exit code.
pub fn cmd_train_edges(args: &TrainArgs) -> i32 {
    match train(args) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e}");
            1
        }
    }
}

fn train(args: &TrainArgs) -> Result<(), String> {
    if args.jobs > 0 {
        rayon::ThreadPoolBuilder::new()
            .num_threads(args.jobs)
            .build_global()
            .map_err(|e| e.to_string())?;
    }
    let started = Instant::now();
    let pairs = load_pairs(&args.data).map_err(|e| e.to_string())?;
    let val = match &args.val {
        Some(v) => load_pairs(v).map_err(|e| e.to_string())?,
        None => Vec::new(),
    };
    let val_truth = args.val.as_deref().map(load_val_truth).unwrap_or_default();
    eprintln!(
        "train-edges: {} training and {} validation samples loaded in {:.1} s",
        pairs.len(),
        val.len(),
        started.elapsed().as_secs_f64()
    );
    let mut trainer = if args.resume && args.out.join("state.json").is_file() {
        let t = Trainer::resume(&args.out).map_err(|e| e.to_string())?;
        eprintln!(
            "train-edges: resumed at step {} (epoch {})",
            t.state.step, t.state.epoch
        );
        t
    } else {
        let mut config = match args.net {
            NetSize::Cpu => TrainConfig::cpu(args.seed),
            NetSize::Thesis => TrainConfig::thesis(args.seed),
        };
        if let Some(b) = args.batch {
            config.batch = b;
        }
        config.balanced_l1 = !args.plain_l1;
        let mut t = Trainer::new(config).map_err(|e| e.to_string())?;
        if let Some(w) = &args.init {
            let side = w.with_extension("json");
            let info: WeightsInfo = std::fs::read_to_string(&side)
                .map_err(|e| format!("{}: {e}", side.display()))
                .and_then(|s| {
                    serde_json::from_str(&s).map_err(|e| format!("{}: {e}", side.display()))
                })?;
            if info.net != t.state.config.net {
                return Err(format!(
                    "{}: the weights are for {:?}, this run trains {:?}",
                    w.display(),
                    info.net,
                    t.state.config.net
                ));
            }
            let bytes = std::fs::read(w).map_err(|e| format!("{}: {e}", w.display()))?;
            t.init_generator(&bytes)
                .map_err(|e| format!("{}: {e}", w.display()))?;
            eprintln!("train-edges: generator initialised from {}", w.display());
        }
        t
    };
    let crop = trainer.state.config.crop;
    if let Some(p) = pairs.iter().find(|p| p.width < crop || p.height < crop) {
        return Err(format!(
            "a sample is {}x{} pixels, smaller than the {crop}x{crop} training crop (make the data with `relievo synth --size {crop}` or more)",
            p.width, p.height
        ));
    }
    let mut pairs = pairs;
    let batch = trainer.state.config.batch as u64;
    let bar = if args.quiet {
        ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden())
    } else {
        ProgressBar::new(0)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:30}] {pos}/{len} steps, epoch {prefix} ({eta}) {msg}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    let say = |line: String| {
        if args.quiet {
            eprintln!("{line}");
        } else {
            bar.println(line);
        }
    };
    let t0 = Instant::now();
    let mut last = serde_json::Value::Null;
    let (mut d_avg, mut l1_avg) = (0.0f64, 0.0f64);
    let mut since = 0u64;
    loop {
        // Done when the last epoch is used up (a batch may straddle epochs, so also when a
        // later one has begun).
        let done = |t: &Trainer, n: usize| {
            t.state.epoch >= args.epochs || (t.at_epoch_end(n) && t.state.epoch + 1 >= args.epochs)
        };
        if done(&trainer, pairs.len()) {
            break;
        }
        if trainer.at_epoch_end(pairs.len()) {
            // The data folder may still be growing (`relievo synth` running beside us):
            // take in the samples completed since.
            if let Ok(n) = count_samples(&args.data)
                && n > pairs.len()
            {
                pairs = load_pairs(&args.data).map_err(|e| e.to_string())?;
                say(format!("train-edges: {} training samples now", pairs.len()));
            }
        }
        let total = trainer.state.step
            + (pairs.len().saturating_sub(trainer.state.cursor) as u64).div_ceil(batch)
            + (args.epochs.saturating_sub(trainer.state.epoch + 1))
                * (pairs.len() as u64).div_ceil(batch);
        bar.set_length(total);
        bar.set_prefix(format!("{}/{}", trainer.state.epoch + 1, args.epochs));
        let l = trainer.step(&pairs);
        d_avg += f64::from(l.d);
        l1_avg += f64::from(l.g_l1);
        since += 1;
        bar.set_position(trainer.state.step);
        bar.set_message(format!(
            "D {:.3}  G_gan {:.3}  L1 {:.4}",
            l.d, l.g_gan, l.g_l1
        ));
        let timed_out = args.minutes > 0.0 && t0.elapsed().as_secs_f64() > args.minutes * 60.0;
        let at_end = timed_out || done(&trainer, pairs.len());
        if trainer.state.step % args.val_every == 0 || at_end {
            let net =
                EdgeNet::from_generator(trainer.state.config.net.clone(), trainer.generator());
            let score = if val.is_empty() {
                None
            } else {
                Some(edge_score(&net, &val)?)
            };
            let strokes = stroke_score(&net, &val, &val_truth)?;
            let record = serde_json::json!({
                "step": trainer.state.step,
                "epoch": trainer.state.epoch,
                "samples": pairs.len(),
                "seconds": t0.elapsed().as_secs_f64(),
                "mean_d_loss": d_avg / since.max(1) as f64,
                "mean_l1": l1_avg / since.max(1) as f64,
                "edges": score,
                "strokes": strokes.map(|(miou, f1)| serde_json::json!({"mean_iou": miou, "f1_at_05": f1})),
            });
            say(format!("validation: {record}"));
            trainer.state.history.push(record.clone());
            last = record;
            (d_avg, l1_avg, since) = (0.0, 0.0, 0);
            trainer.save(&args.out).map_err(|e| e.to_string())?;
            write_weights(&trainer, &args.out, args, &last)?;
        }
        if timed_out {
            say(format!(
                "train-edges: stopping after {} minutes",
                args.minutes
            ));
            break;
        }
    }
    bar.finish_and_clear();
    if last.is_null() {
        trainer.save(&args.out).map_err(|e| e.to_string())?;
        write_weights(&trainer, &args.out, args, &last)?;
    }
    eprintln!(
        "train-edges: {} steps in {:.1} s; weights -> {}",
        trainer.state.step,
        t0.elapsed().as_secs_f64(),
        args.out.join("edges.bpk").display()
    );
    Ok(())
}
