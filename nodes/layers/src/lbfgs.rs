//! Projected L-BFGS for box constraints, in pure Rust.
//!
//! The layer opacities live in the box `[0, 1]ⁿ`. Tan et al. solve with L-BFGS-B (the Fortran
//! code through SciPy); the C port behind the `lbfgsb` crate keeps its state in `static` locals
//! (it is not re-entrant, so two solves at once crash) and needs libclang to build. This is an
//! equivalent bounded quasi-Newton method that is safe to run concurrently and deterministic:
//!
//! 1. variables at a bound whose gradient pushes outward are *active* (held fixed);
//! 2. the L-BFGS two-loop recursion (Nocedal & Wright, Alg. 7.4) with the usual
//!    `γ = sᵀy / yᵀy` scaling gives `d = −P H P g`, `P` zeroing the active variables — a descent
//!    direction, as `H` stays positive definite;
//! 3. a projected backtracking line search `x(t) = P(x + t d)` accepts the first `t = 1, ½, ¼…`
//!    with the Armijo decrease `f(x(t)) ≤ f(x) + c₁ gᵀ(x(t) − x)` (Bertsekas' projection arc);
//! 4. the pair `(s, y)` is kept when the curvature `sᵀy` is positive.
//!
//! It stops when the projected gradient `‖P(x − g) − x‖∞ ≤ pgtol`, when an iteration lowers `f`
//! by less than `ftol · max(|f|, 1)`, or when the evaluation budget is spent. Every reduction
//! is summed over fixed-size chunks in a fixed order, so the iterates are the same bits at any
//! rayon thread count.

use rayon::prelude::*;

/// Stopping rules and memory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Number of correction pairs kept.
    pub memory: usize,
    /// Energy and gradient evaluations allowed.
    pub max_evals: usize,
    /// Stop when an iteration's relative decrease of `f` is below this.
    pub ftol: f64,
    /// Stop when the projected gradient's largest component is below this.
    pub pgtol: f64,
}

/// Why the minimisation stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// Projected gradient below `pgtol`.
    Gradient,
    /// Relative decrease below `ftol`.
    Decrease,
    /// Evaluation budget spent.
    Budget,
    /// No descent found along the steepest projected direction (numerical floor).
    LineSearch,
}

/// The result of [`minimize`].
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The best point found.
    pub x: Vec<f64>,
    /// Its energy.
    pub f: f64,
    /// Evaluations used.
    pub evals: usize,
    /// Iterations (accepted steps).
    pub iterations: usize,
    /// Why it stopped.
    pub stop: Stop,
}

/// Fixed chunk size of every parallel pass (sums are formed per chunk, then in chunk order).
const CHUNK: usize = 8192;

/// Runs `f(offset, chunk of out)` over fixed chunks in parallel and sums the returned partials
/// in chunk order: the result does not depend on the number of threads.
fn pass<T: Send>(out: &mut [T], f: impl Fn(usize, &mut [T]) -> f64 + Sync) -> f64 {
    let parts: Vec<f64> = out
        .par_chunks_mut(CHUNK)
        .enumerate()
        .map(|(ci, c)| f(ci * CHUNK, c))
        .collect();
    parts.iter().sum()
}

/// `Σ a_i b_i` in chunk order.
fn dot32(a: &[f32], b: &[f64]) -> f64 {
    let parts: Vec<f64> = a
        .par_chunks(CHUNK)
        .zip(b.par_chunks(CHUNK))
        .map(|(a, b)| a.iter().zip(b).map(|(x, y)| f64::from(*x) * y).sum::<f64>())
        .collect();
    parts.iter().sum()
}

/// Minimises `f` over the box `[lo, hi]ⁿ`; `fg(x, g)` returns `f(x)` and writes `∇f(x)` into `g`.
/// `x0` is projected onto the box first. The correction pairs are stored in `f32` (the
/// two-loop recursion reads them twice per iteration: this halves its memory traffic), their
/// products summed in `f64`; the iterate, gradient and direction stay `f64`.
///
/// # Panics
/// When `lo > hi`.
pub fn minimize<F>(fg: F, x: Vec<f64>, lo: f64, hi: f64, opts: &Options) -> Outcome
where
    F: FnMut(&[f64], &mut [f64]) -> f64,
{
    minimize_scaled(fg, None, x, lo, hi, opts)
}

/// [`minimize`] with a fixed diagonal scaling `D` (positive, one entry per variable): the
/// initial inverse Hessian of every two-loop recursion is `γ D` instead of `γ I`, with
/// `γ = sᵀy / yᵀDy`. This is L-BFGS in the variables `D^{-1/2} x`, where the box stays a box;
/// with `D` the inverse of the Hessian's diagonal it evens out curvatures that differ by orders
/// of magnitude between variables (the coherent-line term of Eq. 4.8 is such a term).
///
/// # Panics
/// When `lo > hi` or `scale` is not `x.len()` long.
pub fn minimize_scaled<F>(
    mut fg: F,
    scale: Option<&[f64]>,
    mut x: Vec<f64>,
    lo: f64,
    hi: f64,
    opts: &Options,
) -> Outcome
where
    F: FnMut(&[f64], &mut [f64]) -> f64,
{
    if let Some(sc) = scale {
        assert_eq!(sc.len(), x.len(), "one scale per variable");
    }
    let dscale = |i: usize| scale.map_or(1.0, |s| s[i]);
    assert!(lo <= hi, "empty box");
    let n = x.len();
    for v in &mut x {
        *v = v.clamp(lo, hi);
    }
    let mut g = vec![0.0; n];
    let mut f = fg(&x, &mut g);
    let mut evals = 1usize;
    let mut iterations = 0usize;
    let mem = opts.memory.max(1);
    // Ring of correction pairs, oldest first.
    let mut s_hist: Vec<Vec<f32>> = Vec::with_capacity(mem);
    let mut y_hist: Vec<Vec<f32>> = Vec::with_capacity(mem);
    let mut rho_hist: Vec<f64> = Vec::with_capacity(mem);
    let mut spare: Option<(Vec<f32>, Vec<f32>)> = None;
    let mut gamma_last = 1.0;
    let mut free = vec![true; n];
    let mut d = vec![0.0; n];
    let mut xt = vec![0.0; n];
    let mut gt = vec![0.0; n];
    let mut alpha = vec![0.0; mem];
    let stop = loop {
        // One pass: active set, d = P g, the projected gradient's and P g's largest components.
        let (pg, gmax) = free
            .par_chunks_mut(CHUNK)
            .zip(d.par_chunks_mut(CHUNK))
            .zip(x.par_chunks(CHUNK).zip(g.par_chunks(CHUNK)))
            .enumerate()
            .map(|(ci, ((fr, dc), (xc, gc)))| {
                let (mut pg, mut gm) = (0.0f64, 0.0f64);
                for (k, (((fi, di), &xi), &gi)) in fr.iter_mut().zip(dc).zip(xc).zip(gc).enumerate()
                {
                    *fi = !((xi <= lo && gi > 0.0) || (xi >= hi && gi < 0.0));
                    *di = if *fi { gi } else { 0.0 };
                    if *fi {
                        gm = gm.max(gi.abs() * dscale(ci * CHUNK + k));
                    }
                    pg = pg.max(((xi - gi).clamp(lo, hi) - xi).abs());
                }
                (pg, gm)
            })
            .reduce(|| (0.0, 0.0), |a, b| (a.0.max(b.0), a.1.max(b.1)));
        if pg <= opts.pgtol {
            break Stop::Gradient;
        }
        if evals >= opts.max_evals {
            break Stop::Budget;
        }
        // Two-loop recursion, d = −P H P g, each axpy fused with the next product. With H
        // positive definite (every kept pair has sᵀy > 0), gᵀd = −(Pg)ᵀ H (Pg) < 0: descent.
        let k = s_hist.len();
        let first_scale = if gmax > 0.0 {
            (0.1 * (hi - lo)) / gmax
        } else {
            1.0
        };
        let gamma = if k > 0 { gamma_last } else { first_scale };
        let mut next = if k > 0 {
            dot32(&s_hist[k - 1], &d)
        } else {
            0.0
        };
        for j in (0..k).rev() {
            alpha[j] = rho_hist[j] * next;
            let (a, y) = (alpha[j], &y_hist[j]);
            let s_prev = j.checked_sub(1).map(|i| &s_hist[i]);
            next = pass(&mut d, |o, dc| {
                let mut acc = 0.0;
                for (i, di) in dc.iter_mut().enumerate() {
                    *di -= a * f64::from(y[o + i]);
                    if let Some(sp) = s_prev {
                        acc += f64::from(sp[o + i]) * *di;
                    }
                }
                acc
            });
        }
        let y0 = y_hist.first();
        next = pass(&mut d, |o, dc| {
            let mut acc = 0.0;
            for (i, di) in dc.iter_mut().enumerate() {
                *di *= gamma * dscale(o + i);
                if let Some(y0) = y0 {
                    acc += f64::from(y0[o + i]) * *di;
                }
            }
            acc
        });
        let mut gd = 0.0;
        if k == 0 {
            gd = pass(&mut d, |o, dc| {
                let mut acc = 0.0;
                for (i, di) in dc.iter_mut().enumerate() {
                    *di = -*di;
                    acc += g[o + i] * *di;
                }
                acc
            });
        }
        for j in 0..k {
            let c = alpha[j] - rho_hist[j] * next;
            let s = &s_hist[j];
            let last = j + 1 == k;
            let y_next = if last { None } else { Some(&y_hist[j + 1]) };
            let (fr, gg) = (&free, &g);
            let r = pass(&mut d, |o, dc| {
                let mut acc = 0.0;
                for (i, di) in dc.iter_mut().enumerate() {
                    *di += c * f64::from(s[o + i]);
                    if let Some(yn) = y_next {
                        acc += f64::from(yn[o + i]) * *di;
                    } else {
                        *di = if fr[o + i] { -*di } else { 0.0 };
                        acc += gg[o + i] * *di;
                    }
                }
                acc
            });
            if last {
                gd = r;
            } else {
                next = r;
            }
        }
        if gd >= 0.0 || !gd.is_finite() {
            // Lost positive definiteness numerically: forget the pairs, take a scaled steepest step.
            s_hist.clear();
            y_hist.clear();
            rho_hist.clear();
            let (fr, gg) = (&free, &g);
            pass(&mut d, |o, dc| {
                for (i, di) in dc.iter_mut().enumerate() {
                    *di = if fr[o + i] {
                        -first_scale * dscale(o + i) * gg[o + i]
                    } else {
                        0.0
                    };
                }
                0.0
            });
        }
        // Projected backtracking (Armijo along the projection arc); the step and its first-order
        // decrease gᵀ(x(t) − x) come from one pass.
        let mut t = 1.0;
        let mut accepted = None;
        for _ in 0..30 {
            if evals >= opts.max_evals {
                break;
            }
            let (xx, dd, gg) = (&x, &d, &g);
            let decrease = pass(&mut xt, |o, xc| {
                let mut acc = 0.0;
                for (i, xi) in xc.iter_mut().enumerate() {
                    let p = o + i;
                    *xi = (xx[p] + t * dd[p]).clamp(lo, hi);
                    acc += gg[p] * (*xi - xx[p]);
                }
                acc
            });
            if decrease >= 0.0 {
                // The projected step does not move downhill (all of it was clipped).
                t *= 0.5;
                continue;
            }
            let ft = fg(&xt, &mut gt);
            evals += 1;
            if ft.is_finite() && ft <= f + 1e-4 * decrease {
                accepted = Some(ft);
                break;
            }
            t *= 0.5;
        }
        let Some(ft) = accepted else {
            break if evals >= opts.max_evals {
                Stop::Budget
            } else {
                Stop::LineSearch
            };
        };
        iterations += 1;
        // Curvature pair, in one pass; buffers of the dropped oldest pair are reused.
        let (mut s, mut y) = if s_hist.len() == mem {
            rho_hist.remove(0);
            (s_hist.remove(0), y_hist.remove(0))
        } else {
            spare.take().unwrap_or_else(|| (vec![0.0; n], vec![0.0; n]))
        };
        let (sy, yy) = s
            .par_chunks_mut(CHUNK)
            .zip(y.par_chunks_mut(CHUNK))
            .enumerate()
            .map(|(ci, (sc, yc))| {
                let o = ci * CHUNK;
                let (mut sy, mut yy) = (0.0f64, 0.0f64);
                for (i, (si, yi)) in sc.iter_mut().zip(yc.iter_mut()).enumerate() {
                    *si = (xt[o + i] - x[o + i]) as f32;
                    *yi = (gt[o + i] - g[o + i]) as f32;
                    sy += f64::from(*si) * f64::from(*yi);
                    yy += f64::from(*yi) * f64::from(*yi) * dscale(o + i);
                }
                (sy, yy)
            })
            .collect::<Vec<_>>()
            .iter()
            .fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
        if sy > 1e-12 * yy && sy > 0.0 {
            s_hist.push(s);
            y_hist.push(y);
            rho_hist.push(1.0 / sy);
            gamma_last = sy / yy;
        } else {
            spare = Some((s, y));
        }
        let old = f;
        std::mem::swap(&mut x, &mut xt);
        std::mem::swap(&mut g, &mut gt);
        f = ft;
        if old - f <= opts.ftol * old.abs().max(f.abs()).max(1.0) {
            break Stop::Decrease;
        }
    };
    Outcome {
        x,
        f,
        evals,
        iterations,
        stop,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opts() -> Options {
        Options {
            memory: 8,
            max_evals: 2000,
            ftol: 1e-15,
            pgtol: 1e-9,
        }
    }

    #[test]
    fn finds_an_interior_minimum() {
        // f = Σ (i+1)(x_i − c_i)², c inside the box.
        let c: Vec<f64> = (0..50).map(|i| 0.1 + 0.8 * (i as f64 / 49.0)).collect();
        let out = minimize(
            |x, g| {
                let mut f = 0.0;
                for i in 0..x.len() {
                    let w = (i + 1) as f64;
                    f += w * (x[i] - c[i]).powi(2);
                    g[i] = 2.0 * w * (x[i] - c[i]);
                }
                f
            },
            vec![0.5; 50],
            0.0,
            1.0,
            &opts(),
        );
        for (a, b) in out.x.iter().zip(&c) {
            assert!((a - b).abs() < 1e-6, "{a} vs {b}");
        }
    }

    #[test]
    fn respects_the_bounds_and_lands_on_them() {
        // Minimum at c outside the box: the solution is c clamped into [0, 1].
        let c: Vec<f64> = (0..40).map(|i| -0.5 + 2.0 * (i as f64 / 39.0)).collect();
        let out = minimize(
            |x, g| {
                let mut f = 0.0;
                for i in 0..x.len() {
                    f += (x[i] - c[i]).powi(2) + 0.1 * x[i] * x[(i + 1) % x.len()];
                    g[i] = 2.0 * (x[i] - c[i])
                        + 0.1 * (x[(i + 1) % x.len()] + x[(i + x.len() - 1) % x.len()]);
                }
                f
            },
            vec![0.5; 40],
            0.0,
            1.0,
            &opts(),
        );
        assert!(out.x.iter().all(|v| (0.0..=1.0).contains(v)));
        assert_eq!(out.x[0], 0.0);
        assert_eq!(out.x[39], 1.0);
        // KKT: the projected gradient vanishes at the solution.
        let n = out.x.len();
        for i in 0..n {
            let x = &out.x;
            let g = 2.0 * (x[i] - c[i]) + 0.1 * (x[(i + 1) % n] + x[(i + n - 1) % n]);
            let pg = (x[i] - g).clamp(0.0, 1.0) - x[i];
            assert!(
                pg.abs() < 1e-6,
                "x[{i}] = {}: projected gradient {pg}",
                x[i]
            );
        }
    }

    #[test]
    fn minimises_the_bounded_rosenbrock() {
        // Rosenbrock in pairs, box [0, 0.8]: x₁ = 0.8 binds, x₂ → 0.64.
        let out = minimize(
            |x, g| {
                let mut f = 0.0;
                for p in x.chunks(2).zip(g.chunks_mut(2)) {
                    let (a, b) = (p.0[0], p.0[1]);
                    f += 100.0 * (b - a * a).powi(2) + (1.0 - a).powi(2);
                    p.1[0] = -400.0 * a * (b - a * a) - 2.0 * (1.0 - a);
                    p.1[1] = 200.0 * (b - a * a);
                }
                f
            },
            vec![0.1; 20],
            0.0,
            0.8,
            &opts(),
        );
        for p in out.x.chunks(2) {
            assert!(
                (p[0] - 0.8).abs() < 1e-6 && (p[1] - 0.64).abs() < 1e-5,
                "{p:?}"
            );
        }
    }

    #[test]
    fn stops_at_the_budget() {
        let out = minimize(
            |x, g| {
                g.copy_from_slice(x);
                x.iter().map(|v| v * v).sum::<f64>() * 0.5
            },
            vec![1.0; 10],
            -1.0,
            1.0,
            &Options {
                max_evals: 3,
                ..opts()
            },
        );
        assert!(out.evals <= 3);
    }
}
