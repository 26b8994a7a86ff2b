//! Metrics comparing a predicted stroke set with a true one.
//!
//! # Regions
//!
//! A stroke's hard region is, by default ([`Regions::Labels`]), the set of pixels its set's
//! label map gives its id (`labels == id`): `B_i` for predicted stroke `i`, `B*_j` for true
//! stroke `j`. Regions of one set are then disjoint. [`evaluate_with`] can take the amodal
//! regions instead ([`Regions::Amodal`]: the stroke's own opacity above 0.5, hidden parts
//! included), which may overlap. Strokes whose region is empty (fully hidden under later strokes, say)
//! have no region to compare and are left out of every metric and of the counts
//! `n` (predicted) and `m` (true). Ids are only names: predicted and true strokes are paired
//! by their pixels, never by their ids.
//!
//! # Empty denominators
//!
//! Every ratio whose denominator is zero (no predicted stroke, no true stroke, no stroke pixel)
//! is defined as 0, so the metrics are never NaN; in particular an empty prediction scores 0
//! everywhere except the alpha MSE, which is 0 as a mean over no strokes.

use std::collections::{HashMap, HashSet};
use std::fmt;

use rayon::prelude::*;
use relievo_types::{Stroke, StrokeSet, StrokeSetError};

use crate::regions::{Cover, Regions};
use serde::Serialize;

/// Why two stroke sets cannot be compared.
#[derive(Debug, thiserror::Error)]
pub enum MetricsError {
    /// The two sets are not of the same size.
    #[error(
        "predicted strokes are {pred_width}x{pred_height}, true strokes {true_width}x{true_height}"
    )]
    SizeMismatch {
        /// Width of the predicted set.
        pred_width: u32,
        /// Height of the predicted set.
        pred_height: u32,
        /// Width of the true set.
        true_width: u32,
        /// Height of the true set.
        true_height: u32,
    },
    /// A set fails [`StrokeSet::validate`].
    #[error("{which} strokes: {source}")]
    Invalid {
        /// `"predicted"` or `"true"`.
        which: &'static str,
        /// The problem.
        #[source]
        source: StrokeSetError,
    },
    /// Edge maps ([`crate::edges`]) that do not hold one value per pixel of their size.
    #[error("{what} of {got} pixels for a {width}x{height} image")]
    EdgeSize {
        /// Which map (`"predicted edges"`, `"true edges"`).
        what: &'static str,
        /// Its pixel count.
        got: usize,
        /// The image width.
        width: usize,
        /// The image height.
        height: usize,
    },
}

/// The stroke extraction metrics of a predicted set against a true one (see [`evaluate`] for
/// the definitions). Rates are in `[0, 1]`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StrokeMetrics {
    /// Valid rate (thesis §4.3): `Σ_i C_i· / n`, the share of predicted strokes more than 80 %
    /// inside one true stroke.
    pub valid_rate: f64,
    /// Detection rate (thesis §4.3): `Σ_j D_·j / m`, the share of true strokes that validly
    /// cover at least one predicted stroke.
    pub detection_rate: f64,
    /// Mean over true strokes of the IoU (Eq. 5.6) with their best-matching predicted stroke.
    pub mean_iou: f64,
    /// Share of true-stroke pixels that lie in the best-matching predicted stroke of their
    /// true stroke.
    pub pixel_accuracy: f64,
    /// Mean squared opacity error (Eq. 5.7) of the predicted strokes against their
    /// best-matching true strokes.
    pub alpha_mse: f64,
    /// F1 score of the one-to-one matching at IoU > 0.5.
    pub f1_at_05: f64,
    /// Matches at IoU > 0.5 over `n`.
    pub precision_at_05: f64,
    /// Matches at IoU > 0.5 over `m`.
    pub recall_at_05: f64,
    /// `n`: predicted strokes with a non-empty region.
    pub n_pred: usize,
    /// `m`: true strokes with a non-empty region.
    pub n_true: usize,
}

impl fmt::Display for StrokeMetrics {
    /// A two-column table, one metric a line.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let rows: [(&str, String); 10] = [
            ("predicted strokes (n)", self.n_pred.to_string()),
            ("true strokes (m)", self.n_true.to_string()),
            ("valid rate", pct(self.valid_rate)),
            ("detection rate", pct(self.detection_rate)),
            ("mean IoU", pct(self.mean_iou)),
            ("pixel accuracy", pct(self.pixel_accuracy)),
            ("alpha MSE", format!("{:.6}", self.alpha_mse)),
            ("precision @ IoU>0.5", pct(self.precision_at_05)),
            ("recall @ IoU>0.5", pct(self.recall_at_05)),
            ("F1 @ IoU>0.5", pct(self.f1_at_05)),
        ];
        writeln!(f, "{:<22} {:>10}", "metric", "value")?;
        writeln!(f, "{:-<22} {:->10}", "", "")?;
        for (name, value) in rows {
            writeln!(f, "{name:<22} {value:>10}")?;
        }
        Ok(())
    }
}

fn pct(x: f64) -> String {
    format!("{:.2} %", 100.0 * x)
}

fn ratio(num: f64, den: f64) -> f64 {
    if den > 0.0 { num / den } else { 0.0 }
}

/// Pixels per parallel work item of [`intersections`].
const CHUNK: usize = 1 << 16;

/// The intersection table of two label maps: for every pair `(p, t)` of a predicted label and
/// a true label that share at least one pixel, the number of pixels `x` with
/// `pred[x] == p && truth[x] == t` — that is `|B_p ∩ B*_t|`, with label 0 standing for "no
/// stroke" on either side. Summing over `t` gives `|B_p|` (and over `p`, `|B*_t|`).
///
/// One pass over the pixels (run-length accumulated, in parallel chunks), so the cost does not
/// depend on the number of strokes.
///
/// # Panics
/// When the two maps have different lengths.
#[must_use]
pub fn intersections(pred: &[u32], truth: &[u32]) -> HashMap<(u32, u32), u64> {
    assert_eq!(pred.len(), truth.len(), "label maps of different sizes");
    pred.par_chunks(CHUNK)
        .zip(truth.par_chunks(CHUNK))
        .fold(HashMap::new, |mut table, (p, t)| {
            let mut run: Option<((u32, u32), u64)> = None;
            for pair in p.iter().copied().zip(t.iter().copied()) {
                match &mut run {
                    Some((key, n)) if *key == pair => *n += 1,
                    _ => {
                        if let Some((key, n)) = run.replace((pair, 1)) {
                            *table.entry(key).or_insert(0) += n;
                        }
                    }
                }
            }
            if let Some((key, n)) = run {
                *table.entry(key).or_insert(0) += n;
            }
            table
        })
        .reduce(HashMap::new, |a, b| {
            if a.len() >= b.len() {
                merge(a, b)
            } else {
                merge(b, a)
            }
        })
}

fn merge(mut a: HashMap<(u32, u32), u64>, b: HashMap<(u32, u32), u64>) -> HashMap<(u32, u32), u64> {
    for (k, n) in b {
        *a.entry(k).or_insert(0) += n;
    }
    a
}

/// The best partner of a stroke so far: largest IoU `inter / union`, ties to the smaller id.
#[derive(Clone, Copy, Debug)]
struct Best {
    id: u32,
    inter: u64,
    union: u64,
}

impl Best {
    fn iou(self) -> f64 {
        ratio(self.inter as f64, self.union as f64)
    }
    /// Whether `self` beats `other` (exact comparison of the two fractions).
    fn beats(self, other: Best) -> bool {
        let a = u128::from(self.inter) * u128::from(other.union);
        let b = u128::from(other.inter) * u128::from(self.union);
        a > b || (a == b && self.id < other.id)
    }
}

fn offer(best: &mut HashMap<u32, Best>, key: u32, cand: Best) {
    best.entry(key)
        .and_modify(|b| {
            if cand.beats(*b) {
                *b = cand;
            }
        })
        .or_insert(cand);
}

/// Squared opacity error of predicted stroke `p` against true stroke `t` (or against zero
/// opacity when `t` is `None`): `(Σ (α − α̂)², N)` over the `N` pixels of the painting where
/// `α > 0` or `α̂ > 0`.
fn alpha_error(p: &Stroke, t: Option<&Stroke>) -> (f64, u64) {
    let [mut x0, mut y0, mut x1, mut y1] = p.bbox;
    if let Some(t) = t {
        x0 = x0.min(t.bbox[0]);
        y0 = y0.min(t.bbox[1]);
        x1 = x1.max(t.bbox[2]);
        y1 = y1.max(t.bbox[3]);
    }
    let (mut sum, mut n) = (0.0f64, 0u64);
    for y in y0..y1 {
        for x in x0..x1 {
            let a = p.alpha_at(x, y);
            let b = t.map_or(0.0, |t| t.alpha_at(x, y));
            if a > 0.0 || b > 0.0 {
                let d = f64::from(a) - f64::from(b);
                sum += d * d;
                n += 1;
            }
        }
    }
    (sum, n)
}

/// Compares a predicted stroke set with the true one.
///
/// Regions come from the label maps ([`Regions::Labels`]); [`evaluate_with`] takes the
/// amodal regions instead. With `B_i` (`i = 1…n`) the predicted and `B*_j` (`j = 1…m`) the
/// true hard regions (see the [module documentation](self): empty ones are left out) and
/// `|·|` pixel counts:
///
/// - **Valid rate and detection rate** — exactly as thesis §4.3 (Fu 2019, after Li et al.):
///   `C_ij = 1` when `|B_i ∩ B*_j| / |B_i| > 80 %` (`B_i` is *validly covered* by `B*_j`),
///   else 0. `B_i` is *valid* when `C_i· = Σ_j C_ij = 1`; `B*_j` is *detected*
///   (`D_·j = 1`) when `C_·j = Σ_i C_ij ≥ 1`. Valid rate `= Σ_i C_i· / n`, detection rate
///   `= Σ_j D_·j / m`. With label-map regions the true regions are disjoint, so `C_i·` is 0
///   or 1; with amodal ones a predicted region inside the overlap of two true strokes has
///   `C_i· = 2` and is not valid. The threshold is tested exactly (`5 |B_i ∩ B*_j| > 4 |B_i|`).
/// - **Mean IoU** — Eq. 5.6, `IoU = |Target ∩ Prediction| / |Target ∪ Prediction|`: for each
///   true stroke `j`, `IoU_j = max_i |B_i ∩ B*_j| / |B_i ∪ B*_j|` (0 when no predicted region
///   meets it); mean IoU `= Σ_j IoU_j / m`. The maximising `i` is `j`'s *best match*
///   (ties to the smaller predicted id).
/// - **Pixel accuracy** — the thesis names it without a formula; here it is the share of
///   true-stroke pixels that their true stroke's best match contains:
///   `Σ_j |B*_j ∩ B_best(j)| / Σ_j |B*_j|`. Pixels of no true stroke do not count.
/// - **Alpha MSE** — Eq. 5.7, `MSE = (1/M) Σ_j (1/N_j) Σ_i (α_ij − α̂_ij)²` over the `M`
///   predicted ("segmented") strokes: each predicted stroke `j` is paired with its best
///   matching true stroke (largest IoU, ties to the smaller true id) and `α̂` is that stroke's
///   opacity; a predicted stroke that meets no true stroke is compared with zero opacity. The
///   `N_j` pixels are those of the whole painting where either opacity of the pair is above
///   0 (the union of their soft supports; pixels where both are 0 add nothing but would dilute
///   the mean). Opacities are the soft alphas ([`Stroke::alpha_at`]), not the hard regions.
///   Strokes with `N_j = 0` (zero opacity everywhere) are left out of `M`.
/// - **F1 at IoU 0.5** — a predicted and a true stroke *can match* when their IoU is above
///   0.5 (tested exactly: `3 |B_i ∩ B*_j| > |B_i| + |B*_j|`). The matching is one-to-one,
///   greedy by IoU: pairs are taken in order of decreasing IoU (ties: smaller true id, then
///   smaller predicted id), each skipped when either stroke is already matched. (With
///   disjoint regions every such pair is one-to-one anyway; overlapping amodal regions can
///   give a stroke two candidates.) Precision `= matches / n`, recall `= matches / m`,
///   F1 `= 2 P R / (P + R)` (0 when `P + R = 0`).
///
/// Ratios with a zero denominator are 0. The regions are compared in one pass over the
/// pixels, so the cost is linear in the pixels (times the overlap depth of amodal regions)
/// plus, for the alpha MSE, the boxes of the predicted strokes and their matches — not in
/// the number of stroke pairs.
///
/// # Errors
/// [`MetricsError::SizeMismatch`] when the sets differ in width or height, and
/// [`MetricsError::Invalid`] when either fails [`StrokeSet::validate`].
pub fn evaluate(pred: &StrokeSet, truth: &StrokeSet) -> Result<StrokeMetrics, MetricsError> {
    evaluate_with(pred, truth, Regions::Labels)
}

/// [`evaluate`] with the regions taken as `regions` says: [`Regions::Labels`] is
/// [`evaluate`]; [`Regions::Amodal`] compares full strokes, hidden parts included (a stroke's
/// region is its opacity above 0.5, see [`Regions`]), which is how stroke benchmarks with
/// amodal truth score.
///
/// # Errors
/// As [`evaluate`].
pub fn evaluate_with(
    pred: &StrokeSet,
    truth: &StrokeSet,
    regions: Regions,
) -> Result<StrokeMetrics, MetricsError> {
    evaluate_matched(pred, truth, regions).map(|(m, _)| m)
}

/// [`evaluate_with`], also returning the one-to-one matching at IoU > 0.5 behind the F1
/// score: `(predicted id, true id)` pairs, in the order they were taken (decreasing IoU).
///
/// # Errors
/// As [`evaluate`].
pub fn evaluate_matched(
    pred: &StrokeSet,
    truth: &StrokeSet,
    regions: Regions,
) -> Result<(StrokeMetrics, Vec<(u32, u32)>), MetricsError> {
    if (pred.width, pred.height) != (truth.width, truth.height) {
        return Err(MetricsError::SizeMismatch {
            pred_width: pred.width,
            pred_height: pred.height,
            true_width: truth.width,
            true_height: truth.height,
        });
    }
    pred.validate().map_err(|source| MetricsError::Invalid {
        which: "predicted",
        source,
    })?;
    truth.validate().map_err(|source| MetricsError::Invalid {
        which: "true",
        source,
    })?;

    let Overlaps {
        table,
        pred_area,
        true_area,
    } = overlaps(&Cover::of(pred, regions), &Cover::of(truth, regions));
    let (n, m) = (pred_area.len(), true_area.len());

    let mut inside: HashMap<u32, usize> = HashMap::new();
    let mut detected: HashSet<u32> = HashSet::new();
    let mut candidates: Vec<(Best, u32)> = Vec::new();
    let mut best_for_true: HashMap<u32, Best> = HashMap::new();
    let mut best_for_pred: HashMap<u32, Best> = HashMap::new();
    for (&(p, t), &c) in &table {
        let (ap, at) = (pred_area[&p], true_area[&t]);
        if 5 * u128::from(c) > 4 * u128::from(ap) {
            *inside.entry(p).or_insert(0) += 1;
            detected.insert(t);
        }
        let union = ap + at - c;
        let pair = Best {
            id: p,
            inter: c,
            union,
        };
        if 3 * u128::from(c) > u128::from(ap) + u128::from(at) {
            candidates.push((pair, t));
        }
        offer(&mut best_for_true, t, pair);
        offer(
            &mut best_for_pred,
            p,
            Best {
                id: t,
                inter: c,
                union,
            },
        );
    }
    let valid = inside.values().filter(|&&k| k == 1).count();
    let pairs = greedy_matches(candidates);
    let matches = pairs.len();

    // Summed in id order: a HashMap's order differs between processes, and so would the
    // last bits of the sum (the same strokes must score the same on every machine).
    let mut ious: Vec<(u32, f64)> = best_for_true.iter().map(|(t, b)| (*t, b.iou())).collect();
    ious.sort_unstable_by_key(|x| x.0);
    let iou_sum: f64 = ious.iter().map(|x| x.1).sum();
    let hit: u64 = best_for_true.values().map(|b| b.inter).sum();
    let true_pixels: u64 = true_area.values().sum();

    let true_by_id: HashMap<u32, &Stroke> = truth.strokes.iter().map(|s| (s.id, s)).collect();
    let (err_sum, err_n) = pred
        .strokes
        .par_iter()
        .filter(|s| pred_area.contains_key(&s.id))
        .map(|s| {
            let t = best_for_pred.get(&s.id).map(|b| true_by_id[&b.id]);
            let (sum, n) = alpha_error(s, t);
            if n == 0 {
                (0.0, 0)
            } else {
                (sum / n as f64, 1)
            }
        })
        // Collected in stroke order and summed in that order: a parallel reduce would add
        // in an order that depends on the thread count.
        .collect::<Vec<(f64, usize)>>()
        .into_iter()
        .fold((0.0, 0usize), |a, b| (a.0 + b.0, a.1 + b.1));

    let precision = ratio(matches as f64, n as f64);
    let recall = ratio(matches as f64, m as f64);
    let metrics = StrokeMetrics {
        valid_rate: ratio(valid as f64, n as f64),
        detection_rate: ratio(detected.len() as f64, m as f64),
        mean_iou: ratio(iou_sum, m as f64),
        pixel_accuracy: ratio(hit as f64, true_pixels as f64),
        alpha_mse: ratio(err_sum, err_n as f64),
        f1_at_05: ratio(2.0 * precision * recall, precision + recall),
        precision_at_05: precision,
        recall_at_05: recall,
        n_pred: n,
        n_true: m,
    };
    Ok((metrics, pairs))
}

/// Pairwise overlaps of two sets' regions: `table[(p, t)] = |B_p ∩ B*_t|` for every pair that
/// shares a pixel, and each non-empty region's area.
struct Overlaps {
    table: HashMap<(u32, u32), u64>,
    pred_area: HashMap<u32, u64>,
    true_area: HashMap<u32, u64>,
}

fn overlaps(pred: &Cover, truth: &Cover) -> Overlaps {
    assert_eq!(pred.len(), truth.len(), "covers of different sizes");
    let empty = || Overlaps {
        table: HashMap::new(),
        pred_area: HashMap::new(),
        true_area: HashMap::new(),
    };
    let add = |map: &mut HashMap<u32, u64>, k: u32, n: u64| *map.entry(k).or_insert(0) += n;
    (0..pred.len())
        .into_par_iter()
        .with_min_len(CHUNK)
        .fold(empty, |mut o, i| {
            let (ps, ts) = (pred.at(i), truth.at(i));
            for &p in ps {
                add(&mut o.pred_area, p, 1);
                for &t in ts {
                    *o.table.entry((p, t)).or_insert(0) += 1;
                }
            }
            for &t in ts {
                add(&mut o.true_area, t, 1);
            }
            o
        })
        .reduce(empty, |mut a, b| {
            for (k, n) in b.table {
                *a.table.entry(k).or_insert(0) += n;
            }
            for (k, n) in b.pred_area {
                add(&mut a.pred_area, k, n);
            }
            for (k, n) in b.true_area {
                add(&mut a.true_area, k, n);
            }
            a
        })
}

/// The one-to-one matching that takes candidate pairs `(predicted, true id)` in order of
/// decreasing IoU (ties: smaller true id, then smaller predicted id), skipping a pair when
/// either side is already matched: `(predicted id, true id)` pairs.
fn greedy_matches(mut candidates: Vec<(Best, u32)>) -> Vec<(u32, u32)> {
    candidates.sort_by(|(a, ta), (b, tb)| {
        let x = u128::from(a.inter) * u128::from(b.union);
        let y = u128::from(b.inter) * u128::from(a.union);
        y.cmp(&x).then(ta.cmp(tb)).then(a.id.cmp(&b.id))
    });
    let mut used_pred = HashSet::new();
    let mut used_true = HashSet::new();
    candidates
        .into_iter()
        .filter(|(p, t)| {
            if used_pred.contains(&p.id) || used_true.contains(t) {
                return false;
            }
            used_pred.insert(p.id);
            used_true.insert(*t);
            true
        })
        .map(|(p, t)| (p.id, t))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use relievo_types::Image;

    /// A set drawn from a label map written as rows of digits/letters (`.` = 0), with opaque
    /// strokes over their bounding boxes' labelled pixels.
    fn set(rows: &[&str]) -> StrokeSet {
        let h = rows.len();
        let w = rows[0].len();
        let mut labels = Vec::with_capacity(w * h);
        for r in rows {
            assert_eq!(r.len(), w);
            labels.extend(r.chars().map(|c| c.to_digit(36).unwrap_or(0)));
        }
        let mut ids: Vec<u32> = labels.iter().copied().filter(|&l| l != 0).collect();
        ids.sort_unstable();
        ids.dedup();
        let strokes = ids
            .iter()
            .map(|&id| {
                let (mut x0, mut y0, mut x1, mut y1) = (u32::MAX, u32::MAX, 0, 0);
                for (i, _) in labels.iter().enumerate().filter(|&(_, &l)| l == id) {
                    let (x, y) = ((i % w) as u32, (i / w) as u32);
                    (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x + 1), y1.max(y + 1));
                }
                let mut alpha = Vec::new();
                for y in y0..y1 {
                    for x in x0..x1 {
                        let l = labels[y as usize * w + x as usize];
                        alpha.push(if l == id { 1.0 } else { 0.0 });
                    }
                }
                Stroke {
                    id,
                    layer: 0,
                    color: [0, 0, 0],
                    bbox: [x0, y0, x1, y1],
                    alpha,
                }
            })
            .collect();
        let s = StrokeSet {
            width: w as u32,
            height: h as u32,
            strokes,
            labels,
            painting: Image::filled(w, h, 3, 0.5),
        };
        s.validate().unwrap();
        s
    }

    fn eval(pred: &[&str], truth: &[&str]) -> StrokeMetrics {
        let m = evaluate(&set(pred), &set(truth)).unwrap();
        for v in [
            m.valid_rate,
            m.detection_rate,
            m.mean_iou,
            m.pixel_accuracy,
            m.alpha_mse,
            m.f1_at_05,
            m.precision_at_05,
            m.recall_at_05,
        ] {
            assert!(v.is_finite() && v >= 0.0, "{m:?}");
        }
        m
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    const TRUTH: [&str; 4] = ["111222", "111222", "111222", "111222"];

    #[test]
    fn perfect_prediction() {
        let m = eval(&TRUTH, &TRUTH);
        assert_eq!(
            m,
            StrokeMetrics {
                valid_rate: 1.0,
                detection_rate: 1.0,
                mean_iou: 1.0,
                pixel_accuracy: 1.0,
                alpha_mse: 0.0,
                f1_at_05: 1.0,
                precision_at_05: 1.0,
                recall_at_05: 1.0,
                n_pred: 2,
                n_true: 2,
            }
        );
    }

    #[test]
    fn ids_need_not_agree() {
        let pred = ["777999", "777999", "777999", "777999"];
        let m = eval(&pred, &TRUTH);
        assert_eq!(
            (m.valid_rate, m.detection_rate, m.mean_iou),
            (1.0, 1.0, 1.0)
        );
        assert_eq!((m.f1_at_05, m.alpha_mse, m.pixel_accuracy), (1.0, 0.0, 1.0));
    }

    #[test]
    fn empty_prediction() {
        let pred = ["......", "......", "......", "......"];
        let m = eval(&pred, &TRUTH);
        assert_eq!((m.n_pred, m.n_true), (0, 2));
        assert_eq!(
            (m.valid_rate, m.detection_rate, m.mean_iou),
            (0.0, 0.0, 0.0)
        );
        assert_eq!((m.pixel_accuracy, m.alpha_mse), (0.0, 0.0));
        assert_eq!(
            (m.precision_at_05, m.recall_at_05, m.f1_at_05),
            (0.0, 0.0, 0.0)
        );
    }

    #[test]
    fn empty_truth() {
        let truth = ["......", "......", "......", "......"];
        let m = eval(&TRUTH, &truth);
        assert_eq!((m.n_pred, m.n_true), (2, 0));
        assert_eq!(
            (m.valid_rate, m.detection_rate, m.mean_iou),
            (0.0, 0.0, 0.0)
        );
        assert_eq!((m.pixel_accuracy, m.f1_at_05), (0.0, 0.0));
        // Opaque predictions against no stroke at all: every supported pixel is off by 1.
        assert_eq!(m.alpha_mse, 1.0);
        // Both empty: still no NaN.
        let m = eval(&truth, &truth);
        assert_eq!(
            (m.n_pred, m.n_true, m.f1_at_05, m.valid_rate),
            (0, 0, 0.0, 0.0)
        );
    }

    #[test]
    fn one_true_stroke_covered_by_two_predictions() {
        // True stroke 1 is the whole 6x4 image; predictions: 4 columns (16 px) and 2 (8 px).
        let truth = ["111111", "111111", "111111", "111111"];
        let pred = ["111122", "111122", "111122", "111122"];
        let m = eval(&pred, &truth);
        assert_eq!((m.n_pred, m.n_true), (2, 1));
        assert_eq!(
            m.valid_rate, 1.0,
            "both predictions lie inside the true stroke"
        );
        assert_eq!(m.detection_rate, 1.0, "detected once");
        assert!(close(m.mean_iou, 16.0 / 24.0), "{m:?}");
        assert!(m.mean_iou < 1.0);
        assert!(close(m.pixel_accuracy, 16.0 / 24.0));
        // Only the bigger fragment has IoU > 0.5: one match.
        assert_eq!((m.precision_at_05, m.recall_at_05), (0.5, 1.0));
        assert!(close(m.f1_at_05, 2.0 / 3.0));

        // Halves: IoU exactly 0.5 is not a match.
        let pred = ["111222", "111222", "111222", "111222"];
        let m = eval(&pred, &truth);
        assert_eq!((m.valid_rate, m.detection_rate), (1.0, 1.0));
        assert_eq!(m.f1_at_05, 0.0);
        assert!(close(m.mean_iou, 0.5));
    }

    #[test]
    fn one_prediction_covering_two_true_strokes() {
        let pred = ["111111", "111111", "111111", "111111"];
        let m = eval(&pred, &TRUTH);
        assert_eq!((m.n_pred, m.n_true), (1, 2));
        assert_eq!(
            m.valid_rate, 0.0,
            "neither true stroke holds more than 80 %"
        );
        assert_eq!(m.detection_rate, 0.0);
        assert!(close(m.mean_iou, 0.5));
        assert_eq!(m.f1_at_05, 0.0);
        // Best match of both true strokes is the one prediction: every true pixel is in it.
        assert_eq!(m.pixel_accuracy, 1.0);

        // 5 of 6 columns in one true stroke: 20/24 = 83 % > 80 % → valid.
        let truth = ["111112", "111112", "111112", "111112"];
        let m = eval(&pred, &truth);
        assert_eq!((m.valid_rate, m.detection_rate), (1.0, 0.5));
        // Exactly 80 % is not enough: 4 of 5 columns.
        let pred = ["11111.", "11111.", "11111.", "11111."];
        let truth = ["11112.", "11112.", "11112.", "11112."];
        let m = eval(&pred, &truth);
        assert_eq!(m.valid_rate, 0.0);
    }

    #[test]
    fn over_segmentation_keeps_rates_but_drops_iou_and_f1() {
        // Two 4x4 true strokes, each cut into four 2x2 quarters.
        let truth = ["11112222", "11112222", "11112222", "11112222"];
        let pred = ["1122aabb", "1122aabb", "3344ccdd", "3344ccdd"];
        let m = eval(&pred, &truth);
        assert_eq!((m.n_pred, m.n_true), (8, 2));
        assert_eq!(m.valid_rate, 1.0);
        assert_eq!(m.detection_rate, 1.0);
        assert!(close(m.mean_iou, 0.25), "{m:?}");
        assert!(close(m.pixel_accuracy, 0.25));
        assert_eq!(m.f1_at_05, 0.0);
        assert_eq!((m.precision_at_05, m.recall_at_05), (0.0, 0.0));
        // Each fragment against its whole true stroke: opaque on 4 px, truth on 16.
        assert!(close(m.alpha_mse, 12.0 / 16.0));
        let perfect = eval(&truth, &truth);
        assert!(m.mean_iou < perfect.mean_iou && m.f1_at_05 < perfect.f1_at_05);
    }

    #[test]
    fn alpha_mse_counts_the_union_of_soft_supports() {
        let mut pred = set(&TRUTH);
        let truth = set(&TRUTH);
        // Stroke 1 (3x4 box): half opacity everywhere (12 px, error 0.25 each).
        pred.strokes[0].alpha.iter_mut().for_each(|a| *a = 0.5);
        // Stroke 2: exact on the truth's box, plus a column of opacity 0.5 to its left, where
        // the truth has none (its box is widened; its hard region is unchanged).
        let s = &mut pred.strokes[1];
        s.bbox = [2, 0, 6, 4];
        s.alpha = (0..16)
            .map(|i| if i % 4 == 0 { 0.5 } else { 1.0 })
            .collect();
        let m = evaluate(&pred, &truth).unwrap();
        // Stroke 1: 12 px × 0.25 / 12. Stroke 2: 4 px off by 0.5 over 16 px.
        let expect = (0.25 + 4.0 * 0.25 / 16.0) / 2.0;
        assert!(close(m.alpha_mse, expect), "{} vs {expect}", m.alpha_mse);
        // Hard regions unchanged: the hard metrics stay perfect.
        assert_eq!((m.mean_iou, m.f1_at_05), (1.0, 1.0));
    }

    #[test]
    fn hidden_strokes_are_left_out() {
        let mut truth = set(&TRUTH);
        truth.strokes.push(Stroke {
            id: 5,
            layer: 1,
            color: [0, 0, 0],
            bbox: [0, 0, 1, 1],
            alpha: vec![1.0],
        });
        let m = evaluate(&set(&TRUTH), &truth).unwrap();
        assert_eq!(m.n_true, 2);
        assert_eq!(m.detection_rate, 1.0);
    }

    #[test]
    fn sizes_and_validity_are_checked() {
        let a = set(&TRUTH);
        let b = set(&["1111", "1111"]);
        let e = evaluate(&a, &b).unwrap_err();
        assert!(matches!(e, MetricsError::SizeMismatch { .. }));
        assert!(
            e.to_string().contains("6x4") && e.to_string().contains("4x2"),
            "{e}"
        );
        let mut bad = set(&TRUTH);
        bad.labels[0] = 9;
        let e = evaluate(&bad, &a).unwrap_err();
        assert!(e.to_string().starts_with("predicted strokes"), "{e}");
        let e = evaluate(&a, &bad).unwrap_err();
        assert!(e.to_string().starts_with("true strokes"), "{e}");
    }

    #[test]
    fn intersection_table_counts_pairs() {
        let t = intersections(&[1, 1, 2, 0, 2, 2], &[5, 5, 5, 5, 0, 0]);
        let mut v: Vec<_> = t.into_iter().collect();
        v.sort_unstable();
        assert_eq!(v, [((0, 5), 1), ((1, 5), 2), ((2, 0), 2), ((2, 5), 1)]);
    }

    #[test]
    fn thousands_of_strokes_in_one_pass() {
        // 500x400 image of 10x10 blocks (2000 strokes); prediction shifted by one pixel.
        let (w, h) = (500usize, 400usize);
        let block = |x: usize, y: usize| (y / 10 * (w / 10) + x / 10 + 1) as u32;
        let mk = |shift: usize| {
            let labels: Vec<u32> = (0..w * h)
                .map(|i| block((i % w + shift).min(w - 1), i / w))
                .collect();
            let strokes = (1..=(w / 10 * (h / 10)) as u32)
                .map(|id| {
                    let (bx, by) = ((id as usize - 1) % (w / 10), (id as usize - 1) / (w / 10));
                    Stroke {
                        id,
                        layer: 0,
                        color: [0, 0, 0],
                        bbox: [
                            (bx * 10).saturating_sub(shift) as u32,
                            (by * 10) as u32,
                            (bx * 10 + 10).min(w) as u32,
                            (by * 10 + 10) as u32,
                        ],
                        alpha: vec![
                            1.0;
                            ((bx * 10 + 10).min(w) - (bx * 10).saturating_sub(shift)) * 10
                        ],
                    }
                })
                .collect();
            StrokeSet {
                width: w as u32,
                height: h as u32,
                strokes,
                labels,
                painting: Image::filled(w, h, 3, 0.5),
            }
        };
        let m = evaluate(&mk(1), &mk(0)).unwrap();
        assert_eq!((m.n_pred, m.n_true), (2000, 2000));
        // Interior blocks: IoU 9/11, well above 0.5, and > 80 % inside.
        assert!(m.mean_iou > 0.8 && m.mean_iou < 1.0, "{m:?}");
        assert!(m.f1_at_05 > 0.99 && m.valid_rate > 0.99);
    }

    #[test]
    fn display_is_a_table_and_json_has_every_field() {
        let m = eval(&TRUTH, &TRUTH);
        let text = m.to_string();
        assert!(
            text.contains("valid rate") && text.contains("100.00 %"),
            "{text}"
        );
        assert_eq!(text.lines().count(), 12);
        let v = serde_json::to_value(&m).unwrap();
        let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
        assert_eq!(
            keys,
            [
                "valid_rate",
                "detection_rate",
                "mean_iou",
                "pixel_accuracy",
                "alpha_mse",
                "f1_at_05",
                "precision_at_05",
                "recall_at_05",
                "n_pred",
                "n_true"
            ]
        );
    }
}
