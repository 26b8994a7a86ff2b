//! Pieces of one stroke that a stroke of another paint, crossing over it, cut apart.
//!
//! The boundaries between touching strokes of one paint are invisible in that paint's layer
//! (its opacity is flat across them), and an edge map — the thesis's coherent lines (Eq. 4.7)
//! or the DStroke edge net's map (§5.2) — is what marks them; Eq. 4.10 sets its pixels to the
//! layer's minimum, so a line closing off part of a layer splits it. But an edge map also draws
//! the outline of every stroke, and where a stroke of *another* paint crosses one of this layer
//! on top (transparent ink over ink, a dab over a longer stroke), its outline cuts this layer's
//! stroke into a piece on either side of it and one under it. [`join_crossed`] finds those cuts
//! and joins the pieces on either side again:
//!
//! * the cut is a **colour edge**: more than [`CUT_SHARE`] of the boundary between the pieces
//!   lies on a colour step of the painting ([`step_across`] above `step`). Between two strokes
//!   of one paint the same paint shows on both sides of the line, at another paint's outline
//!   it does not;
//! * the pieces show **one paint**: their mean sRGB colours are within `colour`;
//! * they **continue each other** through the cut: within `radius` of the junction each is
//!   elongated (its axes' ratio at least [`MIN_ELONGATION`]) and its axis, and the line between
//!   their centroids there, turn by at most `angle` (a stroke goes on through a crossing; two
//!   strokes of one paint that both touch a third do not line up).
//!
//! The pieces may meet directly (the part under the crossing stroke went to one of them) or
//! across one piece between them (the part under the crossing stroke, of mixed colour); that
//! piece is left as it is. Measured on `relievo bench-strokes` (README): with the edge net's
//! lines, the distinct-colour calligraphy, whose strokes cross strokes of other colours, loses
//! mIoU / F1@0.5 0.869 / 0.798 → 0.839 / 0.750 (40 samples) without the join and is at
//! 0.870 / 0.808 with it, while the painted sets keep what the lines gave them (within 0.004).

use crate::shape::{Moments, major_axis};
use relievo_nodes_image::srgb::oetf;
use relievo_types::Image;
use std::collections::BTreeMap;

/// A cut is a colour edge when more than this share of its boundary pixels are on a colour step.
pub const CUT_SHARE: f64 = 0.5;

/// Near the cut, each piece's axes have at least this ratio (a blob has no direction).
pub const MIN_ELONGATION: f64 = 1.5;

/// How far to each side of a pixel the colours are compared ([`step_across`]), as a fraction
/// of the painting's longer side (at least one pixel): past an edge's own width, 2 px at 256.
pub const STEP_REACH: f64 = 0.008;

/// Parameters of [`join_crossed`], in pixels and sRGB units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JoinParams {
    /// A boundary pixel is on a colour step when [`step_across`] exceeds this.
    pub step: f32,
    /// Two pieces show one paint when their mean sRGB colours differ by at most this.
    pub colour: f32,
    /// The most the pieces' axes and the line between them may turn at the cut, degrees.
    pub angle: f32,
    /// Radius of the neighbourhood of the cut the pieces' axes are read in, pixels.
    pub radius: usize,
    /// [`step_across`]'s distance, pixels.
    pub reach: usize,
}

/// The painting's colours, sRGB-encoded (each channel in `[0, 1]`; grey repeated).
#[must_use]
pub fn srgb_colours(painting: &Image) -> Vec<[f32; 3]> {
    let pc = painting.channels().max(1);
    painting
        .as_slice()
        .chunks_exact(pc)
        .map(|px| {
            let c = |i: usize| {
                let v = px[i.min(pc - 1)];
                oetf(if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) })
            };
            if pc >= 3 {
                [c(0), c(1), c(2)]
            } else {
                [c(0); 3]
            }
        })
        .collect()
}

/// The colour step across pixel `q` of a `w × h` image: the largest Euclidean distance between
/// the colours `d` pixels away on its two sides, along the two axes and the two diagonals
/// (directions that leave the image are skipped; 0 when all do).
#[must_use]
pub fn step_across(colour: &[[f32; 3]], w: usize, h: usize, q: usize, d: usize) -> f32 {
    let (x, y) = ((q % w) as isize, (q / w) as isize);
    let (wi, hi, d) = (w as isize, h as isize, d as isize);
    let at = |x: isize, y: isize| -> Option<[f32; 3]> {
        (x >= 0 && y >= 0 && x < wi && y < hi).then(|| colour[(y * wi + x) as usize])
    };
    [(1, 0), (0, 1), (1, 1), (1, -1)]
        .into_iter()
        .filter_map(|(ux, uy)| {
            let a = at(x + d * ux, y + d * uy)?;
            let b = at(x - d * ux, y - d * uy)?;
            Some((0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f32>())
        })
        .fold(0.0f32, f32::max)
        .sqrt()
}

/// Centroid, unit major axis and elongation (ratio of the axes, `√(λ₁/λ₂)`) of a point set.
fn moments(pts: &[[f64; 2]]) -> ([f64; 2], [f64; 2], f64) {
    let mut m = Moments::default();
    for v in pts {
        m.add(v[0], v[1]);
    }
    let (angle, l1, l2) = major_axis(m.central());
    let n = m.n.max(1.0);
    let t = angle.to_radians();
    (
        [m.sx / n, m.sy / n],
        [t.cos(), t.sin()],
        (l1 / l2.max(1e-9)).sqrt(),
    )
}

/// Joins the pieces of one layer's strokes that a crossing stroke of another paint cut apart
/// (module documentation). `pieces` are the layer's strokes as pixel sets (sorted row-major
/// indices into a `w × h` image, disjoint), `colours` the painting's [`srgb_colours`]. Returns
/// each piece's group: the smallest index of the pieces joined with it (its own when none).
#[must_use]
pub fn join_crossed(
    pieces: &[&[u32]],
    w: usize,
    h: usize,
    colours: &[[f32; 3]],
    p: &JoinParams,
) -> Vec<usize> {
    let n = w * h;
    const NONE: u32 = u32::MAX;
    let mut label = vec![NONE; n];
    let mut mean = vec![[0.0f64; 3]; pieces.len()];
    for (k, s) in pieces.iter().enumerate() {
        for &q in s.iter().filter(|&&q| (q as usize) < n) {
            label[q as usize] = k as u32;
            for (m, &c) in mean[k].iter_mut().zip(&colours[q as usize]) {
                *m += f64::from(c);
            }
        }
        let c = s.len().max(1) as f64;
        for v in &mut mean[k] {
            *v /= c;
        }
    }
    let stepped = |q: usize| step_across(colours, w, h, q, p.reach) > p.step;
    // Per touching pair (a < b): boundary length, its stepped part, the sum of its midpoints.
    let mut pairs: BTreeMap<(u32, u32), (u32, u32, f64, f64)> = BTreeMap::new();
    for y in 0..h {
        for x in 0..w {
            let q = y * w + x;
            let a = label[q];
            if a == NONE {
                continue;
            }
            for nb in [(x + 1 < w).then(|| q + 1), (y + 1 < h).then(|| q + w)]
                .into_iter()
                .flatten()
            {
                let b = label[nb];
                if b == NONE || b == a {
                    continue;
                }
                let e = pairs
                    .entry((a.min(b), a.max(b)))
                    .or_insert((0, 0, 0.0, 0.0));
                e.0 += 1;
                e.1 += u32::from(stepped(q) || stepped(nb));
                e.2 += (x + nb % w) as f64 / 2.0;
                e.3 += (y + nb / w) as f64 / 2.0;
            }
        }
    }
    let one_paint = |a: usize, b: usize| {
        let d2: f64 = mean[a]
            .iter()
            .zip(&mean[b])
            .map(|(x, y)| (x - y).powi(2))
            .sum();
        d2.sqrt() <= f64::from(p.colour)
    };
    let r2 = (p.radius * p.radius) as f64;
    let near = |k: usize, j: [f64; 2]| -> Option<([f64; 2], [f64; 2], f64)> {
        let pts: Vec<[f64; 2]> = pieces[k]
            .iter()
            .map(|&q| [(q as usize % w) as f64, (q as usize / w) as f64])
            .filter(|c| (c[0] - j[0]).powi(2) + (c[1] - j[1]).powi(2) <= r2)
            .collect();
        (pts.len() >= 8).then(|| moments(&pts))
    };
    let cos = f64::from(p.angle).to_radians().cos();
    let continues = |a: usize, b: usize, j: [f64; 2]| -> bool {
        let (Some((ca, ua, ea)), Some((cb, ub, eb))) = (near(a, j), near(b, j)) else {
            return false;
        };
        let (dx, dy) = (cb[0] - ca[0], cb[1] - ca[1]);
        let l = (dx * dx + dy * dy).sqrt();
        l > 1e-9
            && ea >= MIN_ELONGATION
            && eb >= MIN_ELONGATION
            && (ua[0] * dx + ua[1] * dy).abs() / l >= cos
            && (ub[0] * dx + ub[1] * dy).abs() / l >= cos
    };
    // Colour-edge cuts: each piece's neighbours across one, with the junction.
    let mut across: Vec<Vec<(usize, [f64; 2])>> = vec![Vec::new(); pieces.len()];
    let mut joins: Vec<(usize, usize)> = Vec::new();
    for (&(a, b), &(len, on, sx, sy)) in &pairs {
        if f64::from(on) <= CUT_SHARE * f64::from(len) {
            continue;
        }
        let (a, b) = (a as usize, b as usize);
        let j = [sx / f64::from(len), sy / f64::from(len)];
        across[a].push((b, j));
        across[b].push((a, j));
        if one_paint(a, b) && continues(a, b, j) {
            joins.push((a, b));
        }
    }
    // Across one piece between them (the part under the crossing stroke): the junction is
    // midway between the two cuts.
    for nbs in &across {
        for (i, &(x, jx)) in nbs.iter().enumerate() {
            for &(y, jy) in &nbs[i + 1..] {
                let j = [(jx[0] + jy[0]) / 2.0, (jx[1] + jy[1]) / 2.0];
                if one_paint(x, y) && continues(x, y, j) {
                    joins.push((x, y));
                }
            }
        }
    }
    let mut parent: Vec<usize> = (0..pieces.len()).collect();
    fn root(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    for (a, b) in joins {
        let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
        parent[ra.max(rb)] = ra.min(rb);
    }
    (0..pieces.len()).map(|i| root(&mut parent, i)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const W: usize = 96;

    /// A painting of paper with `rects` painted in their colours, in order (later on top),
    /// and the pixel sets of given rectangles.
    fn paint(rects: &[([usize; 4], [f32; 3])]) -> Image {
        let mut data = vec![0.9f32; W * W * 3];
        for &([x0, y0, x1, y1], c) in rects {
            for y in y0..y1 {
                for x in x0..x1 {
                    data[(y * W + x) * 3..(y * W + x) * 3 + 3].copy_from_slice(&c);
                }
            }
        }
        Image::from_vec(W, W, 3, data).unwrap()
    }

    fn rect([x0, y0, x1, y1]: [usize; 4]) -> Vec<u32> {
        let mut v: Vec<u32> = (y0..y1)
            .flat_map(|y| (x0..x1).map(move |x| (y * W + x) as u32))
            .collect();
        v.sort_unstable();
        v
    }

    fn params() -> JoinParams {
        JoinParams {
            step: 0.1,
            colour: 0.1,
            angle: 20.0,
            radius: 24,
            reach: 2,
        }
    }

    const RED: [f32; 3] = [0.6, 0.05, 0.05];
    const BLUE: [f32; 3] = [0.05, 0.05, 0.6];

    #[test]
    fn a_stroke_crossed_by_another_paint_is_joined_across_it() {
        // A horizontal red bar crossed by a vertical blue one on top: the red layer's pieces
        // left and right of the blue bar, and the part under it.
        let img = paint(&[([10, 40, 86, 48], RED), ([44, 10, 52, 86], BLUE)]);
        let (left, under, right) = (
            rect([10, 40, 44, 48]),
            rect([44, 40, 52, 48]),
            rect([52, 40, 86, 48]),
        );
        let g = join_crossed(
            &[&left, &under, &right],
            W,
            W,
            &srgb_colours(&img),
            &params(),
        );
        assert_eq!(g[0], g[2], "the two sides of the crossing are one stroke");
        assert_ne!(
            g[1], g[0],
            "the part under the crossing stroke is left as it is"
        );
        // Meeting directly (the part under the crossing stroke taken by the left piece, whose
        // mean colour it moves by 0.15).
        let left_under = rect([10, 40, 52, 48]);
        let p = JoinParams {
            colour: 0.2,
            ..params()
        };
        let g = join_crossed(&[&left_under, &right], W, W, &srgb_colours(&img), &p);
        assert_eq!(g, vec![0, 0]);
        let g = join_crossed(&[&left_under, &right], W, W, &srgb_colours(&img), &params());
        assert_eq!(
            g,
            vec![0, 1],
            "a colour 0.15 away is another paint at `colour` 0.1"
        );
    }

    #[test]
    fn two_strokes_of_one_paint_meeting_without_a_colour_edge_stay_apart() {
        // Two red bars end to end, nothing between them: the painting shows red on both
        // sides of the cut, so the cut is a boundary between two strokes of one paint.
        let img = paint(&[([10, 40, 86, 48], RED)]);
        let (a, b) = (rect([10, 40, 48, 48]), rect([48, 40, 86, 48]));
        let g = join_crossed(&[&a, &b], W, W, &srgb_colours(&img), &params());
        assert_eq!(g, vec![0, 1]);
    }

    #[test]
    fn pieces_that_do_not_line_up_or_differ_in_colour_stay_apart() {
        // A red bar going right and a red bar going down from the blue square between them.
        let img = paint(&[
            ([10, 40, 44, 48], RED),
            ([44, 40, 52, 48], BLUE),
            ([44, 48, 52, 86], RED),
        ]);
        let (a, m, b) = (
            rect([10, 40, 44, 48]),
            rect([44, 40, 52, 48]),
            rect([44, 48, 52, 86]),
        );
        let g = join_crossed(&[&a, &m, &b], W, W, &srgb_colours(&img), &params());
        assert_ne!(g[0], g[2], "a turn of 90° is no continuation");
        // In line, but one side is a different (darker) red.
        let dark = [0.3, 0.02, 0.02];
        let img = paint(&[
            ([10, 40, 44, 48], RED),
            ([44, 40, 52, 48], BLUE),
            ([52, 40, 86, 48], dark),
        ]);
        let (a, m, b) = (
            rect([10, 40, 44, 48]),
            rect([44, 40, 52, 48]),
            rect([52, 40, 86, 48]),
        );
        let g = join_crossed(&[&a, &m, &b], W, W, &srgb_colours(&img), &params());
        assert_ne!(g[0], g[2], "two paints are two strokes");
    }

    #[test]
    fn step_across_reads_the_larger_side_difference() {
        let img = paint(&[([0, 0, 48, 96], RED)]);
        let c = srgb_colours(&img);
        // On the red/paper edge: a step; inside the red: none; at the border: no panic.
        assert!(step_across(&c, W, W, 40 * W + 48, 2) > 0.3);
        assert!(step_across(&c, W, W, 40 * W + 20, 2) < 1e-6);
        let _ = step_across(&c, W, W, 0, 2);
        let _ = step_across(&c, W, W, W * W - 1, 200);
    }
}
