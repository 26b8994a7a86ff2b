//! `relief.inflate`: round cross-sections by Poisson inflation (Ink-and-Ray, Monster Mash).

use crate::cholesky::Cholesky;
use crate::error::ReliefError;
use crate::regions::{merge, regions};
use faer::sparse::{SparseColMat, Triplet};
use rayon::prelude::*;
use relievo_types::{Image, StrokeSet};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The right-hand side `c` of `−∇²f = c`: with `c = 2`, `√f` over a strip of width `w` is the
/// semicircle of radius `w/2` (`f = s(w − s)`, `s` the distance across the strip).
pub const PRESSURE: f64 = 2.0;

/// Parameters of `relief.inflate` and of `inflation` and `inflation_with_cues`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct InflateParams {
    /// Heights are `height_scale · √f` (no cues; 1 gives round, semicircular cross-sections
    /// in pixels) or `height_scale · f` (with cues).
    #[schemars(range(min = 0))]
    pub height_scale: f64,
    /// With cues: weight `w_φ` per pixel of the heights integrated from the slope cues against
    /// the smoothness of the curvature field (> 0; larger follows the slope cues more closely,
    /// smaller gives a smoother surface of their height).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub slope_weight: f64,
    /// Optional cues file (RON, see `relievo_nodes_relief::cues`), relative to the graph
    /// file; empty for none. Its content is part of the cache key. Read by the node only:
    /// the functions take the parsed `Cues`.
    pub cues: String,
}

impl Default for InflateParams {
    fn default() -> Self {
        InflateParams {
            height_scale: 1.0,
            slope_weight: 0.01,
            cues: String::new(),
        }
    }
}

/// Checks [`InflateParams`].
pub(crate) fn check_params(params: &InflateParams) -> Result<(), ReliefError> {
    if !(params.height_scale.is_finite() && params.height_scale >= 0.0) {
        return Err(ReliefError::param(
            "height_scale",
            format!("must be finite and ≥ 0, got {}", params.height_scale),
        ));
    }
    if !(params.slope_weight.is_finite() && params.slope_weight > 0.0) {
        return Err(ReliefError::param(
            "slope_weight",
            format!("must be finite and > 0, got {}", params.slope_weight),
        ));
    }
    Ok(())
}

/// A Poisson problem on one mask: the symbolic factorisation of its 5-point Laplacian (fixed by
/// the mask) and the numeric `LLᵀ`, reusable for any number of right-hand sides.
pub struct PoissonSolver {
    /// Crop pixel index of each unknown.
    pixels: Vec<usize>,
    /// `LLᵀ` of the Laplacian; `None` for an empty mask.
    llt: Option<Cholesky>,
}

impl PoissonSolver {
    /// Factorises the Dirichlet Laplacian of `mask` (row-major `width · height`): unknowns are
    /// the mask pixels, `f = 0` at every non-mask pixel and beyond the grid edge. The matrix is
    /// `4` on the diagonal and `−1` between 4-neighbours, symmetric positive definite.
    ///
    /// # Errors
    /// [`ReliefError`] when the sizes do not match or faer fails (out of memory).
    pub fn new(width: usize, height: usize, mask: &[bool]) -> Result<Self, ReliefError> {
        if mask.len() != width * height {
            return Err(ReliefError::Input(format!(
                "mask has {} values, expected {}",
                mask.len(),
                width * height
            )));
        }
        let mut index = vec![usize::MAX; mask.len()];
        let mut pixels = Vec::new();
        for (i, &m) in mask.iter().enumerate() {
            if m {
                index[i] = pixels.len();
                pixels.push(i);
            }
        }
        let n = pixels.len();
        let mut trip = Vec::with_capacity(3 * n);
        for (k, &i) in pixels.iter().enumerate() {
            trip.push(Triplet::new(k, k, 4.0));
            let (x, y) = (i % width, i / width);
            // Lower triangle: neighbours with a larger index (right, below).
            if x + 1 < width && index[i + 1] != usize::MAX {
                trip.push(Triplet::new(index[i + 1], k, -1.0));
            }
            if y + 1 < height && index[i + width] != usize::MAX {
                trip.push(Triplet::new(index[i + width], k, -1.0));
            }
        }
        let llt = if n == 0 {
            None
        } else {
            let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &trip)
                .map_err(|e| ReliefError::Solver(format!("{e:?}")))?;
            Some(Cholesky::new(&a)?)
        };
        Ok(PoissonSolver { pixels, llt })
    }

    /// Solves `−∇²f = rhs` (rhs per crop pixel; read at mask pixels) with `f = 0` outside the
    /// mask; returns `f` per crop pixel (0 outside). Sequential, so bit-identical everywhere.
    ///
    /// # Errors
    /// [`ReliefError::Solver`] when faer cannot allocate its workspace.
    pub fn solve(&self, rhs: &[f64]) -> Result<Vec<f64>, ReliefError> {
        let mut b: Vec<f64> = self
            .pixels
            .iter()
            .map(|&i| rhs.get(i).copied().unwrap_or(0.0))
            .collect();
        if let Some(llt) = &self.llt {
            llt.solve_in_place(&mut b)?;
        }
        let mut f = vec![0.0; rhs.len()];
        for (&i, v) in self.pixels.iter().zip(b) {
            if let Some(o) = f.get_mut(i) {
                *o = v;
            }
        }
        Ok(f)
    }
}

/// Inflation of one mask: `z = height_scale · √f` with `−∇²f = c` (`c` = [`PRESSURE`] = 2) on
/// the mask pixels and `f = 0` on the pixels around it (5-point Laplacian, unit pixels). The
/// zero line is the ring of outside pixel centres, so a strip of `n` pixels has width
/// `w = n + 1` and, with `height_scale = 1`, the semicircular cross-section
/// `z(s) = √(s(w − s))` of peak `w/2` (exact for the discrete Laplacian away from the ends).
///
/// # Errors
/// [`ReliefError`] for a bad `height_scale`, sizes that do not match, or a solver failure.
pub fn inflate_mask(
    width: usize,
    height: usize,
    mask: &[bool],
    params: &InflateParams,
) -> Result<Vec<f64>, ReliefError> {
    check_params(params)?;
    let solver = PoissonSolver::new(width, height, mask)?;
    let f = solver.solve(&vec![PRESSURE; mask.len()])?;
    Ok(f.into_iter()
        .map(|v| params.height_scale * v.max(0.0).sqrt())
        .collect())
}

/// The painting's inflation map: [`inflate_mask`] on every stroke's hard mask, merged by the
/// label map (1 channel, pixels, 0 on the background). Strokes are solved in parallel and merged
/// in stroke order.
///
/// # Errors
/// [`ReliefError`] for an invalid stroke set, bad parameters or a solver failure.
pub fn inflation(set: &StrokeSet, params: &InflateParams) -> Result<Image, ReliefError> {
    set.validate()?;
    let (w, h) = (set.width as usize, set.height as usize);
    let regions = regions(set);
    let values = regions
        .par_iter()
        .map(|r| inflate_mask(r.w, r.h, &r.mask, params))
        .collect::<Result<Vec<_>, _>>()?;
    Image::from_vec(w, h, 1, merge(w, h, &regions, &values))
        .map_err(|e| ReliefError::Input(e.to_string()))
}
