//! Porter–Duff "over" of soft sheets (strokes, layers, inserted objects) on a base, thesis
//! Eq. 4.1: `c ← α C + (1 − α) c`, sheet after sheet in paint order, sRGB-encoded `[0, 1]`.

use relievo_nodes_image::srgb::{eotf, oetf};
use relievo_types::{Image, StrokeSet};

/// The colour of a [`Sheet`].
#[derive(Clone, Debug, PartialEq)]
pub enum SheetColor {
    /// One colour (a stroke, a single-colour layer).
    Uniform([f32; 3]),
    /// A colour per pixel of the sheet's box, row-major (a recoloured layer, an object).
    PerPixel(Vec<[f32; 3]>),
}

/// A soft sheet over part of the painting: straight alpha over `bbox = [x0, y0, x1, y1]`
/// (row-major, `x1`/`y1` exclusive), sRGB-encoded colour.
#[derive(Clone, Debug, PartialEq)]
pub struct Sheet<'a> {
    /// Where the sheet lies, painting pixels.
    pub bbox: [u32; 4],
    /// Opacity over the box.
    pub alpha: &'a [f32],
    /// Colour over the box.
    pub color: SheetColor,
}

/// Composites `sheets` in order over `base` (row-major, `width` pixels a row), in place.
pub fn composite_over(base: &mut [[f32; 3]], width: usize, sheets: &[Sheet<'_>]) {
    for s in sheets {
        let [x0, y0, x1, y1] = s.bbox.map(|v| v as usize);
        let bw = x1 - x0;
        for y in y0..y1 {
            for x in x0..x1 {
                let q = (y - y0) * bw + (x - x0);
                let a = s.alpha[q];
                if a <= 0.0 {
                    continue;
                }
                let col = match &s.color {
                    SheetColor::Uniform(c) => *c,
                    SheetColor::PerPixel(v) => v[q],
                };
                let c = &mut base[y * width + x];
                for k in 0..3 {
                    c[k] = a * col[k] + (1.0 - a) * c[k];
                }
            }
        }
    }
}

/// Multiplies `weight` (row-major) by `1 − α` of every sheet: what of a surface beneath the
/// sheets is still seen through them.
pub fn transmit(weight: &mut [f32], width: usize, sheets: &[Sheet<'_>]) {
    for s in sheets {
        let [x0, y0, x1, y1] = s.bbox.map(|v| v as usize);
        let bw = x1 - x0;
        for y in y0..y1 {
            for x in x0..x1 {
                weight[y * width + x] *= 1.0 - s.alpha[(y - y0) * bw + (x - x0)];
            }
        }
    }
}

/// sRGB 0–255 → sRGB-encoded `[0, 1]`.
#[must_use]
pub fn unit(c: [u8; 3]) -> [f32; 3] {
    c.map(|v| f32::from(v) / 255.0)
}

/// sRGB-encoded `[0, 1]` → sRGB 0–255 (rounded, clamped).
#[must_use]
pub fn byte(c: [f32; 3]) -> [u8; 3] {
    c.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)
}

/// The strokes of `set` as sheets, in paint order, each with its own paint colour.
#[must_use]
pub fn stroke_sheets(set: &StrokeSet) -> Vec<Sheet<'_>> {
    set.strokes
        .iter()
        .map(|s| Sheet {
            bbox: s.bbox,
            alpha: &s.alpha,
            color: SheetColor::Uniform(unit(s.color)),
        })
        .collect()
}

/// The painting's RGB, sRGB-encoded, row-major (grey expanded, alpha dropped).
#[must_use]
pub fn painting_srgb(img: &Image) -> Vec<[f32; 3]> {
    let v = img.view();
    let (h, w, ch) = v.dim();
    let mut out = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            let c = if ch >= 3 {
                [v[[y, x, 0]], v[[y, x, 1]], v[[y, x, 2]]]
            } else {
                [v[[y, x, 0]]; 3]
            };
            out.push(c.map(oetf));
        }
    }
    out
}

/// sRGB-encoded RGB (row-major) → a linear RGB [`Image`], clamped to `[0, 1]`.
///
/// # Panics
/// When `px.len() != width · height`.
#[must_use]
pub fn image_from_srgb(px: &[[f32; 3]], width: usize, height: usize) -> Image {
    let data: Vec<f32> = px
        .iter()
        .flat_map(|c| c.map(|v| eotf(v.clamp(0.0, 1.0))))
        .collect();
    Image::from_vec(width, height, 3, data).expect("sizes agree")
}

/// The paper under a stroke set: the per-channel median of the painting where no stroke has
/// any opacity; white when the strokes cover every pixel. sRGB-encoded.
#[must_use]
pub fn paper(set: &StrokeSet, painting: &[[f32; 3]]) -> [f32; 3] {
    let w = set.width as usize;
    let mut covered = vec![false; painting.len()];
    for s in &set.strokes {
        let [x0, y0, x1, y1] = s.bbox.map(|v| v as usize);
        for y in y0..y1 {
            for x in x0..x1 {
                if s.alpha[(y - y0) * (x1 - x0) + (x - x0)] > 0.0 {
                    covered[y * w + x] = true;
                }
            }
        }
    }
    let free: Vec<[f32; 3]> = painting
        .iter()
        .zip(&covered)
        .filter(|(_, c)| !**c)
        .map(|(p, _)| *p)
        .collect();
    if free.is_empty() {
        return [1.0; 3];
    }
    std::array::from_fn(|k| {
        let mut v: Vec<f32> = free.iter().map(|p| p[k]).collect();
        v.sort_by(f32::total_cmp);
        v[v.len() / 2]
    })
}

/// The strokes alone recomposited over their [`paper`] (Eq. 4.1 in paint order): the linear
/// image and its sRGB-encoded pixels.
#[must_use]
pub fn recomposite_strokes(set: &StrokeSet) -> (Image, Vec<[f32; 3]>) {
    let p = painting_srgb(&set.painting);
    let mut base = vec![paper(set, &p); p.len()];
    composite_over(&mut base, set.width as usize, &stroke_sheets(set));
    (
        image_from_srgb(&base, set.width as usize, set.height as usize),
        base,
    )
}

/// The edited painting: where the recomposite is unchanged (`after == before`, bit for bit),
/// the painting itself; elsewhere, with `keep_residual`, the painting plus the change
/// (`painting + after − before`: what the strokes or layers do not explain stays), without it
/// the recomposite `after`. sRGB-encoded in, linear [`Image`] out.
#[must_use]
pub fn apply_change(
    painting: &Image,
    before: &[[f32; 3]],
    after: &[[f32; 3]],
    keep_residual: bool,
) -> Image {
    let w = painting.width();
    let p = painting_srgb(painting);
    let lin = relievo_nodes_image::gray::to_rgb(painting);
    let mut data = lin.into_array();
    for (i, ((b, a), o)) in before.iter().zip(after).zip(&p).enumerate() {
        if a == b {
            continue;
        }
        let c: [f32; 3] = if keep_residual {
            std::array::from_fn(|k| o[k] + a[k] - b[k])
        } else {
            *a
        };
        for k in 0..3 {
            data[[i / w, i % w, k]] = eotf(c[k].clamp(0.0, 1.0));
        }
    }
    Image::from_array(data).expect("RGB")
}
