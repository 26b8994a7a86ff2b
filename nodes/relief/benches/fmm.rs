//! Fast marching on a 1024² grid with a circular zero level set (radius 300 px, unit speed,
//! both sides marched) — the same problem `bench/fmm_skfmm.py` gives scikit-fmm.

use relievo_nodes_relief::fmm::{Order, travel_time};

fn main() {
    divan::main();
}

const N: usize = 1024;

fn circle() -> Vec<f64> {
    let c = (N as f64 - 1.0) / 2.0;
    (0..N * N)
        .map(|i| ((i % N) as f64 - c).hypot((i / N) as f64 - c) - 300.0)
        .collect()
}

#[divan::bench(args = [Order::First, Order::Second], sample_count = 10)]
fn fmm_1024(bencher: divan::Bencher, order: Order) {
    let phi = circle();
    let speed = vec![1.0; N * N];
    bencher.bench(|| travel_time(N, N, &phi, &speed, None, order).unwrap());
}
