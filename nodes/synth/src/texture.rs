//! Brush texture inside a stroke (an option beyond Algorithm 2, off by default): what a real
//! loaded brush leaves that a flat alpha map does not.
//!
//! A textured stroke keeps two opacities. Its **shape** (the library's alpha map, placed) is
//! the stroke a person would mark: it gives the label map, the edge map and the true stroke.
//! Its **paint** (shape × texture) is what is composited onto the canvas. So the edges the
//! texture makes inside a stroke are in the painting but never in the target edge map — the
//! edge net learns to ignore them.
//!
//! The texture factor at a point of the stroke, with `t ∈ [0, 1]` the position along its axis
//! and `(a, s)` the distances along and across in units of the stroke's thickness `T`:
//!
//! - **opacity along the stroke**: a smooth curve through `knots` random values in
//!   `opacity` (the pressure and load of the brush changing);
//! - **bristle streaks**: `1 − bristles · n²`, `n` a value noise stretched `streak` times
//!   finer across the stroke than along it;
//! - **dry brush** (for a `dry_share` of the strokes): towards the stroke's end the streaks
//!   whose level is under a dryness rising along `t` open into gaps of opacity
//!   `gap_opacity` ("flying white").

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::SynthError;
use crate::rng::{Rng, splitmix64};

/// Parameters of the brush texture (see the [module documentation](self)).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct TextureParams {
    /// Share of the strokes that are textured.
    pub share: f32,
    /// Opacity along the stroke: knots drawn uniformly in `[min, max]`.
    pub opacity: [f32; 2],
    /// Number of opacity knots along the stroke (at least 2).
    pub knots: usize,
    /// Bristle streaks lower the opacity by up to this share.
    pub bristles: f32,
    /// How much finer the streaks are across the stroke than along it.
    pub streak: f32,
    /// Share of textured strokes that run dry towards their end.
    pub dry_share: f32,
    /// Dryness reached at the end of a dry stroke: the share of streak levels that open
    /// into gaps, drawn in `[min, max]`.
    pub dryness: [f32; 2],
    /// Opacity factor left in a dry gap.
    pub gap_opacity: f32,
}

impl Default for TextureParams {
    fn default() -> Self {
        TextureParams {
            share: 0.8,
            opacity: [0.55, 1.0],
            knots: 4,
            bristles: 0.35,
            streak: 18.0,
            dry_share: 0.5,
            dryness: [0.2, 0.65],
            gap_opacity: 0.1,
        }
    }
}

impl TextureParams {
    /// Checks ranges.
    ///
    /// # Errors
    /// [`SynthError::Params`] naming the first bad field.
    pub fn validate(&self) -> Result<(), SynthError> {
        let unit = |v: f32| (0.0..=1.0).contains(&v);
        let range = |r: [f32; 2]| unit(r[0]) && unit(r[1]) && r[0] <= r[1];
        let bad = |m: String| Err(SynthError::Params(format!("texture: {m}")));
        if !unit(self.share) || !unit(self.dry_share) || !unit(self.gap_opacity) {
            return bad("share, dry_share and gap_opacity must be in [0, 1]".into());
        }
        if !range(self.opacity) || !range(self.dryness) {
            return bad(format!(
                "opacity {:?} and dryness {:?} must be [min, max] within [0, 1]",
                self.opacity, self.dryness
            ));
        }
        if self.knots < 2 || self.knots > 64 {
            return bad(format!("knots must be 2 to 64, not {}", self.knots));
        }
        if !(unit(self.bristles) && (1.0..=100.0).contains(&self.streak)) {
            return bad(format!(
                "bristles must be in [0, 1] and streak in [1, 100], not {} and {}",
                self.bristles, self.streak
            ));
        }
        Ok(())
    }
}

/// The drawn texture of one stroke.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct StrokeTexture {
    knots: Vec<f32>,
    bristles: f32,
    streak: f32,
    dryness: f32,
    dry_from: f32,
    gap_opacity: f32,
    streak_seed: u64,
    gap_seed: u64,
}

impl StrokeTexture {
    /// Draws a stroke's texture, or `None` for an untextured stroke. Always draws the same
    /// number of random values, so the strokes after it do not depend on the outcome.
    pub fn draw(p: &TextureParams, rng: &mut Rng) -> Option<Self> {
        let textured = rng.chance(p.share);
        let dry = rng.chance(p.dry_share);
        let dryness = rng.uniform(p.dryness[0], p.dryness[1]);
        let dry_from = rng.uniform(0.4, 0.75);
        let (streak_seed, gap_seed) = (rng.next_u64(), rng.next_u64());
        let knots: Vec<f32> = (0..p.knots)
            .map(|_| rng.uniform(p.opacity[0], p.opacity[1]))
            .collect();
        textured.then_some(StrokeTexture {
            knots,
            bristles: p.bristles,
            streak: p.streak,
            dryness: if dry { dryness } else { 0.0 },
            dry_from,
            gap_opacity: p.gap_opacity,
            streak_seed,
            gap_seed,
        })
    }

    /// The texture factor at `t` along the stroke (0 to 1), `a` along and `s` across it in
    /// thicknesses.
    pub fn factor(&self, t: f32, a: f32, s: f32) -> f32 {
        let n = self.knots.len();
        let x = t.clamp(0.0, 1.0) * (n - 1) as f32;
        let i = (x.floor() as usize).min(n - 2);
        let f = smooth(x - i as f32);
        let opacity = self.knots[i] + (self.knots[i + 1] - self.knots[i]) * f;
        let streak = fbm(self.streak_seed, a * 0.7, s * self.streak);
        let bristle = 1.0 - self.bristles * streak * streak;
        let dry = if self.dryness > 0.0 {
            let level = self.dryness
                * smooth(((t - self.dry_from) / (1.0 - self.dry_from)).clamp(0.0, 1.0));
            let g = fbm(self.gap_seed, a * 0.3, s * self.streak * 0.45);
            let open = 1.0 - smooth(((g - level + 0.05) / 0.1).clamp(0.0, 1.0));
            1.0 - (1.0 - self.gap_opacity) * open * f32::from(u8::from(level > 0.0))
        } else {
            1.0
        };
        (opacity * bristle * dry).clamp(0.0, 1.0)
    }
}

fn smooth(t: f32) -> f32 {
    t * t * (3.0 - 2.0 * t)
}

/// Lattice value in `[0, 1)` of integer point `(i, j)` for `seed`.
fn lattice(seed: u64, i: i64, j: i64) -> f32 {
    let mut s = seed
        ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    (splitmix64(&mut s) >> 40) as f32 / (1u64 << 24) as f32
}

/// Smooth value noise in `[0, 1]`.
fn value_noise(seed: u64, x: f32, y: f32) -> f32 {
    let (fx, fy) = (x.floor(), y.floor());
    let (i, j) = (fx as i64, fy as i64);
    let (tx, ty) = (smooth(x - fx), smooth(y - fy));
    let a = lattice(seed, i, j) * (1.0 - tx) + lattice(seed, i + 1, j) * tx;
    let b = lattice(seed, i, j + 1) * (1.0 - tx) + lattice(seed, i + 1, j + 1) * tx;
    a * (1.0 - ty) + b * ty
}

/// Two octaves of value noise, in `[0, 1]`.
fn fbm(seed: u64, x: f32, y: f32) -> f32 {
    (value_noise(seed, x, y) * 2.0 + value_noise(seed ^ 0x5151, x * 2.03, y * 2.03)) / 3.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_factor_is_in_range_and_deterministic() {
        let p = TextureParams {
            share: 1.0,
            dry_share: 1.0,
            ..TextureParams::default()
        };
        let t = StrokeTexture::draw(&p, &mut Rng::new(3)).unwrap();
        assert_eq!(t, StrokeTexture::draw(&p, &mut Rng::new(3)).unwrap());
        for k in 0..200 {
            let f = t.factor(
                k as f32 / 199.0,
                k as f32 * 0.05,
                (k % 7) as f32 * 0.1 - 0.3,
            );
            assert!((0.0..=1.0).contains(&f), "{f}");
        }
        p.validate().unwrap();
        assert!(
            TextureParams {
                knots: 1,
                ..p.clone()
            }
            .validate()
            .is_err()
        );
        assert!(
            TextureParams {
                opacity: [0.9, 0.5],
                ..p
            }
            .validate()
            .is_err()
        );
    }

    #[test]
    fn dry_strokes_open_gaps_towards_their_end() {
        let p = TextureParams {
            share: 1.0,
            dry_share: 1.0,
            dryness: [0.6, 0.6],
            ..TextureParams::default()
        };
        let t = StrokeTexture::draw(&p, &mut Rng::new(11)).unwrap();
        let faint = |t0: f32, t1: f32| {
            (0..400)
                .filter(|&k| {
                    let u = t0 + (t1 - t0) * (k / 20) as f32 / 20.0;
                    let s = (k % 20) as f32 / 20.0 - 0.5;
                    t.factor(u, u * 8.0, s) < 0.3
                })
                .count()
        };
        assert!(
            faint(0.85, 1.0) > 3 * faint(0.0, 0.3).max(1),
            "{} {}",
            faint(0.85, 1.0),
            faint(0.0, 0.3)
        );
    }

    #[test]
    fn an_untextured_draw_takes_as_many_random_values() {
        let mut a = Rng::new(5);
        let mut b = Rng::new(5);
        let _ = StrokeTexture::draw(
            &TextureParams {
                share: 0.0,
                ..TextureParams::default()
            },
            &mut a,
        );
        let _ = StrokeTexture::draw(
            &TextureParams {
                share: 1.0,
                ..TextureParams::default()
            },
            &mut b,
        );
        assert_eq!(a.next_u64(), b.next_u64());
    }
}
