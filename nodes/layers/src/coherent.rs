//! The coherent-line opacity RMSE of thesis Table 4.1.

use relievo_nodes_image::raster::{Connectivity, Grid, label_components};
use serde::Serialize;

/// Per layer (background excluded), `RMSE = Σ_{l=1}^{N} sqrt( Σ_{j=1}^{n_l} (α_{l,j} − ᾱ_l)² / n_l )`
/// over the `N` coherent lines — the 8-connected components of the line mask — with `ᾱ_l` the
/// mean opacity of the `n_l` pixels of line `l` (thesis §4.1.3, below Table 4.1). Lower means
/// the lines are embedded more evenly in the layer's opacity.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CoherentRmse {
    /// Number of coherent lines (connected components).
    pub lines: usize,
    /// Pixels on the lines.
    pub line_pixels: usize,
    /// The sum of RMS deviations for layers `1..n`, index 0 = layer 1.
    pub per_layer: Vec<f64>,
}

/// The 8-connected components of `mask` (row-major `width × height`), each a list of pixel
/// indices in scan order; components are ordered by their first pixel (the raster toolkit's
/// [`label_components`]).
///
/// # Panics
/// When `mask.len() != width · height`.
#[must_use]
pub fn line_components(mask: &[bool], width: usize, height: usize) -> Vec<Vec<usize>> {
    let mask = Grid::new(mask, width, height).expect("mask is width x height");
    label_components(mask, Connectivity::Eight).pixel_lists()
}

/// Table 4.1's metric for each non-background layer. `alphas` is pixel-major with `m` values per
/// pixel (layers `1..=m`), `mask` the coherent-line pixels.
///
/// # Panics
/// When the sizes do not fit.
#[must_use]
pub fn coherent_rmse(
    alphas: &[f32],
    m: usize,
    mask: &[bool],
    width: usize,
    height: usize,
) -> CoherentRmse {
    assert_eq!(mask.len(), width * height, "mask size");
    assert_eq!(alphas.len(), mask.len() * m, "opacity count");
    let comps = line_components(mask, width, height);
    let mut per_layer = vec![0.0f64; m];
    for comp in &comps {
        let n = comp.len() as f64;
        for (i, acc) in per_layer.iter_mut().enumerate() {
            let mean = comp
                .iter()
                .map(|&p| f64::from(alphas[p * m + i]))
                .sum::<f64>()
                / n;
            let var = comp
                .iter()
                .map(|&p| (f64::from(alphas[p * m + i]) - mean).powi(2))
                .sum::<f64>()
                / n;
            *acc += var.sqrt();
        }
    }
    CoherentRmse {
        lines: comps.len(),
        line_pixels: comps.iter().map(Vec::len).sum(),
        per_layer,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn components_are_eight_connected() {
        // Two diagonal pixels touch; the third is apart.
        let mask = [
            true, false, false, false, false, true, false, false, false, false, false, true,
        ];
        let c = line_components(&mask, 4, 3);
        assert_eq!(c, vec![vec![0, 5], vec![11]]);
    }

    #[test]
    fn constant_opacity_along_a_line_scores_zero() {
        let mask = [true, true, true, false];
        let alphas = [0.3, 0.9, 0.3, 0.1, 0.3, 0.5, 0.0, 0.0];
        let r = coherent_rmse(&alphas, 2, &mask, 4, 1);
        assert_eq!(r.lines, 1);
        assert_eq!(r.per_layer[0], 0.0);
        // Layer 2 along the line: 0.9, 0.1, 0.5 → mean 0.5, RMS deviation sqrt(0.32/3).
        assert!((r.per_layer[1] - (0.32f64 / 3.0).sqrt()).abs() < 1e-6);
    }

    #[test]
    fn lines_are_summed_not_averaged() {
        // Two separate lines, each with deviations ±0.5: each contributes 0.5.
        let mask = [true, true, false, true, true];
        let alphas = [0.0, 1.0, 0.7, 1.0, 0.0];
        let r = coherent_rmse(&alphas, 1, &mask, 5, 1);
        assert_eq!(r.lines, 2);
        assert!((r.per_layer[0] - 1.0).abs() < 1e-6);
    }
}
