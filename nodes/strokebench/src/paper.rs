//! Backgrounds: mottled off-white paper (calligraphy) and primed canvas (painted scenes).
//!
//! Texture is defined in units of the painting's longer side (plus a per-pixel grain), so a
//! background rendered at 256 and at 512 pixels is the same sheet.

pub use relievo_nodes_image::gray::to_rgb;
use relievo_nodes_image::srgb;
use relievo_types::Image;

use crate::noise::Noise;
use crate::rng::Rng;

/// Which background.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ground {
    /// Mottled off-white rice paper: cloudy mottles, faint fibres, grain.
    Paper,
    /// Primed canvas: a light warm ground with a fine weave.
    Canvas,
}

/// A `w`×`h` background of kind `ground`, a pure function of `seed` (linear RGB).
///
/// Paper: base colour an off-white in sRGB `[236, 246] × [229, 240] × [212, 228]`, cloudy
/// mottling of ±5 levels (4 octaves), fibres (noise stretched 8:1 in a random direction) of
/// ±3 levels, pixel grain of ±1.5 levels. Canvas: base `[228, 240]` warm white, a weave of
/// period 1/110 of the side, ±4 levels, plus mottling and grain.
#[must_use]
pub fn background(w: usize, h: usize, ground: Ground, seed: u64) -> Image {
    let mut rng = Rng::derived(&[seed, 0xbac6]);
    let base = match ground {
        Ground::Paper => [
            rng.uniform(236.0, 246.0),
            rng.uniform(229.0, 240.0),
            rng.uniform(212.0, 228.0),
        ],
        Ground::Canvas => {
            let l = rng.uniform(228.0, 240.0);
            [l, l - rng.uniform(2.0, 6.0), l - rng.uniform(8.0, 16.0)]
        }
    };
    let mottle = Noise::new(rng.next_u64());
    let fibre = Noise::new(rng.next_u64());
    let grain = Noise::new(rng.next_u64());
    let angle = rng.uniform(0.0, std::f32::consts::PI);
    let (ca, sa) = (angle.cos(), angle.sin());
    let side = w.max(h) as f32;
    let mut data = Vec::with_capacity(w * h * 3);
    for y in 0..h {
        for x in 0..w {
            let (u, v) = ((x as f32 + 0.5) / side, (y as f32 + 0.5) / side);
            let m = (mottle.fbm(u * 6.0, v * 6.0, 4) - 0.5) * 2.0;
            let (a, b) = (u * ca + v * sa, -u * sa + v * ca);
            let f = (fibre.fbm(a * 20.0, b * 160.0, 2) - 0.5) * 2.0;
            let g = (grain.at(x as f32 * 0.9, y as f32 * 0.9) - 0.5) * 2.0;
            let d = match ground {
                Ground::Paper => 3.0 * m + 1.5 * f + 1.0 * g,
                Ground::Canvas => {
                    let wx = (u * 110.0 * std::f32::consts::TAU).sin();
                    let wy = (v * 110.0 * std::f32::consts::TAU).sin();
                    3.0 * m + 4.0 * 0.5 * (wx * wy + 0.3 * (wx + wy)) + 1.5 * g
                }
            };
            for &b in &base[..3] {
                let code = (b + d).clamp(0.0, 255.0);
                data.push(srgb::eotf(code / 255.0));
            }
        }
    }
    Image::from_vec(w, h, 3, data).expect("sizes match")
}
