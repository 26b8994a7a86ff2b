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
//! Every mean is a box filter (running sums: `O(N)` whatever the radius) divided by the
//! number of image pixels in the window: windows are clipped at the image border (as in the
//! paper's MATLAB code, `N = boxfilter(ones)`), not reflected. Sums run in `f64`, images are
//! `f32`.
//!
//! The grey filter runs whole-image box filters ([`box_sum`]). The colour filter, with 13
//! window sums a pixel before `a`, `b` and 4 after, is streamed instead: strips of rows, each
//! keeping running column sums of the quantities it needs (`I`, `I Iᵀ`, `p`, `I p`, made on
//! the fly from the guide and the input) and a ring of the last `2r + 2` rows of `a`, `b`, so
//! that no full-size intermediate image is written: a whole-image version, with some 30 such
//! buffers a call, spent much of its time on their page faults and memory traffic.

use rayon::prelude::*;
use relievo_nodes_image::raster;

/// Box sums of radius `r`: `dst(x, y) = Σ src(x', y')` over `|x' − x| ≤ r`, `|y' − y| ≤ r`
/// inside the `width × height` image (windows are clipped at the border): the raster
/// toolkit's [`raster::box_sum`], for this crate's `(slice, width, height)` callers.
///
/// # Panics
/// When `src` or `dst` does not hold `width · height` values.
pub fn box_sum(src: &[f32], width: usize, height: usize, r: usize, dst: &mut [f32]) {
    raster::box_sum(
        raster::Grid::new(src, width, height).expect("box_sum: src is not width x height"),
        r,
        raster::GridMut::new(dst, width, height).expect("box_sum: dst is not width x height"),
    );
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

/// Rows per strip of the streaming colour filter ([`filter_rows`]). Strips are filtered
/// independently (in parallel), each starting its running sums afresh from its own first
/// rows, so the rounding of every sum depends on where strips start: the layout depends only
/// on the image height and the radius, never on the thread count, which keeps the output
/// byte-identical at any thread count. At least `8r` rows a strip keep the `2r` rows of `a`,
/// `b` that neighbouring strips both compute a small share of the work.
fn strip_rows(h: usize, r: usize) -> usize {
    r.saturating_mul(8).max(h.div_ceil(8).min(128)).max(16)
}

/// Adds `v` to `acc`, lane by lane.
#[inline(always)]
fn add_lanes<const N: usize>(acc: &mut [f64; N], v: &[f64; N]) {
    for (a, &b) in acc.iter_mut().zip(v) {
        *a += b;
    }
}

/// Vertical window sums of row `y` from scratch: `col[x] = Σ load(y')(x)` over the rows `y'`
/// of the window of `y` clipped to `0..h`, top to bottom. `load(y)` gives row `y`'s
/// quantities by column.
fn sweep_start<const N: usize, F, G>(
    col: &mut Vec<[f64; N]>,
    w: usize,
    h: usize,
    r: usize,
    y: usize,
    load: &F,
) where
    F: Fn(usize) -> G,
    G: Fn(usize) -> [f64; N],
{
    col.clear();
    col.resize(w, [0.0; N]);
    for yy in y.saturating_sub(r)..=(y + r).min(h - 1) {
        let row = load(yy);
        for (x, c) in col.iter_mut().enumerate() {
            add_lanes(c, &row(x));
        }
    }
}

/// Moves the vertical window sums `col` from row `y` to row `y + 1` (a running sum: `O(1)` a
/// column whatever the radius): adds row `y + r + 1` and removes row `y − r` where they are
/// inside the image. The rows are asked for again rather than kept: they are cheap to make
/// from the guide and the input, and still in cache.
fn sweep_advance<const N: usize, F, G>(col: &mut [[f64; N]], h: usize, r: usize, y: usize, load: &F)
where
    F: Fn(usize) -> G,
    G: Fn(usize) -> [f64; N],
{
    let add = (y + r + 1 < h).then(|| load(y + r + 1));
    let sub = (y >= r).then(|| load(y - r));
    match (add, sub) {
        (Some(add), Some(sub)) => {
            for (x, c) in col.iter_mut().enumerate() {
                let (a, s) = (add(x), sub(x));
                for ((c, a), s) in c.iter_mut().zip(a).zip(s) {
                    *c += a - s;
                }
            }
        }
        (Some(add), None) => {
            for (x, c) in col.iter_mut().enumerate() {
                add_lanes(c, &add(x));
            }
        }
        (None, Some(sub)) => {
            for (x, c) in col.iter_mut().enumerate() {
                for (c, s) in c.iter_mut().zip(sub(x)) {
                    *c -= s;
                }
            }
        }
        (None, None) => {}
    }
}

/// Horizontal window sums of the column sums `col` (windows clipped to the row) by a running
/// sum from the left: `emit(x, s)` gets the window sums of pixel `x`, in order.
#[inline(always)]
fn sweep_row<const N: usize>(col: &[[f64; N]], r: usize, mut emit: impl FnMut(usize, &[f64; N])) {
    let w = col.len();
    let mut s = [0.0; N];
    for c in &col[..=r.min(w - 1)] {
        add_lanes(&mut s, c);
    }
    // After pixel x the window gains column x + r + 1 while x < add_end and loses column
    // x − r from x = sub_start on: four phases without per-pixel tests.
    let (add_end, sub_start) = (w.saturating_sub(r + 1), r.min(w));
    for x in 0..add_end.min(sub_start) {
        emit(x, &s);
        add_lanes(&mut s, &col[x + r + 1]);
    }
    if add_end > sub_start {
        for x in sub_start..add_end {
            emit(x, &s);
            let (a, m) = (&col[x + r + 1], &col[x - r]);
            for ((s, a), m) in s.iter_mut().zip(a).zip(m) {
                *s += a - m;
            }
        }
    } else {
        for x in add_end..sub_start {
            emit(x, &s);
        }
    }
    for x in add_end.max(sub_start)..w {
        emit(x, &s);
        for (s, m) in s.iter_mut().zip(&col[x - r]) {
            *s -= m;
        }
    }
}

/// `1 / |ω|` for the pixels of one row, `|ω| = cx[x] · cy` the number of image pixels in the
/// window; kept while `cy` does not change (all the rows away from the top and bottom).
#[derive(Clone, Debug, Default)]
struct InvCounts {
    cy: f32,
    row: Vec<f64>,
}

impl InvCounts {
    fn get(&mut self, cx: &[f32], cy: f32) -> &[f64] {
        if self.cy != cy || self.row.len() != cx.len() {
            self.row.clear();
            self.row.extend(cx.iter().map(|&c| 1.0 / f64::from(c * cy)));
            self.cy = cy;
        }
        &self.row
    }
}

/// Working memory of [`filter_rows`], for a first pass over `N` quantities a pixel.
#[derive(Clone, Debug, Default)]
struct Scratch<const N: usize> {
    /// Vertical window sums of the first pass (the `N` quantities) and of the second (`a`, `b`).
    col1: Vec<[f64; N]>,
    col2: Vec<[f64; 4]>,
    /// The last `2r + 2` rows of `a_k` (3 values) and `b_k`, cyclically.
    ring: Vec<[f32; 4]>,
    inv1: InvCounts,
    inv2: InvCounts,
}

/// Reusable working memory for [`ColorGuide::filter_box_with`]: `O(width · radius)` buffers
/// that many calls (one per region in soft segmentation) can share.
#[derive(Clone, Debug, Default)]
pub struct FilterScratch(Scratch<4>);

/// The image (or box) being filtered: size, radius and the window pixel counts by column and
/// by row (`|ω| = cx[x] · cy[y]`).
struct Grid<'a> {
    w: usize,
    h: usize,
    r: usize,
    cx: &'a [f32],
    cy: &'a [f32],
}

/// Both box-filter passes of the guided filter, streamed, for the output rows
/// `y0..y0 + out.len() / w`.
///
/// First pass: the window sums of the `N` quantities `load` gives (`I`, `p`, products)
/// become `(a_k, b_k) = ab(y, x, sums, 1 / |ω_k|)` row by row into a ring of `2r + 2`
/// rows; second pass: the window sums of `a`, `b` become `out = q(y, x, sums, 1 / |ω|)`.
/// Only `O(w · r)` memory is touched besides the inputs and `out` (no full-size
/// intermediate images, which cost more in page faults and memory traffic than in
/// arithmetic), sums run in `f64`. The strip needs `a`, `b` on rows `y0 − r .. y1 + r`,
/// hence first-pass sums from row `y0 − 2r` on.
fn filter_rows<const N: usize, F, G>(
    grid: &Grid,
    y0: usize,
    out: &mut [f32],
    load: &F,
    ab: impl Fn(usize, usize, &[f64; N], f64) -> [f32; 4],
    q: impl Fn(usize, usize, &[f64; 4], f64) -> f32,
    sc: &mut Scratch<N>,
) where
    F: Fn(usize) -> G,
    G: Fn(usize) -> [f64; N],
{
    let Grid { w, h, r, cx, cy } = *grid;
    let y1 = y0 + out.len() / w;
    let ya = y0.saturating_sub(r);
    let yb = (y1 + r).min(h);
    // Rows y − r − 1 ..= y + r are in use while output row y is made.
    let slots = (2 * r + 2).min(yb - ya);
    sc.ring.clear();
    sc.ring.resize(slots * w, [0.0; 4]);
    sc.inv1.row.clear();
    sc.inv2.row.clear();
    let mut next = ya;
    for yo in y0..y1 {
        while next <= (yo + r).min(h - 1) {
            if next == ya {
                sweep_start(&mut sc.col1, w, h, r, ya, load);
            } else {
                sweep_advance(&mut sc.col1, h, r, next - 1, load);
            }
            let inv = sc.inv1.get(cx, cy[next]);
            let slot = (next - ya) % slots;
            let row = &mut sc.ring[slot * w..(slot + 1) * w];
            sweep_row(&sc.col1, r, |x, s| row[x] = ab(next, x, s, inv[x]));
            next += 1;
        }
        let ring = &sc.ring;
        let rows = |y: usize| {
            let slot = (y - ya) % slots;
            let row = &ring[slot * w..(slot + 1) * w];
            move |x: usize| row[x].map(f64::from)
        };
        if yo == y0 {
            sweep_start(&mut sc.col2, w, h, r, yo, &rows);
        } else {
            sweep_advance(&mut sc.col2, h, r, yo - 1, &rows);
        }
        let inv = sc.inv2.get(cx, cy[yo]);
        let line = &mut out[(yo - y0) * w..(yo - y0 + 1) * w];
        sweep_row(&sc.col2, r, |x, s| line[x] = q(yo, x, s, inv[x]));
    }
}

/// The guide's first-pass quantities: `I_c` and the products `I_c I_d` (`c ≤ d`), exact in
/// `f64`.
#[inline(always)]
fn guide_quantities(g: [f32; 3]) -> [f64; 9] {
    let [r, g, b] = g.map(f64::from);
    [r, g, b, r * r, r * g, r * b, g * g, g * b, b * b]
}

/// The input's first-pass quantities: `p` and `I_c p`.
#[inline(always)]
fn input_quantities(g: [f32; 3], p: f32) -> [f64; 4] {
    let [r, g, b] = g.map(f64::from);
    let p = f64::from(p);
    [p, r * p, g * p, b * p]
}

/// [`guide_quantities`] then [`input_quantities`], for the one-pass filter.
#[inline(always)]
fn all_quantities(g: [f32; 3], p: f32) -> [f64; 13] {
    let [r, g, b] = g.map(f64::from);
    let p = f64::from(p);
    [
        r,
        g,
        b,
        r * r,
        r * g,
        r * b,
        g * g,
        g * b,
        b * b,
        p,
        r * p,
        g * p,
        b * p,
    ]
}

/// The window means `μ_k` and `(Σ_k + εU)⁻¹` (entries rr, rg, rb, gg, gb, bb, by the adjugate
/// over the determinant), He et al. Eq. 19, from the window sums of `I_c` and `I_c I_d` and
/// `c = 1 / |ω_k|`.
#[inline(always)]
fn guide_moments(s: &[f64; 9], c: f64, eps: f64) -> ([f64; 3], [f64; 6]) {
    let m = [s[0] * c, s[1] * c, s[2] * c];
    let rr = s[3] * c - m[0] * m[0] + eps;
    let rg = s[4] * c - m[0] * m[1];
    let rb = s[5] * c - m[0] * m[2];
    let gg = s[6] * c - m[1] * m[1] + eps;
    let gb = s[7] * c - m[1] * m[2];
    let bb = s[8] * c - m[2] * m[2] + eps;
    let i_rr = gg * bb - gb * gb;
    let i_rg = gb * rb - rg * bb;
    let i_rb = rg * gb - gg * rb;
    let i_gg = rr * bb - rb * rb;
    let i_gb = rb * rg - rr * gb;
    let i_bb = rr * gg - rg * rg;
    let det = 1.0 / (rr * i_rr + rg * i_rg + rb * i_rb);
    (m, [i_rr, i_rg, i_rb, i_gg, i_gb, i_bb].map(|v| v * det))
}

/// `a_k = (Σ_k + εU)⁻¹ (mean_k(I p) − μ_k p̄_k)` and `b_k = p̄_k − a_kᵀ μ_k` (He et al. Eqs.
/// 19–20) from the guide's window moments ([`guide_moments`]), the window sums `s` of `p`
/// and `I_c p`, and `c = 1 / |ω_k|`.
#[inline(always)]
fn coefficients(m: [f64; 3], v: [f64; 6], s: &[f64; 4], c: f64) -> [f32; 4] {
    if s[0] == 0.0 {
        // No input in the window: a = 0, b = 0 exactly (what makes filter_box exact).
        return [0.0; 4];
    }
    let mp = s[0] * c;
    let cov = [
        s[1] * c - m[0] * mp,
        s[2] * c - m[1] * mp,
        s[3] * c - m[2] * mp,
    ];
    let ar = v[0] * cov[0] + v[1] * cov[1] + v[2] * cov[2];
    let ag = v[1] * cov[0] + v[3] * cov[1] + v[4] * cov[2];
    let ab = v[2] * cov[0] + v[4] * cov[1] + v[5] * cov[2];
    [
        ar as f32,
        ag as f32,
        ab as f32,
        (mp - ar * m[0] - ag * m[1] - ab * m[2]) as f32,
    ]
}

/// `q_i = ā_iᵀ I_i + b̄_i` (He et al. Eq. 21) from the window sums `s` of `a` and `b` and
/// `c = 1 / |ω_i|` (the number of windows that contain `i`).
#[inline(always)]
fn output(g: [f32; 3], s: &[f64; 4], c: f64) -> f32 {
    let [r, g, b] = g.map(f64::from);
    ((s[0] * r + s[1] * g + s[2] * b + s[3]) * c) as f32
}

/// A colour guide prepared for filtering many inputs (He et al. Eqs. 19–21): its pixels, the
/// window means `μ_k` and the inverses `(Σ_k + εU)⁻¹`, which do not depend on the filtered
/// input. Filtering one input then costs the two streamed box-filter passes over `p`, `I p`
/// and over `a`, `b` ([`ColorGuide::filter_box`]), over the whole image or any box of it.
#[derive(Clone, Debug)]
pub struct ColorGuide {
    width: usize,
    height: usize,
    radius: usize,
    /// Guide pixels R, G, B.
    guide: Vec<[f32; 3]>,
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
        // A window wider than the image is the whole image: clamping keeps index sums small.
        let r = radius.min(width.max(height));
        let guide = rgb.as_chunks::<3>().0.to_vec();
        let (cx, cy) = (counts(width, r), counts(height, r));
        let mut stats = vec![[0f32; 9]; n];
        if n > 0 {
            // One streamed pass: the window sums of I and of I Iᵀ become the stored moments
            // row by row, in strips of rows (see strip_rows).
            let eps = f64::from(eps);
            let rows = strip_rows(height, r);
            let load = |y: usize| {
                let row = &guide[y * width..(y + 1) * width];
                move |x: usize| guide_quantities(row[x])
            };
            stats
                .par_chunks_mut(rows * width)
                .enumerate()
                .for_each_init(
                    || (Vec::new(), InvCounts::default()),
                    |(col, inv), (k, strip)| {
                        for (j, line) in strip.chunks_exact_mut(width).enumerate() {
                            let y = k * rows + j;
                            if j == 0 {
                                sweep_start(col, width, height, r, y, &load);
                            } else {
                                sweep_advance(col, height, r, y - 1, &load);
                            }
                            let inv = inv.get(&cx, cy[y]);
                            sweep_row(col, r, |x, s| {
                                let (m, v) = guide_moments(s, inv[x], eps);
                                let [m0, m1, m2] = m.map(|v| v as f32);
                                let [v0, v1, v2, v3, v4, v5] = v.map(|v| v as f32);
                                line[x] = [m0, m1, m2, v0, v1, v2, v3, v4, v5];
                            });
                        }
                    },
                );
        }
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
        self.filter_box_with(p, bbox, &mut FilterScratch::default())
    }

    /// [`Self::filter_box`] with working memory kept in `scratch` for the next call (the
    /// result does not depend on what `scratch` held).
    ///
    /// # Panics
    /// When the box is not inside the image or `p` does not hold its area.
    #[must_use]
    pub fn filter_box_with(
        &self,
        p: &[f32],
        bbox: [usize; 4],
        scratch: &mut FilterScratch,
    ) -> Vec<f32> {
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
        let r = self.radius.min(self.width.max(self.height));
        let grid = Grid {
            w: bw,
            h: bh,
            r,
            cx: &self.cx[x0..x1],
            cy: &self.cy[y0..y1],
        };
        // Box row `by`, column `bx` is image pixel `at(by) + bx`.
        let at = |by: usize| (y0 + by) * self.width + x0;
        let load = |by: usize| {
            let g = &self.guide[at(by)..at(by) + bw];
            let pr = &p[by * bw..(by + 1) * bw];
            move |bx: usize| input_quantities(g[bx], pr[bx])
        };
        let ab = |by: usize, bx: usize, s: &[f64; 4], c: f64| {
            let st = self.stats[at(by) + bx].map(f64::from);
            let m = [st[0], st[1], st[2]];
            let v = [st[3], st[4], st[5], st[6], st[7], st[8]];
            coefficients(m, v, s, c)
        };
        let q = |by: usize, bx: usize, s: &[f64; 4], c: f64| output(self.guide[at(by) + bx], s, c);
        let mut out = vec![0f32; n];
        let rows = strip_rows(bh, r);
        if n >= 1 << 16 && bh > rows {
            out.par_chunks_mut(rows * bw).enumerate().for_each_init(
                Scratch::default,
                |sc, (k, strip)| {
                    filter_rows(&grid, k * rows, strip, &load, ab, q, sc);
                },
            );
        } else {
            for (k, strip) in out.chunks_mut(rows * bw).enumerate() {
                filter_rows(&grid, k * rows, strip, &load, ab, q, &mut scratch.0);
            }
        }
        out
    }
}

/// The guided filter with a colour guide (He et al. Eqs. 19–21) over the whole image: the
/// filter of [`ColorGuide::new`] then [`ColorGuide::filter`], in one streamed pass that never
/// stores the guide's moments (they are used as soon as they are made, in `f64`), so the
/// result can differ from theirs by float rounding (at most `2.4e-7` on the bench image).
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
    let n = width * height;
    assert_eq!(rgb.len(), 3 * n, "guide is not width x height x 3");
    assert!(eps > 0.0 && eps.is_finite(), "eps must be positive");
    assert_eq!(p.len(), n, "p does not fill the box");
    if n == 0 {
        return Vec::new();
    }
    let guide = rgb.as_chunks::<3>().0;
    let r = radius.min(width.max(height));
    let (cx, cy) = (counts(width, r), counts(height, r));
    let grid = Grid {
        w: width,
        h: height,
        r,
        cx: &cx,
        cy: &cy,
    };
    let eps = f64::from(eps);
    let load = |y: usize| {
        let g = &guide[y * width..(y + 1) * width];
        let pr = &p[y * width..(y + 1) * width];
        move |x: usize| all_quantities(g[x], pr[x])
    };
    let ab = |_: usize, _: usize, s: &[f64; 13], c: f64| {
        let (gs, ps) = s.split_first_chunk::<9>().expect("13 lanes");
        let (m, v) = guide_moments(gs, c, eps);
        coefficients(m, v, ps.first_chunk::<4>().expect("13 lanes"), c)
    };
    let q = |y: usize, x: usize, s: &[f64; 4], c: f64| output(guide[y * width + x], s, c);
    let mut out = vec![0f32; n];
    let rows = strip_rows(height, r);
    out.par_chunks_mut(rows * width).enumerate().for_each_init(
        Scratch::default,
        |sc, (k, strip)| {
            filter_rows(&grid, k * rows, strip, &load, ab, q, sc);
        },
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn noise(n: usize, seed: u64) -> Vec<f32> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                ((relievo_nodes_image::raster::rng::lcg64(&mut s) >> 40) as f32)
                    / (1u64 << 24) as f32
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
            let (sx0, sy0) = (w / 3, h / 3);
            let (sparse, bbox, boxed) = sparse_box(&p, w, h, r, [sx0, sy0, sx0 + 4, sy0 + 3]);
            let full = guided_ref(&g, 3, &sparse, w, h, r, eps);
            assert_box_matches(&guide.filter_box(&boxed, bbox), bbox, &full, w, h);
        }
    }

    /// `q`, the filter output on `bbox`, equals `full` there and `full` is 0 outside it.
    fn assert_box_matches(q: &[f32], bbox: [usize; 4], full: &[f64], w: usize, h: usize) {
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

    /// Input supported on `[sx0, sx1) x [sy0, sy1)` of `p`, and the box grown by `2r` (where
    /// the filter output can be non-zero) with `p` restricted to it.
    fn sparse_box(
        p: &[f32],
        w: usize,
        h: usize,
        r: usize,
        support: [usize; 4],
    ) -> (Vec<f32>, [usize; 4], Vec<f32>) {
        let [sx0, sy0, sx1, sy1] = support;
        let mut sparse = vec![0f32; w * h];
        for y in sy0..sy1 {
            for x in sx0..sx1 {
                sparse[y * w + x] = p[y * w + x];
            }
        }
        let bbox = [
            sx0.saturating_sub(2 * r),
            sy0.saturating_sub(2 * r),
            (sx1 + 2 * r).min(w),
            (sy1 + 2 * r).min(h),
        ];
        let boxed = (bbox[1]..bbox[3])
            .flat_map(|y| (bbox[0]..bbox[2]).map(move |x| (x, y)))
            .map(|(x, y)| sparse[y * w + x])
            .collect();
        (sparse, bbox, boxed)
    }

    /// The colour filter runs in strips of rows that each restart their running sums: on an
    /// image of many strips the one-pass filter, the prepared guide and a box spanning several
    /// strips (filtered twice with one reused scratch, after a box of the same width elsewhere)
    /// still match the reference.
    #[test]
    fn color_filter_matches_the_reference_across_strips() {
        let (w, h, r, eps) = (37, 75, 2, 1e-3);
        assert!(h >= 4 * strip_rows(h, r));
        let g = noise(3 * w * h, 5);
        let p = noise(w * h, 6);
        let want = guided_ref(&g, 3, &p, w, h, r, eps);
        let one = guided_filter_color(&g, &p, w, h, r, eps as f32);
        assert!(max_diff(&one, &want) < 1e-5, "{}", max_diff(&one, &want));
        let guide = ColorGuide::new(&g, w, h, r, eps as f32);
        let whole = guide.filter(&p);
        assert!(
            max_diff(&whole, &want) < 1e-5,
            "{}",
            max_diff(&whole, &want)
        );
        let close = one
            .iter()
            .zip(&whole)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f32::max);
        assert!(close < 1e-6, "one pass vs prepared guide: {close}");

        let (sparse, bbox, boxed) = sparse_box(&p, w, h, r, [10, 15, 16, 52]);
        let full = guided_ref(&g, 3, &sparse, w, h, r, eps);
        let mut scratch = FilterScratch::default();
        // Same box width, other columns and rows: nothing of it may leak into the next call.
        let (_, other, other_p) = sparse_box(&p, w, h, r, [17, 0, 23, 5]);
        assert_eq!(other[2] - other[0], bbox[2] - bbox[0]);
        let _ = guide.filter_box_with(&other_p, other, &mut scratch);
        let q = guide.filter_box_with(&boxed, bbox, &mut scratch);
        assert_eq!(q, guide.filter_box(&boxed, bbox));
        assert_box_matches(&q, bbox, &full, w, h);
    }

    /// Byte-identical colour-filter output on 1 and 3 threads (the strips of rows depend on
    /// the image alone), for the one-pass filter, the prepared guide's statistics and whole
    /// image (large enough to be filtered in parallel) and a box.
    #[test]
    fn color_filter_is_identical_at_any_thread_count() {
        let (w, h, r, eps) = (260, 300, 4, 1e-7);
        assert!(w * h >= 1 << 16 && h >= 4 * strip_rows(h, r));
        // Bands of rows alternate between a wide-ranged guide (squared noise: sums of its
        // products round) and a nearly flat one, where the small `Σ_k + εU` magnifies what
        // the running column sums carried over from the band above: with strips that
        // depended on the thread count, thousands of outputs would differ.
        let g: Vec<f32> = noise(3 * w * h, 8)
            .iter()
            .enumerate()
            .map(|(i, &v)| {
                if (i / (3 * w)) % 30 < 12 {
                    v * v
                } else {
                    0.3 + 1e-3 * v
                }
            })
            .collect();
        let p = noise(w * h, 9);
        let (_, bbox, boxed) = sparse_box(&p, w, h, r, [20, 30, 200, 280]);
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let guide = ColorGuide::new(&g, w, h, r, eps);
                let stats: Vec<u32> = guide.stats.iter().flatten().map(|v| v.to_bits()).collect();
                let bits = |v: Vec<f32>| -> Vec<u32> { v.iter().map(|x| x.to_bits()).collect() };
                (
                    bits(guided_filter_color(&g, &p, w, h, r, eps)),
                    stats,
                    bits(guide.filter(&p)),
                    bits(guide.filter_box(&boxed, bbox)),
                )
            })
        };
        let (one, three) = (run(1), run(3));
        assert!(one.0 == three.0, "one-pass filter");
        assert!(one.1 == three.1, "guide statistics");
        assert!(one.2 == three.2, "prepared guide, whole image");
        assert!(one.3 == three.3, "prepared guide, box");
    }
}
