//! He, Sun & Tang's guided filter ("Guided Image Filtering", IEEE TPAMI 35(6), 2013), the
//! edge-preserving filter whose kernel `W_ij(I)` is Eq. 5.5 of the thesis:
//!
//! `q_i = Σ_j W_ij(I) p_j`, `W_ij(I) = 1/|ω|² Σ_{k:(i,j)∈ω_k} (1 + (I_i − μ_k)ᵀ(Σ_k + εU)⁻¹(I_j − μ_k))`
//!
//! computed, as in the paper (Algorithm 1 and its colour form, Eqs. 19–21), through the local
//! linear model `q_i = ā_iᵀ I_i + b̄_i` with, per window `ω_k` of radius `r` (side `2r + 1`):
//!
//! - `a_k = (Σ_k + εU)⁻¹ (mean_k(I p) − μ_k p̄_k)` (grey guide: `cov_k(I, p) / (σ_k² + ε)`),
//! - `b_k = p̄_k − a_kᵀ μ_k`,
//! - `ā_i`, `b̄_i` the means of `a_k`, `b_k` over the windows that contain `i`.
//!
//! Every mean is a box filter ([`box_sum`], running sums: `O(N)` whatever the radius) divided
//! by the number of image pixels in the window: windows are clipped at the image border (as
//! in the paper's MATLAB code, `N = boxfilter(ones)`), not reflected. Sums run in `f64`,
//! images are `f32`.

use rayon::prelude::*;

/// Box sums of radius `r`: `dst(x, y) = Σ src(x', y')` over `|x' − x| ≤ r`, `|y' − y| ≤ r`
/// inside the `width × height` image (windows are clipped at the border). Separable running
/// sums (vertical, then horizontal) accumulated in `f64`: `O(N)` whatever `r`.
///
/// # Panics
/// When `src` or `dst` does not hold `width · height` values.
pub fn box_sum(src: &[f32], width: usize, height: usize, r: usize, dst: &mut [f32]) {
    assert_eq!(
        src.len(),
        width * height,
        "box_sum: src is not width x height"
    );
    box_sum_rows(
        |y, row| row.copy_from_slice(&src[y * width..(y + 1) * width]),
        width,
        height,
        r,
        dst,
    );
}

/// [`box_sum`] of an image given row by row: `row(y, buf)` fills `buf` (`width` values) with
/// row `y` (each row is asked for twice), so products of planes need no buffer of their own.
///
/// # Panics
/// When `dst` does not hold `width · height` values.
pub fn box_sum_rows(
    mut row: impl FnMut(usize, &mut [f32]),
    width: usize,
    height: usize,
    r: usize,
    dst: &mut [f32],
) {
    let (w, h) = (width, height);
    assert_eq!(dst.len(), w * h, "box_sum: dst is not width x height");
    if w == 0 || h == 0 {
        return;
    }
    // Vertical pass into dst.
    let mut acc = vec![0f64; w];
    let mut ad = vec![0f32; w];
    let mut sb = vec![0f32; w];
    for y in 0..=r.min(h - 1) {
        row(y, &mut ad);
        for (a, &v) in acc.iter_mut().zip(&ad) {
            *a += f64::from(v);
        }
    }
    for y in 0..h {
        let out = &mut dst[y * w..(y + 1) * w];
        for (o, &a) in out.iter_mut().zip(&acc) {
            *o = a as f32;
        }
        let add = y + r + 1 < h;
        let sub = y >= r;
        if add {
            row(y + r + 1, &mut ad);
        }
        if sub {
            row(y - r, &mut sb);
        }
        match (add, sub) {
            (true, true) => {
                for ((a, &p), &m) in acc.iter_mut().zip(&ad).zip(&sb) {
                    *a += f64::from(p) - f64::from(m);
                }
            }
            (true, false) => {
                for (a, &p) in acc.iter_mut().zip(&ad) {
                    *a += f64::from(p);
                }
            }
            (false, true) => {
                for (a, &m) in acc.iter_mut().zip(&sb) {
                    *a -= f64::from(m);
                }
            }
            (false, false) => {}
        }
    }
    // Horizontal pass, in place, four rows at a time (independent running sums).
    let mut lines = vec![0f32; 4 * w];
    for rows in dst.chunks_mut(4 * w) {
        let k = rows.len() / w;
        lines[..rows.len()].copy_from_slice(rows);
        if k == 4 {
            horizontal4(&lines, w, r, rows);
        } else {
            for j in 0..k {
                horizontal(&lines[j * w..(j + 1) * w], r, &mut rows[j * w..(j + 1) * w]);
            }
        }
    }
}

/// Running sum of radius `r` along one row.
fn horizontal(line: &[f32], r: usize, out: &mut [f32]) {
    let w = line.len();
    let mut s: f64 = line[..=r.min(w - 1)].iter().map(|&v| f64::from(v)).sum();
    for x in 0..w {
        out[x] = s as f32;
        if x + r + 1 < w {
            s += f64::from(line[x + r + 1]);
        }
        if x >= r {
            s -= f64::from(line[x - r]);
        }
    }
}

/// [`horizontal`] on four rows of width `w` at once (`lines` and `out` hold them in turn).
fn horizontal4(lines: &[f32], w: usize, r: usize, out: &mut [f32]) {
    if 2 * r + 2 > w {
        for j in 0..4 {
            horizontal(&lines[j * w..(j + 1) * w], r, &mut out[j * w..(j + 1) * w]);
        }
        return;
    }
    let (l0, rest) = lines.split_at(w);
    let (l1, rest) = rest.split_at(w);
    let (l2, l3) = rest.split_at(w);
    let (o0, rest) = out.split_at_mut(w);
    let (o1, rest) = rest.split_at_mut(w);
    let (o2, o3) = rest.split_at_mut(w);
    let ls = [l0, l1, l2, l3];
    let mut s = ls.map(|l| l[..=r].iter().map(|&v| f64::from(v)).sum::<f64>());
    // Head: x < r, only additions (x + r + 1 < w holds since 2r + 2 <= w).
    for x in 0..r {
        o0[x] = s[0] as f32;
        o1[x] = s[1] as f32;
        o2[x] = s[2] as f32;
        o3[x] = s[3] as f32;
        for (sj, l) in s.iter_mut().zip(ls) {
            *sj += f64::from(l[x + r + 1]);
        }
    }
    // Middle: both ends move.
    for x in r..w - r - 1 {
        o0[x] = s[0] as f32;
        o1[x] = s[1] as f32;
        o2[x] = s[2] as f32;
        o3[x] = s[3] as f32;
        s[0] += f64::from(l0[x + r + 1]) - f64::from(l0[x - r]);
        s[1] += f64::from(l1[x + r + 1]) - f64::from(l1[x - r]);
        s[2] += f64::from(l2[x + r + 1]) - f64::from(l2[x - r]);
        s[3] += f64::from(l3[x + r + 1]) - f64::from(l3[x - r]);
    }
    // Tail: only subtractions.
    for x in w - r - 1..w {
        o0[x] = s[0] as f32;
        o1[x] = s[1] as f32;
        o2[x] = s[2] as f32;
        o3[x] = s[3] as f32;
        for (sj, l) in s.iter_mut().zip(ls) {
            *sj -= f64::from(l[x - r]);
        }
    }
}

/// Number of image pixels in each window along one axis: `min(i + r, n − 1) − max(i − r, 0) + 1`.
fn counts(n: usize, r: usize) -> Vec<f32> {
    (0..n)
        .map(|i| ((i + r).min(n - 1) - i.saturating_sub(r) + 1) as f32)
        .collect()
}

/// The guided filter with a grey guide (He et al. Algorithm 1): `q = mean(a)·I + mean(b)`,
/// `a = cov(I, p) / (var(I) + eps)`, `b = mean(p) − a·mean(I)` over windows of radius
/// `radius`.
///
/// # Panics
/// When `guide` or `p` does not hold `width · height` values.
#[must_use]
pub fn guided_filter_gray(
    guide: &[f32],
    p: &[f32],
    width: usize,
    height: usize,
    radius: usize,
    eps: f32,
) -> Vec<f32> {
    let n = width * height;
    assert_eq!(guide.len(), n, "guide is not width x height");
    assert_eq!(p.len(), n, "p is not width x height");
    if n == 0 {
        return Vec::new();
    }
    let (cx, cy) = (counts(width, radius), counts(height, radius));
    let count = |i: usize| f64::from(cx[i % width] * cy[i / width]);
    let ii: Vec<f32> = guide.iter().map(|&v| v * v).collect();
    let ip: Vec<f32> = guide.iter().zip(p).map(|(&a, &b)| a * b).collect();
    let sums: Vec<Vec<f32>> = [guide, p, &ii, &ip]
        .par_iter()
        .map(|src| {
            let mut d = vec![0f32; n];
            box_sum(src, width, height, radius, &mut d);
            d
        })
        .collect();
    let mut a = vec![0f32; n];
    let mut b = vec![0f32; n];
    for i in 0..n {
        let c = count(i);
        let mi = f64::from(sums[0][i]) / c;
        let mp = f64::from(sums[1][i]) / c;
        let var = f64::from(sums[2][i]) / c - mi * mi;
        let cov = f64::from(sums[3][i]) / c - mi * mp;
        let ak = cov / (var + f64::from(eps));
        a[i] = ak as f32;
        b[i] = (mp - ak * mi) as f32;
    }
    let mut ma = vec![0f32; n];
    let mut mb = vec![0f32; n];
    rayon::join(
        || box_sum(&a, width, height, radius, &mut ma),
        || box_sum(&b, width, height, radius, &mut mb),
    );
    (0..n)
        .map(|i| ((f64::from(ma[i]) * f64::from(guide[i]) + f64::from(mb[i])) / count(i)) as f32)
        .collect()
}

/// A colour guide prepared for filtering many inputs (He et al. Eqs. 19–21): its planes, the
/// window means `μ_k` and the inverses `(Σ_k + εU)⁻¹`, which do not depend on the filtered
/// input. Filtering one input then costs 8 box filters ([`ColorGuide::filter_box`]), over
/// the whole image or any box of it.
#[derive(Clone, Debug)]
pub struct ColorGuide {
    width: usize,
    height: usize,
    radius: usize,
    /// Guide planes R, G, B.
    guide: [Vec<f32>; 3],
    /// Per pixel: the window means of R, G, B, then `(Σ_k + εU)⁻¹` (entries rr, rg, rb, gg,
    /// gb, bb).
    stats: Vec<[f32; 9]>,
    cx: Vec<f32>,
    cy: Vec<f32>,
}

impl ColorGuide {
    /// Prepares the guide `rgb` (interleaved, 3 values a pixel) for windows of radius `radius`
    /// and regulariser `eps` (on the guide's units squared).
    ///
    /// # Panics
    /// When `rgb` does not hold `3 · width · height` values, or `eps` is not positive and
    /// finite.
    #[must_use]
    pub fn new(rgb: &[f32], width: usize, height: usize, radius: usize, eps: f32) -> Self {
        let n = width * height;
        assert_eq!(rgb.len(), 3 * n, "guide is not width x height x 3");
        assert!(eps > 0.0 && eps.is_finite(), "eps must be positive");
        let guide: [Vec<f32>; 3] =
            std::array::from_fn(|c| rgb.iter().skip(c).step_by(3).copied().collect());
        let (cx, cy) = (counts(width, radius), counts(height, radius));
        // Sums of I_c and of the products I_c I_d (c ≤ d), all in parallel.
        const PAIRS: [(usize, usize); 6] = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];
        let sums: Vec<Vec<f32>> = (0..9)
            .into_par_iter()
            .map(|k| {
                let mut dst = vec![0f32; n];
                if k < 3 {
                    box_sum(&guide[k], width, height, radius, &mut dst);
                } else {
                    let (c, d) = PAIRS[k - 3];
                    let (gc, gd) = (&guide[c], &guide[d]);
                    let product = |y: usize, buf: &mut [f32]| {
                        let span = y * width..(y + 1) * width;
                        for ((o, &a), &b) in buf.iter_mut().zip(&gc[span.clone()]).zip(&gd[span]) {
                            *o = a * b;
                        }
                    };
                    box_sum_rows(product, width, height, radius, &mut dst);
                }
                dst
            })
            .collect();
        let eps = f64::from(eps);
        // Per pixel: means and the inverse of the regularised covariance (adjugate / det).
        let stats: Vec<[f32; 9]> = (0..n)
            .into_par_iter()
            .with_min_len(4096)
            .map(|i| {
                let c = 1.0 / f64::from(cx[i % width] * cy[i / width]);
                let m = [0, 1, 2].map(|k| f64::from(sums[k][i]) * c);
                let e = |k: usize| f64::from(sums[3 + k][i]) * c;
                let rr = e(0) - m[0] * m[0] + eps;
                let rg = e(1) - m[0] * m[1];
                let rb = e(2) - m[0] * m[2];
                let gg = e(3) - m[1] * m[1] + eps;
                let gb = e(4) - m[1] * m[2];
                let bb = e(5) - m[2] * m[2] + eps;
                let i_rr = gg * bb - gb * gb;
                let i_rg = gb * rb - rg * bb;
                let i_rb = rg * gb - gg * rb;
                let i_gg = rr * bb - rb * rb;
                let i_gb = rb * rg - rr * gb;
                let i_bb = rr * gg - rg * rg;
                let det = 1.0 / (rr * i_rr + rg * i_rg + rb * i_rb);
                [
                    m[0] as f32,
                    m[1] as f32,
                    m[2] as f32,
                    (i_rr * det) as f32,
                    (i_rg * det) as f32,
                    (i_rb * det) as f32,
                    (i_gg * det) as f32,
                    (i_gb * det) as f32,
                    (i_bb * det) as f32,
                ]
            })
            .collect();
        ColorGuide {
            width,
            height,
            radius,
            guide,
            stats,
            cx,
            cy,
        }
    }

    /// Image width.
    #[must_use]
    pub fn width(&self) -> usize {
        self.width
    }
    /// Image height.
    #[must_use]
    pub fn height(&self) -> usize {
        self.height
    }
    /// Window radius.
    #[must_use]
    pub fn radius(&self) -> usize {
        self.radius
    }

    /// Filters `p` over the whole image: [`Self::filter_box`] of the full box.
    ///
    /// # Panics
    /// When `p` does not hold `width · height` values.
    #[must_use]
    pub fn filter(&self, p: &[f32]) -> Vec<f32> {
        self.filter_box(p, [0, 0, self.width, self.height])
    }

    /// Filters an input that is zero outside the box `[x0, y0, x1, y1]` (`x1`, `y1`
    /// exclusive): `p` holds its values inside the box, row-major, and the result is the
    /// filter output `q` inside the box.
    ///
    /// The result equals filtering the whole image (with `p = 0` outside the box) at every
    /// pixel of the box whose `radius`-window meets only pixels of the box or pixels whose own
    /// `radius`-window holds no non-zero `p`: since `a_k = b_k = 0` wherever the window of `k`
    /// holds no input, clipping the box sums to the box loses nothing there. In particular a
    /// box holding the input's support dilated by `2·radius` (clipped to the image) gives
    /// exactly the full-image output, which is zero outside it.
    ///
    /// # Panics
    /// When the box is not inside the image or `p` does not hold its area.
    #[must_use]
    pub fn filter_box(&self, p: &[f32], bbox: [usize; 4]) -> Vec<f32> {
        let [x0, y0, x1, y1] = bbox;
        assert!(
            x0 <= x1 && y0 <= y1 && x1 <= self.width && y1 <= self.height,
            "box {bbox:?} outside the image"
        );
        let (bw, bh) = (x1 - x0, y1 - y0);
        let n = bw * bh;
        assert_eq!(p.len(), n, "p does not fill the box");
        if n == 0 {
            return Vec::new();
        }
        let r = self.radius;
        let at = |bx: usize, by: usize| (y0 + by) * self.width + x0 + bx;
        let count = |bx: usize, by: usize| f64::from(self.cx[x0 + bx] * self.cy[y0 + by]);
        let parallel = n >= 1 << 16;
        let boxed = |srcs: Vec<Vec<f32>>| -> Vec<Vec<f32>> {
            let run = |src: &Vec<f32>| {
                let mut d = vec![0f32; n];
                box_sum(src, bw, bh, r, &mut d);
                d
            };
            if parallel {
                srcs.par_iter().map(run).collect()
            } else {
                srcs.iter().map(run).collect()
            }
        };
        // Sums of p and of I_c p (c = 0, 1, 2), products made row by row.
        let sum_of = |c: usize| {
            let mut d = vec![0f32; n];
            if c == 0 {
                box_sum(p, bw, bh, r, &mut d);
            } else {
                let g = &self.guide[c - 1];
                let product = |by: usize, buf: &mut [f32]| {
                    let gi = at(0, by);
                    for ((o, &gv), &pv) in buf
                        .iter_mut()
                        .zip(&g[gi..gi + bw])
                        .zip(&p[by * bw..(by + 1) * bw])
                    {
                        *o = gv * pv;
                    }
                };
                box_sum_rows(product, bw, bh, r, &mut d);
            }
            d
        };
        let s: Vec<Vec<f32>> = if parallel {
            (0..4).into_par_iter().map(sum_of).collect()
        } else {
            (0..4).map(sum_of).collect()
        };
        // a_k (3 planes) and b_k.
        let mut ab: Vec<Vec<f32>> = (0..4).map(|_| vec![0f32; n]).collect();
        {
            let [a0, a1, a2, b] = &mut ab[..] else {
                unreachable!()
            };
            for by in 0..bh {
                for bx in 0..bw {
                    let k = by * bw + bx;
                    let sp = s[0][k];
                    if sp == 0.0 {
                        // No input in the window: a = 0, b = 0 exactly.
                        continue;
                    }
                    let i = at(bx, by);
                    let c = 1.0 / count(bx, by);
                    let st = &self.stats[i];
                    let mp = f64::from(sp) * c;
                    let m = [0, 1, 2].map(|q| f64::from(st[q]));
                    let cov = [1, 2, 3].map(|q| f64::from(s[q][k]) * c);
                    let cov = [cov[0] - m[0] * mp, cov[1] - m[1] * mp, cov[2] - m[2] * mp];
                    let v = |q: usize| f64::from(st[3 + q]);
                    let ar = v(0) * cov[0] + v(1) * cov[1] + v(2) * cov[2];
                    let ag = v(1) * cov[0] + v(3) * cov[1] + v(4) * cov[2];
                    let abb = v(2) * cov[0] + v(4) * cov[1] + v(5) * cov[2];
                    a0[k] = ar as f32;
                    a1[k] = ag as f32;
                    a2[k] = abb as f32;
                    b[k] = (mp - ar * m[0] - ag * m[1] - abb * m[2]) as f32;
                }
            }
        }
        let m = boxed(ab);
        let mut q = vec![0f32; n];
        for by in 0..bh {
            for bx in 0..bw {
                let k = by * bw + bx;
                let i = at(bx, by);
                let v = f64::from(m[0][k]) * f64::from(self.guide[0][i])
                    + f64::from(m[1][k]) * f64::from(self.guide[1][i])
                    + f64::from(m[2][k]) * f64::from(self.guide[2][i])
                    + f64::from(m[3][k]);
                q[k] = (v / count(bx, by)) as f32;
            }
        }
        q
    }
}

/// The guided filter with a colour guide (He et al. Eqs. 19–21) over the whole image:
/// [`ColorGuide::new`] then [`ColorGuide::filter`].
///
/// # Panics
/// As [`ColorGuide::new`] and [`ColorGuide::filter`].
#[must_use]
pub fn guided_filter_color(
    rgb: &[f32],
    p: &[f32],
    width: usize,
    height: usize,
    radius: usize,
    eps: f32,
) -> Vec<f32> {
    ColorGuide::new(rgb, width, height, radius, eps).filter(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn noise(n: usize, seed: u64) -> Vec<f32> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((s >> 40) as f32) / (1u64 << 24) as f32
            })
            .collect()
    }

    /// Window means by direct summation, `f64`.
    fn mean_ref(src: &[f64], w: usize, h: usize, r: usize) -> Vec<f64> {
        let mut out = vec![0.0; w * h];
        for y in 0..h {
            for x in 0..w {
                let (mut s, mut c) = (0.0, 0.0);
                for yy in y.saturating_sub(r)..(y + r + 1).min(h) {
                    for xx in x.saturating_sub(r)..(x + r + 1).min(w) {
                        s += src[yy * w + xx];
                        c += 1.0;
                    }
                }
                out[y * w + x] = s / c;
            }
        }
        out
    }

    /// Straightforward O(N r²) colour (or grey: `channels = 1`) guided filter, `f64`,
    /// solving the 3x3 system by Gaussian elimination.
    fn guided_ref(
        guide: &[f32],
        channels: usize,
        p: &[f32],
        w: usize,
        h: usize,
        r: usize,
        eps: f64,
    ) -> Vec<f64> {
        let n = w * h;
        let plane =
            |c: usize| -> Vec<f64> { (0..n).map(|i| f64::from(guide[i * channels + c])).collect() };
        let ip: Vec<Vec<f64>> = (0..channels).map(plane).collect();
        let pf: Vec<f64> = p.iter().map(|&v| f64::from(v)).collect();
        let mi: Vec<Vec<f64>> = ip.iter().map(|c| mean_ref(c, w, h, r)).collect();
        let mp = mean_ref(&pf, w, h, r);
        let mut corr = vec![vec![vec![0.0; n]; channels]; channels];
        for c in 0..channels {
            for d in 0..channels {
                let prod: Vec<f64> = (0..n).map(|i| ip[c][i] * ip[d][i]).collect();
                corr[c][d] = mean_ref(&prod, w, h, r);
            }
        }
        let mip: Vec<Vec<f64>> = (0..channels)
            .map(|c| {
                mean_ref(
                    &(0..n).map(|i| ip[c][i] * pf[i]).collect::<Vec<_>>(),
                    w,
                    h,
                    r,
                )
            })
            .collect();
        let mut a = vec![vec![0.0; n]; channels];
        let mut b = vec![0.0; n];
        for i in 0..n {
            let mut m = vec![vec![0.0; channels + 1]; channels];
            for c in 0..channels {
                for d in 0..channels {
                    m[c][d] = corr[c][d][i] - mi[c][i] * mi[d][i] + if c == d { eps } else { 0.0 };
                }
                m[c][channels] = mip[c][i] - mi[c][i] * mp[i];
            }
            for col in 0..channels {
                for row in col + 1..channels {
                    let f = m[row][col] / m[col][col];
                    let pivot = m[col].clone();
                    for (v, pv) in m[row][col..].iter_mut().zip(&pivot[col..]) {
                        *v -= f * pv;
                    }
                }
            }
            let mut x = vec![0.0; channels];
            for row in (0..channels).rev() {
                let mut s = m[row][channels];
                for k in row + 1..channels {
                    s -= m[row][k] * x[k];
                }
                x[row] = s / m[row][row];
            }
            let mut bb = mp[i];
            for c in 0..channels {
                a[c][i] = x[c];
                bb -= x[c] * mi[c][i];
            }
            b[i] = bb;
        }
        let ma: Vec<Vec<f64>> = a.iter().map(|c| mean_ref(c, w, h, r)).collect();
        let mb = mean_ref(&b, w, h, r);
        (0..n)
            .map(|i| (0..channels).map(|c| ma[c][i] * ip[c][i]).sum::<f64>() + mb[i])
            .collect()
    }

    fn max_diff(a: &[f32], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(&x, &y)| (f64::from(x) - y).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn box_sum_matches_direct_sums() {
        for (w, h, r) in [(13, 7, 2), (5, 9, 6), (1, 1, 3), (16, 16, 0)] {
            let src = noise(w * h, 7);
            let mut d = vec![0f32; w * h];
            box_sum(&src, w, h, r, &mut d);
            let f: Vec<f64> = src.iter().map(|&v| f64::from(v)).collect();
            let m = mean_ref(&f, w, h, r);
            let c = counts(w, r);
            let cy = counts(h, r);
            for i in 0..w * h {
                let want = m[i] * f64::from(c[i % w] * cy[i / w]);
                assert!((f64::from(d[i]) - want).abs() < 1e-5, "{w}x{h} r{r}");
            }
        }
    }

    #[test]
    fn gray_filter_matches_the_reference() {
        for (w, h, r, eps) in [(23, 17, 3, 1e-3), (9, 31, 5, 1e-2), (12, 12, 1, 1e-4)] {
            let g = noise(w * h, 1);
            let p: Vec<f32> = noise(w * h, 2)
                .iter()
                .map(|&v| if v > 0.5 { 1.0 } else { 0.0 })
                .collect();
            let ours = guided_filter_gray(&g, &p, w, h, r, eps as f32);
            let want = guided_ref(&g, 1, &p, w, h, r, eps);
            let d = max_diff(&ours, &want);
            assert!(d < 1e-5, "{w}x{h} r{r} eps{eps}: {d}");
        }
    }

    #[test]
    fn color_filter_matches_the_reference_whole_and_in_boxes() {
        for (w, h, r, eps) in [(23, 17, 3, 1e-3), (9, 31, 5, 1e-2), (16, 12, 2, 1e-4)] {
            let g = noise(3 * w * h, 3);
            let p = noise(w * h, 4);
            let guide = ColorGuide::new(&g, w, h, r, eps as f32);
            let ours = guide.filter(&p);
            let want = guided_ref(&g, 3, &p, w, h, r, eps);
            let d = max_diff(&ours, &want);
            assert!(d < 1e-5, "{w}x{h} r{r} eps{eps}: {d}");
            // An input supported on a small box: filtering in the box grown by 2r is exact.
            let (sx0, sy0, sx1, sy1) = (w / 3, h / 3, w / 3 + 4, h / 3 + 3);
            let mut sparse = vec![0f32; w * h];
            for y in sy0..sy1 {
                for x in sx0..sx1 {
                    sparse[y * w + x] = p[y * w + x];
                }
            }
            let full = guided_ref(&g, 3, &sparse, w, h, r, eps);
            let bbox = [
                sx0.saturating_sub(2 * r),
                sy0.saturating_sub(2 * r),
                (sx1 + 2 * r).min(w),
                (sy1 + 2 * r).min(h),
            ];
            let boxed: Vec<f32> = (bbox[1]..bbox[3])
                .flat_map(|y| (bbox[0]..bbox[2]).map(move |x| (x, y)))
                .map(|(x, y)| sparse[y * w + x])
                .collect();
            let q = guide.filter_box(&boxed, bbox);
            let bw = bbox[2] - bbox[0];
            for y in 0..h {
                for x in 0..w {
                    let inside = x >= bbox[0] && x < bbox[2] && y >= bbox[1] && y < bbox[3];
                    let ours = if inside {
                        f64::from(q[(y - bbox[1]) * bw + x - bbox[0]])
                    } else {
                        0.0
                    };
                    assert!(
                        (ours - full[y * w + x]).abs() < 1e-5,
                        "box {bbox:?} at {x},{y}"
                    );
                }
            }
        }
    }
}
