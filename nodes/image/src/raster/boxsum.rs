//! Box sums (the unnormalised box filter) of any radius: separable running sums, `O(N)`
//! whatever the radius, accumulated in `f64`. The means of the guided filter (Eq. 5.5) and
//! of the relief mesh's masks are these sums divided by the window's pixel count.

use super::{Grid, GridMut};

/// Box sums of radius `r`: `dst(x, y) = Σ src(x', y')` over `|x' − x| ≤ r`, `|y' − y| ≤ r`
/// inside the `width × height` image (windows are clipped at the border). Separable running
/// sums (vertical, then horizontal) accumulated in `f64`: `O(N)` whatever `r`.
///
/// # Panics
/// When `src` and `dst` differ in size.
pub fn box_sum(src: Grid<'_, f32>, r: usize, dst: GridMut<'_, f32>) {
    assert_eq!(
        (src.width(), src.height()),
        (dst.width(), dst.height()),
        "box_sum: src and dst differ in size"
    );
    box_sum_rows(|y, row| row.copy_from_slice(src.row(y)), r, dst);
}

/// [`box_sum`] of an image of `dst`'s size given row by row: `row(y, buf)` fills `buf`
/// (`width` values) with row `y` (each row is asked for twice), so products of planes need no
/// buffer of their own.
pub fn box_sum_rows(mut row: impl FnMut(usize, &mut [f32]), r: usize, mut dst: GridMut<'_, f32>) {
    let (w, h) = (dst.width(), dst.height());
    let dst = dst.as_mut_slice();
    if w == 0 || h == 0 {
        return;
    }
    // Vertical pass into dst.
    let mut acc = vec![0f64; w];
    let mut ad = vec![0f32; w];
    let mut sb = vec![0f32; w];
    for y in 0..=r.min(h - 1) {
        row(y, &mut ad);
        for (a, &v) in acc.iter_mut().zip(&ad) {
            *a += f64::from(v);
        }
    }
    for y in 0..h {
        let out = &mut dst[y * w..(y + 1) * w];
        for (o, &a) in out.iter_mut().zip(&acc) {
            *o = a as f32;
        }
        let add = y + r + 1 < h;
        let sub = y >= r;
        if add {
            row(y + r + 1, &mut ad);
        }
        if sub {
            row(y - r, &mut sb);
        }
        match (add, sub) {
            (true, true) => {
                for ((a, &p), &m) in acc.iter_mut().zip(&ad).zip(&sb) {
                    *a += f64::from(p) - f64::from(m);
                }
            }
            (true, false) => {
                for (a, &p) in acc.iter_mut().zip(&ad) {
                    *a += f64::from(p);
                }
            }
            (false, true) => {
                for (a, &m) in acc.iter_mut().zip(&sb) {
                    *a -= f64::from(m);
                }
            }
            (false, false) => {}
        }
    }
    // Horizontal pass, in place, four rows at a time (independent running sums).
    let mut lines = vec![0f32; 4 * w];
    for rows in dst.chunks_mut(4 * w) {
        let k = rows.len() / w;
        lines[..rows.len()].copy_from_slice(rows);
        if k == 4 {
            horizontal4(&lines, w, r, rows);
        } else {
            for j in 0..k {
                horizontal(&lines[j * w..(j + 1) * w], r, &mut rows[j * w..(j + 1) * w]);
            }
        }
    }
}

/// Running sum of radius `r` along one row.
fn horizontal(line: &[f32], r: usize, out: &mut [f32]) {
    let w = line.len();
    let mut s: f64 = line[..=r.min(w - 1)].iter().map(|&v| f64::from(v)).sum();
    for x in 0..w {
        out[x] = s as f32;
        if x + r + 1 < w {
            s += f64::from(line[x + r + 1]);
        }
        if x >= r {
            s -= f64::from(line[x - r]);
        }
    }
}

/// [`horizontal`] on four rows of width `w` at once (`lines` and `out` hold them in turn).
fn horizontal4(lines: &[f32], w: usize, r: usize, out: &mut [f32]) {
    if 2 * r + 2 > w {
        for j in 0..4 {
            horizontal(&lines[j * w..(j + 1) * w], r, &mut out[j * w..(j + 1) * w]);
        }
        return;
    }
    let (l0, rest) = lines.split_at(w);
    let (l1, rest) = rest.split_at(w);
    let (l2, l3) = rest.split_at(w);
    let (o0, rest) = out.split_at_mut(w);
    let (o1, rest) = rest.split_at_mut(w);
    let (o2, o3) = rest.split_at_mut(w);
    let ls = [l0, l1, l2, l3];
    let mut s = ls.map(|l| l[..=r].iter().map(|&v| f64::from(v)).sum::<f64>());
    // Head: x < r, only additions (x + r + 1 < w holds since 2r + 2 <= w).
    for x in 0..r {
        o0[x] = s[0] as f32;
        o1[x] = s[1] as f32;
        o2[x] = s[2] as f32;
        o3[x] = s[3] as f32;
        for (sj, l) in s.iter_mut().zip(ls) {
            *sj += f64::from(l[x + r + 1]);
        }
    }
    // Middle: both ends move.
    for x in r..w - r - 1 {
        o0[x] = s[0] as f32;
        o1[x] = s[1] as f32;
        o2[x] = s[2] as f32;
        o3[x] = s[3] as f32;
        s[0] += f64::from(l0[x + r + 1]) - f64::from(l0[x - r]);
        s[1] += f64::from(l1[x + r + 1]) - f64::from(l1[x - r]);
        s[2] += f64::from(l2[x + r + 1]) - f64::from(l2[x - r]);
        s[3] += f64::from(l3[x + r + 1]) - f64::from(l3[x - r]);
    }
    // Tail: only subtractions.
    for x in w - r - 1..w {
        o0[x] = s[0] as f32;
        o1[x] = s[1] as f32;
        o2[x] = s[2] as f32;
        o3[x] = s[3] as f32;
        for (sj, l) in s.iter_mut().zip(ls) {
            *sj -= f64::from(l[x - r]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn brute(src: &[f32], w: usize, h: usize, r: usize) -> Vec<f64> {
        (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                let mut s = 0f64;
                for yy in y.saturating_sub(r)..=(y + r).min(h - 1) {
                    for xx in x.saturating_sub(r)..=(x + r).min(w - 1) {
                        s += f64::from(src[yy * w + xx]);
                    }
                }
                s
            })
            .collect()
    }

    proptest! {
        #[test]
        fn matches_brute_force(
            (w, h, r, v) in (1usize..14, 1usize..14, 0usize..8).prop_flat_map(|(w, h, r)| {
                (Just(w), Just(h), Just(r), proptest::collection::vec(-4.0f32..4.0, w * h))
            })
        ) {
            let mut dst = vec![0f32; w * h];
            box_sum(Grid::new(&v, w, h).unwrap(), r, GridMut::new(&mut dst, w, h).unwrap());
            for (got, want) in dst.iter().zip(brute(&v, w, h, r)) {
                prop_assert!((f64::from(*got) - want).abs() < 1e-3, "{got} vs {want}");
            }
        }
    }

    #[test]
    fn an_empty_raster_is_fine() {
        let mut dst: Vec<f32> = Vec::new();
        box_sum(
            Grid::new(&[], 0, 3).unwrap(),
            2,
            GridMut::new(&mut dst, 0, 3).unwrap(),
        );
    }
}
