//! Stroke selection, shared by every edit: which strokes of a [`StrokeSet`] an edit applies to.

use crate::EditError;
use relievo_types::{Image, StrokeSet};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Which strokes an edit applies to. Every selector must select at least one stroke and may
/// name only strokes, layers and pixels that exist.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub enum Selector {
    /// The strokes with these ids (as in the stroke set's `manifest.json`).
    Ids(Vec<u32>),
    /// Every stroke of this layer (LStroke: the colour layer; synthetic sets: the paint order).
    Layer(u32),
    /// Every stroke whose paint colour lies within `max_distance` of `rgb` (Euclidean distance
    /// of sRGB 0–255 triples).
    Color {
        /// The colour, sRGB 0–255.
        rgb: [u8; 3],
        /// The largest distance that still selects, sRGB units (0–442).
        max_distance: f32,
    },
    /// The strokes that own the given pixels `(x, y)` of the painting (the hard label map:
    /// the stroke seen there).
    Pixels(Vec<[u32; 2]>),
    /// The strokes at least half of whose hard mask lies where the node's `mask` input is on
    /// (first channel above 0.5); the mask has the stroke set's size.
    Mask,
    /// Every stroke of the set.
    All,
}

impl Default for Selector {
    /// Selects nothing (an error when used): a graph must say which strokes it edits.
    fn default() -> Self {
        Selector::Ids(Vec::new())
    }
}

impl std::fmt::Display for Selector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Selector::Ids(ids) => write!(f, "Ids({ids:?})"),
            Selector::Layer(l) => write!(f, "Layer({l})"),
            Selector::Color { rgb, max_distance } => {
                write!(f, "Color(rgb: {rgb:?}, max_distance: {max_distance})")
            }
            Selector::Pixels(p) => write!(f, "Pixels({p:?})"),
            Selector::Mask => write!(f, "Mask"),
            Selector::All => write!(f, "All"),
        }
    }
}

/// The indices (into `set.strokes`, ascending: paint order) of the strokes `selector` selects.
/// `mask` is required by [`Selector::Mask`] and ignored otherwise.
///
/// # Errors
/// [`EditError::Selection`] naming the selector when it selects nothing, names a stroke id or
/// layer not in the set, a pixel outside the painting or a pixel no stroke owns, has a
/// non-finite or negative distance, or needs a mask that is missing or of the wrong size.
pub fn select(
    set: &StrokeSet,
    selector: &Selector,
    mask: Option<&Image>,
) -> Result<Vec<usize>, EditError> {
    let fail = |reason: String| EditError::Selection {
        selector: selector.to_string(),
        reason,
    };
    let (w, h) = (set.width, set.height);
    let mut picked: Vec<usize> = match selector {
        Selector::All => (0..set.strokes.len()).collect(),
        Selector::Ids(ids) => {
            let mut out = Vec::with_capacity(ids.len());
            for &id in ids {
                let Some(i) = set.strokes.iter().position(|s| s.id == id) else {
                    return Err(fail(format!(
                        "stroke {id} is not in the set (it has {} strokes{})",
                        set.strokes.len(),
                        id_range(set)
                    )));
                };
                out.push(i);
            }
            out
        }
        Selector::Layer(l) => {
            if !set.strokes.iter().any(|s| s.layer == *l) {
                let max = set.strokes.iter().map(|s| s.layer).max();
                return Err(fail(match max {
                    Some(m) => format!("no stroke is on layer {l} (layers 0–{m} hold strokes)"),
                    None => "the stroke set is empty".into(),
                }));
            }
            (0..set.strokes.len())
                .filter(|&i| set.strokes[i].layer == *l)
                .collect()
        }
        Selector::Color { rgb, max_distance } => {
            if !max_distance.is_finite() || *max_distance < 0.0 {
                return Err(fail("max_distance must be finite and ≥ 0".into()));
            }
            let d2 = |c: [u8; 3]| -> f32 {
                (0..3)
                    .map(|k| (f32::from(c[k]) - f32::from(rgb[k])).powi(2))
                    .sum()
            };
            let out: Vec<usize> = (0..set.strokes.len())
                .filter(|&i| d2(set.strokes[i].color).sqrt() <= *max_distance)
                .collect();
            if out.is_empty() {
                let nearest = set
                    .strokes
                    .iter()
                    .map(|s| (d2(s.color).sqrt(), s.color))
                    .min_by(|a, b| a.0.total_cmp(&b.0));
                return Err(fail(match nearest {
                    Some((d, c)) => format!(
                        "no stroke colour is within {max_distance} (nearest: {c:?} at {d:.1})"
                    ),
                    None => "the stroke set is empty".into(),
                }));
            }
            out
        }
        Selector::Pixels(px) => {
            let mut out = Vec::with_capacity(px.len());
            for &[x, y] in px {
                if x >= w || y >= h {
                    return Err(fail(format!(
                        "pixel ({x}, {y}) is outside the {w}x{h} painting"
                    )));
                }
                let id = set.labels[y as usize * w as usize + x as usize];
                if id == 0 {
                    return Err(fail(format!("no stroke owns pixel ({x}, {y})")));
                }
                let i = set.strokes.iter().position(|s| s.id == id).ok_or_else(|| {
                    fail(format!("the label map names stroke {id}, not in the set"))
                })?;
                out.push(i);
            }
            out
        }
        Selector::Mask => {
            let Some(m) = mask else {
                return Err(fail("needs the node's `mask` input".into()));
            };
            if (m.width(), m.height()) != (w as usize, h as usize) {
                return Err(fail(format!(
                    "mask is {}x{}, the stroke set {w}x{h}",
                    m.width(),
                    m.height()
                )));
            }
            let on = m.channel(0);
            let mut inside = std::collections::HashMap::<u32, (u64, u64)>::new();
            for y in 0..h as usize {
                for x in 0..w as usize {
                    let id = set.labels[y * w as usize + x];
                    if id != 0 {
                        let e = inside.entry(id).or_default();
                        e.1 += 1;
                        if on[[y, x]] > 0.5 {
                            e.0 += 1;
                        }
                    }
                }
            }
            let out: Vec<usize> = (0..set.strokes.len())
                .filter(|&i| {
                    inside
                        .get(&set.strokes[i].id)
                        .is_some_and(|&(a, n)| n > 0 && 2 * a >= n)
                })
                .collect();
            if out.is_empty() {
                return Err(fail(
                    "no stroke has half of its hard mask inside the mask".into(),
                ));
            }
            out
        }
    };
    if picked.is_empty() {
        return Err(fail("selects no stroke".into()));
    }
    picked.sort_unstable();
    picked.dedup();
    Ok(picked)
}

fn id_range(set: &StrokeSet) -> String {
    let lo = set.strokes.iter().map(|s| s.id).min();
    let hi = set.strokes.iter().map(|s| s.id).max();
    match (lo, hi) {
        (Some(a), Some(b)) => format!(", ids {a}–{b}"),
        _ => String::new(),
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use relievo_types::Stroke;

    /// A 6×4 set of three strokes: 1 (layer 0, red) on the left half, 2 (layer 1, green) on the
    /// right half, 3 (layer 1, blue) over the middle, half transparent. `labels` = the top one.
    pub(crate) fn three() -> StrokeSet {
        let (w, h) = (6u32, 4u32);
        let full = |x0: u32, x1: u32, a: f32| Stroke {
            id: 0,
            layer: 0,
            color: [0; 3],
            bbox: [x0, 0, x1, h],
            alpha: vec![a; ((x1 - x0) * h) as usize],
        };
        let strokes = vec![
            Stroke {
                id: 1,
                color: [200, 30, 30],
                ..full(0, 3, 1.0)
            },
            Stroke {
                id: 2,
                layer: 1,
                color: [30, 200, 30],
                ..full(3, 6, 1.0)
            },
            Stroke {
                id: 3,
                layer: 1,
                color: [30, 30, 200],
                ..full(2, 4, 0.5)
            },
        ];
        let mut labels = vec![0u32; (w * h) as usize];
        for y in 0..h {
            for x in 0..w {
                labels[(y * w + x) as usize] = match x {
                    2 | 3 => 3,
                    0 | 1 => 1,
                    _ => 2,
                };
            }
        }
        let mut set = StrokeSet {
            width: w,
            height: h,
            strokes,
            labels,
            painting: Image::filled(w as usize, h as usize, 3, 0.0),
        };
        set.painting = crate::composite::recomposite_strokes(&set).0;
        set.validate().unwrap();
        set
    }

    #[test]
    fn each_selector_selects_in_paint_order() {
        let s = three();
        assert_eq!(
            select(&s, &Selector::Ids(vec![3, 1]), None).unwrap(),
            [0, 2]
        );
        assert_eq!(select(&s, &Selector::Layer(1), None).unwrap(), [1, 2]);
        let c = Selector::Color {
            rgb: [25, 195, 40],
            max_distance: 20.0,
        };
        assert_eq!(select(&s, &c, None).unwrap(), [1]);
        assert_eq!(
            select(&s, &Selector::Pixels(vec![[5, 0], [2, 3]]), None).unwrap(),
            [1, 2]
        );
        let mut m = Image::filled(6, 4, 1, 0.0);
        let mut a = m.clone().into_array();
        for y in 0..4 {
            for x in 0..2 {
                a[[y, x, 0]] = 1.0;
            }
        }
        m = Image::from_array(a).unwrap();
        assert_eq!(select(&s, &Selector::Mask, Some(&m)).unwrap(), [0]);
        assert_eq!(select(&s, &Selector::All, None).unwrap(), [0, 1, 2]);
    }

    #[test]
    fn empty_or_out_of_range_selections_name_the_selector() {
        let s = three();
        let err = |sel: Selector| select(&s, &sel, None).unwrap_err().to_string();
        assert!(err(Selector::Ids(vec![])).contains("Ids([])"));
        let e = err(Selector::Ids(vec![9]));
        assert!(e.contains("Ids([9])") && e.contains("stroke 9"), "{e}");
        assert!(err(Selector::Layer(4)).contains("Layer(4)"));
        let e = err(Selector::Color {
            rgb: [255, 255, 0],
            max_distance: 10.0,
        });
        assert!(e.contains("Color") && e.contains("nearest"), "{e}");
        assert!(err(Selector::Pixels(vec![[6, 0]])).contains("outside"));
        assert!(err(Selector::Mask).contains("mask"));
        let small = Image::filled(2, 2, 1, 1.0);
        assert!(select(&s, &Selector::Mask, Some(&small)).is_err());
        let none = Image::filled(6, 4, 1, 0.0);
        assert!(select(&s, &Selector::Mask, Some(&none)).is_err());
    }
}
