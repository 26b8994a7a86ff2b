//! Inserting objects between strokes (thesis §7.2): an RGBA object is composited at a chosen
//! place in the paint order, so the strokes painted after it lie over it with their own
//! opacity — hidden where they are opaque, showing through by `1 − α` where they are
//! translucent (Fig. 7.2 (d), not the paste on top of (c)).

use crate::EditError;
use crate::composite::{
    Sheet, SheetColor, byte, composite_over, image_from_srgb, painting_srgb, paper, stroke_sheets,
    transmit,
};
use relievo_nodes_image::srgb::oetf;
use relievo_types::{Image, Stroke, StrokeSet};

/// Where the object goes on the painting.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// Painting pixel of the object's top-left corner (may be outside: the object is clipped).
    pub x: i64,
    /// See `x`.
    pub y: i64,
    /// Painting pixels per object pixel (> 0).
    pub scale: f32,
}

/// The composite, the object's footprint and the stroke set with the object as a stroke.
#[derive(Clone, Debug, PartialEq)]
pub struct Inserted {
    /// The painting with the object in it (linear RGB).
    pub painting: Image,
    /// The set with the object inserted as a stroke at its paint order (colour: the object's
    /// mean colour; alpha: its opacity; label: where it is opaque and not under a later
    /// stroke's hard mask), carrying the new painting.
    pub strokes: StrokeSet,
    /// How much of the object is seen at each pixel (its alpha times the transmittance of the
    /// strokes above), row-major.
    pub visible: Vec<f32>,
}

/// A box `[x0, y0, x1, y1]`, straight alpha and sRGB-encoded colour over it.
type Footprint = ([u32; 4], Vec<f32>, Vec<[f32; 3]>);

/// The object resampled onto the painting's grid: bounding box, straight alpha and
/// sRGB-encoded colour per box pixel (bilinear on premultiplied linear RGBA). `None` when it
/// falls outside the painting or is transparent there.
fn resample(object: &Image, at: Placement, w: u32, h: u32) -> Option<Footprint> {
    let (ow, oh) = (object.width() as f64, object.height() as f64);
    let s = f64::from(at.scale);
    let fx0 = at.x as f64;
    let fy0 = at.y as f64;
    let clampi = |v: f64, hi: u32| v.clamp(0.0, f64::from(hi)) as u32;
    let bx = [
        clampi(fx0.floor(), w),
        clampi(fy0.floor(), h),
        clampi((fx0 + ow * s).ceil(), w),
        clampi((fy0 + oh * s).ceil(), h),
    ];
    if bx[0] >= bx[2] || bx[1] >= bx[3] {
        return None;
    }
    let v = object.view();
    let ch = object.channels();
    let get = |x: i64, y: i64| -> [f32; 4] {
        if x < 0 || y < 0 || x >= ow as i64 || y >= oh as i64 {
            return [0.0; 4];
        }
        let (x, y) = (x as usize, y as usize);
        let a = if ch == 4 || ch == 2 {
            v[[y, x, ch - 1]]
        } else {
            1.0
        };
        let c = if ch >= 3 {
            [v[[y, x, 0]], v[[y, x, 1]], v[[y, x, 2]]]
        } else {
            [v[[y, x, 0]]; 3]
        };
        [c[0] * a, c[1] * a, c[2] * a, a]
    };
    let (bw, bh) = ((bx[2] - bx[0]) as usize, (bx[3] - bx[1]) as usize);
    let mut alpha = vec![0.0f32; bw * bh];
    let mut color = vec![[0.0f32; 3]; bw * bh];
    for j in 0..bh {
        for i in 0..bw {
            // Pixel centre → object coordinates (object pixel centres at k + ½).
            let ox = ((f64::from(bx[0]) + i as f64 + 0.5) - fx0) / s - 0.5;
            let oy = ((f64::from(bx[1]) + j as f64 + 0.5) - fy0) / s - 0.5;
            let (x0, y0) = (ox.floor(), oy.floor());
            let (tx, ty) = ((ox - x0) as f32, (oy - y0) as f32);
            let (x0, y0) = (x0 as i64, y0 as i64);
            let mut p = [0.0f32; 4];
            for (dx, dy, wgt) in [
                (0, 0, (1.0 - tx) * (1.0 - ty)),
                (1, 0, tx * (1.0 - ty)),
                (0, 1, (1.0 - tx) * ty),
                (1, 1, tx * ty),
            ] {
                let q = get(x0 + dx, y0 + dy);
                for k in 0..4 {
                    p[k] += wgt * q[k];
                }
            }
            let q = j * bw + i;
            alpha[q] = p[3].clamp(0.0, 1.0);
            if p[3] > 0.0 {
                color[q] = [p[0] / p[3], p[1] / p[3], p[2] / p[3]].map(|c| oetf(c.clamp(0.0, 1.0)));
            }
        }
    }
    alpha.iter().any(|&a| a > 0.0).then_some((bx, alpha, color))
}

/// Inserts `object` (RGBA, linear, straight alpha; grey or RGB count as opaque) at `at` after
/// the first `order` strokes of `set` (`0`: under every stroke, `set.strokes.len()`: on top).
///
/// With `before` the strokes recomposited over their [`paper`], `after` the same with the
/// object composited at its order, and `v` the object's visible weight (its alpha times
/// `Π (1 − αⱼ)` over the strokes above), the new painting is
/// `painting + (after − before) − v · (painting − before)`: the change the object makes to
/// the composite, with what the strokes do not explain of the painting (the residual) treated
/// as lying under the object, covered where the object is seen. Where the object is fully
/// seen, the result is the object; where it is hidden, the painting. Untouched pixels are the
/// painting as it was.
///
/// # Errors
/// [`EditError::Invalid`] for an invalid set, `order` past the strokes, a scale that is not
/// positive and finite, an object larger than the painting limit once scaled, or an object
/// that misses the painting or is transparent on it.
pub fn insert_object(
    set: &StrokeSet,
    object: &Image,
    at: Placement,
    order: usize,
) -> Result<Inserted, EditError> {
    set.validate()
        .map_err(|e| EditError::Invalid(e.to_string()))?;
    if order > set.strokes.len() {
        return Err(EditError::Invalid(format!(
            "paint order {order} is past the set's {} strokes",
            set.strokes.len()
        )));
    }
    if !(at.scale.is_finite() && at.scale > 0.0 && at.scale <= 64.0) {
        return Err(EditError::Invalid(format!(
            "scale must be in (0, 64], got {}",
            at.scale
        )));
    }
    let (w, h) = (set.width, set.height);
    let Some((bbox, oalpha, ocolor)) = resample(object, at, w, h) else {
        return Err(EditError::Invalid(format!(
            "the object ({}x{} at ({}, {}), scale {}) does not cover any of the {w}x{h} painting",
            object.width(),
            object.height(),
            at.x,
            at.y,
            at.scale
        )));
    };
    let wu = w as usize;
    let p = painting_srgb(&set.painting);
    let sheets = stroke_sheets(set);
    let base = vec![paper(set, &p); p.len()];
    let mut before = base.clone();
    composite_over(&mut before, wu, &sheets);
    let obj = Sheet {
        bbox,
        alpha: &oalpha,
        color: SheetColor::PerPixel(ocolor.clone()),
    };
    let mut after = base;
    composite_over(&mut after, wu, &sheets[..order]);
    composite_over(&mut after, wu, std::slice::from_ref(&obj));
    composite_over(&mut after, wu, &sheets[order..]);
    let mut visible = vec![0.0f32; p.len()];
    let [x0, y0, x1, y1] = bbox.map(|v| v as usize);
    for y in y0..y1 {
        for x in x0..x1 {
            visible[y * wu + x] = oalpha[(y - y0) * (x1 - x0) + (x - x0)];
        }
    }
    transmit(&mut visible, wu, &sheets[order..]);
    let edited: Vec<[f32; 3]> = (0..p.len())
        .map(|i| {
            let v = visible[i];
            std::array::from_fn(|k| {
                p[i][k] + (after[i][k] - before[i][k]) - v * (p[i][k] - before[i][k])
            })
        })
        .collect();
    let mut painting = image_from_srgb(&edited, wu, h as usize);
    // Pixels the object leaves as they were (not seen, composite unchanged) keep the
    // painting's own bits.
    {
        let orig = relievo_nodes_image::gray::to_rgb(&set.painting);
        let (o, mut d) = (orig.view(), painting.clone().into_array());
        for i in 0..p.len() {
            if visible[i] == 0.0 && after[i] == before[i] {
                for k in 0..3 {
                    d[[i / wu, i % wu, k]] = o[[i / wu, i % wu, k]];
                }
            }
        }
        painting = Image::from_array(d).expect("RGB");
    }
    // The object as a stroke at its paint order.
    let id = set.strokes.iter().map(|s| s.id).max().unwrap_or(0) + 1;
    let layer = set
        .strokes
        .get(order)
        .or_else(|| set.strokes.last())
        .map_or(0, |s| s.layer);
    let (mut sum, mut wsum) = ([0.0f64; 3], 0.0f64);
    for (a, c) in oalpha.iter().zip(&ocolor) {
        for k in 0..3 {
            sum[k] += f64::from(*a) * f64::from(c[k]);
        }
        wsum += f64::from(*a);
    }
    let mean = sum.map(|s| (s / wsum.max(1e-12)) as f32);
    let stroke = Stroke {
        id,
        layer,
        color: byte(mean),
        bbox,
        alpha: oalpha.clone(),
    };
    let mut out = set.clone();
    // Hard label: the object owns its opaque pixels unless a stroke above owns them.
    let above: std::collections::HashSet<u32> = set.strokes[order..].iter().map(|s| s.id).collect();
    for y in y0..y1 {
        for x in x0..x1 {
            let l = &mut out.labels[y * wu + x];
            if oalpha[(y - y0) * (x1 - x0) + (x - x0)] > 0.5 && !above.contains(l) {
                *l = id;
            }
        }
    }
    out.strokes.insert(order, stroke);
    out.painting = painting.clone();
    // A stroke below the object may have lost every labelled pixel: that is allowed (its
    // soft alpha stays), and the set stays valid.
    out.validate()
        .map_err(|e| EditError::Invalid(format!("inserting the object: {e}")))?;
    Ok(Inserted {
        painting,
        strokes: out,
        visible,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::composite::recomposite_strokes;
    use crate::select::tests::three;

    /// A 2×4 opaque yellow object.
    fn yellow(a: f32) -> Image {
        let data: Vec<f32> = (0..8).flat_map(|_| [1.0, 1.0, 0.0, a]).collect();
        Image::from_vec(2, 4, 4, data).unwrap()
    }

    #[test]
    fn the_object_is_hidden_under_opaque_strokes_and_shows_by_one_minus_alpha() {
        let set = three();
        // Columns 2–3: stroke 3 (α 0.5) lies over the object; column 4–5: stroke 2 (opaque),
        // which is painted before stroke 3. Insert after stroke 2 (order 2): only stroke 3 is above.
        let at = Placement {
            x: 1,
            y: 0,
            scale: 1.0,
        };
        let ins = insert_object(&set, &yellow(1.0), at, 2).unwrap();
        let got = crate::composite::painting_srgb(&ins.painting);
        let before = recomposite_strokes(&set).1;
        let yellow_s = [1.0, 1.0, 0.0];
        for y in 0..4 {
            for x in 0..6 {
                let i = y * 6 + x;
                let want: [f32; 3] = match x {
                    1 => yellow_s,
                    // Under stroke 3 (blue, α 0.5): half yellow, half blue.
                    2 => std::array::from_fn(|k| {
                        0.5 * yellow_s[k] + 0.5 * [30.0, 30.0, 200.0][k] / 255.0
                    }),
                    _ => before[i],
                };
                for k in 0..3 {
                    assert!(
                        (got[i][k] - want[k]).abs() < 1e-4,
                        "({x},{y}) {:?} vs {want:?}",
                        got[i]
                    );
                }
                let v = match x {
                    1 => 1.0,
                    2 => 0.5,
                    _ => 0.0,
                };
                assert!((ins.visible[i] - v).abs() < 1e-6);
            }
        }
        // Under everything (order 0) at x = 4, 5 the opaque stroke 2 hides it entirely.
        let at = Placement {
            x: 4,
            y: 0,
            scale: 1.0,
        };
        let ins = insert_object(&set, &yellow(1.0), at, 0).unwrap();
        assert_eq!(ins.painting, set.painting);
        assert!(ins.visible.iter().all(|&v| v == 0.0));
        // The object is a stroke at its order, the set stays valid, ids unique.
        assert_eq!(ins.strokes.strokes.len(), 4);
        assert_eq!(ins.strokes.strokes[0].id, 4);
        assert_eq!(ins.strokes.strokes[0].color, [255, 255, 0]);
        assert!(ins.strokes.labels.iter().all(|&l| l != 4));
    }

    #[test]
    fn a_translucent_object_blends_and_a_missing_one_is_an_error() {
        let set = three();
        let at = Placement {
            x: 0,
            y: 0,
            scale: 0.5,
        };
        let ins = insert_object(&set, &yellow(0.5), at, 3).unwrap();
        let got = crate::composite::painting_srgb(&ins.painting);
        let before = recomposite_strokes(&set).1;
        // On top, α 0.5, scaled to 1×2 pixels at (0, 0)-(1, 2).
        for k in 0..3 {
            let want = 0.5 * [1.0, 1.0, 0.0][k] + 0.5 * before[0][k];
            assert!((got[0][k] - want).abs() < 1e-4);
        }
        assert_eq!(ins.strokes.strokes[3].bbox, [0, 0, 1, 2]);
        let far = Placement {
            x: 100,
            y: 0,
            scale: 1.0,
        };
        assert!(insert_object(&set, &yellow(1.0), far, 0).is_err());
        assert!(insert_object(&set, &yellow(1.0), at, 9).is_err());
        let bad = Placement { scale: 0.0, ..at };
        assert!(insert_object(&set, &yellow(1.0), bad, 0).is_err());
    }
}
