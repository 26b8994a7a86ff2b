//! Growing the palette from the isolated shared regions of a decomposition: thesis §4.1.4,
//! Algorithm 1 ("Iterative Scheme").
//!
//! # The regions, as the thesis defines them, and their mapping here
//!
//! * **Binarised layers** (Algorithm 1, line 1: "Binarize each decomposed layers"): layer
//!   `i ≥ 1` is foreground where its opacity exceeds [`GrowParams::threshold`]
//!   (`B_i = {α_i > τ}`). The background layer (opaque everywhere) takes no part.
//! * **Shared regions** ("regions shared in multiple layers since such shared regions have
//!   visible opacity at the multiple layers"): the 8-connected components of
//!   `S = {p : #{i : p ∈ B_i} ≥ 2}`.
//! * The thesis splits the shared regions in two: those "overlapped by multiple brush strokes
//!   with palette colour", which "are always merged into the other regions within some
//!   layers", and "the isolated ones", which "are always isolated in all the layers". Here a
//!   shared region `R` is **merged into layer `i`** when the 8-connected components of `B_i`
//!   that meet `R` reach outside `R`, i.e. `R` is part of a larger stroke of colour `i`, by
//!   more than [`GrowParams::merge_fraction`]` · |R|` pixels (0: any pixel at all, the
//!   literal reading; the default tolerates the thin fringe a soft solve leaves around a
//!   stroke). `R` is **isolated** when it is merged into none of the layers it is visible in
//!   (Algorithm 1, line 2).
//!
//! # The iteration ([`grow_palette`])
//!
//! Line 3: the mean painting colour over the largest isolated region (of at least
//! [`GrowParams::min_area`] pixels) becomes the new palette colour `C_{n+1}`; line 4: the
//! decomposition is recomputed with it by [`solve`] (Eq. 4.9 with the caller's
//! [`SolveParams`], flow and coherent lines passed through); line 5: the loop stops when no
//! isolated region is left, or after [`GrowParams::max_new`] colours.
//!
//! **Where the new colour goes** (the thesis does not say; "over" compositing, Eq. 4.1, is
//! order dependent): with [`Insert::Search`] (default) it is tried at every position above the
//! background, each candidate scored by the reconstruction RMSE of a preview solve (thesis
//! §6.3, as [`crate::search_order`] scores orders), and the best position is kept (ties: the
//! lowest position); [`Insert::Top`] puts it on top of the stack. The rest of the order is kept.
//!
//! One guard the thesis does not need to state: a region whose mean colour is within
//! [`GrowParams::min_color_distance`] of a colour already in the palette is passed over (the
//! next largest isolated region is taken), since adding a colour twice explains nothing new.

use crate::coherent::line_components;
use crate::solve::{LayersError, SolveInput, SolveOutput, SolveParams, solve};
use crate::stack::LayerStack;
use rayon::prelude::*;
use relievo_node::MAX_PIXELS;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Where [`grow_palette`] inserts a new colour in the layer order.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub enum Insert {
    /// At the position (above the background) whose preview solve reconstructs best.
    #[default]
    Search,
    /// On top of the stack.
    Top,
}

/// Parameters of palette growth (Algorithm 1, `layers.grow_palette`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct GrowParams {
    /// The solves, as `layers.solve`'s parameters (defaults: Eq. 4.9). `order` applies to the
    /// given palette before the first solve; `preview` must stay `false`. (Read by the node:
    /// the library function takes them as an argument of their own.)
    pub solve: SolveParams,
    /// Binarisation threshold τ (Algorithm 1, line 1): a layer is foreground where its opacity
    /// exceeds this. In `(0, 1)`.
    #[schemars(extend("exclusiveMinimum" = 0, "exclusiveMaximum" = 1))]
    pub threshold: f64,
    /// Isolated regions smaller than this many pixels are not potential strokes.
    pub min_area: usize,
    /// At most this many colours are added.
    #[schemars(range(max = 64))]
    pub max_new: usize,
    /// A shared region is merged into a layer when that layer's foreground around it reaches
    /// outside it by more than this fraction of its area (0: by any pixel; see the module
    /// documentation).
    #[schemars(range(min = 0))]
    pub merge_fraction: f64,
    /// A region whose mean colour is within this sRGB `[0, 1]` distance of a palette colour is
    /// passed over.
    #[schemars(range(min = 0))]
    pub min_color_distance: f64,
    /// Where a new colour goes: `Search` (the position whose preview solve reconstructs best)
    /// or `Top`.
    pub insert: Insert,
    /// Longer side of the preview solves that score the insertion positions (`insert: Search`).
    #[schemars(range(min = 1, max = MAX_PIXELS))]
    pub preview_side: usize,
}

impl Default for GrowParams {
    fn default() -> Self {
        GrowParams {
            solve: SolveParams::default(),
            threshold: 0.25,
            min_area: 16,
            max_new: 3,
            merge_fraction: 0.5,
            min_color_distance: 0.05,
            insert: Insert::Search,
            preview_side: 48,
        }
    }
}

/// A shared region of a decomposition (module documentation).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SharedRegion {
    /// Its pixels (row-major indices), in scan order.
    pub pixels: Vec<usize>,
    /// The layers (`1..n`) that are foreground somewhere in it.
    pub layers: Vec<usize>,
    /// The layers it is merged into (their foreground reaches outside it).
    pub merged_into: Vec<usize>,
    /// Merged into no layer: a potential stroke of a missing colour.
    pub isolated: bool,
}

/// One iteration of Algorithm 1.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GrowStep {
    /// The colour added, sRGB `[0, 1]`.
    pub color: [f32; 3],
    /// The colour as 8-bit sRGB codes.
    pub color_srgb_0_255: [u8; 3],
    /// Its position in the new layer order (0 = background, never chosen).
    pub position: usize,
    /// Pixels of the isolated region it was taken from.
    pub region_area: usize,
    /// The layers that region was shared by.
    pub region_layers: Vec<usize>,
    /// Isolated regions (of at least `min_area` pixels) found before adding it.
    pub isolated_regions: usize,
    /// Reconstruction RMSE (0–255) of the decomposition before adding it.
    pub rmse_before: f64,
    /// Reconstruction RMSE (0–255) after re-solving with it.
    pub rmse_after: f64,
}

/// Why the iteration stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum StopReason {
    /// No isolated region of at least `min_area` pixels is left (Algorithm 1, line 5).
    NoIsolatedRegion,
    /// Isolated regions are left, but every one's colour is already in the palette.
    KnownColours,
    /// `max_new` colours were added.
    MaxNew,
}

/// The result of [`grow_palette`].
#[derive(Clone, Debug)]
pub struct GrowOutput {
    /// The final decomposition (its palette is the grown one, in layer order).
    pub stack: LayerStack,
    /// The final solve (recomposite, error, RMSE, levels).
    pub solve: SolveOutput,
    /// One entry per added colour.
    pub steps: Vec<GrowStep>,
    /// Why it stopped.
    pub stop: StopReason,
}

/// A bad input or parameter of [`grow_palette`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GrowError {
    /// The solve failed (bad sizes or values).
    #[error(transparent)]
    Solve(#[from] LayersError),
    /// A parameter out of range.
    #[error("layers.grow_palette: {0}")]
    Param(String),
}

fn check(params: &GrowParams, solve_params: &SolveParams) -> Result<(), GrowError> {
    if !(params.threshold > 0.0 && params.threshold < 1.0) {
        return Err(GrowError::Param(format!(
            "threshold must be in (0, 1), not {}",
            params.threshold
        )));
    }
    if !(params.merge_fraction.is_finite() && params.merge_fraction >= 0.0) {
        return Err(GrowError::Param(format!(
            "merge_fraction must be a finite number ≥ 0, not {}",
            params.merge_fraction
        )));
    }
    if !(params.min_color_distance.is_finite() && params.min_color_distance >= 0.0) {
        return Err(GrowError::Param(format!(
            "min_color_distance must be a finite number ≥ 0, not {}",
            params.min_color_distance
        )));
    }
    if params.preview_side == 0 {
        return Err(GrowError::Param("preview_side must be at least 1".into()));
    }
    if solve_params.preview {
        return Err(GrowError::Param(
            "the solve parameters ask for a preview: the regions and their colours need \
             full-resolution solves (set preview: false)"
                .into(),
        ));
    }
    Ok(())
}

/// Per pixel, the 8-connected component of `mask` it belongs to (`usize::MAX` outside), and
/// each component's size.
fn label(mask: &[bool], width: usize, height: usize) -> (Vec<usize>, Vec<usize>) {
    let comps = line_components(mask, width, height);
    let mut id = vec![usize::MAX; mask.len()];
    let mut sizes = Vec::with_capacity(comps.len());
    for (k, c) in comps.iter().enumerate() {
        for &p in c {
            id[p] = k;
        }
        sizes.push(c.len());
    }
    (id, sizes)
}

/// The shared regions of a decomposition (Algorithm 1, lines 1–2; definitions in the module
/// documentation). `alphas` are pixel-major, `m` per pixel (background excluded), as in
/// [`LayerStack::alphas`]. Regions are ordered by their first pixel.
#[must_use]
pub fn shared_regions(
    alphas: &[f32],
    m: usize,
    width: usize,
    height: usize,
    threshold: f64,
    merge_fraction: f64,
) -> Vec<SharedRegion> {
    let n = width * height;
    if m == 0 || alphas.len() != n * m {
        return Vec::new();
    }
    // Line 1: binarise each layer.
    let fg: Vec<Vec<bool>> = (0..m)
        .map(|i| {
            (0..n)
                .map(|p| f64::from(alphas[p * m + i]) > threshold)
                .collect()
        })
        .collect();
    let labels: Vec<(Vec<usize>, Vec<usize>)> =
        fg.iter().map(|b| label(b, width, height)).collect();
    let shared: Vec<bool> = (0..n)
        .map(|p| fg.iter().filter(|b| b[p]).count() >= 2)
        .collect();
    // Line 2: classify each shared region.
    line_components(&shared, width, height)
        .into_iter()
        .map(|pixels| {
            let mut layers = Vec::new();
            let mut merged_into = Vec::new();
            for i in 0..m {
                let (id, sizes) = &labels[i];
                let mut inside = 0usize;
                let mut comps: Vec<usize> = Vec::new();
                for &p in &pixels {
                    if fg[i][p] {
                        inside += 1;
                        comps.push(id[p]);
                    }
                }
                if inside == 0 {
                    continue;
                }
                layers.push(i + 1);
                comps.sort_unstable();
                comps.dedup();
                let total: usize = comps.iter().map(|&c| sizes[c]).sum();
                let outside = total - inside;
                if outside as f64 > merge_fraction * pixels.len() as f64 {
                    merged_into.push(i + 1);
                }
            }
            let isolated = merged_into.is_empty();
            SharedRegion {
                pixels,
                layers,
                merged_into,
                isolated,
            }
        })
        .collect()
}

fn mean_color(image: &[[f32; 3]], pixels: &[usize]) -> [f32; 3] {
    let mut acc = [0.0f64; 3];
    for &p in pixels {
        for c in 0..3 {
            acc[c] += f64::from(image[p][c]);
        }
    }
    acc.map(|v| (v / pixels.len().max(1) as f64) as f32)
}

fn dist(a: [f32; 3], b: [f32; 3]) -> f64 {
    (0..3)
        .map(|c| f64::from(a[c] - b[c]).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// The position (≥ 1) at which to insert `color` into `palette` (module documentation).
fn insertion_position(
    input: &SolveInput<'_>,
    palette: &[[f32; 3]],
    color: [f32; 3],
    solve_params: &SolveParams,
    params: &GrowParams,
) -> Result<usize, LayersError> {
    if params.insert == Insert::Top {
        return Ok(palette.len());
    }
    let side = params.preview_side.max(8);
    let preview = SolveParams {
        preview: true,
        preview_side: side,
        coarsest_side: solve_params.coarsest_side.min((side / 2).max(4)),
        max_evals: solve_params.max_evals.min(40),
        ..solve_params.clone()
    };
    let scored: Vec<(f64, usize)> = (1..=palette.len())
        .into_par_iter()
        .map(|pos| {
            let mut cand = palette.to_vec();
            cand.insert(pos, color);
            let inp = SolveInput {
                palette: &cand,
                ..*input
            };
            solve(&inp, &preview).map(|o| (o.rmse_255, pos))
        })
        .collect::<Result<_, _>>()?;
    Ok(scored
        .iter()
        .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
        .map_or(palette.len(), |s| s.1))
}

/// Algorithm 1 (thesis §4.1.4): decomposes `input` with its palette, then repeatedly adds the
/// mean painting colour of the largest isolated shared region as a new layer colour and
/// re-solves Eq. 4.9 (with `solve_params`; `input.flow` and `input.lines` are passed to every
/// solve), until no isolated region of at least `min_area` pixels is left or `max_new`
/// colours were added. `input.palette` is taken in the given layer order.
///
/// Deterministic: the solves are, the regions are found in scan order, and ties (equal areas,
/// equal preview RMSEs) go to the first in scan / layer order.
///
/// # Errors
/// [`GrowError::Param`] for a parameter out of range or a preview `solve_params`;
/// [`GrowError::Solve`] as [`solve`].
pub fn grow_palette(
    input: &SolveInput<'_>,
    solve_params: &SolveParams,
    params: &GrowParams,
) -> Result<GrowOutput, GrowError> {
    check(params, solve_params)?;
    let (w, h) = (input.width, input.height);
    let mut palette = input.palette.to_vec();
    let mut out = solve(input, solve_params)?;
    let mut steps = Vec::new();
    let stop = loop {
        let m = palette.len() - 1;
        // Lines 1–2.
        let mut isolated: Vec<SharedRegion> = shared_regions(
            &out.alphas,
            m,
            w,
            h,
            params.threshold,
            params.merge_fraction,
        )
        .into_iter()
        .filter(|r| r.isolated && r.pixels.len() >= params.min_area.max(1))
        .collect();
        // Line 5.
        if isolated.is_empty() {
            break StopReason::NoIsolatedRegion;
        }
        if steps.len() >= params.max_new {
            break StopReason::MaxNew;
        }
        // Line 3: the largest (first in scan order among equals), skipping known colours.
        isolated.sort_by(|a, b| {
            b.pixels
                .len()
                .cmp(&a.pixels.len())
                .then(a.pixels[0].cmp(&b.pixels[0]))
        });
        let count = isolated.len();
        let Some((region, color)) = isolated.into_iter().find_map(|r| {
            let c = mean_color(input.image, &r.pixels);
            palette
                .iter()
                .all(|&q| dist(q, c) > params.min_color_distance)
                .then_some((r, c))
        }) else {
            break StopReason::KnownColours;
        };
        // Line 4.
        let pos = insertion_position(input, &palette, color, solve_params, params)?;
        let mut grown = palette.clone();
        grown.insert(pos, color);
        let next = solve(
            &SolveInput {
                palette: &grown,
                ..*input
            },
            solve_params,
        )?;
        steps.push(GrowStep {
            color,
            color_srgb_0_255: color.map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u8),
            position: pos,
            region_area: region.pixels.len(),
            region_layers: region.layers,
            isolated_regions: count,
            rmse_before: out.rmse_255,
            rmse_after: next.rmse_255,
        });
        palette = grown;
        out = next;
    };
    let stack = LayerStack {
        width: out.width,
        height: out.height,
        palette,
        alphas: out.alphas.clone(),
    };
    Ok(GrowOutput {
        stack,
        solve: out,
        steps,
        stop,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shared_region_inside_a_larger_stroke_is_merged_and_a_lone_one_isolated() {
        // 12×6, two layers. Left: layer 1 is a 6-px-wide stroke, layer 2 covers its middle
        // (merged into layer 1). Right: both layers exactly on the same 2×2 block (isolated).
        let (w, h) = (12, 6);
        let mut alphas = vec![0.0f32; w * h * 2];
        for y in 1..5 {
            for x in 0..6 {
                alphas[(y * w + x) * 2] = 1.0;
            }
            for x in 2..4 {
                alphas[(y * w + x) * 2 + 1] = 0.8;
            }
        }
        for y in 2..4 {
            for x in 9..11 {
                alphas[(y * w + x) * 2] = 0.6;
                alphas[(y * w + x) * 2 + 1] = 0.6;
            }
        }
        let regions = shared_regions(&alphas, 2, w, h, 0.25, 0.0);
        assert_eq!(regions.len(), 2);
        assert_eq!(regions[0].pixels.len(), 8);
        assert_eq!(regions[0].merged_into, vec![1]);
        assert!(!regions[0].isolated);
        assert_eq!(regions[1].pixels.len(), 4);
        assert_eq!(regions[1].layers, vec![1, 2]);
        assert!(regions[1].isolated);
    }

    #[test]
    fn bad_parameters_are_errors() {
        let img = vec![[1.0f32; 3]; 16];
        let pal = [[1.0, 1.0, 1.0], [0.0, 0.0, 0.0]];
        let input = SolveInput {
            width: 4,
            height: 4,
            image: &img,
            palette: &pal,
            flow: None,
            lines: None,
        };
        let sp = SolveParams::default();
        for p in [
            GrowParams {
                threshold: 1.5,
                ..GrowParams::default()
            },
            GrowParams {
                threshold: f64::NAN,
                ..GrowParams::default()
            },
            GrowParams {
                merge_fraction: -1.0,
                ..GrowParams::default()
            },
        ] {
            assert!(matches!(
                grow_palette(&input, &sp, &p),
                Err(GrowError::Param(_))
            ));
        }
        let preview = SolveParams {
            preview: true,
            ..sp.clone()
        };
        assert!(grow_palette(&input, &preview, &GrowParams::default()).is_err());
        let short = SolveInput {
            image: &img[..3],
            ..input
        };
        assert!(matches!(
            grow_palette(&short, &sp, &GrowParams::default()),
            Err(GrowError::Solve(_))
        ));
    }
}
