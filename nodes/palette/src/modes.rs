//! The painting's colour modes: colours that many pixels carry (up to noise), the colours its
//! strokes were painted in.
//!
//! Why the hull alone is not enough (measured on `relievo bench-strokes`' painted scenes with a
//! similar palette): every palette colour of §4.1.1 is a vertex of the colours' convex hull, so
//! a colour *inside* the hull — the middle of a narrow ramp of paints, 7–11 8-bit units apart —
//! can only be a blend of the hull's corners. The ramp's five to seven paints then become two
//! layers (its two ends), each stroke is a partial opacity of both, and no layer's opacity says
//! where a stroke is (LStroke's mIoU 0.07 there, under the naive floor's 0.18). A painted colour
//! shows as a dense mode of the colour histogram wherever a stroke is opaque; [`colour_modes`]
//! finds those modes, and `palette.hull` (`modes`) makes them palette colours beside the hull
//! vertices that no mode stands for (the thesis's future work, "better palette colour
//! selection from the image contents").

use crate::colors::ColorSet;
use crate::geom::dist;
use rayon::prelude::*;

/// The colour modes of `colors`, densest first: every distinct colour's *mass* is the number
/// of pixels within `radius` of it (L∞, sRGB `[0, 1]` units, rounded to 8-bit steps), its
/// *mode colour* the pixel-weighted mean of those pixels; in decreasing order of mass (ties:
/// the lower code), a mode colour is kept when its mass is at least `share` of the pixels and
/// it lies at least `separation` (Euclidean, sRGB `[0, 1]`) from every mode kept before it.
/// At most `max` modes.
#[must_use]
pub fn colour_modes(
    colors: &ColorSet,
    radius: f64,
    share: f64,
    separation: f64,
    max: usize,
) -> Vec<[f64; 3]> {
    let code = |p: &[f64; 3]| p.map(|c| (c * 255.0).round() as i32);
    let packed = |c: [i32; 3]| (c[0] << 16) | (c[1] << 8) | c[2];
    // The colours by their 8-bit code: a neighbourhood's colours of one (r, g) lie in one run
    // of codes (b from c − r to c + r), found by a binary search.
    let mut index: Vec<(i32, usize)> = colors
        .colors
        .iter()
        .enumerate()
        .map(|(i, p)| (packed(code(p)), i))
        .collect();
    // One entry per code (the last colour with it, as a map from codes would keep).
    index.sort_unstable_by(|a, b| a.0.cmp(&b.0).then(b.1.cmp(&a.1)));
    index.dedup_by_key(|e| e.0);
    let r = (radius * 255.0).round().max(0.0) as i32;
    let total = colors.pixels() as f64;
    let need = share * total;
    // Mass and weighted mean of each colour's neighbourhood, summed in (r, g, b) order.
    let mut mass: Vec<(u64, [f64; 3], usize)> = colors
        .colors
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            let c = code(p);
            let mut m = 0u64;
            let mut sum = [0.0f64; 3];
            for dr in -r..=r {
                for dg in -r..=r {
                    let (cr, cg) = (c[0] + dr, c[1] + dg);
                    if !(0..=255).contains(&cr) || !(0..=255).contains(&cg) {
                        continue;
                    }
                    let (b0, b1) = ((c[2] - r).max(0), (c[2] + r).min(255));
                    let (lo, hi) = (packed([cr, cg, b0]), packed([cr, cg, b1]));
                    let start = index.partition_point(|e| e.0 < lo);
                    for &(k, j) in index[start..].iter().take_while(|e| e.0 <= hi) {
                        debug_assert!(k >= lo);
                        let n = u64::from(colors.counts[j]);
                        m += n;
                        for (s, c) in sum.iter_mut().zip(colors.colors[j]) {
                            *s += c * n as f64;
                        }
                    }
                }
            }
            (m, sum.map(|s| s / m.max(1) as f64), i)
        })
        .collect();
    mass.sort_by(|a, b| b.0.cmp(&a.0).then(a.2.cmp(&b.2)));
    let mut modes: Vec<[f64; 3]> = Vec::new();
    for (m, mean, _) in mass {
        if (m as f64) < need || modes.len() >= max {
            break;
        }
        if modes.iter().all(|q| dist(*q, mean) >= separation) {
            modes.push(mean);
        }
    }
    modes
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set(entries: &[([u8; 3], u32)]) -> ColorSet {
        let mut e = entries.to_vec();
        e.sort_by_key(|(c, _)| *c);
        ColorSet {
            colors: e
                .iter()
                .map(|(c, _)| c.map(|v| f64::from(v) / 255.0))
                .collect(),
            counts: e.iter().map(|(_, n)| *n).collect(),
        }
    }

    #[test]
    fn a_ramp_gives_one_mode_per_paint() {
        // Three paints 9 units apart, each with ±1 noise, and thin blends between them.
        let mut e = Vec::new();
        for base in [100u8, 109, 118] {
            e.push(([base, 60, 60], 500));
            e.push(([base + 1, 60, 60], 100));
            e.push(([base - 1, 60, 60], 100));
        }
        e.push(([104, 60, 60], 20));
        e.push(([113, 60, 60], 20));
        let m = colour_modes(&set(&e), 2.0 / 255.0, 0.05, 0.02, 12);
        assert_eq!(m.len(), 3, "{m:?}");
        let mut reds: Vec<i32> = m.iter().map(|p| (p[0] * 255.0).round() as i32).collect();
        reds.sort_unstable();
        assert_eq!(reds, [100, 109, 118]);
    }

    #[test]
    fn rare_colours_and_noise_are_not_modes() {
        let e = [([10, 10, 10], 1000), ([12, 11, 10], 300), ([200, 0, 0], 5)];
        let m = colour_modes(&set(&e), 2.0 / 255.0, 0.02, 0.02, 12);
        assert_eq!(m.len(), 1, "{m:?}");
        assert!(colour_modes(&set(&e), 2.0 / 255.0, 0.02, 0.02, 0).is_empty());
    }
}
