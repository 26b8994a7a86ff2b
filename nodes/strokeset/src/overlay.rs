//! `overlay.png`: the strokes of a set drawn in distinct colours over its painting, for
//! people to look at.

use relievo_nodes_image::srgb;
use relievo_types::{Image, StrokeSet};

/// Seed of the per-id overlay colours; changing it changes every `overlay.png`.
pub const OVERLAY_SEED: u64 = 0x5eed_0f57_420c_e5a1;

/// Opacity of the stroke colour blended over the painting.
const BLEND: f32 = 0.5;
/// Factor applied to boundary pixels.
const BOUNDARY: f32 = 0.4;

/// SplitMix64 finaliser: a well-mixed 64-bit hash of `x`.
fn mix(x: u64) -> u64 {
    use relievo_nodes_image::raster::rng::{GOLDEN_GAMMA, splitmix_mix};
    splitmix_mix(x.wrapping_add(GOLDEN_GAMMA))
}

/// The overlay colour of stroke `id`, linear RGB.
///
/// Hue is `frac(h₀ + id · φ⁻¹)` with `φ⁻¹ = 0.618…` (golden-ratio steps, so consecutive ids get
/// far-apart hues) and `h₀` drawn from [`OVERLAY_SEED`]; saturation in `[0.55, 0.95)` and value
/// in `[0.8, 1)` are drawn from a hash of the id and the seed. Deterministic.
#[must_use]
pub fn overlay_color(id: u32) -> [f32; 3] {
    let unit = |bits: u64| (bits >> 11) as f64 / (1u64 << 53) as f64;
    let h0 = unit(mix(OVERLAY_SEED));
    let r = mix(u64::from(id) ^ OVERLAY_SEED);
    let hue = (h0 + f64::from(id) * 0.618_033_988_749_895).fract();
    let sat = 0.55 + 0.4 * unit(r);
    let val = 0.8 + 0.2 * unit(mix(r));
    hsv_to_rgb(hue, sat, val).map(|c| srgb::eotf(c as f32))
}

/// HSV (all in `[0, 1]`) to sRGB-encoded RGB.
fn hsv_to_rgb(h: f64, s: f64, v: f64) -> [f64; 3] {
    let h6 = h * 6.0;
    let sector = h6.floor();
    let f = h6 - sector;
    let (p, q, t) = (v * (1.0 - s), v * (1.0 - s * f), v * (1.0 - s * (1.0 - f)));
    match sector as i64 % 6 {
        0 => [v, t, p],
        1 => [q, v, p],
        2 => [p, v, t],
        3 => [p, q, v],
        4 => [t, p, v],
        _ => [v, p, q],
    }
}

/// Draws the overlay of `set`: a linear RGB image of the painting's size where every pixel
/// owned by a stroke (hard labels) is `0.5 · painting + 0.5 · `[`overlay_color`]`(id)`, pixels
/// of no stroke show the painting, and boundary pixels — those whose label differs from the
/// label of the pixel to their right or below, a 1-pixel line — are darkened to 40 %.
///
/// The painting is taken as RGB: grey is replicated, alpha ignored.
///
/// # Panics
/// When `set` fails [`StrokeSet::validate`] (sizes that do not fit).
#[must_use]
pub fn overlay(set: &StrokeSet) -> Image {
    overlay_on(set, &set.painting)
}

/// [`overlay`] of `set`'s labels drawn over `painting` instead of `set.painting`.
///
/// # Panics
/// When `set.labels` or `painting` is not `set.width × set.height`.
#[must_use]
pub fn overlay_on(set: &StrokeSet, painting: &Image) -> Image {
    let (w, h) = (set.width as usize, set.height as usize);
    assert_eq!(
        (painting.width(), painting.height()),
        (w, h),
        "painting size"
    );
    assert_eq!(set.labels.len(), w * h, "labels size");
    let c = painting.channels();
    let src = painting.as_slice();
    let mut colours = std::collections::HashMap::new();
    let mut out = Vec::with_capacity(w * h * 3);
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let p = &src[i * c..(i + 1) * c];
            let mut rgb = if c >= 3 {
                [p[0], p[1], p[2]]
            } else {
                [p[0]; 3]
            };
            let l = set.labels[i];
            if l != 0 {
                let k = *colours.entry(l).or_insert_with(|| overlay_color(l));
                for (v, k) in rgb.iter_mut().zip(k) {
                    *v = (1.0 - BLEND) * *v + BLEND * k;
                }
            }
            let edge =
                (x + 1 < w && set.labels[i + 1] != l) || (y + 1 < h && set.labels[i + w] != l);
            if edge {
                rgb.iter_mut().for_each(|v| *v *= BOUNDARY);
            }
            out.extend(rgb);
        }
    }
    Image::from_vec(w, h, 3, out).expect("validated sizes")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_are_deterministic_and_distinct() {
        assert_eq!(overlay_color(7), overlay_color(7));
        for id in 1..200u32 {
            let (a, b) = (overlay_color(id), overlay_color(id + 1));
            let d: f32 = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).sum();
            assert!(d > 0.05, "ids {id} and {} look alike", id + 1);
            assert!(a.iter().all(|v| (0.0..=1.0).contains(v)));
        }
    }

    #[test]
    fn overlay_blends_and_marks_boundaries() {
        let set = StrokeSet {
            width: 3,
            height: 2,
            strokes: vec![relievo_types::Stroke {
                id: 1,
                layer: 0,
                color: [0, 0, 0],
                bbox: [0, 0, 1, 2],
                alpha: vec![1.0, 1.0],
            }],
            labels: vec![1, 0, 0, 1, 0, 0],
            painting: Image::filled(3, 2, 1, 0.2),
        };
        let o = overlay(&set);
        let px = |x: usize, y: usize| {
            let i = (y * 3 + x) * 3;
            [o.as_slice()[i], o.as_slice()[i + 1], o.as_slice()[i + 2]]
        };
        let k = overlay_color(1);
        // (0, 0) and (0, 1) border the background on the right: blended then darkened.
        for y in 0..2 {
            for (v, k) in px(0, y).iter().zip(k) {
                assert!((v - 0.4 * (0.1 + 0.5 * k)).abs() < 1e-6);
            }
        }
        assert_eq!(px(1, 0), [0.2; 3]);
        assert_eq!(px(2, 1), [0.2; 3]);
    }
}
