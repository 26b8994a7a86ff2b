//! Choosing the compositing order of the layers.
//!
//! The "over" model (Eq. 4.1) is order dependent: the same colours stacked in another order
//! explain a painting differently well (on Starry Night with six colours, the reconstruction
//! RMSE at 256 px ranges over more than a factor of 1.5 between orders). The thesis lets the
//! user pick; Tan et al.'s code takes the order as given. [`search_order`] picks it: a local
//! search over pairwise swaps of the layers above the background, each candidate scored by the reconstruction RMSE of a solve at a
//! small preview resolution (the multi-resolution preview of thesis §6.3).

use crate::solve::{LayersError, SolveInput, SolveParams, solve};
use rayon::prelude::*;

/// Searches the order of `input.palette` that best reconstructs the painting at preview
/// resolution, the background (`palette[0]`) kept in place: start from the given order,
/// evaluate every swap of two upper layers, take the best strict improvement, repeat until none improves (at most `passes`
/// rounds). Candidates are solved in parallel; ties go to the first in a fixed enumeration,
/// so the result does not depend on the thread count. Every term of `params` takes part, the
/// flow and lines downsampled with the painting.
///
/// Returns the permutation: `order[k]` is the index in `input.palette` of the `k`-th layer
/// from the bottom (`order[0]` the background).
///
/// # Errors
/// As [`solve`].
pub fn search_order(
    input: &SolveInput<'_>,
    params: &SolveParams,
    side: usize,
    passes: usize,
) -> Result<Vec<usize>, LayersError> {
    let n = input.palette.len();
    let preview = SolveParams {
        preview: true,
        preview_side: side.max(8),
        coarsest_side: (side / 2).max(4),
        max_evals: params.max_evals.min(40),
        ..params.clone()
    };
    let score = |order: &[usize]| -> Result<f64, LayersError> {
        let palette: Vec<[f32; 3]> = order.iter().map(|&i| input.palette[i]).collect();
        let candidate = SolveInput {
            palette: &palette,
            ..*input
        };
        Ok(solve(&candidate, &preview)?.rmse_255)
    };
    let mut order: Vec<usize> = (0..n).collect();
    let mut best = score(&order)?;
    // The background stays: it is the palette's decision (the colour of the canvas, nearest
    // the most common colour); letting the search swap it in makes an upper layer of the
    // canvas colour, a single layer-sized "stroke".
    let swaps: Vec<(usize, usize)> = (1..n)
        .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
        .collect();
    for _ in 0..passes {
        let scored: Vec<(f64, usize)> = swaps
            .par_iter()
            .enumerate()
            .map(|(k, &(i, j))| {
                let mut cand = order.clone();
                cand.swap(i, j);
                score(&cand).map(|s| (s, k))
            })
            .collect::<Result<_, _>>()?;
        let Some(&(s, k)) = scored
            .iter()
            .filter(|(s, _)| *s < best - 1e-6)
            .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
        else {
            break;
        };
        order.swap(swaps[k].0, swaps[k].1);
        best = s;
    }
    Ok(order)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_searched_order_is_no_worse_than_the_given_one() {
        // Five colours (with four or fewer, every order reaches every colour of the simplex):
        // strokes of half-transparent paint stacked in the order 0, 3, 1, 4, 2.
        let (w, h) = (32, 24);
        let palette = [
            [1.0, 1.0, 1.0],
            [0.9, 0.1, 0.1],
            [0.1, 0.2, 0.9],
            [0.1, 0.7, 0.2],
            [0.95, 0.85, 0.1],
        ];
        let mut img = vec![palette[0]; w * h];
        for (k, &c) in [3usize, 1, 4, 2].iter().enumerate() {
            for y in 0..h {
                for x in 0..w {
                    if (x + 2 * y + 5 * k) % 11 < 6 {
                        let p = y * w + x;
                        for ch in 0..3 {
                            img[p][ch] = 0.6 * palette[c][ch] + 0.4 * img[p][ch];
                        }
                    }
                }
            }
        }
        let input = SolveInput {
            width: w,
            height: h,
            image: &img,
            palette: &palette,
            flow: None,
            lines: None,
        };
        let order = search_order(&input, &SolveParams::default(), 16, 4).unwrap();
        let preview = SolveParams {
            preview: true,
            preview_side: 16,
            coarsest_side: 8,
            max_evals: 40,
            ..SolveParams::default()
        };
        let rmse = |o: &[usize]| {
            let pal: Vec<[f32; 3]> = o.iter().map(|&i| palette[i]).collect();
            solve(
                &SolveInput {
                    palette: &pal,
                    ..input
                },
                &preview,
            )
            .unwrap()
            .rmse_255
        };
        assert!(rmse(&order) <= rmse(&[0, 1, 2, 3, 4]), "{order:?}");
    }

    #[test]
    fn order_is_a_permutation_and_independent_of_threads() {
        let (w, h) = (20, 20);
        let palette = [
            [1.0, 1.0, 1.0],
            [0.9, 0.1, 0.1],
            [0.1, 0.2, 0.9],
            [0.1, 0.7, 0.2],
        ];
        let img: Vec<[f32; 3]> = (0..w * h).map(|p| palette[(p / 7 + p % 5) % 4]).collect();
        let input = SolveInput {
            width: w,
            height: h,
            image: &img,
            palette: &palette,
            flow: None,
            lines: None,
        };
        let run = |t| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .unwrap();
            pool.install(|| search_order(&input, &SolveParams::default(), 16, 2).unwrap())
        };
        let a = run(1);
        let mut sorted = a.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, vec![0, 1, 2, 3]);
        assert_eq!(a, run(2));
    }
}
