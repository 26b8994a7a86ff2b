//! Lattice value noise, hashed (no tables), for paper mottling, fibrous edges and bristles.
//!
//! Coordinates are in whatever unit the caller picks; the benchmark's renderers use units of
//! the painting's side (or of a stroke's width), so the same scene rendered at 256 and 512
//! pixels shows the same texture, only sharper.

use relievo_nodes_image::raster::rng::{GOLDEN_GAMMA, splitmix_mix};

/// Smooth value noise in `[0, 1]`: random values on the integer lattice, blended with a
/// quintic fade.
#[derive(Clone, Copy, Debug)]
pub struct Noise {
    seed: u64,
}

fn hash(seed: u64, x: i64, y: i64) -> f32 {
    let z = splitmix_mix(
        seed ^ (x as u64).wrapping_mul(GOLDEN_GAMMA)
            ^ (y as u64).wrapping_mul(0xc2b2_ae3d_27d4_eb4f),
    );
    (z >> 40) as f32 / (1u64 << 24) as f32
}

fn fade(t: f32) -> f32 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

impl Noise {
    /// The noise field of a seed.
    #[must_use]
    pub fn new(seed: u64) -> Self {
        Noise { seed }
    }

    /// The field at `(x, y)`, in `[0, 1]`.
    #[must_use]
    pub fn at(&self, x: f32, y: f32) -> f32 {
        let (fx, fy) = (x.floor(), y.floor());
        let (ix, iy) = (fx as i64, fy as i64);
        let (tx, ty) = (fade(x - fx), fade(y - fy));
        let v00 = hash(self.seed, ix, iy);
        let v10 = hash(self.seed, ix + 1, iy);
        let v01 = hash(self.seed, ix, iy + 1);
        let v11 = hash(self.seed, ix + 1, iy + 1);
        let top = v00 + (v10 - v00) * tx;
        let bottom = v01 + (v11 - v01) * tx;
        top + (bottom - top) * ty
    }

    /// One-dimensional noise (the field along a line).
    #[must_use]
    pub fn at1(&self, x: f32) -> f32 {
        self.at(x, 0.5)
    }

    /// Fractal sum of `octaves` octaves (frequency doubling, amplitude halving), in `[0, 1]`.
    #[must_use]
    pub fn fbm(&self, x: f32, y: f32, octaves: u32) -> f32 {
        let (mut sum, mut amp, mut norm, mut f) = (0.0, 1.0, 0.0, 1.0);
        for o in 0..octaves {
            let n = Noise::new(self.seed.wrapping_add(u64::from(o) * 0x51_7cc1_b727_220a));
            sum += amp * n.at(x * f, y * f);
            norm += amp;
            amp *= 0.5;
            f *= 2.0;
        }
        sum / norm
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_is_smooth_bounded_and_seeded() {
        let n = Noise::new(3);
        let mut prev = n.at(0.0, 0.3);
        for i in 1..2000 {
            let x = i as f32 * 0.01;
            let v = n.at(x, 0.3);
            assert!((0.0..=1.0).contains(&v));
            assert!((v - prev).abs() < 0.05, "jump at {x}");
            prev = v;
            assert!((0.0..=1.0).contains(&n.fbm(x, 1.7, 4)));
        }
        assert_eq!(n.at(1.5, 2.5), Noise::new(3).at(1.5, 2.5));
        assert_ne!(n.at(1.5, 2.5), Noise::new(4).at(1.5, 2.5));
    }
}
