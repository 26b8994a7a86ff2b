//! The layer-opacity energy of thesis Eq. 4.3 / 4.9 and its analytic gradient.
//!
//! Unknowns: the opacities `α_i(x)` of the `m = n − 1` non-background layers at every pixel
//! `x`, stored pixel-major (`x·m + i`). With `N` pixels and `K = 3` channels:
//!
//! - `E_polynomial = 1/(K N) Σ_x ‖c_m(x) − p(x)‖²`, `c_m` the "over" composite (Eq. 4.2);
//! - `E_opaque = −1/(m N) Σ_x Σ_i (1 − α_i(x))²` — **with the minus sign** of Tan et al.'s code.
//!   The thesis prints it without the sign, but then the term would reward opaque layers;
//!   with it, the term rewards transparent ones, pushing each pixel's opacity onto few layers:
//!   the sparse opacities the thesis asks for.
//! - `E_spatial = 1/(m N) Σ_i Σ_x ‖∇α_i(x)‖²` (forward differences);
//! - `E_flow = 1/(m N) Σ_i Σ_x ‖t(x)‖ (t̂(x)·∇α_i(x))²` (Eq. 4.6): the derivative along the edge
//!   tangent flow `t`, weighted by its norm — smooth along strokes, free across them;
//! - `E_edge` (Eq. 4.8) on the graph of 8-connected coherent-line pixels with Laplacian
//!   `L = D − A`: `Σ_i ‖L α_i‖²` ([`EdgeForm::SquaredLaplacian`], as Eq. 4.8 is written) or
//!   `Σ_i α_iᵀ L α_i = Σ_i Σ_{x~y} (α_i(x) − α_i(y))²` ([`EdgeForm::Dirichlet`], the
//!   `min ∫_l ‖∇α‖²` the text motivates it with). Eq. 4.8 prints a plain sum; by default it is
//!   a mean over the line pixels ([`EdgeNorm::LinePixels`]: `1/(m N_lines) Σ_i ‖L α_i‖²`), as
//!   the other terms are means over pixels. Measured on the bench paintings, the plain sum
//!   ([`EdgeNorm::Sum`]) with `ω_edge = 1` pins the opacity along every line and wrecks the
//!   reconstruction (Starry Night 256 px, RMSE 38 vs 5 for Eq. 4.3), while the mean keeps it
//!   close to Eq. 4.3's and still lowers the line RMSE on 10 of 12 layers.
//!
//! `E = ω_p E_polynomial + ω_o E_opaque + ω_s E_spatial + ω_f E_flow + ω_e E_edge`; Eq. 4.3 is
//! `ω = (375, 1, 10, 0, 0)`, Eq. 4.9 is `ω = (375, 1, 0, 10, 1)`.

use crate::input::SolveInput;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Term weights; a zero weight switches a term off (an ablation is a parameter change).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct Weights {
    /// ω_polynomial: reconstruction of the painting by the composite (Eq. 4.3: 375).
    pub polynomial: f64,
    /// ω_opaque: sparsity, rewards transparent layers (Eq. 4.3: 1).
    pub opaque: f64,
    /// ω_spatial: isotropic smoothness of opacity (Eq. 4.3: 10; Eq. 4.9: 0).
    pub spatial: f64,
    /// ω_flow: smoothness along the edge tangent flow, Eq. 4.6 (Eq. 4.9: 10).
    pub flow: f64,
    /// ω_edge: coherent-line Laplacian, Eq. 4.8 (Eq. 4.9: 1).
    pub edge: f64,
}

impl Weights {
    /// Thesis Eq. 4.3.
    pub const EQ_4_3: Weights = Weights {
        polynomial: 375.0,
        opaque: 1.0,
        spatial: 10.0,
        flow: 0.0,
        edge: 0.0,
    };
    /// Thesis Eq. 4.9.
    pub const EQ_4_9: Weights = Weights {
        polynomial: 375.0,
        opaque: 1.0,
        spatial: 0.0,
        flow: 10.0,
        edge: 1.0,
    };
}

impl Default for Weights {
    fn default() -> Self {
        Weights::EQ_4_9
    }
}

/// How the coherent-line term of Eq. 4.8 is formed.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
pub enum EdgeForm {
    /// `‖L α‖²`, Eq. 4.8 as printed.
    #[default]
    SquaredLaplacian,
    /// `αᵀ L α`, the Dirichlet energy along the lines.
    Dirichlet,
}

/// How the coherent-line term of Eq. 4.8 is normalised.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
pub enum EdgeNorm {
    /// A mean over the line pixels, `1/(m N_lines) Σ_i ‖L α_i‖²`, as the other terms are means
    /// over pixels. With ω_edge = 1 the lines are embedded (Table 4.1) and the reconstruction
    /// stays close to Eq. 4.3's.
    #[default]
    LinePixels,
    /// The plain sum `Σ_i ‖L α_i‖²` of Eq. 4.8 as printed. With ω_edge = 1 it all but pins the
    /// opacity to a constant along each line and costs the reconstruction dearly (Starry Night
    /// 256 px: RMSE 38 against 5 for Eq. 4.3), and its stiffness slows the solver.
    Sum,
}

/// Which terms exist (have data and a non-zero weight).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Terms {
    /// Flow data present and ω_flow ≠ 0.
    pub flow: bool,
    /// Line data present and ω_edge ≠ 0.
    pub edge: bool,
}

/// The energy of one resolution level, ready to evaluate.
pub struct Energy {
    width: usize,
    height: usize,
    m: usize,
    target: Vec<[f64; 3]>,
    palette: Vec<[f64; 3]>,
    weights: Weights,
    edge_form: EdgeForm,
    /// The factor in front of the line sum (ω_edge, normalised per [`EdgeNorm`]).
    edge_scale: f64,
    /// Per pixel: unit tangent (a, b) and weight ‖t‖.
    flow: Option<Vec<[f64; 3]>>,
    /// Per pixel: 8-connected line neighbours (indices), empty off the lines.
    lines: Option<Vec<Vec<u32>>>,
}

const CHUNK: usize = 2048;

impl Energy {
    /// Builds the energy of one image: `input.image` and `input.palette` are sRGB in `[0, 1]`
    /// (`palette[0]` the background); `input.flow` per pixel tangent vectors (unit or zero;
    /// zero = no constraint); `input.lines` per pixel "on a coherent line".
    ///
    /// # Panics
    /// When sizes do not match `width × height` or the palette has fewer than 2 colours.
    #[must_use]
    pub fn new(
        input: &SolveInput<'_>,
        weights: Weights,
        edge_form: EdgeForm,
        edge_norm: EdgeNorm,
    ) -> Self {
        let SolveInput {
            width,
            height,
            image: target,
            palette,
            flow,
            lines,
        } = *input;
        let n = width * height;
        assert_eq!(target.len(), n, "target size");
        assert!(palette.len() >= 2, "at least a background and one layer");
        let flow = flow.filter(|_| weights.flow != 0.0).map(|f| {
            assert_eq!(f.len(), n, "flow size");
            f.iter()
                .map(|t| {
                    let (x, y) = (f64::from(t[0]), f64::from(t[1]));
                    let norm = (x * x + y * y).sqrt();
                    if norm > 1e-12 && norm.is_finite() {
                        [x / norm, y / norm, norm]
                    } else {
                        [0.0, 0.0, 0.0]
                    }
                })
                .collect()
        });
        let lines = lines.filter(|_| weights.edge != 0.0).map(|l| {
            assert_eq!(l.len(), n, "lines size");
            (0..n)
                .map(|i| {
                    if !l[i] {
                        return Vec::new();
                    }
                    let (x, y) = ((i % width) as isize, (i / width) as isize);
                    let mut v = Vec::new();
                    for dy in -1..=1isize {
                        for dx in -1..=1isize {
                            if dx == 0 && dy == 0 {
                                continue;
                            }
                            let (nx, ny) = (x + dx, y + dy);
                            if nx >= 0 && ny >= 0 && (nx as usize) < width && (ny as usize) < height
                            {
                                let j = ny as usize * width + nx as usize;
                                if l[j] {
                                    v.push(j as u32);
                                }
                            }
                        }
                    }
                    v
                })
                .collect()
        });
        let m = palette.len() - 1;
        let n_lines = lines.as_ref().map_or(0, |l: &Vec<Vec<u32>>| {
            l.iter().filter(|nb| !nb.is_empty()).count()
        });
        let edge_scale = match edge_norm {
            EdgeNorm::LinePixels => weights.edge / (m as f64 * n_lines.max(1) as f64),
            EdgeNorm::Sum => weights.edge,
        };
        Energy {
            width,
            height,
            m,
            target: target.iter().map(|p| p.map(f64::from)).collect(),
            palette: palette.iter().map(|p| p.map(f64::from)).collect(),
            weights,
            edge_form,
            edge_scale,
            flow,
            lines,
        }
    }

    /// Number of unknowns (`m · N`).
    #[must_use]
    pub fn len(&self) -> usize {
        self.m * self.width * self.height
    }

    /// Whether there are no unknowns.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Which optional terms are active.
    #[must_use]
    pub fn terms(&self) -> Terms {
        Terms {
            flow: self.flow.is_some(),
            edge: self.lines.is_some(),
        }
    }

    /// A positive approximation of the Hessian's diagonal at `x` (pixel-major, one entry per
    /// unknown): the Gauss–Newton diagonal `2 ω_p/(K N) Σ_c (∂c_c/∂α_i)²` of `E_polynomial`,
    /// the exact diagonals of the spatial, flow and edge terms, and a floor of 1 % of the
    /// polynomial scale (a layer hidden under an opaque one has no curvature of its own). The
    /// concave `E_opaque` is left out. Its inverse is the solver's variable scaling.
    ///
    /// # Panics
    /// When `x` is not [`Energy::len`] long.
    #[must_use]
    pub fn curvature_diagonal(&self, x: &[f64]) -> Vec<f64> {
        let (w, h, m) = (self.width, self.height, self.m);
        let npx = w * h;
        assert_eq!(x.len(), m * npx);
        let nf = npx as f64;
        let cp = self.weights.polynomial / (3.0 * nf);
        let cs = self.weights.spatial / (m as f64 * nf);
        let cf = self.weights.flow / (m as f64 * nf);
        let ce = self.edge_scale;
        let floor = 0.01 * 2.0 * cp.abs().max(1e-12 / nf);
        let mut out = vec![0.0; m * npx];
        out.par_chunks_mut(CHUNK * m)
            .enumerate()
            .for_each(|(ci, oc)| {
                let mut below = vec![[0.0f64; 3]; m + 1];
                for (k, op) in oc.chunks_mut(m).enumerate() {
                    let p = ci * CHUNK + k;
                    let a = &x[p * m..p * m + m];
                    below[0] = self.palette[0];
                    for i in 0..m {
                        let col = self.palette[i + 1];
                        for c in 0..3 {
                            below[i + 1][c] = a[i] * col[c] + (1.0 - a[i]) * below[i][c];
                        }
                    }
                    let (col, row) = (p % w, p / w);
                    let mut coupling = floor;
                    if cs != 0.0 {
                        let deg = usize::from(col + 1 < w)
                            + usize::from(row + 1 < h)
                            + usize::from(col > 0)
                            + usize::from(row > 0);
                        coupling += 2.0 * cs * deg as f64;
                    }
                    if let Some(flow) = &self.flow {
                        let [fa, fb, fw] = flow[p];
                        let own =
                            if col + 1 < w { fa } else { 0.0 } + if row + 1 < h { fb } else { 0.0 };
                        coupling += 2.0 * cf * fw * own * own;
                        if col > 0 {
                            let [la, _, lw] = flow[p - 1];
                            coupling += 2.0 * cf * lw * la * la;
                        }
                        if row > 0 {
                            let [_, ub, uw] = flow[p - w];
                            coupling += 2.0 * cf * uw * ub * ub;
                        }
                    }
                    if let Some(lines) = &self.lines {
                        let deg = lines[p].len() as f64;
                        coupling += match self.edge_form {
                            EdgeForm::SquaredLaplacian => 2.0 * ce * (deg * deg + deg),
                            EdgeForm::Dirichlet => 2.0 * ce * deg,
                        };
                    }
                    // ∂c/∂α_i = Π_{j>i}(1 − α_j)(C_i − c_{i−1}).
                    let mut prod = 1.0;
                    for i in (0..m).rev() {
                        let colr = self.palette[i + 1];
                        let mut j2 = 0.0;
                        for c in 0..3 {
                            let jc = prod * (colr[c] - below[i][c]);
                            j2 += jc * jc;
                        }
                        op[i] = 2.0 * cp * j2 + coupling;
                        prod *= 1.0 - a[i];
                    }
                }
            });
        out
    }

    /// The energy at `x` (pixel-major opacities); writes its gradient into `grad`.
    /// Deterministic: partial sums are formed per fixed chunk and added in order, whatever the
    /// number of threads.
    ///
    /// # Panics
    /// When `x` or `grad` is not [`Energy::len`] long.
    pub fn eval(&self, x: &[f64], grad: &mut [f64]) -> f64 {
        let (w, h, m) = (self.width, self.height, self.m);
        let npx = w * h;
        assert_eq!(x.len(), m * npx);
        assert_eq!(grad.len(), m * npx);
        let nf = npx as f64;
        let cp = self.weights.polynomial / (3.0 * nf);
        let co = self.weights.opaque / (m as f64 * nf);
        let cs = self.weights.spatial / (m as f64 * nf);
        let cf = self.weights.flow / (m as f64 * nf);
        // Eq. 4.8 is a sum, not a mean (see the module docs).
        let ce = self.edge_scale;

        // Per-pixel auxiliary values for the neighbour-coupled terms.
        let d: Option<Vec<f64>> = self.flow.as_ref().map(|flow| {
            let mut d = vec![0.0; m * npx];
            d.par_chunks_mut(CHUNK * m)
                .enumerate()
                .for_each(|(ci, dc)| {
                    for (k, di) in dc.chunks_mut(m).enumerate() {
                        let p = ci * CHUNK + k;
                        let (col, row) = (p % w, p / w);
                        let [a, b, _] = flow[p];
                        for (i, dv) in di.iter_mut().enumerate() {
                            let v = x[p * m + i];
                            let dx = if col + 1 < w {
                                x[(p + 1) * m + i] - v
                            } else {
                                0.0
                            };
                            let dy = if row + 1 < h {
                                x[(p + w) * m + i] - v
                            } else {
                                0.0
                            };
                            *dv = a * dx + b * dy;
                        }
                    }
                });
            d
        });
        let q: Option<Vec<f64>> = match (&self.lines, self.edge_form) {
            (Some(lines), EdgeForm::SquaredLaplacian) => {
                let mut q = vec![0.0; m * npx];
                q.par_chunks_mut(CHUNK * m)
                    .enumerate()
                    .for_each(|(ci, qc)| {
                        for (k, qi) in qc.chunks_mut(m).enumerate() {
                            let p = ci * CHUNK + k;
                            let nb = &lines[p];
                            if nb.is_empty() {
                                continue;
                            }
                            for (i, qv) in qi.iter_mut().enumerate() {
                                let mut s = nb.len() as f64 * x[p * m + i];
                                for &j in nb {
                                    s -= x[j as usize * m + i];
                                }
                                *qv = s;
                            }
                        }
                    });
                Some(q)
            }
            _ => None,
        };

        let partial: Vec<f64> = grad
            .par_chunks_mut(CHUNK * m)
            .enumerate()
            .map(|(ci, gc)| {
                let mut e = 0.0;
                let mut back = vec![0.0f64; m];
                let mut below = vec![[0.0f64; 3]; m + 1];
                for (k, g) in gc.chunks_mut(m).enumerate() {
                    let p = ci * CHUNK + k;
                    let a = &x[p * m..p * m + m];
                    g.fill(0.0);
                    // Polynomial term: forward composite, then reverse-mode gradient.
                    if cp != 0.0 {
                        below[0] = self.palette[0];
                        for i in 0..m {
                            let col = self.palette[i + 1];
                            for c in 0..3 {
                                below[i + 1][c] = a[i] * col[c] + (1.0 - a[i]) * below[i][c];
                            }
                        }
                        let t = self.target[p];
                        let mut r = [0.0; 3];
                        for c in 0..3 {
                            r[c] = below[m][c] - t[c];
                            e += cp * r[c] * r[c];
                        }
                        // d c_m / d α_i = Π_{j>i}(1 − α_j) (C_i − c_{i−1}).
                        let mut gr = r.map(|v| 2.0 * cp * v);
                        for i in (0..m).rev() {
                            let col = self.palette[i + 1];
                            let mut s = 0.0;
                            for c in 0..3 {
                                s += gr[c] * (col[c] - below[i][c]);
                            }
                            back[i] = s;
                            for v in &mut gr {
                                *v *= 1.0 - a[i];
                            }
                        }
                        for i in 0..m {
                            g[i] += back[i];
                        }
                    }
                    // Opaque term (with Tan's minus sign: sparsity).
                    if co != 0.0 {
                        for i in 0..m {
                            let u = 1.0 - a[i];
                            e -= co * u * u;
                            g[i] += 2.0 * co * u;
                        }
                    }
                    let (col, row) = (p % w, p / w);
                    // Spatial term: forward differences; gradient gathered from the four edges.
                    if cs != 0.0 {
                        for i in 0..m {
                            let v = a[i];
                            let mut gi = 0.0;
                            if col + 1 < w {
                                let dv = x[(p + 1) * m + i] - v;
                                e += cs * dv * dv;
                                gi -= 2.0 * cs * dv;
                            }
                            if row + 1 < h {
                                let dv = x[(p + w) * m + i] - v;
                                e += cs * dv * dv;
                                gi -= 2.0 * cs * dv;
                            }
                            if col > 0 {
                                gi += 2.0 * cs * (v - x[(p - 1) * m + i]);
                            }
                            if row > 0 {
                                gi += 2.0 * cs * (v - x[(p - w) * m + i]);
                            }
                            g[i] += gi;
                        }
                    }
                    // Flow term (Eq. 4.6): E = Σ ‖t‖ d², d = t̂·∇α.
                    if let (Some(flow), Some(d)) = (&self.flow, &d) {
                        let [fa, fb, fw] = flow[p];
                        let own = -(if col + 1 < w { fa } else { 0.0 }
                            + if row + 1 < h { fb } else { 0.0 });
                        for i in 0..m {
                            let dp = d[p * m + i];
                            e += cf * fw * dp * dp;
                            let mut gi = 2.0 * cf * fw * dp * own;
                            if col > 0 {
                                let [la, _, lw] = flow[p - 1];
                                gi += 2.0 * cf * lw * d[(p - 1) * m + i] * la;
                            }
                            if row > 0 {
                                let [_, ub, uw] = flow[p - w];
                                gi += 2.0 * cf * uw * d[(p - w) * m + i] * ub;
                            }
                            g[i] += gi;
                        }
                    }
                    // Edge term (Eq. 4.8) on the coherent-line graph.
                    if let Some(lines) = &self.lines {
                        let nb = &lines[p];
                        if !nb.is_empty() {
                            match &q {
                                // ‖Lα‖²: gradient 2 L (L α).
                                Some(q) => {
                                    for i in 0..m {
                                        let qp = q[p * m + i];
                                        e += ce * qp * qp;
                                        let mut s = nb.len() as f64 * qp;
                                        for &j in nb {
                                            s -= q[j as usize * m + i];
                                        }
                                        g[i] += 2.0 * ce * s;
                                    }
                                }
                                // αᵀLα = Σ_{edges} (α_x − α_y)²: each edge once (j > p); gradient 2 L α.
                                None => {
                                    for i in 0..m {
                                        let v = a[i];
                                        let mut s = 0.0;
                                        for &j in nb {
                                            let dv = v - x[j as usize * m + i];
                                            s += dv;
                                            if (j as usize) > p {
                                                e += ce * dv * dv;
                                            }
                                        }
                                        g[i] += 2.0 * ce * s;
                                    }
                                }
                            }
                        }
                    }
                }
                e
            })
            .collect();
        partial.iter().sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problem(weights: Weights, form: EdgeForm) -> (Energy, Vec<f64>) {
        let (w, h) = (7, 5);
        let n = w * h;
        let target: Vec<[f32; 3]> = (0..n)
            .map(|i| [(i % 7) as f32 / 7.0, (i / 7) as f32 / 5.0, 0.3])
            .collect();
        let palette = [
            [1.0, 1.0, 1.0],
            [0.9, 0.1, 0.1],
            [0.1, 0.8, 0.2],
            [0.1, 0.1, 0.9],
        ];
        let flow: Vec<[f32; 2]> = (0..n)
            .map(|i| {
                let t = i as f32 * 0.37;
                [t.cos(), t.sin() * 0.5]
            })
            .collect();
        let lines: Vec<bool> = (0..n)
            .map(|i| (i % 7 == 3) || (i / 7 == 2 && i % 7 > 1))
            .collect();
        let input = SolveInput {
            width: w,
            height: h,
            image: &target,
            palette: &palette,
            flow: Some(&flow),
            lines: Some(&lines),
        };
        let e = Energy::new(&input, weights, form, EdgeNorm::Sum);
        let x: Vec<f64> = (0..e.len())
            .map(|i| 0.1 + 0.8 * ((i * 7919) % 97) as f64 / 97.0)
            .collect();
        (e, x)
    }

    fn check_gradient(weights: Weights, form: EdgeForm) {
        let (e, x) = problem(weights, form);
        let mut g = vec![0.0; e.len()];
        e.eval(&x, &mut g);
        let mut scratch = vec![0.0; e.len()];
        let h = 1e-6;
        for k in (0..e.len()).step_by(3) {
            let mut xp = x.clone();
            xp[k] += h;
            let fp = e.eval(&xp, &mut scratch);
            xp[k] -= 2.0 * h;
            let fm = e.eval(&xp, &mut scratch);
            let fd = (fp - fm) / (2.0 * h);
            let tol = 1e-6 * (1.0 + fd.abs());
            assert!(
                (fd - g[k]).abs() < tol,
                "d/dx[{k}]: analytic {} vs finite difference {fd}",
                g[k]
            );
        }
    }

    #[test]
    fn gradient_matches_finite_differences_eq_4_3() {
        check_gradient(Weights::EQ_4_3, EdgeForm::SquaredLaplacian);
    }

    #[test]
    fn gradient_matches_finite_differences_eq_4_9() {
        check_gradient(Weights::EQ_4_9, EdgeForm::SquaredLaplacian);
    }

    #[test]
    fn gradient_matches_finite_differences_dirichlet_edges() {
        check_gradient(
            Weights {
                edge: 3.0,
                ..Weights::EQ_4_9
            },
            EdgeForm::Dirichlet,
        );
    }

    #[test]
    fn gradient_matches_finite_differences_all_terms() {
        check_gradient(
            Weights {
                polynomial: 375.0,
                opaque: 1.0,
                spatial: 10.0,
                flow: 10.0,
                edge: 1.0,
            },
            EdgeForm::SquaredLaplacian,
        );
    }

    #[test]
    fn curvature_diagonal_matches_finite_differences_of_the_gradient() {
        // Without the (left-out, concave) opaque term and at a point where the Gauss–Newton
        // approximation is exact for the diagonal up to the residual term, compare with
        // finite differences of the gradient of the quadratic terms alone.
        let weights = Weights {
            polynomial: 0.0,
            opaque: 0.0,
            spatial: 10.0,
            flow: 10.0,
            edge: 1.0,
        };
        let (e, x) = problem(weights, EdgeForm::SquaredLaplacian);
        let diag = e.curvature_diagonal(&x);
        let (mut g0, mut g1) = (vec![0.0; e.len()], vec![0.0; e.len()]);
        e.eval(&x, &mut g0);
        for k in (0..e.len()).step_by(5) {
            let mut xp = x.clone();
            xp[k] += 1e-4;
            e.eval(&xp, &mut g1);
            let fd = (g1[k] - g0[k]) / 1e-4;
            // The floor is 1 % of the (here zero) polynomial scale: negligible.
            assert!(
                (fd - diag[k]).abs() < 1e-6 * (1.0 + fd.abs()),
                "[{k}] {fd} vs {}",
                diag[k]
            );
        }
    }

    #[test]
    fn energy_is_independent_of_thread_count() {
        let (e, x) = problem(Weights::EQ_4_9, EdgeForm::SquaredLaplacian);
        let run = |threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut g = vec![0.0; e.len()];
            let f = pool.install(|| e.eval(&x, &mut g));
            (
                f.to_bits(),
                g.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            )
        };
        assert_eq!(run(1), run(3));
    }
}
