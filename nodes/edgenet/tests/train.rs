//! Training behaviour of the edge net on tiny synthetic pairs (fast: a 3-level, 4-filter net).

use relievo_nodes_edgenet::{EdgeNet, NetConfig, Pair, TrainConfig, Trainer};
use std::sync::Mutex;

/// burn's random generator is per process: tests that draw weights or dropout masks take
/// turns, so that one test's draws do not interleave with another's.
static RNG: Mutex<()> = Mutex::new(());

fn rng_turn() -> std::sync::MutexGuard<'static, ()> {
    RNG.lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// A painting of two flat discs on a background and its edge map (the disc outlines).
fn discs(w: usize, h: usize, shift: f32) -> Pair {
    let mut painting = vec![0u8; 3 * w * h];
    let mut label = vec![0u8; w * h];
    for y in 0..h {
        for x in 0..w {
            let (fx, fy) = (x as f32, y as f32);
            let d1 = ((fx - 10.0 - shift).powi(2) + (fy - 12.0).powi(2)).sqrt();
            let d2 = ((fx - 22.0).powi(2) + (fy - 20.0 - shift).powi(2)).sqrt();
            label[y * w + x] = if d2 < 7.0 {
                2
            } else if d1 < 8.0 {
                1
            } else {
                0
            };
        }
    }
    let colours = [[0.9, 0.85, 0.7], [0.3, 0.5, 0.8], [0.8, 0.3, 0.2]];
    let mut edges = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            let l = label[y * w + x];
            for c in 0..3 {
                painting[c * w * h + y * w + x] = (colours[l as usize][c] * 255.0f32).round() as u8;
            }
            let differs = (x + 1 < w && label[y * w + x + 1] != l)
                || (y + 1 < h && label[(y + 1) * w + x] != l);
            if differs {
                edges[y * w + x] = true;
            }
        }
    }
    Pair {
        width: w,
        height: h,
        painting,
        edges,
    }
}

fn tiny(seed: u64) -> TrainConfig {
    TrainConfig {
        net: NetConfig {
            levels: 3,
            base_filters: 4,
            disc_filters: 4,
            dropout: 0.5,
        },
        crop: 32,
        batch: 2,
        lr: 2e-3,
        beta1: 0.5,
        lambda_l1: 100.0,
        balanced_l1: true,
        seed,
    }
}

fn pairs() -> Vec<Pair> {
    vec![discs(32, 32, 0.0), discs(32, 32, 3.0), discs(40, 36, 1.5)]
}

fn interleaved(p: &Pair) -> Vec<f32> {
    p.interleaved()
}

#[test]
fn training_lowers_the_l1_term() {
    let _turn = rng_turn();
    let data = pairs();
    let mut t = Trainer::new(tiny(1)).unwrap();
    let first: f32 = (0..5).map(|_| t.step(&data).g_l1).sum::<f32>() / 5.0;
    for _ in 0..80 {
        t.step(&data);
    }
    let last: f32 = (0..5).map(|_| t.step(&data).g_l1).sum::<f32>() / 5.0;
    assert!(last < 0.7 * first, "L1 {first} -> {last}");
}

#[test]
fn a_resumed_run_continues_exactly() {
    let _turn = rng_turn();
    let data = pairs();
    let dir = tempfile::tempdir().unwrap();
    let mut a = Trainer::new(tiny(3)).unwrap();
    let losses_a: Vec<_> = (0..6).map(|_| a.step(&data)).collect();
    let mut b = Trainer::new(tiny(3)).unwrap();
    for _ in 0..4 {
        b.step(&data);
    }
    b.save(dir.path()).unwrap();
    drop(b);
    let mut b = Trainer::resume(dir.path()).unwrap();
    assert_eq!(b.state.step, 4);
    let losses_b: Vec<_> = (0..2).map(|_| b.step(&data)).collect();
    // The same batches, dropout masks, weights and Adam moments give bit-identical losses.
    for (la, lb) in losses_a[4..].iter().zip(&losses_b) {
        assert_eq!(la.d.to_bits(), lb.d.to_bits());
        assert_eq!(la.g_gan.to_bits(), lb.g_gan.to_bits());
        assert_eq!(la.g_l1.to_bits(), lb.g_l1.to_bits());
    }
    assert_eq!(
        (a.state.epoch, a.state.cursor),
        (b.state.epoch, b.state.cursor)
    );
}

#[test]
fn shipped_form_loads_back_and_predicts_the_same() {
    let _turn = rng_turn();
    let data = pairs();
    let mut t = Trainer::new(tiny(5)).unwrap();
    for _ in 0..3 {
        t.step(&data);
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("edges.bpk");
    t.save_generator(&path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let cfg = tiny(5).net;
    let loaded = EdgeNet::from_bytes(cfg.clone(), &bytes).unwrap();
    let probe = interleaved(&data[0]);
    let direct = EdgeNet::from_generator(cfg, t.generator())
        .predict(&probe, 32, 32)
        .unwrap();
    // Stored as f16: the predictions move, but by less than 0.01.
    let back = loaded.predict(&probe, 32, 32).unwrap();
    let diff = back
        .iter()
        .zip(&direct)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(diff < 0.01, "{diff}");
    assert!(std::fs::metadata(&path).unwrap().len() > 0);
    // Weights of another size are an error, not a panic.
    let other = NetConfig {
        levels: 3,
        base_filters: 8,
        disc_filters: 4,
        dropout: 0.5,
    };
    assert!(EdgeNet::from_bytes(other, &bytes).is_err());
    assert!(EdgeNet::from_bytes(tiny(5).net, b"not weights").is_err());
}

#[test]
fn prediction_is_the_same_at_any_thread_count() {
    let _turn = rng_turn();
    let net = relievo_nodes_edgenet::nodes::bundled().unwrap();
    let p = discs(70, 50, 0.0);
    let probe = interleaved(&p);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| net.predict(&probe, 70, 50).unwrap())
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
}

#[test]
fn bad_configurations_are_errors() {
    let _turn = rng_turn();
    let mut c = tiny(0);
    c.crop = 30;
    assert!(Trainer::new(c).is_err());
    let mut c = tiny(0);
    c.batch = 0;
    assert!(Trainer::new(c).is_err());
    let mut c = tiny(0);
    c.net.levels = 1;
    assert!(Trainer::new(c).is_err());
}

#[test]
fn same_seed_same_initial_weights() {
    let _turn = rng_turn();
    let data = pairs();
    let probe = interleaved(&data[2]);
    let cfg = tiny(3).net;
    let a = Trainer::new(tiny(3)).unwrap();
    let b = Trainer::new(tiny(3)).unwrap();
    let pa = EdgeNet::from_generator(cfg.clone(), a.generator())
        .predict(&probe, 40, 36)
        .unwrap();
    let pb = EdgeNet::from_generator(cfg, b.generator())
        .predict(&probe, 40, 36)
        .unwrap();
    assert_eq!(pa, pb);
}
