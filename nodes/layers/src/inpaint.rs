//! Brush-stroke completion: patch-based inpainting of the layer opacities under a user mask
//! (thesis §4.1.5, Fig. 4.7, after Xu & Sun 2010, "Image inpainting by patch propagation
//! using patch sparsity" — the thesis' reference [80]).
//!
//! "Within one layer, the gap is specified by a mask, while the patches are extracted from
//! the outside of the gap in all layers and are utilized to create the patch dictionary. Then,
//! the gap is filled through iteratively projecting each patch of the layer to its nearest
//! neighbour in the dictionary." Here:
//!
//! * A **patch** is the `(2r+1)²` window around a pixel with the opacities of *every* layer
//!   (`m` values per pixel), so the layers of a gap are filled together from the same source
//!   and the recomposite (Eq. 4.2) stays a composite of consistent strokes.
//! * The **dictionary** is every patch lying wholly inside the image and wholly outside the
//!   gap (optionally on a coarser grid, [`InpaintParams::stride`]).
//! * **Fill order** (onion peel, with Xu & Sun's priority): the fill front is the gap pixels
//!   with a known 8-neighbour; each front pixel `p` gets the priority
//!   `P(p) = T(ρ(p)) · C(p)` where `C(p)` is the mean confidence of its patch (1 for known
//!   pixels, the priority-step's confidence for filled ones, 0 for the gap; Criminisi et al.)
//!   and `ρ(p)` is Xu & Sun's *structure sparsity*: with
//!   `w_{p,j} = exp(−d(Ψ_p, Ψ_j) / σ²) / Z(p)` over the fully known patches `Ψ_j` centred in
//!   the `(2R+1)²` neighbourhood `N(p)` (d: mean squared difference over the known pixels of
//!   `Ψ_p`), `ρ(p) = ‖w_p‖₂ · sqrt(|N_s(p)| / |N(p)|)`; `T` maps the front's sparsities
//!   linearly onto `[0.2, 1]` (Xu & Sun's `ε = 0.2`). Patches on structure (a stroke edge:
//!   few similar neighbours) go first, flat ones later.
//! * The patch of highest priority (first in scan order among equals) is filled from its
//!   **nearest dictionary patch** (least squared difference over its known pixels); its
//!   unknown pixels take that patch's values. Xu & Sun combine several candidates sparsely;
//!   the thesis' nearest-neighbour projection takes one.
//! * Then [`InpaintParams::passes`] rounds of **projection**: every patch that overlaps the
//!   gap is replaced by its nearest dictionary patch (over all its pixels, now all known) and
//!   each gap pixel takes the mean of the values the overlapping patches give it.
//!
//! Deterministic: every search is a minimum with ties to the lowest index, and the votes are
//! summed in a fixed order, so the result does not depend on the thread count.

use crate::stack::LayerStack;
use rayon::prelude::*;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of [`inpaint`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct InpaintParams {
    /// Patch radius `r`: patches are `(2r+1)²` pixels. At least 1.
    #[schemars(range(min = 1, max = 64))]
    pub patch_radius: usize,
    /// Radius `R` of the neighbourhood `N(p)` for the structure sparsity (Xu & Sun use 25×25
    /// windows: `R = 12`). At least 1.
    #[schemars(range(min = 1, max = 256))]
    pub sparsity_radius: usize,
    /// σ of the similarity weights `exp(−d/σ²)`, in opacity units (`d` is a mean squared
    /// opacity difference). Positive.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub sigma: f64,
    /// Rounds of nearest-patch projection after the priority fill.
    #[schemars(range(max = 1000))]
    pub passes: usize,
    /// Dictionary patches are taken every `stride` pixels in x and y (1: all). At least 1.
    #[schemars(range(min = 1, max = 4096))]
    pub stride: usize,
}

impl Default for InpaintParams {
    fn default() -> Self {
        InpaintParams {
            patch_radius: 3,
            sparsity_radius: 12,
            sigma: 0.1,
            passes: 2,
            stride: 1,
        }
    }
}

/// What [`inpaint`] did.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct InpaintReport {
    /// Gap pixels filled.
    pub gap_pixels: usize,
    /// Patches in the dictionary.
    pub dictionary: usize,
    /// Patches filled in priority order.
    pub fill_steps: usize,
    /// Projection rounds run.
    pub passes: usize,
}

/// A bad input or parameter of [`inpaint`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum InpaintError {
    /// The mask does not fit the stack.
    #[error("layers.inpaint: the mask has {mask} pixels but the layers are {width}x{height}")]
    MaskSize {
        /// Pixels in the mask.
        mask: usize,
        /// Stack width.
        width: usize,
        /// Stack height.
        height: usize,
    },
    /// A parameter out of range, or a stack that does not hold together.
    #[error("layers.inpaint: {0}")]
    Param(String),
    /// No patch lies wholly outside the gap.
    #[error(
        "layers.inpaint: no {side}x{side} patch lies wholly outside the gap (a smaller patch_radius, or a smaller mask)"
    )]
    NoDictionary {
        /// Patch side.
        side: usize,
    },
}

struct Grid<'a> {
    w: usize,
    h: usize,
    m: usize,
    r: isize,
    a: &'a [f32],
}

impl Grid<'_> {
    /// The in-image pixels of the patch around `c`: (pixel, offset index in the full patch).
    fn patch(&self, c: usize) -> impl Iterator<Item = (usize, usize)> + '_ {
        let (cx, cy) = ((c % self.w) as isize, (c / self.w) as isize);
        let side = 2 * self.r + 1;
        (-self.r..=self.r).flat_map(move |dy| {
            (-self.r..=self.r).filter_map(move |dx| {
                let (x, y) = (cx + dx, cy + dy);
                (x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h).then(|| {
                    (
                        y as usize * self.w + x as usize,
                        ((dy + self.r) * side + dx + self.r) as usize,
                    )
                })
            })
        })
    }

    /// Squared difference of the patches around `t` and `d` (a dictionary centre, wholly
    /// inside) over the pixels of `t`'s patch where `use_px` holds.
    fn dist(&self, t: usize, d: usize, use_px: &dyn Fn(usize) -> bool) -> f64 {
        let (tx, ty) = ((t % self.w) as isize, (t / self.w) as isize);
        let (dx0, dy0) = ((d % self.w) as isize, (d / self.w) as isize);
        let mut s = 0.0f64;
        for (p, _) in self.patch(t) {
            if !use_px(p) {
                continue;
            }
            let (px, py) = ((p % self.w) as isize, (p / self.w) as isize);
            let q = (dy0 + py - ty) as usize * self.w + (dx0 + px - tx) as usize;
            for i in 0..self.m {
                let e = f64::from(self.a[p * self.m + i] - self.a[q * self.m + i]);
                s += e * e;
            }
        }
        s
    }
}

/// The index (into `dict`) of the nearest dictionary patch to the patch around `t`, over the
/// pixels where `use_px` holds; ties to the lowest index.
fn nearest(
    g: &Grid<'_>,
    t: usize,
    dict: &[usize],
    use_px: &(dyn Fn(usize) -> bool + Sync),
) -> usize {
    dict.par_iter()
        .enumerate()
        .map(|(k, &d)| (g.dist(t, d, use_px), k))
        .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
        .map_or(0, |b| b.1)
}

fn check(params: &InpaintParams) -> Result<(), InpaintError> {
    if params.patch_radius == 0 || params.patch_radius > 64 {
        return Err(InpaintError::Param(format!(
            "patch_radius must be in 1..=64, not {}",
            params.patch_radius
        )));
    }
    if params.sparsity_radius == 0 || params.sparsity_radius > 256 {
        return Err(InpaintError::Param(format!(
            "sparsity_radius must be in 1..=256, not {}",
            params.sparsity_radius
        )));
    }
    if !(params.sigma.is_finite() && params.sigma > 0.0) {
        return Err(InpaintError::Param(format!(
            "sigma must be a finite number > 0, not {}",
            params.sigma
        )));
    }
    if params.stride == 0 {
        return Err(InpaintError::Param("stride must be at least 1".into()));
    }
    Ok(())
}

/// Fills the opacities of every layer of `stack` where `mask` is `true` (the gap) from
/// patches outside it (thesis §4.1.5; method in the module documentation). Without a mask, or
/// with an empty one, the stack is returned unchanged. The palette is kept; the opacities
/// outside the gap are not touched.
///
/// # Errors
/// [`InpaintError::MaskSize`] when the mask is not `width × height`;
/// [`InpaintError::Param`] for a parameter out of range or a stack whose opacities do not fit
/// its size; [`InpaintError::NoDictionary`] when no patch lies wholly outside the gap.
pub fn inpaint(
    stack: &LayerStack,
    mask: Option<&[bool]>,
    params: &InpaintParams,
) -> Result<(LayerStack, InpaintReport), InpaintError> {
    check(params)?;
    let (w, h) = (stack.width, stack.height);
    let n = w * h;
    if stack.is_empty() || stack.alphas.len() != n * (stack.len() - 1) {
        return Err(InpaintError::Param(format!(
            "the stack has {} opacities for {w}x{h} pixels and {} layers",
            stack.alphas.len(),
            stack.len()
        )));
    }
    let Some(mask) = mask else {
        return Ok((stack.clone(), InpaintReport::default()));
    };
    if mask.len() != n {
        return Err(InpaintError::MaskSize {
            mask: mask.len(),
            width: w,
            height: h,
        });
    }
    let m = stack.len() - 1;
    let gap_pixels = mask.iter().filter(|&&g| g).count();
    if gap_pixels == 0 || m == 0 {
        return Ok((
            stack.clone(),
            InpaintReport {
                gap_pixels: if m == 0 { 0 } else { gap_pixels },
                ..InpaintReport::default()
            },
        ));
    }
    let r = params.patch_radius;
    let side = 2 * r + 1;
    // The dictionary: patches wholly inside the image and outside the gap.
    let mut dict = Vec::new();
    if w >= side && h >= side {
        for cy in (r..h - r).step_by(params.stride) {
            for cx in (r..w - r).step_by(params.stride) {
                let clean = (cy - r..=cy + r).all(|y| (cx - r..=cx + r).all(|x| !mask[y * w + x]));
                if clean {
                    dict.push(cy * w + cx);
                }
            }
        }
    }
    if dict.is_empty() {
        return Err(InpaintError::NoDictionary { side });
    }
    let mut alphas = stack.alphas.clone();
    for p in 0..n {
        if mask[p] {
            alphas[p * m..(p + 1) * m].fill(0.0);
        }
    }
    let mut known: Vec<bool> = mask.iter().map(|&g| !g).collect();
    let mut conf: Vec<f64> = known.iter().map(|&k| f64::from(u8::from(k))).collect();
    let mut left = gap_pixels;
    let mut fill_steps = 0;
    let rr = params.sparsity_radius as isize;
    let sigma2 = params.sigma * params.sigma;
    while left > 0 {
        let g = Grid {
            w,
            h,
            m,
            r: r as isize,
            a: &alphas,
        };
        // The fill front: gap pixels with a known 8-neighbour (scan order).
        let front: Vec<usize> = (0..n)
            .filter(|&p| {
                !known[p] && {
                    let (x, y) = ((p % w) as isize, (p / w) as isize);
                    (-1..=1isize).any(|dy| {
                        (-1..=1isize).any(|dx| {
                            let (nx, ny) = (x + dx, y + dy);
                            nx >= 0
                                && ny >= 0
                                && (nx as usize) < w
                                && (ny as usize) < h
                                && known[ny as usize * w + nx as usize]
                        })
                    })
                }
            })
            .collect();
        if front.is_empty() {
            // Unreachable while the dictionary is non-empty (some pixel is known), but never
            // loop forever.
            break;
        }
        // Confidence and structure sparsity of each front patch (Xu & Sun 2010, §2).
        let scored: Vec<(f64, f64)> = front
            .par_iter()
            .map(|&p| {
                let (mut c, mut cnt) = (0.0, 0.0);
                let mut nk = 0usize;
                for (q, _) in g.patch(p) {
                    c += conf[q];
                    cnt += 1.0;
                    nk += usize::from(known[q]);
                }
                let confidence = c / cnt;
                let (px, py) = ((p % w) as isize, (p / w) as isize);
                let mut weights = Vec::new();
                let mut total = 0usize;
                for dy in -rr..=rr {
                    for dx in -rr..=rr {
                        let (x, y) = (px + dx, py + dy);
                        if (dx, dy) == (0, 0) {
                            continue;
                        }
                        if x < 0 || y < 0 || x as usize >= w || y as usize >= h {
                            continue;
                        }
                        total += 1;
                        let (x, y) = (x as usize, y as usize);
                        if x < r || y < r || x + r >= w || y + r >= h {
                            continue;
                        }
                        let full =
                            (y - r..=y + r).all(|yy| (x - r..=x + r).all(|xx| known[yy * w + xx]));
                        if !full {
                            continue;
                        }
                        let d = g.dist(p, y * w + x, &|q| known[q]) / (nk * m).max(1) as f64;
                        weights.push((-d / sigma2).exp());
                    }
                }
                let z: f64 = weights.iter().sum();
                let sparsity = if z > 0.0 && total > 0 {
                    let norm = weights.iter().map(|v| (v / z).powi(2)).sum::<f64>().sqrt();
                    norm * (weights.len() as f64 / total as f64).sqrt()
                } else {
                    0.0
                };
                (confidence, sparsity)
            })
            .collect();
        let (smin, smax) = scored
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| {
                (a.min(s.1), b.max(s.1))
            });
        let eps = 0.2;
        let t = |s: f64| {
            if smax > smin {
                eps + (1.0 - eps) * (s - smin) / (smax - smin)
            } else {
                1.0
            }
        };
        let (best, _) = scored
            .iter()
            .enumerate()
            .map(|(k, &(c, s))| (k, t(s) * c))
            .fold((0usize, f64::NEG_INFINITY), |acc, (k, v)| {
                if v > acc.1 { (k, v) } else { acc }
            });
        let target = front[best];
        let target_conf = scored[best].0;
        let k = nearest(&g, target, &dict, &|q| known[q]);
        let src = dict[k];
        let (tx, ty) = ((target % w) as isize, (target / w) as isize);
        let (sx, sy) = ((src % w) as isize, (src / w) as isize);
        let fills: Vec<(usize, usize)> = g
            .patch(target)
            .filter(|&(q, _)| !known[q])
            .map(|(q, _)| {
                let (qx, qy) = ((q % w) as isize, (q / w) as isize);
                (q, (sy + qy - ty) as usize * w + (sx + qx - tx) as usize)
            })
            .collect();
        for (q, s) in fills {
            for i in 0..m {
                alphas[q * m + i] = alphas[s * m + i];
            }
            known[q] = true;
            conf[q] = target_conf;
            left -= 1;
        }
        fill_steps += 1;
    }
    // Projection rounds: every patch overlapping the gap → its nearest dictionary patch;
    // each gap pixel averages the values its patches give it.
    let centres: Vec<usize> = {
        let mut near = vec![false; n];
        for p in (0..n).filter(|&p| mask[p]) {
            let (x, y) = (p % w, p / w);
            for yy in y.saturating_sub(r)..=(y + r).min(h - 1) {
                for xx in x.saturating_sub(r)..=(x + r).min(w - 1) {
                    near[yy * w + xx] = true;
                }
            }
        }
        (0..n).filter(|&p| near[p]).collect()
    };
    for _ in 0..params.passes {
        let g = Grid {
            w,
            h,
            m,
            r: r as isize,
            a: &alphas,
        };
        let matches: Vec<usize> = centres
            .par_iter()
            .map(|&c| dict[nearest(&g, c, &dict, &|_| true)])
            .collect();
        let mut sum = vec![0.0f64; n * m];
        let mut cnt = vec![0u32; n];
        for (&c, &d) in centres.iter().zip(&matches) {
            let (cx, cy) = ((c % w) as isize, (c / w) as isize);
            let (dx, dy) = ((d % w) as isize, (d / w) as isize);
            for (q, _) in g.patch(c) {
                if !mask[q] {
                    continue;
                }
                let (qx, qy) = ((q % w) as isize, (q / w) as isize);
                let s = (dy + qy - cy) as usize * w + (dx + qx - cx) as usize;
                for i in 0..m {
                    sum[q * m + i] += f64::from(alphas[s * m + i]);
                }
                cnt[q] += 1;
            }
        }
        for p in 0..n {
            if mask[p] && cnt[p] > 0 {
                for i in 0..m {
                    alphas[p * m + i] = (sum[p * m + i] / f64::from(cnt[p])) as f32;
                }
            }
        }
    }
    Ok((
        LayerStack {
            alphas,
            ..stack.clone()
        },
        InpaintReport {
            gap_pixels,
            dictionary: dict.len(),
            fill_steps,
            passes: params.passes,
        },
    ))
}
