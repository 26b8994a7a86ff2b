//! Seeded generators and hash mixers with fixed algorithms: a painting, a synthetic sample or
//! a benchmark set made from a seed is the same bytes on every run, at every thread count and
//! whatever versions of other crates are in the build. Each algorithm is written once here;
//! the node crates build their own draws (uniforms, normals, shuffles) on top, since those
//! conversions are part of their streams too.

/// The golden-ratio increment of SplitMix64's Weyl sequence, `2⁶⁴ / φ`.
pub const GOLDEN_GAMMA: u64 = 0x9e37_79b9_7f4a_7c15;

/// SplitMix64's output function (Steele, Lea & Flood 2014; Stafford's "Mix13"): a bijective,
/// well-mixed 64-bit hash of `z`.
#[inline]
#[must_use]
pub fn splitmix_mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// One SplitMix64 step on a bare state word: advance the state by [`GOLDEN_GAMMA`] and
/// return [`splitmix_mix`] of it.
#[inline]
pub fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(GOLDEN_GAMMA);
    splitmix_mix(*state)
}

/// The SplitMix64 generator: 64 bits of state, each output [`splitmix64`] of it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator whose state word is `state` (the seed itself: no extra mixing).
    #[must_use]
    pub fn from_state(state: u64) -> Self {
        SplitMix64(state)
    }

    /// The state word (to save and resume the stream exactly).
    #[must_use]
    pub fn state(&self) -> u64 {
        self.0
    }

    /// The next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        splitmix64(&mut self.0)
    }
}

/// xoshiro256\*\* (Blackman & Vigna 2018), seeded by SplitMix64.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Xoshiro256StarStar {
    s: [u64; 4],
}

impl Xoshiro256StarStar {
    /// A generator whose state is the next four [`splitmix64`] outputs from state `seed`
    /// (the seeding its authors recommend).
    #[must_use]
    pub fn from_splitmix(seed: u64) -> Self {
        let mut st = seed;
        let s = [
            splitmix64(&mut st),
            splitmix64(&mut st),
            splitmix64(&mut st),
            splitmix64(&mut st),
        ];
        Xoshiro256StarStar { s }
    }

    /// The next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        let result = self.s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = self.s[1] << 17;
        self.s[2] ^= self.s[0];
        self.s[3] ^= self.s[1];
        self.s[1] ^= self.s[2];
        self.s[0] ^= self.s[3];
        self.s[2] ^= t;
        self.s[3] = self.s[3].rotate_left(45);
        result
    }
}

/// One step of Knuth's MMIX linear congruential generator, `s ← 6364136223846793005 s +
/// 1442695040888963407 (mod 2⁶⁴)`; returns the new state (use its high bits: the low ones
/// are weak). For test inputs, where a one-line stream is enough.
#[inline]
pub fn lcg64(state: &mut u64) -> u64 {
    *state = state
        .wrapping_mul(6_364_136_223_846_793_005)
        .wrapping_add(1_442_695_040_888_963_407);
    *state
}

/// xorshift64\* (Vigna 2016): a 64-bit xorshift state scrambled by a multiplication. The
/// state must not be 0.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct XorShift64Star(u64);

impl XorShift64Star {
    /// A generator from a non-zero state word.
    #[must_use]
    pub fn from_state(state: u64) -> Self {
        XorShift64Star(state)
    }

    /// The next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
}

/// Wellons' "lowbias32" integer hash: a bijective, well-mixed 32-bit hash of `x`.
#[inline]
#[must_use]
pub fn lowbias32(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^ (x >> 16)
}

/// FNV-1a, 64 bits: a fixed, dependency-free content fingerprint (not for security).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Fnv1a64(u64);

impl Default for Fnv1a64 {
    fn default() -> Self {
        Self::new()
    }
}

impl Fnv1a64 {
    /// The empty hash (the offset basis).
    #[must_use]
    pub fn new() -> Self {
        Fnv1a64(0xcbf2_9ce4_8422_2325)
    }

    /// Hashes bytes in.
    pub fn bytes(&mut self, b: &[u8]) -> &mut Self {
        for &x in b {
            self.0 = (self.0 ^ u64::from(x)).wrapping_mul(0x0000_0100_0000_01b3);
        }
        self
    }

    /// A length-prefixed string, so that `("ab", "c")` and `("a", "bc")` differ.
    pub fn str(&mut self, s: &str) -> &mut Self {
        self.u64(s.len() as u64).bytes(s.as_bytes())
    }

    /// A word, little-endian.
    pub fn u64(&mut self, v: u64) -> &mut Self {
        self.bytes(&v.to_le_bytes())
    }

    /// A length-prefixed list of floats, by their bits.
    pub fn f32s(&mut self, v: &[f32]) -> &mut Self {
        self.u64(v.len() as u64);
        for x in v {
            self.bytes(&x.to_bits().to_le_bytes());
        }
        self
    }

    /// The hash so far.
    #[must_use]
    pub fn finish(&self) -> u64 {
        self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_values() {
        // SplitMix64 from state 0: the first outputs of the reference implementation.
        let mut s = SplitMix64::from_state(0);
        assert_eq!(s.next_u64(), 0xe220_a839_7b1d_cdaf);
        assert_eq!(s.next_u64(), 0x6e78_9e6a_a1b9_65f4);
        assert_eq!(s.state(), GOLDEN_GAMMA.wrapping_mul(2));
        // xoshiro256** is a fixed function of its SplitMix64 seeding.
        let mut a = Xoshiro256StarStar::from_splitmix(42);
        let mut b = Xoshiro256StarStar::from_splitmix(42);
        let va: Vec<u64> = (0..4).map(|_| a.next_u64()).collect();
        assert_eq!(va, (0..4).map(|_| b.next_u64()).collect::<Vec<_>>());
        assert_ne!(va[0], va[1]);
        // FNV-1a 64 of "a".
        assert_eq!(Fnv1a64::new().bytes(b"a").finish(), 0xaf63_dc4c_8601_ec8c);
        assert_ne!(
            Fnv1a64::new().str("ab").str("c").finish(),
            Fnv1a64::new().str("a").str("bc").finish()
        );
        let mut l = 0u64;
        assert_eq!(lcg64(&mut l), 1_442_695_040_888_963_407);
        assert_eq!(lowbias32(0), 0);
        assert_ne!(lowbias32(1), 1);
        let mut x = XorShift64Star::from_state(1);
        assert_ne!(x.next_u64(), x.next_u64());
    }

    #[test]
    fn the_mixer_is_a_bijection_on_a_sample() {
        let mut seen: Vec<u64> = (0..4096u64).map(splitmix_mix).collect();
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(seen.len(), 4096);
    }
}
