//! Which pixels make a stroke's region: the label map's (visible, disjoint) or the stroke's own
//! opacity above one half (amodal, possibly overlapping).
//!
//! A set's regions are kept as one list of stroke ids per pixel ([`Cover`]), so that both
//! modes share one scoring pass: under [`Regions::Labels`] every pixel lists at most one id.

use std::collections::HashMap;

use relievo_types::{Stroke, StrokeSet};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A stroke's opacity must be above this for a pixel to be in its amodal region.
pub const HARD_ALPHA: f32 = 0.5;

/// How a stroke's hard region `B` is taken from a stroke set.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
pub enum Regions {
    /// The visible region: the pixels the set's label map gives the stroke's id
    /// (`labels == id`). Regions of one set are disjoint. The thesis's reading (§4.3, §5.4).
    #[default]
    Labels,
    /// The full (amodal) region, hidden parts included: the pixels of the stroke's box where
    /// its own opacity is above one half (`α > 0.5`); outside its box (where its opacity map
    /// has no pixel) the pixels the label map gives it. Regions of one set may overlap. A
    /// faint soft stroke therefore shrinks: pixels the label map gives it but where its
    /// opacity is 0.5 or less are not in its region.
    Amodal,
}

impl Regions {
    /// The mode's name as the CLI writes it (`labels`, `amodal`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Regions::Labels => "labels",
            Regions::Amodal => "amodal",
        }
    }
}

impl std::str::FromStr for Regions {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "labels" | "Labels" => Ok(Regions::Labels),
            "amodal" | "Amodal" => Ok(Regions::Amodal),
            _ => Err(format!(
                "unknown region mode `{s}` (expected `labels` or `amodal`)"
            )),
        }
    }
}

/// The regions of one set as a list of stroke ids per pixel (compressed rows: pixel `i`
/// holds `ids[start[i]..start[i + 1]]`, in stroke order).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Cover {
    start: Vec<u32>,
    ids: Vec<u32>,
}

impl Cover {
    /// The regions of `set` under `mode`. The set must be valid ([`StrokeSet::validate`]).
    #[must_use]
    pub fn of(set: &StrokeSet, mode: Regions) -> Cover {
        let n = set.labels.len();
        match mode {
            Regions::Labels => {
                let mut start = Vec::with_capacity(n + 1);
                let mut ids = Vec::with_capacity(n);
                start.push(0);
                for &l in &set.labels {
                    if l != 0 {
                        ids.push(l);
                    }
                    start.push(ids.len() as u32);
                }
                Cover { start, ids }
            }
            Regions::Amodal => {
                let w = set.width as usize;
                let by_id: HashMap<u32, &Stroke> = set.strokes.iter().map(|s| (s.id, s)).collect();
                // Calls `f(pixel, id)` for every pixel of every region, strokes in set order
                // (then the label pixels outside their stroke's box).
                let each = |f: &mut dyn FnMut(usize, u32)| {
                    for s in &set.strokes {
                        let [x0, y0, _, _] = s.bbox;
                        for (r, row) in s.alpha.chunks_exact(s.width()).enumerate() {
                            let base = (y0 as usize + r) * w + x0 as usize;
                            for (dx, &a) in row.iter().enumerate() {
                                if a > HARD_ALPHA {
                                    f(base + dx, s.id);
                                }
                            }
                        }
                    }
                    for (i, &l) in set.labels.iter().enumerate() {
                        if l != 0 && by_id.get(&l).is_some_and(|s| !in_box(s, i, w)) {
                            f(i, l);
                        }
                    }
                };
                // Two passes: count per pixel, then fill.
                let mut count = vec![0u32; n];
                each(&mut |i, _| count[i] += 1);
                let mut start = Vec::with_capacity(n + 1);
                start.push(0u32);
                let mut total = 0u32;
                for &c in &count {
                    total += c;
                    start.push(total);
                }
                let mut ids = vec![0u32; total as usize];
                let mut fill: Vec<u32> = start[..n].to_vec();
                each(&mut |i, id| {
                    ids[fill[i] as usize] = id;
                    fill[i] += 1;
                });
                Cover { start, ids }
            }
        }
    }

    /// Number of pixels.
    #[must_use]
    pub fn len(&self) -> usize {
        self.start.len() - 1
    }

    /// Whether there is no pixel.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The ids whose region holds pixel `i`.
    #[must_use]
    pub fn at(&self, i: usize) -> &[u32] {
        &self.ids[self.start[i] as usize..self.start[i + 1] as usize]
    }
}

fn in_box(s: &Stroke, i: usize, w: usize) -> bool {
    let (x, y) = ((i % w) as u32, (i / w) as u32);
    let [x0, y0, x1, y1] = s.bbox;
    x >= x0 && x < x1 && y >= y0 && y < y1
}
