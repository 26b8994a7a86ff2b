//! The benchmark's random numbers: SplitMix64 streams derived from (seed, set, sample, purpose)
//! so that every painting is a pure function of its name, whatever renders it and in which
//! order.

/// A SplitMix64 generator (Steele, Lea & Flood 2014): 64 bits of state, every output a
/// bijective mix of a Weyl sequence. Plenty for picking stroke shapes and noise lattices.
#[derive(Clone, Debug)]
pub struct Rng(SplitMix64);

use relievo_nodes_image::raster::rng::{GOLDEN_GAMMA as GOLDEN, SplitMix64, splitmix_mix as mix};

impl Rng {
    /// A generator from a seed.
    #[must_use]
    pub fn new(seed: u64) -> Self {
        Rng(SplitMix64::from_state(mix(seed ^ GOLDEN)))
    }

    /// A generator for a path of names: different paths give unrelated streams.
    #[must_use]
    pub fn derived(parts: &[u64]) -> Self {
        let mut h = 0x6a09_e667_f3bc_c908u64;
        for &p in parts {
            h = mix(h ^ p.wrapping_mul(GOLDEN)).rotate_left(17);
        }
        Rng::new(h)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }

    /// Uniform in `[0, 1)`.
    pub fn f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.f32()
    }

    /// Uniform in `0..n` (`n > 0`).
    pub fn below(&mut self, n: usize) -> usize {
        ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64 * n as f64) as usize % n.max(1)
    }

    /// Uniform in `lo..=hi`.
    pub fn range(&mut self, lo: usize, hi: usize) -> usize {
        lo + self.below(hi - lo + 1)
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f32) -> bool {
        self.f32() < p
    }

    /// A standard normal number (Box–Muller).
    pub fn normal(&mut self) -> f32 {
        let u = (1.0 - self.f32()).max(1e-7);
        let v = self.f32();
        (-2.0 * u.ln()).sqrt() * (std::f32::consts::TAU * v).cos()
    }

    /// Shuffles `v` (Fisher–Yates).
    pub fn shuffle<T>(&mut self, v: &mut [T]) {
        for i in (1..v.len()).rev() {
            let j = self.below(i + 1);
            v.swap(i, j);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_deterministic_and_distinct() {
        let a: Vec<u64> = (0..4).map(|_| Rng::derived(&[1, 2]).next_u64()).collect();
        assert!(a.windows(2).all(|w| w[0] == w[1]));
        assert_ne!(
            Rng::derived(&[1, 2]).next_u64(),
            Rng::derived(&[2, 1]).next_u64()
        );
        let mut r = Rng::new(7);
        for _ in 0..1000 {
            let x = r.f32();
            assert!((0.0..1.0).contains(&x));
            assert!(r.below(5) < 5);
            assert!((3..=9).contains(&r.range(3, 9)));
        }
    }
}
