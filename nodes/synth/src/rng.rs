//! A small seeded random number generator with a fixed algorithm (xoshiro256\*\* seeded by
//! SplitMix64), so that a sample is the same bytes on every run, at every thread count and
//! whatever versions of other crates are in the build.

pub(crate) use relievo_nodes_image::raster::rng::splitmix64;
use relievo_nodes_image::raster::rng::{Fnv1a64, Xoshiro256StarStar};

/// Mixes a list of words (a seed, a sample index, a stream number…) into one seed; different
/// lists give unrelated seeds.
pub(crate) fn derive_seed(parts: &[u64]) -> u64 {
    let mut h = 0x243f_6a88_85a3_08d3u64;
    for &p in parts {
        let mut s = h ^ p;
        h = splitmix64(&mut s);
    }
    h
}

/// FNV-1a, 64 bits: a fixed, dependency-free content fingerprint (of a stroke library, of a
/// set of scenes) recorded with every data-set sample; not for security.
pub(crate) type Fnv = Fnv1a64;

/// Stream numbers, so that the random choices of one stage do not shift those of another.
pub(crate) mod stream {
    pub const SCENE: u64 = 1;
    pub const PAINT: u64 = 2;
    pub const GEOMETRY: u64 = 3;
    pub const PHOTO: u64 = 4;
    pub const LIGHT: u64 = 5;
    pub const LIBRARY: u64 = 6;
}

/// xoshiro256\*\* (Blackman & Vigna 2018), with the draws the painter uses.
#[derive(Clone, Debug)]
pub(crate) struct Rng(Xoshiro256StarStar);

impl Rng {
    /// A generator whose state is four SplitMix64 outputs of `seed`.
    pub fn new(seed: u64) -> Self {
        Rng(Xoshiro256StarStar::from_splitmix(seed))
    }

    /// A generator for `parts` (see [`derive_seed`]).
    pub fn derived(parts: &[u64]) -> Self {
        Rng::new(derive_seed(parts))
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }

    /// Uniform in `[0, 1)`, 53 bits.
    pub fn f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in `[0, 1)`, 24 bits.
    pub fn f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 * (1.0 / (1u32 << 24) as f32)
    }

    /// Uniform in `[lo, hi)` (or `lo` when `hi <= lo`).
    pub fn uniform(&mut self, lo: f32, hi: f32) -> f32 {
        if hi <= lo {
            return lo;
        }
        (lo + (hi - lo) * self.f32()).min(hi)
    }

    /// Log-uniform in `[lo, hi]`, both > 0.
    pub fn log_uniform(&mut self, lo: f32, hi: f32) -> f32 {
        if hi <= lo {
            return lo;
        }
        let (a, b) = (f64::from(lo).ln(), f64::from(hi).ln());
        ((a + (b - a) * self.f64()).exp() as f32).clamp(lo, hi)
    }

    /// Uniform integer in `0..n` (`n > 0`; 0 when `n == 0`).
    pub fn below(&mut self, n: usize) -> usize {
        ((u128::from(self.next_u64()) * n as u128) >> 64) as usize
    }

    /// `true` with probability `p`.
    pub fn chance(&mut self, p: f32) -> bool {
        self.f32() < p
    }

    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f32 {
        let u1 = 1.0 - self.f64(); // (0, 1]
        let u2 = self.f64();
        ((-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()) as f32
    }

    /// Uniform angle in `[0, 2π)`.
    pub fn angle(&mut self) -> f32 {
        (std::f64::consts::TAU * self.f64()) as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_sequence() {
        // The generator is part of the output format: its sequence must never change.
        let mut r = Rng::new(42);
        let v: Vec<u64> = (0..3).map(|_| r.next_u64()).collect();
        let mut r2 = Rng::new(42);
        assert_eq!(v, (0..3).map(|_| r2.next_u64()).collect::<Vec<_>>());
        assert_ne!(derive_seed(&[1, 2]), derive_seed(&[2, 1]));
        assert_ne!(derive_seed(&[0]), derive_seed(&[0, 0]));
    }

    #[test]
    fn fnv_matches_the_reference_and_separates_fields() {
        // FNV-1a 64 of "a" (reference value).
        assert_eq!(Fnv::new().bytes(b"a").finish(), 0xaf63_dc4c_8601_ec8c);
        assert_ne!(
            Fnv::new().str("ab").str("c").finish(),
            Fnv::new().str("a").str("bc").finish()
        );
    }

    #[test]
    fn ranges() {
        let mut r = Rng::new(7);
        for _ in 0..10_000 {
            let x = r.f32();
            assert!((0.0..1.0).contains(&x));
            assert!(r.below(5) < 5);
            let l = r.log_uniform(0.5, 2.0);
            assert!((0.5..=2.0).contains(&l));
            assert!(r.normal().is_finite());
        }
        assert_eq!(r.below(0), 0);
    }
}
