//! `relief.compose`: stack the stroke surfaces into one high relief.

use crate::error::ReliefError;
use relievo_types::{Image, Relief, StrokeSet};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// How a stroke drawn over others is lifted ([`compose`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub enum Stacking {
    /// The base of a stroke is `step · dᵢ`, `dᵢ` its overlap depth (the length of the longest
    /// chain of strokes under it): a stroke sits `step` in front of the base of every stroke it
    /// lies over, so it stands out along every boundary where it covers one (both surfaces start
    /// at their base there), and the stack takes `step · max d` whatever the surfaces are.
    /// Scales to hundreds of overlapping strokes.
    #[default]
    Front,
    /// The base of a stroke is `step` above the highest point of every stroke it lies over
    /// (entirely above them). The stack grows with the surfaces along each chain, so deep
    /// chains flatten every surface; for a few strokes.
    Above,
}

/// Parameters of [`compose`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct ComposeParams {
    /// Height of the highest point above the background plate, mm (> 0).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub depth_mm: f64,
    /// Physical width of the relief, mm (> 0); `mm_per_px = width_mm / width`.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub width_mm: f64,
    /// Step per overlap level, mm (≥ 0); lowered where needed so the deepest chain's offset is
    /// at most `stack_fraction · depth_mm`.
    #[schemars(range(min = 0))]
    pub layer_step_mm: f64,
    /// The largest share of `depth_mm` the stacking offsets may take, in `[0, 1)`; the rest is
    /// left to the stroke surfaces.
    #[schemars(range(min = 0), extend("exclusiveMaximum" = 1))]
    pub stack_fraction: f64,
    /// How a stroke drawn over others is lifted.
    pub stacking: Stacking,
    /// Weight of the inflation in a stroke's surface (≥ 0).
    #[schemars(range(min = 0))]
    pub inflation_weight: f64,
    /// Weight of the displacement in a stroke's surface (≥ 0).
    #[schemars(range(min = 0))]
    pub displacement_weight: f64,
    /// A stroke lies over an earlier one where the earlier one's soft opacity is at least this
    /// on a pixel the later one owns.
    #[schemars(range(min = 0, max = 1))]
    pub overlap_alpha: f64,
}

impl Default for ComposeParams {
    fn default() -> Self {
        ComposeParams {
            depth_mm: 10.0,
            width_mm: 200.0,
            layer_step_mm: 0.5,
            stack_fraction: 0.5,
            stacking: Stacking::Front,
            inflation_weight: 1.0,
            displacement_weight: 0.25,
            overlap_alpha: 0.1,
        }
    }
}

/// What [`compose`] found about the stack (for messages and tests).
#[derive(Clone, Debug, PartialEq)]
pub struct StackInfo {
    /// Overlap depth `dᵢ` of every stroke, in stroke order.
    pub depth: Vec<u32>,
    /// The step used, mm (`layer_step_mm`, or less so the stack fits).
    pub step_mm: f64,
    /// Base of every stroke, mm, in stroke order.
    pub base_mm: Vec<f64>,
    /// Surface scale, mm per pixel of surface height.
    pub scale: f64,
}

fn check(p: &ComposeParams) -> Result<(), ReliefError> {
    let pos = |name, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(ReliefError::param(name, format!("must be > 0, got {v}")))
        }
    };
    let nonneg = |name, v: f64| {
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(ReliefError::param(name, format!("must be ≥ 0, got {v}")))
        }
    };
    pos("depth_mm", p.depth_mm)?;
    pos("width_mm", p.width_mm)?;
    nonneg("layer_step_mm", p.layer_step_mm)?;
    nonneg("inflation_weight", p.inflation_weight)?;
    nonneg("displacement_weight", p.displacement_weight)?;
    nonneg("overlap_alpha", p.overlap_alpha)?;
    if !(p.stack_fraction.is_finite() && (0.0..1.0).contains(&p.stack_fraction)) {
        return Err(ReliefError::param(
            "stack_fraction",
            format!("must be in [0, 1), got {}", p.stack_fraction),
        ));
    }
    Ok(())
}

/// Composes the relief; see [`compose_with_info`].
///
/// # Errors
/// As [`compose_with_info`].
pub fn compose(
    set: &StrokeSet,
    inflation: &Image,
    displacement: &Image,
    p: &ComposeParams,
) -> Result<Relief, ReliefError> {
    compose_with_info(set, inflation, displacement, p).map(|(r, _)| r)
}

/// Composes the relief. Stroke `i`'s surface is `sᵢ = w_inf · inflation + w_disp ·
/// displacement` (pixels, clamped at 0) on the pixels it owns (hard labels). Strokes are
/// ordered by `(layer, paint order)`; stroke `i` lies over an earlier `j` when
/// `αⱼ ≥ overlap_alpha` (and `αⱼ > 0`) on a pixel `i` owns. Its overlap depth is `dᵢ = 0` when
/// it lies over nothing, else `1 + max dⱼ` over the strokes it lies over; `D = max dᵢ`.
///
/// The step is `t = min(layer_step_mm, stack_fraction · depth_mm / D)`, so the offsets never
/// take more than `stack_fraction` of the depth, however many strokes overlap. The base `bᵢ` is
/// - [`Stacking::Front`] (default): `bᵢ = t · dᵢ`;
/// - [`Stacking::Above`]: `bᵢ = max_j (bⱼ + k · max sⱼ) + t` over the strokes `i` lies over
///   (0 when none);
///
/// and `z = bᵢ + k · sᵢ` (mm), with the surface scale `k` (mm per pixel of height) the largest
/// for which the highest point is `depth_mm` (closed form for `Front`, bisection for `Above`).
/// Either way a stroke drawn over another sits in front of it: at least `t` above its base
/// (`Front`) or above all of it (`Above`). The background stays at 0.
///
/// # Errors
/// [`ReliefError`] for bad parameters or inputs of the wrong size.
pub fn compose_with_info(
    set: &StrokeSet,
    inflation: &Image,
    displacement: &Image,
    p: &ComposeParams,
) -> Result<(Relief, StackInfo), ReliefError> {
    set.validate()?;
    check(p)?;
    let (w, h) = (set.width as usize, set.height as usize);
    for (name, img) in [("inflation", inflation), ("displacement", displacement)] {
        if img.width() != w || img.height() != h || img.channels() != 1 {
            return Err(ReliefError::Input(format!(
                "{name} is {}x{}x{}, the strokes need {w}x{h}x1",
                img.width(),
                img.height(),
                img.channels()
            )));
        }
    }
    let n = set.strokes.len();
    let index: std::collections::HashMap<u32, usize> = set
        .strokes
        .iter()
        .enumerate()
        .map(|(k, s)| (s.id, k))
        .collect();
    let surface: Vec<f64> = inflation
        .as_slice()
        .iter()
        .zip(displacement.as_slice())
        .map(|(&a, &b)| {
            let s = p.inflation_weight * f64::from(a) + p.displacement_weight * f64::from(b);
            if s.is_finite() { s.max(0.0) } else { 0.0 }
        })
        .collect();
    let owner: Vec<Option<usize>> = set.labels.iter().map(|l| index.get(l).copied()).collect();
    let mut smax = vec![0.0f64; n];
    for (o, &s) in owner.iter().zip(&surface) {
        if let Some(k) = *o {
            smax[k] = smax[k].max(s);
        }
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&k| (set.strokes[k].layer, k));
    let mut rank = vec![0; n];
    for (r, &k) in order.iter().enumerate() {
        rank[k] = r;
    }
    // under[i]: the strokes i lies over, found by scanning each stroke's opacity box once.
    let mut under: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut seen = vec![usize::MAX; n];
    for (j, s) in set.strokes.iter().enumerate() {
        let [x0, y0, x1, y1] = s.bbox;
        let bw = (x1 - x0) as usize;
        for y in y0..y1 {
            for x in x0..x1 {
                let a = s.alpha[(y - y0) as usize * bw + (x - x0) as usize];
                if !(a > 0.0 && f64::from(a) >= p.overlap_alpha) {
                    continue;
                }
                if let Some(i) = owner[y as usize * w + x as usize]
                    && rank[j] < rank[i]
                    && seen[i] != j
                {
                    seen[i] = j;
                    under[i].push(j);
                }
            }
        }
    }
    let mut depth = vec![0u32; n];
    for &i in &order {
        depth[i] = under[i].iter().map(|&j| depth[j] + 1).max().unwrap_or(0);
    }
    let d_max = depth.iter().copied().max().unwrap_or(0);
    let step = if d_max == 0 {
        p.layer_step_mm
    } else {
        p.layer_step_mm
            .min(p.stack_fraction * p.depth_mm / f64::from(d_max))
    };
    // Above: bases and the highest top for a surface scale k, in (layer, paint) order.
    let above = |k: f64| {
        let mut base = vec![0.0f64; n];
        let mut top_max = 0.0f64;
        for &i in &order {
            let b = under[i]
                .iter()
                .map(|&j| base[j] + k * smax[j] + step)
                .fold(0.0, f64::max);
            base[i] = b;
            top_max = top_max.max(b + k * smax[i]);
        }
        (base, top_max)
    };
    let s_top = smax.iter().copied().fold(0.0, f64::max);
    let (base, k) = match p.stacking {
        Stacking::Front => {
            let base: Vec<f64> = depth.iter().map(|&d| step * f64::from(d)).collect();
            // The largest k with bᵢ + k · max sᵢ ≤ depth_mm for every stroke.
            let k = (0..n)
                .filter(|&i| smax[i] > 0.0)
                .map(|i| (p.depth_mm - base[i]) / smax[i])
                .fold(f64::INFINITY, f64::min);
            (base, if k.is_finite() { k.max(0.0) } else { 0.0 })
        }
        Stacking::Above => {
            let k = if s_top > 0.0 {
                let (mut lo, mut hi) = (0.0, p.depth_mm / s_top);
                for _ in 0..80 {
                    let mid = 0.5 * (lo + hi);
                    if above(mid).1 <= p.depth_mm {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                lo
            } else {
                0.0
            };
            (above(k).0, k)
        }
    };
    let z_mm = owner
        .iter()
        .zip(&surface)
        .map(|(o, &s)| match *o {
            Some(i) => (base[i] + k * s) as f32,
            None => 0.0,
        })
        .collect();
    let relief = Relief {
        width: set.width,
        height: set.height,
        mm_per_px: (p.width_mm / w.max(1) as f64) as f32,
        z_mm,
        labels: set.labels.clone(),
    };
    relief
        .validate()
        .map_err(|e| ReliefError::Input(e.to_string()))?;
    Ok((
        relief,
        StackInfo {
            depth,
            step_mm: step,
            base_mm: base,
            scale: k,
        },
    ))
}
