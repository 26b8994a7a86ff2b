//! Times energy evaluations and one solve level at 256 px (development aid).
use relievo_nodes_layers::{EdgeForm, Energy, Weights};
use std::time::Instant;
fn main() {
    let (w, h) = (256, 256);
    let n = w * h;
    let target: Vec<[f32; 3]> = (0..n)
        .map(|i| [(i % w) as f32 / w as f32, (i / w) as f32 / h as f32, 0.3])
        .collect();
    let palette = [
        [1.0, 1.0, 1.0],
        [0.9, 0.1, 0.1],
        [0.1, 0.8, 0.2],
        [0.1, 0.1, 0.9],
    ];
    for weights in [
        Weights::EQ_4_3,
        Weights {
            spatial: 0.0,
            ..Weights::EQ_4_3
        },
        Weights {
            spatial: 0.0,
            opaque: 0.0,
            ..Weights::EQ_4_3
        },
    ] {
        let input = relievo_nodes_layers::SolveInput {
            width: w,
            height: h,
            image: &target,
            palette: &palette,
            flow: None,
            lines: None,
        };
        let e = Energy::new(&input, weights, EdgeForm::SquaredLaplacian);
        let x = vec![0.4; e.len()];
        let mut g = vec![0.0; e.len()];
        let t = Instant::now();
        let mut s = 0.0;
        for _ in 0..100 {
            s += e.eval(&x, &mut g);
        }
        println!(
            "{weights:?}: {:.3} ms per eval ({s})",
            t.elapsed().as_secs_f64() * 10.0
        );
    }
}
