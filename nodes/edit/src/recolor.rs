//! Recolouring strokes (thesis §7.1): new RGB for the selected strokes, their opacity kept,
//! and the painting recomposited with Eq. 4.1 in layer order.

use crate::EditError;
use crate::composite::{
    Sheet, SheetColor, apply_change, composite_over, painting_srgb, paper, stroke_sheets, unit,
};
use relievo_nodes_layers::LayerStack;
use relievo_types::{Image, StrokeSet};

/// One recolouring: the strokes (indices into the set, from [`crate::select`]) and their new
/// colour, sRGB 0–255.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Recolor {
    /// Indices into `StrokeSet::strokes`.
    pub strokes: Vec<usize>,
    /// The new paint colour.
    pub color: [u8; 3],
}

/// The edited painting (linear RGB) and the stroke set with the new colours and that painting
/// (alphas, ids, order and labels unchanged, so the relief can be rebuilt from it).
#[derive(Clone, Debug, PartialEq)]
pub struct Edited {
    /// The edited painting.
    pub painting: Image,
    /// The edited stroke set.
    pub strokes: StrokeSet,
}

fn check(set: &StrokeSet, edits: &[Recolor]) -> Result<(), EditError> {
    set.validate()
        .map_err(|e| EditError::Invalid(e.to_string()))?;
    for e in edits {
        if let Some(&i) = e.strokes.iter().find(|&&i| i >= set.strokes.len()) {
            return Err(EditError::Invalid(format!(
                "stroke index {i} is past the set's {} strokes",
                set.strokes.len()
            )));
        }
    }
    Ok(())
}

fn edited_set(set: &StrokeSet, edits: &[Recolor], painting: Image) -> StrokeSet {
    let mut out = set.clone();
    for e in edits {
        for &i in &e.strokes {
            out.strokes[i].color = e.color;
        }
    }
    out.painting = painting;
    out
}

/// Recolours on the strokes themselves (DStroke, or any stroke set): every stroke is a sheet
/// of its own colour and alpha, composited in paint order over the [`paper`]; the edited
/// strokes take their new colour. The painting changes only where an edited stroke's alpha is
/// above 0 (`before` and `after` agree bit for bit elsewhere, and there the painting is copied
/// as it is); see [`apply_change`] for `keep_residual`. Later edits win where they overlap.
///
/// # Errors
/// [`EditError::Invalid`] for an invalid set or an index past its strokes.
pub fn recolor_strokes(
    set: &StrokeSet,
    edits: &[Recolor],
    keep_residual: bool,
) -> Result<Edited, EditError> {
    check(set, edits)?;
    let p = painting_srgb(&set.painting);
    let w = set.width as usize;
    let base = vec![paper(set, &p); p.len()];
    let mut before = base.clone();
    let sheets = stroke_sheets(set);
    composite_over(&mut before, w, &sheets);
    let mut sheets = sheets;
    for e in edits {
        for &i in &e.strokes {
            sheets[i].color = SheetColor::Uniform(unit(e.color));
        }
    }
    let mut after = base;
    composite_over(&mut after, w, &sheets);
    let painting = apply_change(&set.painting, &before, &after, keep_residual);
    Ok(Edited {
        strokes: edited_set(set, edits, painting.clone()),
        painting,
    })
}

/// Recolours on the LStroke layers, as §7.1 describes: layer `Lᵢ` of an edited stroke is an
/// RGBA image whose RGB, on the stroke's pixels (its alpha above 0), becomes the new colour
/// while the layer's opacity stays; all layers are then composited with Eq. 4.1 in layer order
/// (background first). A stroke's `layer` names its layer. The painting changes only where an
/// edited stroke's alpha is above 0; see [`apply_change`] for `keep_residual`.
///
/// # Errors
/// [`EditError::Invalid`] for an invalid set, an index past its strokes, layers of another
/// size than the set, or a stroke whose layer is not in the stack.
pub fn recolor_layers(
    set: &StrokeSet,
    layers: &LayerStack,
    edits: &[Recolor],
    keep_residual: bool,
) -> Result<Edited, EditError> {
    check(set, edits)?;
    let (w, h) = (set.width as usize, set.height as usize);
    if (layers.width, layers.height) != (w, h) || layers.is_empty() {
        return Err(EditError::Invalid(format!(
            "the layers are {}x{} ({} layers), the stroke set {w}x{h}",
            layers.width,
            layers.height,
            layers.len()
        )));
    }
    let n = layers.len();
    let alphas: Vec<Vec<f32>> = (0..n).map(|i| layers.alpha(i)).collect();
    let whole = [0, 0, w as u32, h as u32];
    let sheets = |colors: &[SheetColor]| -> Vec<Sheet<'_>> {
        (0..n)
            .map(|i| Sheet {
                bbox: whole,
                alpha: &alphas[i],
                color: colors[i].clone(),
            })
            .collect()
    };
    let mut colors: Vec<SheetColor> = layers
        .palette
        .iter()
        .map(|&c| SheetColor::Uniform(c))
        .collect();
    // Layer 0 is opaque everywhere: compositing it over any base gives the background.
    let mut before = vec![[0.0; 3]; w * h];
    composite_over(&mut before, w, &sheets(&colors));
    for e in edits {
        for &i in &e.strokes {
            let s = &set.strokes[i];
            let l = s.layer as usize;
            if l >= n {
                return Err(EditError::Invalid(format!(
                    "stroke {} is on layer {l}, the stack has {n} layers",
                    s.id
                )));
            }
            if let SheetColor::Uniform(c) = colors[l] {
                colors[l] = SheetColor::PerPixel(vec![c; w * h]);
            }
            let SheetColor::PerPixel(px) = &mut colors[l] else {
                unreachable!("made per-pixel above");
            };
            let [x0, y0, x1, y1] = s.bbox.map(|v| v as usize);
            for y in y0..y1 {
                for x in x0..x1 {
                    if s.alpha[(y - y0) * (x1 - x0) + (x - x0)] > 0.0 {
                        px[y * w + x] = unit(e.color);
                    }
                }
            }
        }
    }
    let mut after = vec![[0.0; 3]; w * h];
    composite_over(&mut after, w, &sheets(&colors));
    let painting = apply_change(&set.painting, &before, &after, keep_residual);
    Ok(Edited {
        strokes: edited_set(set, edits, painting.clone()),
        painting,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::composite::recomposite_strokes;
    use crate::select::tests::three;

    fn px(img: &Image) -> Vec<f32> {
        img.as_slice().to_vec()
    }

    #[test]
    fn recolouring_nothing_reproduces_the_recomposite_exactly() {
        let set = three();
        let (recomposite, _) = recomposite_strokes(&set);
        // The set's painting is its recomposite; recolour nothing, with and without residual.
        for keep in [true, false] {
            let e = recolor_strokes(&set, &[], keep).unwrap();
            assert_eq!(px(&e.painting), px(&recomposite));
            assert_eq!(e.strokes, set);
        }
        // With a painting the strokes do not explain, nothing recoloured is the painting.
        let mut odd = set.clone();
        odd.painting = Image::filled(6, 4, 3, 0.3);
        let e = recolor_strokes(&odd, &[], true).unwrap();
        assert_eq!(px(&e.painting), px(&odd.painting));
    }

    #[test]
    fn a_recoloured_stroke_changes_only_where_its_alpha_is_above_zero() {
        let mut set = three();
        // Stroke 3 (index 2) covers columns 2–3; give it zero alpha on column 2, row 0.
        set.strokes[2].alpha[0] = 0.0;
        set.painting = recomposite_strokes(&set).0;
        let e = recolor_strokes(
            &set,
            &[Recolor {
                strokes: vec![2],
                color: [250, 250, 0],
            }],
            true,
        )
        .unwrap();
        let (a, b) = (e.painting.view(), set.painting.view());
        for y in 0..4 {
            for x in 0..6 {
                let changed = (0..3).any(|k| a[[y, x, k]] != b[[y, x, k]]);
                let alpha = set.strokes[2].alpha_at(x as u32, y as u32);
                assert_eq!(changed, alpha > 0.0, "pixel ({x}, {y}), alpha {alpha}");
            }
        }
        // Alpha, labels and the other strokes untouched; the stroke has its new colour.
        for (s, t) in e.strokes.strokes.iter().zip(&set.strokes) {
            assert_eq!(s.alpha, t.alpha);
        }
        assert_eq!(e.strokes.labels, set.labels);
        assert_eq!(e.strokes.strokes[2].color, [250, 250, 0]);
        assert_eq!(e.strokes.strokes[0].color, set.strokes[0].color);
        assert_eq!(e.strokes.painting, e.painting);
        // Half-opaque yellow over red (x = 2, y = 1): 0.5·yellow + 0.5·red in sRGB.
        let c = crate::composite::painting_srgb(&e.painting)[6 + 2];
        let want = [
            0.5 * 250.0 / 255.0 + 0.5 * 200.0 / 255.0,
            0.5 * 250.0 / 255.0 + 0.5 * 30.0 / 255.0,
            0.5 * 30.0 / 255.0,
        ];
        for k in 0..3 {
            assert!((c[k] - want[k]).abs() < 1e-4, "{c:?} vs {want:?}");
        }
    }

    /// Two layers over a background; stroke 1 owns the left half of layer 1.
    fn layered() -> (StrokeSet, LayerStack) {
        let (w, h) = (4usize, 2usize);
        let palette = vec![[1.0, 1.0, 1.0], [0.8, 0.1, 0.1], [0.1, 0.1, 0.8]];
        // Pixel-major: (α₁, α₂) per pixel.
        let mut alphas = Vec::new();
        for _y in 0..h {
            for x in 0..w {
                alphas.extend([
                    if x < 3 { 0.7 } else { 0.0 },
                    if x >= 2 { 0.4 } else { 0.0 },
                ]);
            }
        }
        let layers = LayerStack {
            width: w,
            height: h,
            palette,
            alphas,
        };
        let comp = layers.composite_srgb();
        let painting = crate::composite::image_from_srgb(&comp, w, h);
        let stroke = relievo_types::Stroke {
            id: 1,
            layer: 1,
            color: [204, 26, 26],
            bbox: [0, 0, 2, 2],
            alpha: vec![0.7; 4],
        };
        let set = StrokeSet {
            width: w as u32,
            height: h as u32,
            strokes: vec![stroke],
            labels: vec![1, 1, 0, 0, 1, 1, 0, 0],
            painting,
        };
        (set, layers)
    }

    #[test]
    fn on_layers_the_stroke_pixels_of_its_layer_take_the_colour_under_the_layers_above() {
        let (set, layers) = layered();
        let none = recolor_layers(&set, &layers, &[], false).unwrap();
        assert_eq!(px(&none.painting), px(&set.painting));
        let e = recolor_layers(
            &set,
            &layers,
            &[Recolor {
                strokes: vec![0],
                color: [0, 255, 0],
            }],
            false,
        )
        .unwrap();
        let got = crate::composite::painting_srgb(&e.painting);
        // x = 0, 1 (both rows): 0.7 green over white; x = 2, 3 unchanged.
        for (x, g) in got.iter().enumerate() {
            let want = if x % 4 < 2 {
                [0.3, 0.7 + 0.3, 0.3]
            } else {
                crate::composite::painting_srgb(&set.painting)[x]
            };
            for k in 0..3 {
                assert!(
                    (g[k] - want[k]).abs() < 1e-4,
                    "pixel {x}: {g:?} vs {want:?}"
                );
            }
        }
        let mut bad = layers.clone();
        bad.width = 3;
        assert!(recolor_layers(&set, &bad, &[], false).is_err());
    }
}
