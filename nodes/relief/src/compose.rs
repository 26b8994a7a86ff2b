//! `relief.compose`: stack the stroke surfaces into one high relief.

use crate::error::ReliefError;
use relievo_types::{Image, Relief, StrokeSet};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of [`compose`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct ComposeParams {
    /// Height of the highest point above the background plate, mm (> 0).
    pub depth_mm: f64,
    /// Physical width of the relief, mm (> 0); `mm_per_px = width_mm / width`.
    pub width_mm: f64,
    /// Gap between a stroke's highest point and the base of a stroke drawn over it, mm (≥ 0).
    pub layer_step_mm: f64,
    /// Weight of the inflation in a stroke's surface (≥ 0).
    pub inflation_weight: f64,
    /// Weight of the displacement in a stroke's surface (≥ 0).
    pub displacement_weight: f64,
    /// A stroke lies over an earlier one where the earlier one's soft opacity is at least this
    /// on a pixel the later one owns.
    pub overlap_alpha: f64,
}

impl Default for ComposeParams {
    fn default() -> Self {
        ComposeParams {
            depth_mm: 10.0,
            width_mm: 200.0,
            layer_step_mm: 0.5,
            inflation_weight: 1.0,
            displacement_weight: 0.25,
            overlap_alpha: 0.1,
        }
    }
}

/// Composes the relief. Stroke `i`'s surface is `sᵢ = w_inf · inflation + w_disp ·
/// displacement` (pixels) on the pixels it owns (hard labels). Strokes are ordered by
/// `(layer, paint order)`; stroke `i` lies over an earlier `j` when `αⱼ ≥ overlap_alpha` on a
/// pixel `i` owns. Its base is `bᵢ = max_j (bⱼ + k·maxⱼ s) + layer_step_mm` over the strokes
/// it lies over (0 when none), and `z = bᵢ + k·sᵢ` (mm): a stroke drawn over another is above
/// all of it. The surface scale `k` (mm per pixel of height) is found by bisection so that the
/// highest point is `depth_mm`. The background stays at 0.
///
/// # Errors
/// [`ReliefError`] for bad parameters, inputs of the wrong size, or a `layer_step_mm` that
/// leaves no room under `depth_mm`.
pub fn compose(
    set: &StrokeSet,
    inflation: &Image,
    displacement: &Image,
    p: &ComposeParams,
) -> Result<Relief, ReliefError> {
    set.validate()?;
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
    let mut smax = vec![0.0f64; n];
    let mut under = vec![vec![false; n]; n]; // under[i][j]: i lies over j
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&k| (set.strokes[k].layer, k));
    let mut rank = vec![0; n];
    for (r, &k) in order.iter().enumerate() {
        rank[k] = r;
    }
    for (i, &l) in set.labels.iter().enumerate() {
        let Some(&k) = index.get(&l) else { continue };
        smax[k] = smax[k].max(surface[i]);
        let (x, y) = ((i % w) as u32, (i / w) as u32);
        for (j, s) in set.strokes.iter().enumerate() {
            if rank[j] < rank[k]
                && !under[k][j]
                && f64::from(s.alpha_at(x, y)) >= p.overlap_alpha
                && s.alpha_at(x, y) > 0.0
            {
                under[k][j] = true;
            }
        }
    }
    // Bases and tops for a surface scale k, in (layer, paint) order.
    let bases = |k: f64| {
        let mut base = vec![0.0f64; n];
        let mut top_max = 0.0f64;
        for &i in &order {
            let mut b = 0.0f64;
            for &j in &order {
                if under[i][j] {
                    b = b.max(base[j] + k * smax[j] + p.layer_step_mm);
                }
            }
            base[i] = b;
            top_max = top_max.max(b + k * smax[i]);
        }
        (base, top_max)
    };
    let (_, floor) = bases(0.0);
    let s_top = smax.iter().copied().fold(0.0, f64::max);
    if floor >= p.depth_mm && s_top > 0.0 {
        return Err(ReliefError::param(
            "layer_step_mm",
            format!(
                "stacks the strokes {floor} mm high, leaving no room under depth_mm = {}",
                p.depth_mm
            ),
        ));
    }
    let k = if s_top > 0.0 {
        let (mut lo, mut hi) = (0.0, p.depth_mm / s_top);
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            if bases(mid).1 <= p.depth_mm {
                lo = mid
            } else {
                hi = mid
            }
        }
        lo
    } else {
        0.0
    };
    let (base, _) = bases(k);
    let z_mm = set
        .labels
        .iter()
        .zip(&surface)
        .map(|(l, &s)| match index.get(l) {
            Some(&i) => (base[i] + k * s) as f32,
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
    Ok(relief)
}
