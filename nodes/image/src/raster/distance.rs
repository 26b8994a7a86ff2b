//! Exact Euclidean distance and feature transforms (Felzenszwalb & Huttenlocher, "Distance
//! Transforms of Sampled Functions", Theory of Computing 8, 2012): the squared distance from
//! every pixel to the nearest *site* pixel, and which site that is, in `O(N)` for `N` pixels
//! (two separable passes of the lower envelope of parabolas).
//!
//! These give the trapped-ball segmentation its erosions and dilations by a disc of any radius
//! in time independent of the radius and of the number of regions, and LStroke's crossing
//! split its medial axis.

use super::Grid;

/// "No site": the squared distance of pixels when the image has no site at all.
pub const NO_SITE: u64 = u64::MAX;

/// Squared Euclidean distance from every pixel to the nearest pixel where `site` is true, and
/// the row-major index of that site (ties: the one found first by the separable passes, a
/// deterministic choice).
///
/// Pixels outside the image are never sites. When there is no site at all every distance is
/// [`NO_SITE`] and every index `u32::MAX`.
///
/// # Panics
/// When the image has `2³²` pixels or more.
#[must_use]
pub fn feature_transform(site: Grid<'_, bool>) -> (Vec<u64>, Vec<u32>) {
    let (width, height) = (site.width(), site.height());
    let site = site.as_slice();
    let n = site.len();
    assert!(u32::try_from(n).is_ok(), "image too large");
    // Column pass: g = squared vertical distance to the nearest site in the column, and its row.
    let mut g = vec![NO_SITE; n];
    let mut gy = vec![u32::MAX; n];
    for x in 0..width {
        // Two sweeps (down, up) give the nearest site in a column exactly.
        let mut last: Option<usize> = None;
        for y in 0..height {
            if site[y * width + x] {
                last = Some(y);
            }
            if let Some(l) = last {
                let d = (y - l) as u64;
                g[y * width + x] = d * d;
                gy[y * width + x] = l as u32;
            }
        }
        let mut next: Option<usize> = None;
        for y in (0..height).rev() {
            if site[y * width + x] {
                next = Some(y);
            }
            if let Some(nx) = next {
                let d = (nx - y) as u64;
                let i = y * width + x;
                if d * d < g[i] {
                    g[i] = d * d;
                    gy[i] = nx as u32;
                }
            }
        }
    }
    // Row pass: lower envelope of the parabolas (x - q)² + g(q) over the finite g of the row.
    let mut dist = vec![NO_SITE; n];
    let mut idx = vec![u32::MAX; n];
    let mut v = vec![0usize; width];
    let mut z = vec![0f64; width + 1];
    for y in 0..height {
        let row = &g[y * width..(y + 1) * width];
        let f = |q: usize| row[q] as f64 + (q * q) as f64;
        let mut k: isize = -1;
        for (q, &gq) in row.iter().enumerate() {
            if gq == NO_SITE {
                continue;
            }
            loop {
                if k < 0 {
                    k = 0;
                    v[0] = q;
                    z[0] = f64::NEG_INFINITY;
                    z[1] = f64::INFINITY;
                    break;
                }
                let p = v[k as usize];
                let s = (f(q) - f(p)) / (2.0 * (q as f64 - p as f64));
                if s <= z[k as usize] {
                    k -= 1;
                } else {
                    k += 1;
                    v[k as usize] = q;
                    z[k as usize] = s;
                    z[k as usize + 1] = f64::INFINITY;
                    break;
                }
            }
        }
        if k < 0 {
            continue;
        }
        let mut j = 0usize;
        for x in 0..width {
            while z[j + 1] < x as f64 {
                j += 1;
            }
            let q = v[j];
            let dx = x.abs_diff(q) as u64;
            let i = y * width + x;
            dist[i] = dx * dx + row[q];
            idx[i] = gy[y * width + q] * width as u32 + q as u32;
        }
    }
    (dist, idx)
}

/// Squared Euclidean distance from every pixel to the nearest site ([`feature_transform`]
/// without the indices).
///
/// # Panics
/// As [`feature_transform`].
#[must_use]
pub fn distance_transform(site: Grid<'_, bool>) -> Vec<u64> {
    feature_transform(site).0
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::strategy::{Just, Strategy};

    fn brute(site: &[bool], w: usize, h: usize) -> Vec<u64> {
        (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as i64, (i / w) as i64);
                (0..w * h)
                    .filter(|&j| site[j])
                    .map(|j| {
                        let (a, b) = ((j % w) as i64, (j / w) as i64);
                        ((a - x).pow(2) + (b - y).pow(2)) as u64
                    })
                    .min()
                    .unwrap_or(NO_SITE)
            })
            .collect()
    }

    proptest::proptest! {
        #[test]
        fn distances_match_brute_force(
            (w, h, site) in (1usize..10, 1usize..10).prop_flat_map(|(w, h)| {
                (Just(w), Just(h), proptest::collection::vec(proptest::bool::weighted(0.15), w * h))
            })
        ) {
            let d = distance_transform(Grid::new(&site, w, h).unwrap());
            proptest::prop_assert_eq!(d, brute(&site, w, h));
        }
    }

    #[test]
    fn matches_brute_force_and_indices_point_at_nearest_sites() {
        let mut state = 12345u64;
        for (w, h, density) in [
            (17, 13, 5),
            (1, 9, 3),
            (9, 1, 3),
            (23, 19, 40),
            (8, 8, 1000),
        ] {
            let site: Vec<bool> = (0..w * h)
                .map(|_| (crate::raster::rng::lcg64(&mut state) >> 33).is_multiple_of(density))
                .collect();
            let (d, idx) = feature_transform(Grid::new(&site, w, h).unwrap());
            assert_eq!(d, brute(&site, w, h), "{w}x{h}");
            for i in 0..w * h {
                if d[i] == NO_SITE {
                    assert_eq!(idx[i], u32::MAX);
                    continue;
                }
                let j = idx[i] as usize;
                assert!(site[j]);
                let (dx, dy) = ((i % w).abs_diff(j % w), (i / w).abs_diff(j / w));
                assert_eq!((dx * dx + dy * dy) as u64, d[i]);
            }
        }
    }
}
