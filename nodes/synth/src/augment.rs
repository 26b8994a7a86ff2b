//! Algorithm 2 line 21, data augmentation (thesis Fig. 5.5): flips, rotations and a mild
//! distortion, which change the ground truth; Gaussian and salt-and-pepper noise and a hue
//! shift, which do not.
//!
//! # How the ground truth stays exact
//! Geometric augmentations are applied to **each stroke's alpha map** (resampled through the
//! inverse of the transform, bilinearly, and quantised to 1/255 again); the canvas, labels,
//! edges and height map are then replayed from the warped strokes ([`crate::truth`]), and the
//! painting is lit from that height map. So after any warp, compositing the ground-truth
//! strokes reproduces the canvas, and labels and edges agree with the alphas, exactly as
//! without augmentation. Flips and quarter turns map pixel centres onto pixel centres, so for
//! them the warp is an exact permutation of every map. Small rotations zoom in just enough to
//! keep the corners covered. Photometric augmentations are applied to the painting only,
//! after lighting, in sRGB-encoded values; the ground-truth stroke colours are those before
//! the hue shift.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use relievo_nodes_image::srgb;

use crate::SynthError;
use crate::library::bilinear;
use crate::rng::Rng;
use crate::stroke::{RawStroke, crop, quantise_alpha};

/// Which augmentations may be applied, and how strongly. Each one is drawn per painting:
/// flips and the distortion and rotation with probability 1/2, a quarter-turn count uniform in
/// 0–3, the noise, salt-and-pepper and hue amounts uniform up to their maxima (each applied
/// with probability 1/2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct AugmentParams {
    /// Master switch: `false` gives the painting as lit, with no augmentation.
    pub enabled: bool,
    /// Random horizontal and vertical flips.
    pub flip: bool,
    /// Random quarter turns (a non-square painting then swaps width and height).
    pub rotate90: bool,
    /// Largest small rotation, degrees (0 = none).
    pub max_rotation_deg: f32,
    /// Largest displacement of the wavy distortion, as a share of the shorter side (0 = none).
    pub distortion: f32,
    /// Largest standard deviation of Gaussian noise, in sRGB-encoded units (0 = none).
    pub noise_sigma: f32,
    /// Largest share of pixels set to black or white (salt and pepper; 0 = none).
    pub salt_pepper: f32,
    /// Largest hue rotation, degrees (0 = none).
    pub hue_shift_deg: f32,
}

impl Default for AugmentParams {
    fn default() -> Self {
        AugmentParams {
            enabled: true,
            flip: true,
            rotate90: true,
            max_rotation_deg: 10.0,
            distortion: 0.01,
            noise_sigma: 0.03,
            salt_pepper: 0.005,
            hue_shift_deg: 20.0,
        }
    }
}

impl AugmentParams {
    /// No augmentation.
    #[must_use]
    pub fn off() -> Self {
        AugmentParams {
            enabled: false,
            ..AugmentParams::default()
        }
    }

    /// Checks ranges.
    ///
    /// # Errors
    /// [`SynthError::Params`] naming the first bad field.
    pub fn validate(&self) -> Result<(), SynthError> {
        let fields = [
            ("max_rotation_deg", self.max_rotation_deg, 45.0),
            ("distortion", self.distortion, 0.1),
            ("noise_sigma", self.noise_sigma, 1.0),
            ("salt_pepper", self.salt_pepper, 1.0),
            ("hue_shift_deg", self.hue_shift_deg, 180.0),
        ];
        for (name, v, max) in fields {
            if !(0.0..=max).contains(&v) {
                return Err(SynthError::Params(format!(
                    "augment.{name} must be in [0, {max}], not {v}"
                )));
            }
        }
        Ok(())
    }
}

/// A drawn geometric transform from a `w × h` source to a `dw × dh` destination.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Warp {
    w: usize,
    h: usize,
    dw: usize,
    dh: usize,
    flip_x: bool,
    flip_y: bool,
    quarter_turns: u8,
    angle: f32,
    zoom: f32,
    amp: f32,
    wave: [f32; 4],
}

impl Warp {
    /// Draws a transform for a `w × h` painting. Every random number is drawn whatever is
    /// enabled, so that switching one augmentation off does not change the others.
    pub fn draw(p: &AugmentParams, rng: &mut Rng, w: usize, h: usize) -> Self {
        let flip_x = rng.chance(0.5) && p.flip;
        let flip_y = rng.chance(0.5) && p.flip;
        let q = rng.below(4) as u8;
        let quarter_turns = if p.rotate90 { q } else { 0 };
        let rotate = rng.chance(0.5);
        let a = rng.uniform(-1.0, 1.0) * p.max_rotation_deg.to_radians();
        let angle = if rotate { a } else { 0.0 };
        let distort = rng.chance(0.5);
        let amp = rng.uniform(0.3, 1.0) * p.distortion * w.min(h) as f32;
        let amp = if distort { amp } else { 0.0 };
        let wave = [
            rng.uniform(0.5, 2.0),
            rng.angle(),
            rng.uniform(0.5, 2.0),
            rng.angle(),
        ];
        let (dw, dh) = if quarter_turns % 2 == 1 {
            (h, w)
        } else {
            (w, h)
        };
        let zoom = if angle != 0.0 || amp > 0.0 {
            let (c, s) = (angle.abs().cos(), angle.abs().sin());
            let r = (dw as f32 / dh as f32).max(dh as f32 / dw as f32);
            (c + s * r) * (1.0 + 2.0 * amp / dw.min(dh) as f32)
        } else {
            1.0
        };
        Warp {
            w,
            h,
            dw,
            dh,
            flip_x,
            flip_y,
            quarter_turns,
            angle,
            zoom,
            amp,
            wave,
        }
    }

    /// Destination size.
    pub fn size(&self) -> (usize, usize) {
        (self.dw, self.dh)
    }

    /// Destination point → source point (continuous coordinates, pixel centres at +0.5).
    fn inverse(&self, x: f32, y: f32) -> (f32, f32) {
        let (mut qx, mut qy) = (x, y);
        if self.amp > 0.0 {
            let tau = std::f32::consts::TAU;
            qx += self.amp * (tau * self.wave[0] * y / self.dh as f32 + self.wave[1]).sin();
            qy += self.amp * (tau * self.wave[2] * x / self.dw as f32 + self.wave[3]).sin();
        }
        let (mut rx, mut ry) = (qx - self.dw as f32 / 2.0, qy - self.dh as f32 / 2.0);
        if self.angle != 0.0 || self.zoom != 1.0 {
            let (c, s) = (self.angle.cos(), self.angle.sin());
            (rx, ry) = (
                (c * rx + s * ry) / self.zoom,
                (-s * rx + c * ry) / self.zoom,
            );
        }
        for _ in 0..self.quarter_turns {
            (rx, ry) = (ry, -rx);
        }
        if self.flip_x {
            rx = -rx;
        }
        if self.flip_y {
            ry = -ry;
        }
        (rx + self.w as f32 / 2.0, ry + self.h as f32 / 2.0)
    }

    /// Source point → destination point, without the distortion (which moves points by at
    /// most `amp`).
    fn forward_affine(&self, x: f32, y: f32) -> (f32, f32) {
        let (mut rx, mut ry) = (x - self.w as f32 / 2.0, y - self.h as f32 / 2.0);
        if self.flip_x {
            rx = -rx;
        }
        if self.flip_y {
            ry = -ry;
        }
        for _ in 0..self.quarter_turns {
            (rx, ry) = (-ry, rx);
        }
        if self.angle != 0.0 || self.zoom != 1.0 {
            let (c, s) = (self.angle.cos(), self.angle.sin());
            (rx, ry) = ((c * rx - s * ry) * self.zoom, (s * rx + c * ry) * self.zoom);
        }
        (rx + self.dw as f32 / 2.0, ry + self.dh as f32 / 2.0)
    }

    /// Whether this is the identity.
    pub fn is_identity(&self) -> bool {
        !self.flip_x
            && !self.flip_y
            && self.quarter_turns == 0
            && self.angle == 0.0
            && self.zoom == 1.0
            && self.amp == 0.0
    }

    /// The strokes, warped; strokes that leave the painting are dropped.
    pub fn apply(&self, strokes: &[RawStroke]) -> Vec<RawStroke> {
        if self.is_identity() {
            return strokes.to_vec();
        }
        let pad = self.amp.ceil() + 2.0;
        strokes
            .iter()
            .filter_map(|s| {
                let [x0, y0, x1, y1] = s.bbox;
                let (sw, sh) = (x1 - x0, y1 - y0);
                let (mut bx0, mut by0, mut bx1, mut by1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
                for (cx, cy) in [(x0, y0), (x1, y0), (x0, y1), (x1, y1)] {
                    let (px, py) = self.forward_affine(cx as f32, cy as f32);
                    bx0 = bx0.min(px);
                    by0 = by0.min(py);
                    bx1 = bx1.max(px);
                    by1 = by1.max(py);
                }
                let clip = |v: f32, n: usize| v.clamp(0.0, n as f32) as usize;
                let (dx0, dy0) = (
                    clip((bx0 - pad).floor(), self.dw),
                    clip((by0 - pad).floor(), self.dh),
                );
                let (dx1, dy1) = (
                    clip((bx1 + pad).ceil(), self.dw),
                    clip((by1 + pad).ceil(), self.dh),
                );
                if dx0 >= dx1 || dy0 >= dy1 {
                    return None;
                }
                let bw = dx1 - dx0;
                let mut buf = vec![0.0f32; bw * (dy1 - dy0)];
                let mut pbuf = s.paint.as_ref().map(|_| vec![0.0f32; bw * (dy1 - dy0)]);
                let (mut nx0, mut ny0, mut nx1, mut ny1) = (usize::MAX, usize::MAX, 0, 0);
                for y in dy0..dy1 {
                    for x in dx0..dx1 {
                        let (u, v) = self.inverse(x as f32 + 0.5, y as f32 + 0.5);
                        let (u, v) = (u - x0 as f32, v - y0 as f32);
                        let a = quantise_alpha(bilinear(&s.alpha, sw, sh, u, v));
                        if a > 0.0 {
                            let i = (y - dy0) * bw + (x - dx0);
                            buf[i] = a;
                            if let (Some(src), Some(pb)) = (s.paint.as_ref(), pbuf.as_mut()) {
                                pb[i] = quantise_alpha(bilinear(src, sw, sh, u, v));
                            }
                            nx0 = nx0.min(x);
                            ny0 = ny0.min(y);
                            nx1 = nx1.max(x + 1);
                            ny1 = ny1.max(y + 1);
                        }
                    }
                }
                if nx0 >= nx1 {
                    return None;
                }
                let outer = [dx0, dy0, dx1, dy1];
                let inner = [nx0, ny0, nx1, ny1];
                let (bbox, alpha) = crop(&buf, outer, inner);
                Some(RawStroke {
                    bbox,
                    alpha,
                    color: s.color,
                    paint: pbuf.map(|pb| crop(&pb, outer, inner).1),
                })
            })
            .collect()
    }
}

/// Applies the photometric augmentations to a linear RGB painting (`w·h·3`), in
/// sRGB-encoded values: a hue rotation about the grey axis, Gaussian noise, then salt and
/// pepper. Returns the painting unchanged when none is drawn.
pub(crate) fn photometric(px: &mut [f32], p: &AugmentParams, rng: &mut Rng) {
    let hue_on = rng.chance(0.5);
    let hue = rng.uniform(-1.0, 1.0) * p.hue_shift_deg.to_radians();
    let noise_on = rng.chance(0.5);
    let sigma = rng.uniform(0.0, p.noise_sigma);
    let sp_on = rng.chance(0.5);
    let sp = rng.uniform(0.0, p.salt_pepper);
    let hue = if hue_on { hue } else { 0.0 };
    let sigma = if noise_on { sigma } else { 0.0 };
    let sp = if sp_on { sp } else { 0.0 };
    if hue == 0.0 && sigma == 0.0 && sp == 0.0 {
        return;
    }
    // Rotation by `hue` about (1, 1, 1)/√3 (Rodrigues).
    let (c, s) = (hue.cos(), hue.sin());
    let k = (1.0 - c) / 3.0;
    let r = s / 3f32.sqrt();
    let m = [
        [c + k, k - r, k + r],
        [k + r, c + k, k - r],
        [k - r, k + r, c + k],
    ];
    for p in px.chunks_exact_mut(3) {
        let e = [srgb::oetf(p[0]), srgb::oetf(p[1]), srgb::oetf(p[2])];
        let mut o = if hue != 0.0 {
            [0, 1, 2].map(|i| m[i][0] * e[0] + m[i][1] * e[1] + m[i][2] * e[2])
        } else {
            e
        };
        if sigma > 0.0 {
            for v in &mut o {
                *v += sigma * rng.normal();
            }
        }
        if sp > 0.0 && rng.f32() < sp {
            o = [if rng.chance(0.5) { 0.0 } else { 1.0 }; 3];
        }
        for (d, v) in p.iter_mut().zip(o) {
            *d = srgb::eotf(v.clamp(0.0, 1.0));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn warp(flip_x: bool, flip_y: bool, q: u8, angle: f32, w: usize, h: usize) -> Warp {
        let (dw, dh) = if q % 2 == 1 { (h, w) } else { (w, h) };
        Warp {
            w,
            h,
            dw,
            dh,
            flip_x,
            flip_y,
            quarter_turns: q,
            angle,
            zoom: 1.0,
            amp: 0.0,
            wave: [1.0, 0.0, 1.0, 0.0],
        }
    }

    #[test]
    fn inverse_undoes_forward() {
        for q in 0..4 {
            for (fx, fy) in [(false, false), (true, false), (false, true), (true, true)] {
                let wp = warp(fx, fy, q, 0.1, 7, 5);
                let (a, b) = wp.forward_affine(2.5, 1.5);
                let (x, y) = wp.inverse(a, b);
                assert!(
                    (x - 2.5).abs() < 1e-4 && (y - 1.5).abs() < 1e-4,
                    "{q} {fx} {fy}"
                );
            }
        }
    }

    #[test]
    fn quarter_turn_permutes_pixels_exactly() {
        let wp = warp(false, false, 1, 0.0, 3, 2);
        let s = RawStroke {
            bbox: [0, 0, 3, 2],
            alpha: vec![0.2, 0.4, 0.6, 0.8, 1.0, 0.0]
                .into_iter()
                .map(quantise_alpha)
                .collect(),
            color: [1, 2, 3],
            paint: None,
        };
        let out = wp.apply(std::slice::from_ref(&s));
        assert_eq!(out.len(), 1);
        let mut got: Vec<f32> = out[0].alpha.clone();
        let mut want = s.alpha.clone();
        got.sort_by(f32::total_cmp);
        want.sort_by(f32::total_cmp);
        assert_eq!(got, want);
        assert_eq!(wp.size(), (2, 3));
    }

    #[test]
    fn geometric_augmentation_off_is_the_identity() {
        let wp = Warp::draw(
            &AugmentParams {
                flip: false,
                rotate90: false,
                max_rotation_deg: 0.0,
                distortion: 0.0,
                ..AugmentParams::default()
            },
            &mut Rng::new(1),
            8,
            8,
        );
        assert!(wp.is_identity());
    }

    #[test]
    fn photometric_augmentation_stays_in_range() {
        let mut px: Vec<f32> = (0..300).map(|i| (i % 17) as f32 / 16.0).collect();
        for seed in 0..8 {
            photometric(&mut px, &AugmentParams::default(), &mut Rng::new(seed));
            assert!(px.iter().all(|v| (0.0..=1.0).contains(v)));
        }
    }

    #[test]
    fn photometric_augmentation_changes_the_painting() {
        let orig: Vec<f32> = (0..300).map(|i| (i % 17) as f32 / 16.0).collect();
        let changed = (0..8).any(|seed| {
            let mut px = orig.clone();
            photometric(&mut px, &AugmentParams::default(), &mut Rng::new(seed));
            px != orig
        });
        assert!(changed);
    }

    #[test]
    fn out_of_range_augmentation_is_an_error() {
        let p = AugmentParams {
            distortion: 0.5,
            ..AugmentParams::default()
        };
        assert!(matches!(p.validate(), Err(SynthError::Params(_))));
    }

    #[test]
    fn warped_strokes_stay_inside_the_painting() {
        let s = RawStroke {
            bbox: [2, 2, 10, 6],
            alpha: vec![1.0; 32],
            color: [9, 9, 9],
            paint: None,
        };
        for seed in 0..16 {
            let wp = Warp::draw(&AugmentParams::default(), &mut Rng::new(seed), 16, 12);
            let (dw, dh) = wp.size();
            for o in wp.apply(std::slice::from_ref(&s)) {
                assert!(
                    o.bbox[2] <= dw && o.bbox[3] <= dh,
                    "{:?} in {dw}x{dh}",
                    o.bbox
                );
                assert_eq!(
                    o.alpha.len(),
                    (o.bbox[2] - o.bbox[0]) * (o.bbox[3] - o.bbox[1])
                );
            }
        }
    }
}
