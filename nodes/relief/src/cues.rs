//! Inflation with markup cues (thesis §6.2, after Yeh et al. 2017, "Interactive high-relief
//! reconstruction for organic and double-sided objects from a photo").
//!
//! A cues file gives **slope cues** (a point and the surface gradient `s = (∂z/∂x, ∂z/∂y)` there,
//! in height units per pixel) and **curvature cues** (a point and a target mean curvature `H`,
//! per pixel). A cue applies to the stroke it names, or to the stroke whose hard mask holds its
//! pixel. On each 4-connected piece of a stroke's mask that holds a cue, [`inflation_with_cues`]
//! replaces the round Poisson inflation by the surface of the three steps below (5-point
//! stencils on unit pixels; `Ω` the piece's pixels, `∂Ω` the ring of outside pixels 4-adjacent
//! to it, where the surface is 0 as in [`crate::inflate_mask`]). Pieces without cues, and
//! strokes without cues, keep the default `z = √f`, `−∇²f = 2`.
//!
//! 1. **Gradient field** (thesis: `min ∫∫ |∇Φ| + |∇×Φ|` subject to `Φ(xᵢ) = sᵢ`). The field is
//!    taken as `Φ = ∇g` of a scalar `g` on `Ω ∪ ∂Ω`, so it is curl-free by construction, and `g`
//!    minimises the smoothness of `Φ` (`∫ |∇Φ|² = ∫ g_xx² + 2 g_xy² + g_yy²`, the thin-plate
//!    energy, whose null space is the planes) plus the misfit at the cues:
//!    `E(g) = Σ (g_xx² + 2 g_xy² + g_yy²) + w_s Σᵢ |∇g(xᵢ) − sᵢ|² + ε Σ g²`,
//!    with second differences wherever their stencil lies in `Ω ∪ ∂Ω`, central differences for
//!    `∇g` (one-sided where a neighbour is missing), `w_s` = [`SLOPE_CUE_WEIGHT`] (near-hard
//!    cues) and a tiny gauge `ε` for the constant. Normal equations, sparse Cholesky (faer).
//! 2. **Integration**: `φ = g − mean_{∂Ω} g`. The thesis sets one boundary vertex to 0; the mean
//!    over the ring is its least-squares form, the best fit of the zero boundary below.
//! 3. **Biharmonic surface** (thesis: `Δ²f = 0`, `Δf(xᵢ) = k̂ᵢ` at curvature cues, Dirichlet on
//!    the boundary). With `u = Δf` (Dirichlet, `f = 0` on `∂Ω`), `f` minimises
//!    `E(f) = Σ_{p~q in Ω} (u_p − u_q)² + w_c Σᵢ (u(xᵢ) + 2Hᵢ)² + w_φ Σ_Ω (f − φ)²`:
//!    a smooth (harmonic, natural boundary) curvature field `u` that meets `Δf = −2H` at the
//!    curvature cues (`H > 0` bulges towards the viewer; `Δf ≈ 2H` is the small-slope mean
//!    curvature), and the integrated slope heights `φ` as soft constraints of weight
//!    `w_φ` = `slope_weight` per pixel. Stationarity is `Δ((K + D)Δf) + w_φ (f − φ) = Δ D t`
//!    (`K` the graph Laplacian of `Ω`, `D` the cue weights, `t = −2H`), i.e. `Δ²f = 0` away
//!    from the cues. Without slope cues it is solved as `(K + D) u = D t`, then `Δf = u`; with
//!    them as one sparse SPD system. `w_c` = [`CURVATURE_CUE_WEIGHT`].
//!
//! One curvature cue makes `u ≡ −2H`: `f = H · f₀` with `f₀` the Poisson solution of
//! `−∇²f₀ = 2`, a smooth dome zero on the boundary; on a strip of half-width `r`, `H = 1/r`
//! gives the peak `r` of the default round inflation. Heights are `height_scale · f`, in pixels,
//! and may be negative where the cues ask for a dent (`relief.compose` clamps surfaces at 0).

use crate::cholesky::Cholesky;
use crate::error::ReliefError;
use crate::inflate::{InflateParams, PoissonSolver, check_params, inflate_mask};
use crate::regions::{Region, merge, regions};
use faer::Par;
use faer::sparse::linalg::matmul::sparse_sparse_matmul;
use faer::sparse::{SparseColMat, Triplet};
use rayon::prelude::*;
use relievo_types::{Image, StrokeSet};
use serde::Deserialize;
use std::collections::{BTreeSet, HashMap};

/// Weight `w_s` of a slope cue's gradient misfit against the thin-plate energy of `g`.
pub const SLOPE_CUE_WEIGHT: f64 = 1e3;
/// Weight `w_c` of a curvature cue's misfit against the smoothness of the curvature field.
pub const CURVATURE_CUE_WEIGHT: f64 = 1e3;
/// Gauge `ε` that fixes the free constant of `g`.
const GAUGE: f64 = 1e-8;

/// A slope cue: at pixel `(x, y)` the surface has gradient `slope = [∂z/∂x, ∂z/∂y]` (height
/// units per pixel; `+y` runs down the image).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlopeCue {
    /// Pixel column (rounded to the nearest pixel centre).
    pub x: f64,
    /// Pixel row (rounded to the nearest pixel centre).
    pub y: f64,
    /// `[∂z/∂x, ∂z/∂y]`.
    pub slope: [f64; 2],
    /// The stroke it applies to; by default the stroke that owns the pixel.
    #[serde(default)]
    pub stroke: Option<u32>,
}

/// A curvature cue: at pixel `(x, y)` the surface has mean curvature `curvature` (per pixel;
/// `> 0` bulges towards the viewer), i.e. `Δz = −2 · curvature` there.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CurvatureCue {
    /// Pixel column (rounded to the nearest pixel centre).
    pub x: f64,
    /// Pixel row (rounded to the nearest pixel centre).
    pub y: f64,
    /// Target mean curvature `H`, per pixel.
    pub curvature: f64,
    /// The stroke it applies to; by default the stroke that owns the pixel.
    #[serde(default)]
    pub stroke: Option<u32>,
}

/// The cues of one painting. In RON:
///
/// ```ron
/// Cues(
///     slopes: [(x: 40, y: 32, slope: (0.5, 0.0)), (x: 12, y: 9, slope: (0, -1), stroke: 3)],
///     curvatures: [(x: 50, y: 50, curvature: 0.05)],
/// )
/// ```
///
/// Both lists are optional; `stroke` may be left out.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Cues {
    /// Slope cues.
    pub slopes: Vec<SlopeCue>,
    /// Curvature cues.
    pub curvatures: Vec<CurvatureCue>,
    /// Where they came from, for messages.
    origin: String,
    /// Source line of each slope cue (empty when not parsed from text).
    slope_lines: Vec<usize>,
    /// Source line of each curvature cue.
    curvature_lines: Vec<usize>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CuesFile {
    #[serde(default)]
    slopes: Vec<SlopeCue>,
    #[serde(default)]
    curvatures: Vec<CurvatureCue>,
}

impl Cues {
    /// Cues made in code (messages name cues by kind and number).
    #[must_use]
    pub fn new(slopes: Vec<SlopeCue>, curvatures: Vec<CurvatureCue>) -> Self {
        Cues {
            slopes,
            curvatures,
            ..Default::default()
        }
    }

    /// No cue at all.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.slopes.is_empty() && self.curvatures.is_empty()
    }

    /// Parses a cues file (see [`Cues`]); `origin` (the file name) prefixes every message.
    ///
    /// # Errors
    /// [`ReliefError::Cues`] with `origin:line:column` for a syntax error, an unknown field or
    /// a value of the wrong type, and `origin:line` for a non-finite number.
    pub fn parse(text: &str, origin: &str) -> Result<Self, ReliefError> {
        let file: CuesFile =
            relievo_ron::from_str_located(text, origin).map_err(ReliefError::Cues)?;
        // Parsed once more for the line of each cue (it parsed above, so this cannot fail).
        let node = relievo_ron::parse(text).map_err(|e| ReliefError::Cues(e.message))?;
        let lines = |field: &str| -> Vec<usize> {
            let fields = node.as_fields().unwrap_or_default();
            match fields
                .iter()
                .find(|(k, _)| k.name == field)
                .map(|(_, v)| &v.value)
            {
                Some(relievo_ron::Value::List(items)) => items
                    .iter()
                    .map(|n| relievo_ron::line_col(text, n.span.start).0)
                    .collect(),
                _ => Vec::new(),
            }
        };
        let cues = Cues {
            slope_lines: lines("slopes"),
            curvature_lines: lines("curvatures"),
            slopes: file.slopes,
            curvatures: file.curvatures,
            origin: origin.to_owned(),
        };
        for (i, c) in cues.slopes.iter().enumerate() {
            if ![c.x, c.y, c.slope[0], c.slope[1]]
                .iter()
                .all(|v| v.is_finite())
            {
                return Err(cues.error(Kind::Slope, i, "has a value that is not a finite number"));
            }
        }
        for (i, c) in cues.curvatures.iter().enumerate() {
            if ![c.x, c.y, c.curvature].iter().all(|v| v.is_finite()) {
                return Err(cues.error(
                    Kind::Curvature,
                    i,
                    "has a value that is not a finite number",
                ));
            }
        }
        Ok(cues)
    }

    fn error(&self, kind: Kind, i: usize, problem: &str) -> ReliefError {
        let (name, lines, x, y) = match kind {
            Kind::Slope => (
                "slope",
                &self.slope_lines,
                self.slopes[i].x,
                self.slopes[i].y,
            ),
            Kind::Curvature => (
                "curvature",
                &self.curvature_lines,
                self.curvatures[i].x,
                self.curvatures[i].y,
            ),
        };
        let place = match (self.origin.is_empty(), lines.get(i)) {
            (false, Some(l)) => format!("{}:{l}: ", self.origin),
            (false, None) => format!("{}: ", self.origin),
            (true, _) => String::new(),
        };
        ReliefError::Cues(format!(
            "{place}{name} cue #{} at ({x}, {y}) {problem}",
            i + 1
        ))
    }
}

#[derive(Clone, Copy)]
enum Kind {
    Slope,
    Curvature,
}

/// The cues of one stroke, at crop pixel indices of its region.
#[derive(Clone, Debug, Default)]
struct RegionCues {
    slopes: Vec<(usize, [f64; 2])>,
    curvatures: Vec<(usize, f64)>,
}

impl RegionCues {
    fn is_empty(&self) -> bool {
        self.slopes.is_empty() && self.curvatures.is_empty()
    }
}

/// Places every cue on its stroke's region.
fn assign(
    set: &StrokeSet,
    regions: &[Region],
    cues: &Cues,
) -> Result<Vec<RegionCues>, ReliefError> {
    let (w, h) = (set.width as usize, set.height as usize);
    let index: HashMap<u32, usize> = set
        .strokes
        .iter()
        .enumerate()
        .map(|(k, s)| (s.id, k))
        .collect();
    let mut out = vec![RegionCues::default(); set.strokes.len()];
    let locate = |kind: Kind, i: usize, x: f64, y: f64, stroke: Option<u32>| {
        let (px, py) = (x.round(), y.round());
        if !(px >= 0.0 && py >= 0.0 && px < w as f64 && py < h as f64) {
            return Err(cues.error(
                kind,
                i,
                &format!("is outside the {w}x{h} painting, so outside every stroke"),
            ));
        }
        let (px, py) = (px as usize, py as usize);
        let label = set.labels[py * w + px];
        let owner = index.get(&label).copied();
        let k = match (stroke, owner) {
            (Some(id), _) if !index.contains_key(&id) => {
                return Err(cues.error(
                    kind,
                    i,
                    &format!("names stroke {id}, which is not in the stroke set"),
                ));
            }
            (Some(id), Some(k)) if label == id => k,
            (Some(id), Some(_)) => {
                return Err(cues.error(
                    kind,
                    i,
                    &format!("is not on stroke {id}: pixel ({px}, {py}) belongs to stroke {label}"),
                ));
            }
            (Some(id), None) => {
                return Err(cues.error(
                    kind,
                    i,
                    &format!(
                        "is not on stroke {id}: pixel ({px}, {py}) is background, outside \
                         every stroke"
                    ),
                ));
            }
            (None, Some(k)) => k,
            (None, None) => {
                return Err(cues.error(
                    kind,
                    i,
                    &format!("is outside every stroke: pixel ({px}, {py}) is background"),
                ));
            }
        };
        let r = &regions[k];
        let (cx, cy) = (px as i64 - r.x0, py as i64 - r.y0);
        Ok((k, cy as usize * r.w + cx as usize))
    };
    for (i, c) in cues.slopes.iter().enumerate() {
        let (k, p) = locate(Kind::Slope, i, c.x, c.y, c.stroke)?;
        out[k].slopes.push((p, c.slope));
    }
    for (i, c) in cues.curvatures.iter().enumerate() {
        let (k, p) = locate(Kind::Curvature, i, c.x, c.y, c.stroke)?;
        out[k].curvatures.push((p, c.curvature));
    }
    Ok(out)
}

/// Solves the SPD system `a x = b` (`a` full or lower triangle) by sparse Cholesky.
fn solve_spd(a: &SparseColMat<usize, f64>, mut b: Vec<f64>) -> Result<Vec<f64>, ReliefError> {
    if !b.is_empty() {
        Cholesky::new(a)?.solve_in_place(&mut b)?;
    }
    Ok(b)
}

fn matrix(
    n: usize,
    trip: &[Triplet<usize, usize, f64>],
) -> Result<SparseColMat<usize, f64>, ReliefError> {
    SparseColMat::try_new_from_triplets(n, n, trip)
        .map_err(|e| ReliefError::Solver(format!("{e:?}")))
}

fn matmul(
    a: &SparseColMat<usize, f64>,
    b: &SparseColMat<usize, f64>,
) -> Result<SparseColMat<usize, f64>, ReliefError> {
    sparse_sparse_matmul(a.as_ref(), b.as_ref(), 1.0, Par::Seq)
        .map_err(|e| ReliefError::Solver(format!("{e:?}")))
}

/// Unknown index of every crop pixel in `dom` (`usize::MAX` outside) and the pixel of each.
fn numbering(dom: &[bool]) -> (Vec<usize>, Vec<usize>) {
    let mut index = vec![usize::MAX; dom.len()];
    let mut pixels = Vec::new();
    for (i, &d) in dom.iter().enumerate() {
        if d {
            index[i] = pixels.len();
            pixels.push(i);
        }
    }
    (index, pixels)
}

/// The 4-neighbours of crop pixel `i` that lie in the crop.
fn neighbours(w: usize, h: usize, i: usize) -> impl Iterator<Item = usize> {
    let (x, y) = (i % w, i / w);
    [
        (x > 0).then(|| i - 1),
        (x + 1 < w).then(|| i + 1),
        (y > 0).then(|| i - w),
        (y + 1 < h).then(|| i + w),
    ]
    .into_iter()
    .flatten()
}

/// Steps 1–2 of the module docs: the integrated slope heights `φ` on the mask (per crop pixel,
/// 0 outside), from the slope cues `(crop pixel, [∂z/∂x, ∂z/∂y])` on one connected mask.
fn slope_heights(
    w: usize,
    h: usize,
    mask: &[bool],
    slopes: &[(usize, [f64; 2])],
) -> Result<Vec<f64>, ReliefError> {
    // Ω ∪ ∂Ω: the mask and the ring of outside pixels around it.
    let mut dom = mask.to_vec();
    for (i, _) in mask.iter().enumerate().filter(|(_, m)| **m) {
        for q in neighbours(w, h, i) {
            dom[q] = true;
        }
    }
    let (index, pixels) = numbering(&dom);
    let n = pixels.len();
    let at = |i: usize| index[i];
    let inside = |x: usize, y: usize| x < w && y < h && dom[y * w + x];
    let mut rows: Vec<Triplet<usize, usize, f64>> = Vec::new();
    let mut rhs: Vec<f64> = Vec::new();
    let row = |entries: &[(usize, f64)], b: f64, rows: &mut Vec<_>, rhs: &mut Vec<f64>| {
        let r = rhs.len();
        for &(c, v) in entries {
            rows.push(Triplet::new(r, c, v));
        }
        rhs.push(b);
    };
    let s2 = std::f64::consts::SQRT_2;
    for &i in &pixels {
        let (x, y) = (i % w, i / w);
        if x > 0 && inside(x - 1, y) && inside(x + 1, y) {
            row(
                &[(at(i - 1), 1.0), (at(i), -2.0), (at(i + 1), 1.0)],
                0.0,
                &mut rows,
                &mut rhs,
            );
        }
        if y > 0 && inside(x, y - 1) && inside(x, y + 1) {
            row(
                &[(at(i - w), 1.0), (at(i), -2.0), (at(i + w), 1.0)],
                0.0,
                &mut rows,
                &mut rhs,
            );
        }
        if inside(x + 1, y) && inside(x, y + 1) && inside(x + 1, y + 1) {
            let e = [
                (at(i), s2),
                (at(i + 1), -s2),
                (at(i + w), -s2),
                (at(i + w + 1), s2),
            ];
            row(&e, 0.0, &mut rows, &mut rhs);
        }
        row(&[(at(i), GAUGE.sqrt())], 0.0, &mut rows, &mut rhs);
    }
    let ws = SLOPE_CUE_WEIGHT.sqrt();
    for &(c, s) in slopes {
        let (x, y) = (c % w, c / w);
        // ∂/∂x then ∂/∂y: central where both neighbours are in the domain, else one-sided.
        for (axis, step) in [(0usize, 1usize), (1, w)] {
            let (lo, hi) = if axis == 0 {
                (x > 0 && inside(x - 1, y), inside(x + 1, y))
            } else {
                (y > 0 && inside(x, y - 1), inside(x, y + 1))
            };
            let e: Vec<(usize, f64)> = match (lo, hi) {
                (true, true) => vec![(at(c + step), 0.5 * ws), (at(c - step), -0.5 * ws)],
                (false, true) => vec![(at(c + step), ws), (at(c), -ws)],
                (true, false) => vec![(at(c), ws), (at(c - step), -ws)],
                (false, false) => continue,
            };
            row(&e, ws * s[axis], &mut rows, &mut rhs);
        }
    }
    let m = rhs.len();
    let err = |e: &dyn std::fmt::Debug| ReliefError::Solver(format!("{e:?}"));
    let a = SparseColMat::<usize, f64>::try_new_from_triplets(m, n, &rows).map_err(|e| err(&e))?;
    let at_trip: Vec<_> = rows
        .iter()
        .map(|t| Triplet::new(t.col, t.row, t.val))
        .collect();
    let a_t =
        SparseColMat::<usize, f64>::try_new_from_triplets(n, m, &at_trip).map_err(|e| err(&e))?;
    let normal = matmul(&a_t, &a)?;
    let mut b = vec![0.0; n];
    for t in &rows {
        b[t.col] += t.val * rhs[t.row];
    }
    let g = solve_spd(&normal, b)?;
    let ring: Vec<f64> = pixels
        .iter()
        .zip(&g)
        .filter(|(i, _)| !mask[**i])
        .map(|(_, &v)| v)
        .collect();
    let shift = ring.iter().sum::<f64>() / ring.len().max(1) as f64;
    let mut phi = vec![0.0; mask.len()];
    for (&i, &v) in pixels.iter().zip(&g) {
        if mask[i] {
            phi[i] = v - shift;
        }
    }
    Ok(phi)
}

/// Step 3 of the module docs on one connected mask: `f` per crop pixel (0 outside).
fn cue_surface(
    w: usize,
    h: usize,
    mask: &[bool],
    curvatures: &[(usize, f64)],
    phi: Option<&[f64]>,
    slope_weight: f64,
) -> Result<Vec<f64>, ReliefError> {
    let (index, pixels) = numbering(mask);
    let n = pixels.len();
    // Curvature cue weights D and D·t, t = −2H, per unknown.
    let mut d = vec![0.0; n];
    let mut dt = vec![0.0; n];
    for &(c, hc) in curvatures {
        d[index[c]] += CURVATURE_CUE_WEIGHT;
        dt[index[c]] += CURVATURE_CUE_WEIGHT * (-2.0 * hc);
    }
    // K + D: the graph Laplacian of the mask (free boundary) plus the cue weights.
    let mut kd = Vec::with_capacity(5 * n);
    for (k, &i) in pixels.iter().enumerate() {
        let mut deg = 0.0;
        for q in neighbours(w, h, i).filter(|&q| mask[q]) {
            kd.push(Triplet::new(index[q], k, -1.0));
            deg += 1.0;
        }
        kd.push(Triplet::new(k, k, deg + d[k]));
    }
    let kd = matrix(n, &kd)?;
    let Some(phi) = phi else {
        // (K + D) u = D t, then Δf = u with f = 0 on the ring (−Δf = −u for the Poisson solver).
        let u = solve_spd(&kd, dt)?;
        let mut rhs = vec![0.0; mask.len()];
        for (&i, &v) in pixels.iter().zip(&u) {
            rhs[i] = -v;
        }
        return PoissonSolver::new(w, h, mask)?.solve(&rhs);
    };
    // Δ (Dirichlet) on the mask: −4 on the diagonal, 1 between 4-neighbours.
    let mut lap = Vec::with_capacity(5 * n);
    for (k, &i) in pixels.iter().enumerate() {
        lap.push(Triplet::new(k, k, -4.0));
        for q in neighbours(w, h, i).filter(|&q| mask[q]) {
            lap.push(Triplet::new(index[q], k, 1.0));
        }
    }
    let lap = matrix(n, &lap)?;
    let m = matmul(&matmul(&lap, &kd)?, &lap)?;
    let mut trip: Vec<_> = m
        .triplet_iter()
        .map(|t| Triplet::new(t.row, t.col, *t.val))
        .collect();
    for k in 0..n {
        trip.push(Triplet::new(k, k, slope_weight));
    }
    let m = matrix(n, &trip)?;
    // rhs = Δ (D t) + w_φ φ.
    let mut b: Vec<f64> = pixels.iter().map(|&i| slope_weight * phi[i]).collect();
    for (k, &i) in pixels.iter().enumerate() {
        b[k] -= 4.0 * dt[k];
        for q in neighbours(w, h, i).filter(|&q| mask[q]) {
            b[index[q]] += dt[k];
        }
    }
    let f = solve_spd(&m, b)?;
    let mut out = vec![0.0; mask.len()];
    for (&i, v) in pixels.iter().zip(f) {
        out[i] = v;
    }
    Ok(out)
}

/// 4-connected pieces of a mask: the piece of every crop pixel (`u32::MAX` outside).
fn pieces(w: usize, h: usize, mask: &[bool]) -> Vec<u32> {
    let mut piece = vec![u32::MAX; mask.len()];
    let mut next = 0;
    let mut stack = Vec::new();
    for s in 0..mask.len() {
        if !mask[s] || piece[s] != u32::MAX {
            continue;
        }
        piece[s] = next;
        stack.push(s);
        while let Some(i) = stack.pop() {
            for q in neighbours(w, h, i) {
                if mask[q] && piece[q] == u32::MAX {
                    piece[q] = next;
                    stack.push(q);
                }
            }
        }
        next += 1;
    }
    piece
}

/// One stroke's surface with its cues: [`inflate_mask`] on the pieces without cues, the cue
/// surface (module docs) on the others.
fn inflate_region(
    r: &Region,
    cues: &RegionCues,
    params: &InflateParams,
) -> Result<Vec<f64>, ReliefError> {
    let mut z = inflate_mask(r.w, r.h, &r.mask, params)?;
    if cues.is_empty() {
        return Ok(z);
    }
    let piece = pieces(r.w, r.h, &r.mask);
    let cued: BTreeSet<u32> = cues
        .slopes
        .iter()
        .map(|(c, _)| piece[*c])
        .chain(cues.curvatures.iter().map(|(c, _)| piece[*c]))
        .collect();
    for p in cued {
        let sub: Vec<bool> = piece.iter().map(|&q| q == p).collect();
        let slopes: Vec<_> = cues
            .slopes
            .iter()
            .filter(|(c, _)| piece[*c] == p)
            .copied()
            .collect();
        let curv: Vec<_> = cues
            .curvatures
            .iter()
            .filter(|(c, _)| piece[*c] == p)
            .copied()
            .collect();
        let phi = if slopes.is_empty() {
            None
        } else {
            Some(slope_heights(r.w, r.h, &sub, &slopes)?)
        };
        let f = cue_surface(r.w, r.h, &sub, &curv, phi.as_deref(), params.slope_weight)?;
        for (i, &s) in sub.iter().enumerate() {
            if s {
                z[i] = params.height_scale * f[i];
            }
        }
    }
    Ok(z)
}

/// The painting's inflation map with markup cues: on every stroke, [`crate::inflate_mask`]
/// where it has no cue and the cue surface of the module docs where it has; merged by the label
/// map (1 channel, pixels, 0 on the background). Strokes are solved in parallel.
///
/// # Errors
/// [`ReliefError`] for an invalid stroke set or parameters, a solver failure, and
/// [`ReliefError::Cues`] for a cue outside the painting, outside every stroke, or off the
/// stroke it names (with the cue's file and line when parsed by [`Cues::parse`]).
pub fn inflation_with_cues(
    set: &StrokeSet,
    params: &InflateParams,
    cues: &Cues,
) -> Result<Image, ReliefError> {
    set.validate()?;
    check_params(params)?;
    let (w, h) = (set.width as usize, set.height as usize);
    let regions = regions(set);
    let per = assign(set, &regions, cues)?;
    let values = regions
        .par_iter()
        .zip(&per)
        .map(|(r, c)| inflate_region(r, c, params))
        .collect::<Result<Vec<_>, _>>()?;
    Image::from_vec(w, h, 1, merge(w, h, &regions, &values))
        .map_err(|e| ReliefError::Input(e.to_string()))
}
