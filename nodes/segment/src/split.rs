//! Splitting regions by their paints (DStroke beyond the thesis).
//!
//! Where neighbouring strokes are of near paints (a narrow palette ramp) the edge net often
//! marks no boundary between them, and trapped ball (§5.3) leaves them in one region. Such a
//! region is a mixture of a few flat colours, whereas a single stroke's colour varies
//! continuously (bristle streaks, opacity along the stroke). [`split_by_paint`] cuts a region
//! in two where its colours fall into two well-separated groups: 2-means in CIELAB on the
//! painting smoothed over a small box (so that the texture of a stroke averages out), the
//! cut kept when the two groups' means are at least `min_de` apart and that distance is at
//! least [`SEPARATION`] times their pooled spread (a bimodal mixture, not a gradient), each
//! part at least `min_area` pixels, and the cut between them short ([`ROUGHNESS`]: two strokes
//! meet along a line, a stroke's streaks interleave) and sharp ([`SHARPNESS`]: a step, not a
//! fade). The parts are cut again, down to [`MAX_DEPTH`] levels;
//! the pieces are 4-connected components, and pieces under `min_area` join the neighbour
//! with which they share the longest border.

use relievo_types::Image;

/// A cut is kept when the two groups' mean colours are at least this many times their pooled
/// RMS standard deviation apart (two flat paints: far more; an even ramp gives 3.5, a Gaussian spread 2.7).
pub const SEPARATION: f64 = 4.0;

/// How many times a region is cut in two at most (up to `2^MAX_DEPTH` paints per region).
pub const MAX_DEPTH: u32 = 3;

/// Lloyd iterations of each 2-means.
const ITERATIONS: usize = 8;

/// The label map `labels` (row-major, `1..=n`; 0 = no region, left as it is) with each region
/// split by its paints (see the [module documentation](self)), and the mask of the pixels on
/// either side of a new cut (for the merge gate: a cut is not merged back by affinity).
/// Groups more than `max_de` apart are not cut (a strong step the edge net does not mark
/// is rarely a boundary between strokes: ink over ink where calligraphy strokes cross).
/// `painting` is linear RGB (or grey); `min_de` of 0 or less, NaN, or above `max_de`
/// returns the labels unchanged. Labels of the result are `1..=m` in raster order of first appearance.
///
/// # Panics
/// When `labels` does not have the painting's pixel count.
#[must_use]
pub fn split_by_paint(
    painting: &Image,
    labels: &[u32],
    min_de: f32,
    max_de: f32,
    min_area: usize,
) -> (Vec<u32>, Vec<bool>) {
    let (w, h) = (painting.width(), painting.height());
    let n = w * h;
    assert_eq!(labels.len(), n, "labels and painting sizes differ");
    if min_de.is_nan() || min_de <= 0.0 || max_de.is_nan() || max_de < min_de || n == 0 {
        return (labels.to_vec(), vec![false; n]);
    }
    let min_area = min_area.max(1);
    let (raw, smooth) = smoothed_lab(painting);
    let ctx = Ctx {
        smooth: &smooth,
        raw: &raw,
        width: w,
        reach: ((w.max(h) as f32 / 256.0).round() as usize).max(1),
        min_de: f64::from(min_de),
        max_de: f64::from(max_de),
        min_area,
    };
    // Pixels of each region (counting sort by label).
    let max = labels.iter().copied().max().unwrap_or(0) as usize;
    let mut start = vec![0usize; max + 2];
    for &l in labels {
        start[l as usize + 1] += 1;
    }
    for k in 1..start.len() {
        start[k] += start[k - 1];
    }
    let mut fill = start.clone();
    let mut order = vec![0usize; n];
    for (i, &l) in labels.iter().enumerate() {
        order[fill[l as usize]] = i;
        fill[l as usize] += 1;
    }
    // Paint group of every pixel: (region, group) pairs become the new labels.
    let mut group = vec![0u32; n];
    let mut was_cut = vec![false; max + 1];
    for l in 1..=max {
        let px = &order[start[l]..start[l + 1]];
        if px.len() < 2 * min_area {
            continue;
        }
        let mut next = 1u32;
        bisect(&ctx, px, 0, &mut next, &mut group);
        was_cut[l] = next > 2;
    }
    // Regions not cut keep their label (ids 1..=max); the cut ones become 4-connected
    // pieces of equal (region, group), ids above max.
    let key = |i: usize| (labels[i], group[i]);
    let mut piece: Vec<u32> = labels
        .iter()
        .map(|&l| if was_cut[l as usize] { 0 } else { l })
        .collect();
    let mut count = max as u32;
    let mut stack = Vec::new();
    for s in 0..n {
        if piece[s] != 0 || labels[s] == 0 {
            continue;
        }
        count += 1;
        piece[s] = count;
        stack.push(s);
        while let Some(i) = stack.pop() {
            let (x, y) = (i % w, i / w);
            let nb = [
                (y > 0).then(|| i - w),
                (x > 0).then(|| i - 1),
                (x + 1 < w).then(|| i + 1),
                (y + 1 < h).then(|| i + w),
            ];
            for j in nb.into_iter().flatten() {
                if piece[j] == 0 && labels[j] != 0 && key(j) == key(i) {
                    piece[j] = count;
                    stack.push(j);
                }
            }
        }
    }
    // Only the small pieces of a cut merge into a neighbour here (the uncut regions are
    // as trapped ball left them; specks are `segment.merge`'s `min_share` at the end).
    let mut area = vec![0usize; count as usize + 1];
    for &p in &piece {
        area[p as usize] += 1;
    }
    // (`n` is at least `min_area` whenever anything was cut, and sums of areas stay under 2n.)
    for a in &mut area[..=max] {
        *a = n;
    }
    crate::trapped_ball::merge_small(&mut piece, &mut area, w, h, min_area);
    let out = crate::merge::renumber_keep_zero(&piece);
    // The new cuts: adjacent pixels of one original region in different pieces.
    let mut cut = vec![false; n];
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            for j in [(x + 1 < w).then(|| i + 1), (y + 1 < h).then(|| i + w)]
                .into_iter()
                .flatten()
            {
                if labels[i] != 0 && labels[i] == labels[j] && out[i] != out[j] {
                    cut[i] = true;
                    cut[j] = true;
                }
            }
        }
    }
    (out, cut)
}

/// CIELAB of the painting, as it is and each channel box-averaged over a radius of one pixel
/// per 256 of the painting's longer side.
fn smoothed_lab(painting: &Image) -> (Vec<[f32; 3]>, Vec<[f32; 3]>) {
    let (w, h) = (painting.width(), painting.height());
    let c = painting.channels();
    let px = painting.as_slice();
    let n = w * h;
    let labs: Vec<[f32; 3]> = (0..n)
        .map(|i| {
            let p = &px[i * c..];
            crate::merge::lab(if c >= 3 {
                [p[0], p[1], p[2]]
            } else {
                [p[0]; 3]
            })
        })
        .collect();
    let r = ((w.max(h) as f32 / 256.0).round() as usize).max(1);
    let mut out = vec![[0.0f32; 3]; n];
    let mut ones = vec![0.0f32; n];
    crate::guided::box_sum(&vec![1.0; n], w, h, r, &mut ones);
    let mut src = vec![0.0f32; n];
    let mut dst = vec![0.0f32; n];
    for k in 0..3 {
        for (s, l) in src.iter_mut().zip(&labs) {
            *s = l[k];
        }
        crate::guided::box_sum(&src, w, h, r, &mut dst);
        for i in 0..n {
            out[i][k] = dst[i] / ones[i].max(1.0);
        }
    }
    (labs, out)
}

/// What [`bisect`] works on.
struct Ctx<'a> {
    smooth: &'a [[f32; 3]],
    raw: &'a [[f32; 3]],
    width: usize,
    /// One pixel per 256 of the painting's longer side (at least 1).
    reach: usize,
    min_de: f64,
    max_de: f64,
    min_area: usize,
}

/// A cut is kept only when it is short: the 4-adjacent pixel pairs between the two groups
/// at most this many times the square root of the smaller group's area. Two strokes side by
/// side meet along a line (about 1.5 for a straight cut through a compact region, 3.5 along
/// a stroke eight pixels wide); the bristle streaks and dry-brush gaps inside one stroke
/// interleave, and nearly every pixel of the smaller group borders the other.
pub const ROUGHNESS: f64 = 8.0;

/// A cut is kept only where the colour steps across it: the mean difference of the
/// painting's colours (unsmoothed) across the cut's pixel pairs, along the line from one
/// group's mean to the other's, at least this share of the distance between the means. Two
/// paints meet at a step one or two pixels wide (0.5 to 1); a stroke fading along its
/// length or towards its rim changes gradually (a fade over ten pixels: 0.1).
pub const SHARPNESS: f64 = 0.25;

/// Whether the cut between pixel groups `a` (mean colour `ma`) and `b` (`mb`) is short
/// ([`ROUGHNESS`]) and sharp ([`SHARPNESS`]).
fn clean_cut(ctx: &Ctx<'_>, a: &[usize], b: &[usize], ma: [f64; 3], mb: [f64; 3]) -> bool {
    let (n, width) = (ctx.raw.len(), ctx.width);
    let dist = (0..3).map(|k| (mb[k] - ma[k]).powi(2)).sum::<f64>().sqrt();
    if dist <= 1e-9 {
        return false;
    }
    let u = [0, 1, 2].map(|k| (mb[k] - ma[k]) / dist);
    let in_b: std::collections::HashSet<usize> = b.iter().copied().collect();
    let mut pairs = 0usize;
    let mut step = 0.0f64;
    for &i in a {
        let x = i % width;
        let nb = [
            (i >= width).then(|| i - width),
            (x > 0).then(|| i - 1),
            (x + 1 < width).then(|| i + 1),
            (i + width < n).then(|| i + width),
        ];
        for j in nb.into_iter().flatten().filter(|j| in_b.contains(j)) {
            pairs += 1;
            // The step over one pixel per 256 of the painting on either side of the cut
            // (a boundary as soft at 512 px as at 256 spans twice the pixels).
            let (xi, yi) = ((i % width) as isize, (i / width) as isize);
            let (dx, dy) = ((j % width) as isize - xi, (j / width) as isize - yi);
            let at = |x: isize, y: isize, or: usize| {
                if x < 0 || y < 0 || x as usize >= width || (y as usize) * width + x as usize >= n {
                    or
                } else {
                    y as usize * width + x as usize
                }
            };
            let reach = ctx.reach as isize - 1;
            let far_i = at(xi - dx * reach, yi - dy * reach, i);
            let far_j = at(xi + dx * (1 + reach), yi + dy * (1 + reach), j);
            step += (0..3)
                .map(|k| f64::from(ctx.raw[far_j][k] - ctx.raw[far_i][k]) * u[k])
                .sum::<f64>();
        }
    }
    pairs > 0
        && (pairs as f64) <= ROUGHNESS * (a.len().min(b.len()) as f64).sqrt()
        && step / pairs as f64 >= SHARPNESS * dist
}

/// Mean and summed squared deviation (over the three channels) of `px`'s colours.
fn stats(px: &[usize], lab: &[[f32; 3]]) -> ([f64; 3], f64) {
    let n = px.len().max(1) as f64;
    let mut m = [0.0f64; 3];
    for &i in px {
        for k in 0..3 {
            m[k] += f64::from(lab[i][k]);
        }
    }
    m = m.map(|v| v / n);
    let ss = px
        .iter()
        .map(|&i| {
            (0..3)
                .map(|k| (f64::from(lab[i][k]) - m[k]).powi(2))
                .sum::<f64>()
        })
        .sum();
    (m, ss)
}

/// Cuts `px` in two by 2-means on the smoothed colours when the cut is kept (see
/// [`split_by_paint`]), recursively;
/// leaves get consecutive group ids from `next`.
fn bisect(ctx: &Ctx<'_>, px: &[usize], depth: u32, next: &mut u32, group: &mut [u32]) {
    let (lab, min_de, min_area) = (ctx.smooth, ctx.min_de, ctx.min_area);
    let leaf = |next: &mut u32, group: &mut [u32]| {
        for &i in px {
            group[i] = *next;
        }
        *next += 1;
    };
    if depth >= MAX_DEPTH || px.len() < 2 * min_area {
        leaf(next, group);
        return;
    }
    let (mean, _) = stats(px, lab);
    // Initial centres: along the principal axis of the colours (power iteration on the
    // covariance), one standard deviation either side of the mean.
    let mut cov = [[0.0f64; 3]; 3];
    for &i in px {
        let d = [0, 1, 2].map(|k| f64::from(lab[i][k]) - mean[k]);
        for a in 0..3 {
            for b in 0..3 {
                cov[a][b] += d[a] * d[b];
            }
        }
    }
    let nf = px.len() as f64;
    let mut axis = [1.0f64, 0.577, 0.577];
    for _ in 0..20 {
        let v = [0, 1, 2].map(|a| (0..3).map(|b| cov[a][b] * axis[b]).sum::<f64>());
        let norm = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        if norm <= 1e-12 {
            leaf(next, group);
            return;
        }
        axis = v.map(|x| x / norm);
    }
    let var = (0..3)
        .map(|a| (0..3).map(|b| axis[a] * cov[a][b] * axis[b]).sum::<f64>())
        .sum::<f64>()
        / nf;
    let sd = var.max(0.0).sqrt();
    let mut c = [
        [0, 1, 2].map(|k| mean[k] - sd * axis[k]),
        [0, 1, 2].map(|k| mean[k] + sd * axis[k]),
    ];
    let d2 = |i: usize, m: &[f64; 3]| {
        (0..3)
            .map(|k| (f64::from(lab[i][k]) - m[k]).powi(2))
            .sum::<f64>()
    };
    let mut side = vec![false; px.len()];
    for _ in 0..ITERATIONS {
        let mut sum = [[0.0f64; 3]; 2];
        let mut cnt = [0.0f64; 2];
        for (s, &i) in side.iter_mut().zip(px) {
            *s = d2(i, &c[1]) < d2(i, &c[0]);
            let g = usize::from(*s);
            cnt[g] += 1.0;
            for k in 0..3 {
                sum[g][k] += f64::from(lab[i][k]);
            }
        }
        if cnt[0] == 0.0 || cnt[1] == 0.0 {
            leaf(next, group);
            return;
        }
        c = [0, 1].map(|g| sum[g].map(|v| v / cnt[g]));
    }
    let (a, b): (Vec<usize>, Vec<usize>) = {
        let mut a = Vec::new();
        let mut b = Vec::new();
        for (&s, &i) in side.iter().zip(px) {
            if s { b.push(i) } else { a.push(i) }
        }
        (a, b)
    };
    if a.len() < min_area || b.len() < min_area {
        leaf(next, group);
        return;
    }
    let (ma, sa) = stats(&a, lab);
    let (mb, sb) = stats(&b, lab);
    let dist = (0..3).map(|k| (ma[k] - mb[k]).powi(2)).sum::<f64>().sqrt();
    // Pooled RMS standard deviation over the three channels.
    let spread = ((sa + sb) / (3.0 * nf)).sqrt();
    if dist < min_de
        || dist > ctx.max_de
        || dist < SEPARATION * spread
        || !clean_cut(ctx, &a, &b, ma, mb)
    {
        leaf(next, group);
        return;
    }
    bisect(ctx, &a, depth + 1, next, group);
    bisect(ctx, &b, depth + 1, next, group);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn painting(w: usize, h: usize, f: impl Fn(usize, usize) -> [f32; 3]) -> Image {
        let v = (0..w * h).flat_map(|i| f(i % w, i / w)).collect();
        Image::from_vec(w, h, 3, v).unwrap()
    }

    #[test]
    fn two_flat_near_paints_in_one_region_are_split_along_their_boundary() {
        // Two paints about 4 ΔE apart, in one region.
        let p = painting(32, 16, |x, _| {
            if x < 16 {
                [0.40, 0.30, 0.10]
            } else {
                [0.44, 0.33, 0.11]
            }
        });
        let (out, cut) = split_by_paint(&p, &vec![1; 32 * 16], 2.0, 10.0, 16);
        assert_eq!(out.iter().copied().max(), Some(2));
        for y in 0..16 {
            assert!(out[y * 32..y * 32 + 15].iter().all(|&l| l == out[y * 32]));
            assert!(
                out[y * 32 + 17..y * 32 + 32]
                    .iter()
                    .all(|&l| l == out[y * 32 + 31])
            );
            assert_ne!(out[y * 32], out[y * 32 + 31]);
        }
        assert!(cut.iter().any(|&c| c) && cut.iter().filter(|&&c| c).count() < 32 * 16 / 4);
    }

    #[test]
    fn a_gradient_or_noise_is_not_split() {
        // A smooth ramp over 10 ΔE: no two groups.
        let ramp = painting(64, 16, |x, _| {
            let t = x as f32 / 63.0;
            [0.30 + 0.1 * t, 0.25 + 0.08 * t, 0.1]
        });
        let (out, _) = split_by_paint(&ramp, &vec![1; 64 * 16], 2.0, 10.0, 16);
        assert!(out.iter().all(|&l| l == 1));
        // Too near to split at this min_de.
        let p = painting(32, 16, |x, _| {
            if x < 16 {
                [0.40, 0.30, 0.10]
            } else {
                [0.41, 0.305, 0.10]
            }
        });
        let (out, cut) = split_by_paint(&p, &vec![1; 32 * 16], 2.0, 10.0, 16);
        assert!(out.iter().all(|&l| l == 1) && !cut.contains(&true));
    }

    #[test]
    fn off_and_background_are_left_alone() {
        let p = painting(8, 8, |x, _| if x < 4 { [0.0; 3] } else { [1.0; 3] });
        let labels: Vec<u32> = (0..64).map(|i| u32::from(i % 8 >= 2)).collect();
        assert_eq!(split_by_paint(&p, &labels, 0.0, 10.0, 4).0, labels);
        let (out, _) = split_by_paint(&p, &labels, 2.0, 10.0, 4);
        assert!((0..64).all(|i| (out[i] == 0) == (labels[i] == 0)));
    }
}
