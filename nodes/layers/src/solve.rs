//! Multi-resolution bounded solve of the layer opacities.

use crate::composite::composite_pixel;
use crate::energy::{EdgeForm, EdgeNorm, Energy, Weights};
pub use crate::input::SolveInput;
use crate::lbfgs;
use relievo_node::MAX_PIXELS;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// How to solve: the parameters of `layers.solve` (and, as `solve`, of `layers.grow_palette`).
/// The defaults are thesis Eq. 4.9; Eq. 4.3 is `w_spatial: 10, w_flow: 0, w_edge: 0`
/// (`SolveParams::with_weights(Weights::EQ_4_3)` in code).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct SolveParams {
    /// ω_polynomial: reconstruction of the painting by the composite (Eq. 4.3 and 4.9: 375).
    #[schemars(range(min = 0))]
    pub w_polynomial: f64,
    /// ω_opaque: sparsity. E_opaque = −1/(mN) Σ (1 − α)², with Tan et al.'s minus sign: it
    /// rewards transparent layers, so each pixel's paint sits on few layers (1).
    #[schemars(range(min = 0))]
    pub w_opaque: f64,
    /// ω_spatial: isotropic smoothness of opacity ‖∇α‖² (Eq. 4.3: 10; Eq. 4.9: 0).
    #[schemars(range(min = 0))]
    pub w_spatial: f64,
    /// ω_flow: smoothness along the edge tangent flow, Eq. 4.6 (Eq. 4.9: 10); needs `flow`.
    #[schemars(range(min = 0))]
    pub w_flow: f64,
    /// ω_edge: Laplacian of opacity along the coherent lines, Eq. 4.8 (Eq. 4.9: 1); needs `lines`.
    #[schemars(range(min = 0))]
    pub w_edge: f64,
    /// Form of the coherent-line term: `SquaredLaplacian` (‖Lα‖², Eq. 4.8 as printed) or
    /// `Dirichlet` (αᵀLα).
    pub edge_form: EdgeForm,
    /// Normalisation of the coherent-line term: `LinePixels` (a mean over line pixels, like
    /// the other terms' means over pixels) or `Sum` (Eq. 4.8 as printed; far stronger).
    pub edge_norm: EdgeNorm,
    /// The image pyramid is halved until its longer side is at most this (the coarsest level).
    #[schemars(range(min = 1, max = MAX_PIXELS))]
    pub coarsest_side: usize,
    /// Energy evaluations allowed per pyramid level (the coarsest level gets four times as many,
    /// the finest `fine_evals`).
    #[schemars(range(min = 1, max = 1_000_000))]
    pub max_evals: usize,
    /// Energy evaluations allowed at the finest level. It starts from the upsampled solution
    /// of the level below (and, with `init: Nearest`, the painting's flat paint as itself), so
    /// it only refines edges, and an evaluation there costs four times one of the level below:
    /// at 512 px with 12 colours, 40 evaluations took three quarters of the solve. Measured on
    /// `relievo bench-strokes` (256 px, 8 per set), 40 → 10 evaluations: mIoU / F1@0.5
    /// 0.888 / 0.812 → 0.875 / 0.805 (calligraphy, distinct colours), 0.730 / 0.789 both (one
    /// ink), 0.403 / 0.235 → 0.407 / 0.236 (painted, distinct), 0.315 / 0.165 → 0.361 / 0.188
    /// (painted, similar: fewer steps keep more of the nearest-colour start).
    #[schemars(range(min = 1, max = 1_000_000))]
    pub fine_evals: usize,
    /// Levels whose longer side is above this many pixels get `fine_evals` too, not only the
    /// finest: a 512 px painting's 256 px level is then solved as a 256 px painting's finest
    /// level is, and its finer level refines it (without it, that level's 40 evaluations were
    /// 0.8 s of Starry Night's 512 px solve, a quarter of the graph, and the scores moved by
    /// less than this figure's noise, see the README's LStroke table). A value at least the
    /// painting's side gives the former budget (only the finest level).
    #[schemars(range(min = 1, max = MAX_PIXELS))]
    pub fine_side: usize,
    /// Quasi-Newton memory (correction pairs).
    #[schemars(range(min = 1, max = 100))]
    pub memory: usize,
    /// A level stops when an iteration lowers the energy by less than this fraction.
    #[schemars(range(min = 0))]
    pub ftol: f64,
    /// A level stops when the projected gradient (of the pixel-summed energy) is below this.
    #[schemars(range(min = 0))]
    pub pgtol: f64,
    /// Scale each unknown by its inverse curvature (the Hessian's diagonal at the start of each
    /// level): needed when the coherent-line term of Eq. 4.8 makes line pixels orders of
    /// magnitude stiffer than the rest.
    pub scaling: bool,
    /// Stop at a low resolution for a quick look, e.g. to choose the palette size (thesis 6.3).
    pub preview: bool,
    /// Longer side of the preview resolution.
    #[schemars(range(min = 1, max = MAX_PIXELS))]
    pub preview_side: usize,
    /// Opacity of every layer at the start of the coarsest level.
    #[schemars(range(min = 0, max = 1))]
    pub initial_alpha: f64,
    /// Where the opacities start: `Uniform` (Tan et al.'s multi-resolution scheme from
    /// `initial_alpha`; the thesis) or `Nearest` (default: as `Uniform`, and at full resolution
    /// every pixel within `init_within` of a palette colour starts opaque in its layer, so that
    /// palette colours inside the hull are not left as blends).
    pub init: Init,
    /// `Nearest`: how near (sRGB `[0, 1]` distance) a pixel must be to a palette colour to
    /// start opaque in its layer.
    #[schemars(range(min = 0))]
    pub init_within: f64,
    /// Layer order: `Given` (default) composites in the palette's order (`palette.hull`'s
    /// `order`); `Search` tries swaps of two layers above the background (which stays) scored
    /// by preview solves and keeps the order that reconstructs the painting best at preview
    /// resolution (see `search_order`). `Search` pays for few colours and not for many
    /// (`cargo run --release -p relievo-nodes-layers --example order_search`, Eq. 4.9 at 256 px,
    /// full-resolution RMSE given → searched): with `Fixed(5)` it gains 1–3 % on Sunflowers,
    /// Starry Night and Sakai's flowers for under a second; with the `Auto` palettes of 12
    /// colours it takes 16–27 s on one core and ends worse on two of the three (Starry Night
    /// 2.07 → 3.91), its preview scores not carrying over to the full solve. Read by the nodes
    /// (`layers.solve`, `layers.grow_palette`); the solver takes the palette in the order
    /// given.
    pub order: OrderChoice,
    /// Longer side of the preview solves that score the orders in `Search` (read by the nodes).
    #[schemars(range(min = 1, max = MAX_PIXELS))]
    pub order_side: usize,
}

/// How `layers.solve` orders the layers.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
pub enum OrderChoice {
    /// The palette's order.
    #[default]
    Given,
    /// Local search over swaps, scored at preview resolution.
    Search,
}

impl SolveParams {
    /// The term weights.
    #[must_use]
    pub fn weights(&self) -> Weights {
        Weights {
            polynomial: self.w_polynomial,
            opaque: self.w_opaque,
            spatial: self.w_spatial,
            flow: self.w_flow,
            edge: self.w_edge,
        }
    }

    /// The defaults with the term weights `w` (e.g. [`Weights::EQ_4_3`]).
    #[must_use]
    pub fn with_weights(w: Weights) -> Self {
        SolveParams {
            w_polynomial: w.polynomial,
            w_opaque: w.opaque,
            w_spatial: w.spatial,
            w_flow: w.flow,
            w_edge: w.edge,
            ..SolveParams::default()
        }
    }
}

/// Where [`solve`] starts the opacities.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
pub enum Init {
    /// `initial_alpha` everywhere at the coarsest level, each finer level started from the
    /// coarser solution (Tan et al.'s multi-resolution scheme, which the thesis follows).
    Uniform,
    /// As `Uniform`, and at full resolution every pixel within `init_within` of a palette
    /// colour (sRGB distance) starts opaque in that colour's layer, the layers above it
    /// transparent: the painting's flat paint starts as itself. Coarse levels average
    /// neighbouring strokes into blends that the finer levels then start from, and with palette
    /// colours inside the hull (`palette.hull` `modes`: a narrow ramp of paints) the solve
    /// stays in those blends: the ramp's layers stay empty. Pixels farther from every colour
    /// (soft edges, overlaps, blends) keep the coarser solution. The energy is the same.
    #[default]
    Nearest,
}

impl Default for SolveParams {
    fn default() -> Self {
        let w = Weights::default();
        SolveParams {
            w_polynomial: w.polynomial,
            w_opaque: w.opaque,
            w_spatial: w.spatial,
            w_flow: w.flow,
            w_edge: w.edge,
            edge_form: EdgeForm::default(),
            edge_norm: EdgeNorm::default(),
            coarsest_side: 32,
            max_evals: 40,
            fine_evals: 10,
            fine_side: 192,
            memory: 5,
            ftol: 1e-7,
            pgtol: 1e-6,
            scaling: true,
            preview: false,
            preview_side: 64,
            initial_alpha: 0.5,
            init: Init::default(),
            init_within: 0.016,
            order: OrderChoice::Given,
            order_side: 48,
        }
    }
}

/// One level of the pyramid, as solved.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LevelReport {
    /// Level width.
    pub width: usize,
    /// Level height.
    pub height: usize,
    /// Energy and gradient evaluations used.
    pub evals: usize,
    /// Final energy (mean per pixel, Eq. 4.3/4.9 scale).
    pub energy: f64,
    /// Wall time in seconds.
    pub seconds: f64,
}

/// The result.
#[derive(Clone, Debug)]
pub struct SolveOutput {
    /// Width of the solved level (the input's, unless `preview`).
    pub width: usize,
    /// Height of the solved level.
    pub height: usize,
    /// Opacities, pixel-major: `m = palette − 1` values per pixel (background excluded; it is 1).
    pub alphas: Vec<f32>,
    /// The composite of the layers (Eq. 4.2), sRGB `[0, 1]`.
    pub recomposite: Vec<[f32; 3]>,
    /// Per-pixel reconstruction error ‖composite − painting‖ / √3, sRGB `[0, 1]` scale.
    pub error: Vec<f32>,
    /// RMSE of the composite against the painting over all channels, 0–255 scale.
    pub rmse_255: f64,
    /// The levels solved, coarsest first.
    pub levels: Vec<LevelReport>,
}

/// A bad input.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LayersError {
    /// Sizes that do not fit.
    #[error("layers.solve: {0}")]
    Shape(String),
    /// A non-finite input value.
    #[error("layers.solve: {0} contains NaN or infinite values")]
    NotFinite(&'static str),
}

struct Level {
    width: usize,
    height: usize,
    image: Vec<[f32; 3]>,
    flow: Option<Vec<[f32; 2]>>,
    lines: Option<Vec<bool>>,
}

fn downsample(l: &Level) -> Level {
    let (w2, h2) = (l.width.div_ceil(2), l.height.div_ceil(2));
    let mut image = Vec::with_capacity(w2 * h2);
    let mut flow = l.flow.as_ref().map(|_| Vec::with_capacity(w2 * h2));
    let mut lines = l.lines.as_ref().map(|_| Vec::with_capacity(w2 * h2));
    for y in 0..h2 {
        for x in 0..w2 {
            let mut acc = [0.0f32; 3];
            let mut cnt = 0.0f32;
            let mut on_line = false;
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let (sx, sy) = (2 * x + dx, 2 * y + dy);
                if sx < l.width && sy < l.height {
                    let p = sy * l.width + sx;
                    for c in 0..3 {
                        acc[c] += l.image[p][c];
                    }
                    cnt += 1.0;
                    if let Some(ls) = &l.lines {
                        on_line |= ls[p];
                    }
                }
            }
            image.push(acc.map(|v| v / cnt));
            // The tangent's sign is arbitrary, so vectors are not averaged: take the block's first.
            if let (Some(f), Some(src)) = (&mut flow, &l.flow) {
                f.push(src[2 * y * l.width + 2 * x]);
            }
            if let Some(ls) = &mut lines {
                ls.push(on_line);
            }
        }
    }
    Level {
        width: w2,
        height: h2,
        image,
        flow,
        lines,
    }
}

/// Bilinear upsampling of pixel-major opacities (`m` per pixel) from `(w0, h0)` to `(w, h)`.
/// [`Init::Nearest`]: every pixel within `within` of a palette colour gets opacity 1 in the
/// layer of its nearest colour and 0 in the layers above it (pixel-major, `palette.len() − 1`
/// per pixel; a background pixel has 0 in every layer); the others keep `x`.
fn nearest_layers(image: &[[f32; 3]], palette: &[[f32; 3]], within: f64, x: &mut [f64]) {
    let m = palette.len() - 1;
    let within2 = (within * within) as f32;
    for (q, p) in image.iter().enumerate() {
        let d = |c: &[f32; 3]| (0..3).map(|k| (c[k] - p[k]).powi(2)).sum::<f32>();
        let Some(k) = (0..palette.len())
            .min_by(|&a, &b| d(&palette[a]).total_cmp(&d(&palette[b])).then(a.cmp(&b)))
        else {
            continue;
        };
        if d(&palette[k]) > within2 {
            continue;
        }
        let px = &mut x[q * m..(q + 1) * m];
        if k > 0 {
            px[k - 1] = 1.0;
        }
        for a in &mut px[k..] {
            *a = 0.0;
        }
    }
}

fn upsample(a: &[f64], m: usize, w0: usize, h0: usize, w: usize, h: usize) -> Vec<f64> {
    let mut out = vec![0.0; w * h * m];
    let sx = w0 as f64 / w as f64;
    let sy = h0 as f64 / h as f64;
    for y in 0..h {
        let fy = ((y as f64 + 0.5) * sy - 0.5).clamp(0.0, (h0 - 1) as f64);
        let y0 = fy.floor() as usize;
        let y1 = (y0 + 1).min(h0 - 1);
        let ty = fy - y0 as f64;
        for x in 0..w {
            let fx = ((x as f64 + 0.5) * sx - 0.5).clamp(0.0, (w0 - 1) as f64);
            let x0 = fx.floor() as usize;
            let x1 = (x0 + 1).min(w0 - 1);
            let tx = fx - x0 as f64;
            for i in 0..m {
                let v = |xx: usize, yy: usize| a[(yy * w0 + xx) * m + i];
                let top = v(x0, y0) * (1.0 - tx) + v(x1, y0) * tx;
                let bot = v(x0, y1) * (1.0 - tx) + v(x1, y1) * tx;
                out[(y * w + x) * m + i] = (top * (1.0 - ty) + bot * ty).clamp(0.0, 1.0);
            }
        }
    }
    out
}

/// Solves one level from `x0` by projected L-BFGS over `[0, 1]` ([`crate::lbfgs`]); returns the
/// point, the evaluations used and its energy (mean per pixel). The energy is minimised summed
/// over pixels (not averaged) so that gradients are O(1) per variable whatever the level size.
fn solve_level(
    e: &Energy,
    x0: Vec<f64>,
    max_evals: usize,
    p: &SolveParams,
    npx: usize,
) -> (Vec<f64>, usize, f64) {
    let scale = npx as f64;
    let opts = lbfgs::Options {
        memory: p.memory.max(1),
        max_evals,
        ftol: p.ftol,
        pgtol: p.pgtol,
    };
    // Variable scaling by the inverse curvature at the start of the level (see
    // `Energy::curvature_diagonal`); the solver minimises the pixel-summed energy.
    let diag: Option<Vec<f64>> = p.scaling.then(|| {
        e.curvature_diagonal(&x0)
            .iter()
            .map(|h| 1.0 / (h * scale))
            .collect()
    });
    let out = lbfgs::minimize_scaled(
        |x, g| {
            let f = e.eval(x, g) * scale;
            g.iter_mut().for_each(|v| *v *= scale);
            f
        },
        diag.as_deref(),
        x0,
        0.0,
        1.0,
        &opts,
    );
    (out.x, out.evals, out.f / scale)
}

/// Decomposes the painting into layers (thesis §4.1.2–4.1.3): minimises Eq. 4.3 / 4.9 over
/// `α ∈ [0, 1]` with a projected L-BFGS (bounded quasi-Newton) on an image pyramid, each level starting from the bilinear
/// upsampling of the coarser solution.
///
/// # Errors
/// [`LayersError`] for sizes that do not fit, fewer than two palette colours, or non-finite
/// values.
pub fn solve(input: &SolveInput<'_>, params: &SolveParams) -> Result<SolveOutput, LayersError> {
    let (w, h) = (input.width, input.height);
    let n = w * h;
    if w == 0 || h == 0 {
        return Err(LayersError::Shape(format!("empty image ({w}x{h})")));
    }
    if input.image.len() != n {
        return Err(LayersError::Shape(format!(
            "image has {} pixels, expected {w}x{h}",
            input.image.len()
        )));
    }
    if input.palette.len() < 2 {
        return Err(LayersError::Shape(format!(
            "the palette needs a background and at least one layer colour, got {}",
            input.palette.len()
        )));
    }
    if input.flow.is_some_and(|f| f.len() != n) || input.lines.is_some_and(|l| l.len() != n) {
        return Err(LayersError::Shape(
            "flow or lines do not match the image size".into(),
        ));
    }
    if input.image.iter().flatten().any(|v| !v.is_finite()) {
        return Err(LayersError::NotFinite("the image"));
    }
    if input.palette.iter().flatten().any(|v| !v.is_finite()) {
        return Err(LayersError::NotFinite("the palette"));
    }
    let m = input.palette.len() - 1;
    let mut levels = vec![Level {
        width: w,
        height: h,
        image: input.image.to_vec(),
        flow: input.flow.map(<[_]>::to_vec),
        lines: input.lines.map(<[_]>::to_vec),
    }];
    while levels
        .last()
        .is_some_and(|l| l.width.max(l.height) > params.coarsest_side.max(2))
    {
        let next = downsample(levels.last().expect("non-empty"));
        levels.push(next);
    }
    // Solve from the coarsest level up (to the preview level when previewing).
    let stop = if params.preview {
        levels
            .iter()
            .rposition(|l| l.width.max(l.height) > params.preview_side)
            .map_or(levels.len() - 1, |i| (i + 1).min(levels.len() - 1))
    } else {
        0
    };
    let mut x: Vec<f64> = Vec::new();
    let mut prev: Option<(usize, usize)> = None;
    let mut reports = Vec::new();
    for li in (stop..levels.len()).rev() {
        let l = &levels[li];
        let t0 = Instant::now();
        let mut x0 = match prev {
            None => vec![params.initial_alpha.clamp(0.0, 1.0); l.width * l.height * m],
            Some((pw, ph)) => upsample(&x, m, pw, ph, l.width, l.height),
        };
        if li == stop && params.init == Init::Nearest {
            nearest_layers(&l.image, input.palette, params.init_within, &mut x0);
        }
        let level_input = SolveInput {
            width: l.width,
            height: l.height,
            image: &l.image,
            palette: input.palette,
            flow: l.flow.as_deref(),
            lines: l.lines.as_deref(),
        };
        let e = Energy::new(
            &level_input,
            params.weights(),
            params.edge_form,
            params.edge_norm,
        );
        let budget = if prev.is_none() {
            4 * params.max_evals
        } else if !params.preview && (li == 0 || l.width.max(l.height) > params.fine_side) {
            // The full resolution and the levels near it (a preview's last level is a coarse
            // one: `max_evals`).
            params.fine_evals
        } else {
            params.max_evals
        };
        let (sol, evals, energy) = solve_level(&e, x0, budget.max(1), params, l.width * l.height);
        reports.push(LevelReport {
            width: l.width,
            height: l.height,
            evals,
            energy,
            seconds: t0.elapsed().as_secs_f64(),
        });
        x = sol;
        prev = Some((l.width, l.height));
    }
    let l = &levels[stop];
    let alphas: Vec<f32> = x.iter().map(|&v| v as f32).collect();
    let recomposite: Vec<[f32; 3]> = alphas
        .chunks_exact(m)
        .map(|a| composite_pixel(input.palette, a))
        .collect();
    let mut sq = 0.0f64;
    let error: Vec<f32> = recomposite
        .iter()
        .zip(&l.image)
        .map(|(c, p)| {
            let d: f64 = (0..3).map(|k| f64::from(c[k] - p[k]).powi(2)).sum();
            sq += d;
            (d / 3.0).sqrt() as f32
        })
        .collect();
    let rmse_255 = (sq / (3.0 * (l.width * l.height) as f64)).sqrt() * 255.0;
    Ok(SolveOutput {
        width: l.width,
        height: l.height,
        alphas,
        recomposite,
        error,
        rmse_255,
        levels: reports,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Strokes of 4 distinct colours (plus white background), opaque-ish, on a 64×48 canvas.
    /// Width, height, painting, palette, and each layer's true stroke mask.
    type Strokes = (usize, usize, Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<Vec<bool>>);

    fn strokes() -> Strokes {
        let (w, h) = (64, 48);
        let palette = vec![
            [1.0, 1.0, 1.0],
            [0.85, 0.1, 0.1],
            [0.1, 0.6, 0.2],
            [0.1, 0.2, 0.8],
            [0.95, 0.8, 0.1],
        ];
        let mut img = vec![palette[0]; w * h];
        let mut truth = vec![vec![false; w * h]; 4];
        let shapes: [(usize, usize, usize, usize); 4] = [
            (4, 4, 30, 14),
            (20, 10, 50, 24),
            (8, 28, 40, 44),
            (44, 20, 60, 44),
        ];
        for (k, &(x0, y0, x1, y1)) in shapes.iter().enumerate() {
            for y in y0..y1 {
                for x in x0..x1 {
                    let p = y * w + x;
                    let a = 0.95f32;
                    for c in 0..3 {
                        img[p][c] = a * palette[k + 1][c] + (1.0 - a) * img[p][c];
                    }
                    for t in &mut truth {
                        t[p] = false;
                    }
                    truth[k][p] = true;
                }
            }
        }
        (w, h, img, palette, truth)
    }

    #[test]
    fn recovers_each_strokes_layer() {
        let (w, h, img, palette, truth) = strokes();
        let input = SolveInput {
            width: w,
            height: h,
            image: &img,
            palette: &palette,
            flow: None,
            lines: None,
        };
        let params = SolveParams {
            max_evals: 400,
            fine_evals: 400,
            ..SolveParams::with_weights(Weights::EQ_4_3)
        };
        let out = solve(&input, &params).unwrap();
        assert!(out.alphas.iter().all(|a| (0.0..=1.0).contains(a)));
        assert!(out.rmse_255 < 3.0, "rmse {}", out.rmse_255);
        let m = palette.len() - 1;
        for (k, t) in truth.iter().enumerate() {
            let (mut inter, mut union) = (0, 0);
            for p in 0..w * h {
                let pred = out.alphas[p * m + k] > 0.5;
                inter += usize::from(pred && t[p]);
                union += usize::from(pred || t[p]);
            }
            let iou = inter as f64 / union as f64;
            assert!(iou > 0.9, "layer {k}: IoU {iou}");
        }
    }

    #[test]
    fn recomposite_is_exactly_the_composite_of_the_layers() {
        let (w, h, img, palette, _) = strokes();
        let input = SolveInput {
            width: w,
            height: h,
            image: &img,
            palette: &palette,
            flow: None,
            lines: None,
        };
        let out = solve(
            &input,
            &SolveParams {
                max_evals: 20,
                ..SolveParams::default()
            },
        )
        .unwrap();
        let m = palette.len() - 1;
        for p in 0..w * h {
            assert_eq!(
                out.recomposite[p],
                composite_pixel(&palette, &out.alphas[p * m..(p + 1) * m])
            );
        }
    }

    #[test]
    fn preview_stops_at_low_resolution() {
        let (w, h, img, palette, _) = strokes();
        let input = SolveInput {
            width: w,
            height: h,
            image: &img,
            palette: &palette,
            flow: None,
            lines: None,
        };
        let out = solve(
            &input,
            &SolveParams {
                preview: true,
                preview_side: 32,
                coarsest_side: 16,
                ..SolveParams::default()
            },
        )
        .unwrap();
        assert_eq!((out.width, out.height), (32, 24));
        assert_eq!(out.levels.len(), 2);
    }

    #[test]
    fn same_result_at_any_thread_count() {
        let (w, h, img, palette, _) = strokes();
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
            pool.install(|| {
                solve(
                    &input,
                    &SolveParams {
                        max_evals: 60,
                        ..SolveParams::default()
                    },
                )
                .unwrap()
                .alphas
            })
        };
        assert_eq!(run(1), run(2));
    }

    #[test]
    fn bad_inputs_are_errors() {
        let img = vec![[0.5f32; 3]; 4];
        let pal = vec![[1.0f32; 3]];
        let input = SolveInput {
            width: 2,
            height: 2,
            image: &img,
            palette: &pal,
            flow: None,
            lines: None,
        };
        assert!(solve(&input, &SolveParams::default()).is_err());
        let pal = vec![[1.0f32; 3], [0.0; 3]];
        let input = SolveInput {
            width: 3,
            height: 2,
            image: &img,
            palette: &pal,
            flow: None,
            lines: None,
        };
        assert!(solve(&input, &SolveParams::default()).is_err());
        let bad = vec![[f32::NAN; 3]; 4];
        let input = SolveInput {
            width: 2,
            height: 2,
            image: &bad,
            palette: &pal,
            flow: None,
            lines: None,
        };
        assert!(matches!(
            solve(&input, &SolveParams::default()),
            Err(LayersError::NotFinite(_))
        ));
    }
}
