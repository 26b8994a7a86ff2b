//! Palettes of fewer than four colours for colour sets that are *nearly* flat.
//!
//! A painting in one ink on paper has two colours, but its pixels (paper mottling, ink jitter,
//! noise) fill a thin 3-D cloud around the segment between them, so their convex hull is a
//! polytope and hull simplification stops at a tetrahedron: two of its four colours stand for
//! noise, and the ink's opacity is shared out among three layers. [`flat_candidates`] fits the
//! lower-dimensional palettes by principal axes — one colour (the mean), two (the extremes of
//! the colours along the first axis) and the polygons of the colours projected on the plane of
//! the first two axes, simplified down to a triangle — so that `Auto` can choose them when they
//! leave the pixels as close as its threshold asks.

use crate::colors::ColorSet;
use crate::geom::{V3, add, dot, scale, sub};
use crate::hull::Hull;
use std::ops::ControlFlow;

/// Pixel-weighted mean and principal axes (unit, by decreasing variance) of a colour set.
fn principal_axes(colors: &ColorSet) -> (V3, [V3; 3]) {
    let total: f64 = colors
        .counts
        .iter()
        .map(|&n| f64::from(n))
        .sum::<f64>()
        .max(1.0);
    let mut mean = [0.0; 3];
    for (p, &n) in colors.colors.iter().zip(&colors.counts) {
        mean = add(mean, scale(*p, f64::from(n) / total));
    }
    let mut cov = [[0.0f64; 3]; 3];
    for (p, &n) in colors.colors.iter().zip(&colors.counts) {
        let d = sub(*p, mean);
        let w = f64::from(n) / total;
        for i in 0..3 {
            for j in 0..3 {
                cov[i][j] += w * d[i] * d[j];
            }
        }
    }
    (mean, eigenvectors(cov))
}

/// Eigenvectors of a symmetric 3×3 matrix by cyclic Jacobi rotations, ordered by decreasing
/// eigenvalue.
fn eigenvectors(mut a: [[f64; 3]; 3]) -> [V3; 3] {
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _ in 0..64 {
        let off = a[0][1].abs() + a[0][2].abs() + a[1][2].abs();
        if off <= 1e-30 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q].abs() <= 1e-300 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            // A ← Jᵀ A J, V ← V J.
            for row in &mut a {
                let (akp, akq) = (row[p], row[q]);
                row[p] = c * akp - s * akq;
                row[q] = s * akp + c * akq;
            }
            let (rp, rq) = (a[p], a[q]);
            for k in 0..3 {
                a[p][k] = c * rp[k] - s * rq[k];
                a[q][k] = s * rp[k] + c * rq[k];
            }
            for row in &mut v {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&i, &j| a[j][j].total_cmp(&a[i][i]).then(i.cmp(&j)));
    idx.map(|i| [v[0][i], v[1][i], v[2][i]])
}

/// The flat palettes of a colour set, fewest colours first: the mean colour; the segment
/// between the extremes along the first principal axis; and the convex polygon of the colours
/// projected on the plane of the first two axes with each of its simplifications down to a
/// triangle. Every candidate is a [`Hull`] of dimension below 3 (unclipped).
#[must_use]
pub fn flat_candidates(colors: &ColorSet) -> Vec<Hull> {
    let (mean, axes) = principal_axes(colors);
    let mut out = Vec::new();
    if let Ok(h) = Hull::from_points(&[mean]) {
        out.push(h);
    }
    // Segment: the extremes of the projections on the first axis.
    let t: Vec<f64> = colors
        .colors
        .iter()
        .map(|p| dot(sub(*p, mean), axes[0]))
        .collect();
    let (lo, hi) = t
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    if hi > lo
        && let Ok(h) =
            Hull::from_points(&[add(mean, scale(axes[0], lo)), add(mean, scale(axes[0], hi))])
        && h.dimension() == 1
    {
        out.push(h);
    }
    // Polygon: the projections on the plane of the first two axes.
    let projected: Vec<V3> = colors
        .colors
        .iter()
        .map(|p| {
            let d = sub(*p, mean);
            add(
                mean,
                add(
                    scale(axes[0], dot(d, axes[0])),
                    scale(axes[1], dot(d, axes[1])),
                ),
            )
        })
        .collect();
    if let Ok(poly) = Hull::from_points(&projected)
        && poly.dimension() == 2
    {
        let mut chain = vec![poly.clone()];
        crate::simplify::simplify(&poly, 3, crate::Objective::Distance, |h| {
            chain.push(h.clone());
            ControlFlow::Continue(())
        });
        chain.sort_by_key(|h| h.vertices().len());
        out.extend(chain);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_of_a_line_of_colours() {
        // Colours along (1, 1, 0)/√2 with a little spread along z.
        let colors = ColorSet {
            colors: (0..20)
                .map(|i| {
                    let t = f64::from(i) / 19.0;
                    [0.1 + 0.8 * t, 0.1 + 0.8 * t, 0.5 + 0.01 * f64::from(i % 2)]
                })
                .collect(),
            counts: vec![1; 20],
        };
        let (_, axes) = principal_axes(&colors);
        let s = std::f64::consts::FRAC_1_SQRT_2;
        // The z ripple (i % 2) correlates a little with t over 20 colours, so the exact axis
        // leans by ~1e-3 out of the plane: cos of the angle within 1e-5 of 1.
        assert!(
            (dot(axes[0], [s, s, 0.0]).abs() - 1.0).abs() < 1e-5,
            "{axes:?}"
        );
        let c = flat_candidates(&colors);
        assert_eq!(c[0].vertices().len(), 1);
        assert_eq!(c[1].vertices().len(), 2);
        // The segment runs from the darkest to the lightest colour (projected).
        let mut ends: Vec<f64> = c[1].vertices().iter().map(|v| v[0]).collect();
        ends.sort_by(f64::total_cmp);
        assert!(
            (ends[0] - 0.1).abs() < 1e-3 && (ends[1] - 0.9).abs() < 1e-3,
            "{ends:?}"
        );
    }

    #[test]
    fn eigenvectors_are_orthonormal() {
        let v = eigenvectors([[2.0, 0.5, 0.1], [0.5, 1.0, 0.3], [0.1, 0.3, 0.5]]);
        for i in 0..3 {
            for j in 0..3 {
                let d = dot(v[i], v[j]);
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((d - want).abs() < 1e-9);
            }
        }
    }
}
