//! Edge-map quality (DStroke's edge net, thesis §5.2): pixel precision, recall and F-score of
//! a thresholded edge probability against a true edge map, with a one-pixel tolerance: a
//! predicted (true) edge pixel counts as correct when a true (predicted) edge pixel is the same
//! pixel or one of its 4 neighbours.

use crate::MetricsError;

/// Precision, recall and F-score of predicted edges ([`EdgeCounts::score`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct EdgeScore {
    /// Share of predicted edge pixels near a true one.
    pub precision: f64,
    /// Share of true edge pixels near a predicted one.
    pub recall: f64,
    /// Harmonic mean of precision and recall (0 when both are 0).
    pub f_score: f64,
}

/// Edge pixel counts summed over any number of images, so that a score over a set is the
/// pooled (micro-averaged) one.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EdgeCounts {
    /// Predicted edge pixels near a true one.
    pub precise: u64,
    /// Predicted edge pixels.
    pub predicted: u64,
    /// True edge pixels near a predicted one.
    pub recalled: u64,
    /// True edge pixels.
    pub truth: u64,
}

/// Whether `mask` is set at `(x, y)` or one of its 4 neighbours.
fn near(mask: &[bool], w: usize, h: usize, x: usize, y: usize) -> bool {
    let i = y * w + x;
    mask[i]
        || (x > 0 && mask[i - 1])
        || (x + 1 < w && mask[i + 1])
        || (y > 0 && mask[i - w])
        || (y + 1 < h && mask[i + w])
}

impl EdgeCounts {
    /// Adds one image: `pred` and `truth` are row-major `w × h` edge masks.
    ///
    /// # Errors
    /// [`MetricsError::EdgeSize`] when a mask does not have `w × h` pixels.
    pub fn add(
        &mut self,
        pred: &[bool],
        truth: &[bool],
        w: usize,
        h: usize,
    ) -> Result<(), MetricsError> {
        for (what, got) in [("predicted edges", pred.len()), ("true edges", truth.len())] {
            if got != w * h {
                return Err(MetricsError::EdgeSize {
                    what,
                    got,
                    width: w,
                    height: h,
                });
            }
        }
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                if pred[i] {
                    self.predicted += 1;
                    self.precise += u64::from(near(truth, w, h, x, y));
                }
                if truth[i] {
                    self.truth += 1;
                    self.recalled += u64::from(near(pred, w, h, x, y));
                }
            }
        }
        Ok(())
    }

    /// The scores of the pixels added so far (0 for a ratio with nothing to count).
    #[must_use]
    pub fn score(&self) -> EdgeScore {
        let ratio = |a: u64, b: u64| if b == 0 { 0.0 } else { a as f64 / b as f64 };
        let precision = ratio(self.precise, self.predicted);
        let recall = ratio(self.recalled, self.truth);
        let f_score = if precision + recall == 0.0 {
            0.0
        } else {
            2.0 * precision * recall / (precision + recall)
        };
        EdgeScore {
            precision,
            recall,
            f_score,
        }
    }
}

/// The [`EdgeScore`] of one edge probability map `pred` (edges where it exceeds `threshold`)
/// against the true edge mask `truth`, both row-major `w × h`.
///
/// # Errors
/// [`MetricsError::EdgeSize`] when the sizes disagree.
pub fn edge_score(
    pred: &[f32],
    truth: &[bool],
    w: usize,
    h: usize,
    threshold: f32,
) -> Result<EdgeScore, MetricsError> {
    let mask: Vec<bool> = pred.iter().map(|&v| v > threshold).collect();
    let mut c = EdgeCounts::default();
    c.add(&mask, truth, w, h)?;
    Ok(c.score())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_prediction_one_pixel_off_counts_and_two_pixels_off_does_not() {
        // A vertical true edge at x = 3 in an 8x4 image.
        let (w, h) = (8, 4);
        let truth: Vec<bool> = (0..w * h).map(|i| i % w == 3).collect();
        let at = |col: usize| -> Vec<f32> {
            (0..w * h)
                .map(|i| if i % w == col { 1.0 } else { 0.0 })
                .collect()
        };
        let exact = edge_score(&at(3), &truth, w, h, 0.5).unwrap();
        assert_eq!(
            (exact.precision, exact.recall, exact.f_score),
            (1.0, 1.0, 1.0)
        );
        let off1 = edge_score(&at(4), &truth, w, h, 0.5).unwrap();
        assert_eq!(off1.f_score, 1.0);
        let off2 = edge_score(&at(5), &truth, w, h, 0.5).unwrap();
        assert_eq!((off2.precision, off2.recall, off2.f_score), (0.0, 0.0, 0.0));
    }

    #[test]
    fn counts_pool_over_images_and_half_an_edge_scores_accordingly() {
        let (w, h) = (4, 4);
        let truth: Vec<bool> = (0..w * h).map(|i| i / w == 0).collect();
        // Predicted: the true row plus a false row far away.
        let pred: Vec<bool> = (0..w * h).map(|i| i / w == 0 || i / w == 3).collect();
        let mut c = EdgeCounts::default();
        c.add(&pred, &truth, w, h).unwrap();
        c.add(&truth, &truth, w, h).unwrap();
        assert_eq!(
            c,
            EdgeCounts {
                precise: 8,
                predicted: 12,
                recalled: 8,
                truth: 8
            }
        );
        let s = c.score();
        assert!((s.precision - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(s.recall, 1.0);
        assert!((s.f_score - 0.8).abs() < 1e-12);
        assert!(c.add(&pred, &truth[..3], w, h).is_err());
    }
}
