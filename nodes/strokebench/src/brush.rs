//! The calligraphy brush model: one stroke's soft opacity from its outline and median.
//!
//! Each pixel near the outline gets two stroke coordinates from the median (centre line): `a`,
//! the arc length of its nearest median point (so `t = a / L ∈ [0, 1]` along the stroke), and
//! `s`, its signed distance across. In units of the stroke's mean width `W` (outline area over
//! median length), they drive four effects of a real ink brush:
//!
//! - **ragged fibrous edges**: the outline's signed distance is perturbed by noise stretched
//!   along the stroke (fibres, ±[`InkBrush::raggedness`]·`W`) plus sub-pixel jitter, then
//!   anti-aliased over about one pixel;
//! - **bristle streaks**: a streak pattern (noise 25 times finer across than along) lowers the
//!   opacity by up to [`InkBrush::bristles`];
//! - **flying white** (dry brush): towards the stroke's end, where the brush runs dry, the
//!   streaks whose level is below a dryness that rises along the stroke open into gaps;
//! - **opacity along the stroke**: a smooth curve through random knots around the stroke's
//!   base opacity ([`InkBrush::base_opacity`] ± [`InkBrush::opacity_swing`]), within
//!   [`InkBrush::opacity`] (0.6–1.0).
//!
//! All texture is in units of `W`, so the same stroke rendered at twice the size looks the
//! same, only sharper.

use crate::noise::Noise;
use crate::rng::Rng;

/// Parameters of the brush model (defaults as used by the benchmark).
#[derive(Clone, Debug, PartialEq)]
pub struct InkBrush {
    /// Opacity along the stroke stays in `[min, max]`.
    pub opacity: [f32; 2],
    /// A stroke's base opacity is drawn uniformly in `[min, max]`…
    pub base_opacity: [f32; 2],
    /// … and its knots deviate from it by up to this (then clamped to [`InkBrush::opacity`]).
    pub opacity_swing: f32,
    /// Number of opacity knots along the stroke.
    pub knots: usize,
    /// Bristle streaks lower the opacity by up to this share.
    pub bristles: f32,
    /// Edge fibres move the outline by up to this share of the stroke width.
    pub raggedness: f32,
    /// Share of strokes that run dry towards their end (flying white).
    pub dry_share: f32,
    /// Dryness reached at the end of a dry stroke: a range to draw from (share of streak
    /// levels that open into gaps).
    pub dryness: [f32; 2],
    /// Where along a dry stroke (`t`) the gaps start to open: a range to draw from.
    pub dry_from: [f32; 2],
    /// Opacity left in a dry gap.
    pub gap_opacity: f32,
}

impl Default for InkBrush {
    fn default() -> Self {
        InkBrush {
            opacity: [0.6, 1.0],
            base_opacity: [0.7, 1.0],
            opacity_swing: 0.12,
            knots: 4,
            bristles: 0.12,
            raggedness: 0.06,
            dry_share: 0.7,
            dryness: [0.25, 0.7],
            dry_from: [0.45, 0.75],
            gap_opacity: 0.08,
        }
    }
}

/// A stroke's opacity on a pixel buffer: pixel `(0, 0)` of `alpha` (row-major, `width`
/// wide) is painting pixel `origin`.
#[derive(Clone, Debug, PartialEq)]
pub struct AlphaPatch {
    /// Painting pixel of the buffer's first pixel.
    pub origin: [usize; 2],
    /// Buffer width.
    pub width: usize,
    /// Opacities in `[0, 1]`.
    pub alpha: Vec<f32>,
}

fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Signed distance (positive inside, even-odd rule) from `p` to the rings.
fn signed_distance(rings: &[Vec<[f32; 2]>], p: [f32; 2]) -> f32 {
    let mut inside = false;
    let mut d2 = f32::INFINITY;
    for ring in rings {
        let n = ring.len();
        for i in 0..n {
            let a = ring[i];
            let b = ring[(i + 1) % n];
            if (a[1] > p[1]) != (b[1] > p[1]) {
                let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
                if p[0] < x {
                    inside = !inside;
                }
            }
            let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
            let len2 = ex * ex + ey * ey;
            let t = if len2 > 0.0 {
                (((p[0] - a[0]) * ex + (p[1] - a[1]) * ey) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (dx, dy) = (p[0] - a[0] - t * ex, p[1] - a[1] - t * ey);
            d2 = d2.min(dx * dx + dy * dy);
        }
    }
    if inside { d2.sqrt() } else { -d2.sqrt() }
}

/// Arc length along the polyline of its nearest point to `p` (projections beyond the two
/// ends extend the end segments) and the signed distance across (left of the direction of
/// travel positive).
fn stroke_coords(median: &[[f32; 2]], cum: &[f32], p: [f32; 2]) -> (f32, f32) {
    let mut best = (f32::INFINITY, 0.0f32, 0.0f32);
    let last = median.len() - 2;
    for i in 0..=last {
        let (a, b) = (median[i], median[i + 1]);
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let len = (ex * ex + ey * ey).sqrt().max(1e-6);
        let (ux, uy) = (ex / len, ey / len);
        let mut t = (p[0] - a[0]) * ux + (p[1] - a[1]) * uy;
        let lo = if i == 0 { f32::NEG_INFINITY } else { 0.0 };
        let hi = if i == last { f32::INFINITY } else { len };
        t = t.clamp(lo, hi);
        let (qx, qy) = (a[0] + t * ux, a[1] + t * uy);
        let d2 = (p[0] - qx).powi(2) + (p[1] - qy).powi(2);
        if d2 < best.0 {
            let across = (p[0] - a[0]) * -uy + (p[1] - a[1]) * ux;
            best = (d2, cum[i] + t, across);
        }
    }
    (best.1, best.2)
}

fn ring_area(ring: &[[f32; 2]]) -> f32 {
    let n = ring.len();
    (0..n)
        .map(|i| {
            let (a, b) = (ring[i], ring[(i + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f32>()
        .abs()
        * 0.5
}

/// Renders one calligraphy stroke: its soft opacity over the outline's box (plus a margin),
/// clipped to the `w`×`h` painting. `outline` (closed rings) and `median` are in painting
/// pixels; `seed` fixes the stroke's texture. `None` when the stroke lies outside the
/// painting or its median has fewer than two points.
#[must_use]
pub fn ink_stroke(
    outline: &[Vec<[f32; 2]>],
    median: &[[f32; 2]],
    brush: &InkBrush,
    seed: u64,
    w: usize,
    h: usize,
) -> Option<AlphaPatch> {
    if median.len() < 2 || outline.iter().all(|r| r.len() < 3) {
        return None;
    }
    let mut cum = vec![0.0f32];
    for p in median.windows(2) {
        let d = ((p[1][0] - p[0][0]).powi(2) + (p[1][1] - p[0][1]).powi(2)).sqrt();
        cum.push(cum.last().copied().unwrap_or(0.0) + d);
    }
    let length = cum.last().copied().unwrap_or(0.0).max(1.0);
    let area: f32 = outline.iter().map(|r| ring_area(r)).sum();
    let width = (area / length).clamp(1.0, length);

    let mut rng = Rng::new(seed);
    let base = rng.uniform(brush.base_opacity[0], brush.base_opacity[1]);
    let knots: Vec<f32> = (0..brush.knots.max(2))
        .map(|_| {
            (base + rng.uniform(-brush.opacity_swing, brush.opacity_swing))
                .clamp(brush.opacity[0], brush.opacity[1])
        })
        .collect();
    let dry = rng.chance(brush.dry_share);
    let dryness = if dry {
        rng.uniform(brush.dryness[0], brush.dryness[1])
    } else {
        0.0
    };
    let dry_from = rng.uniform(brush.dry_from[0], brush.dry_from[1]);
    let fibres = Noise::new(rng.next_u64());
    let jitter = Noise::new(rng.next_u64());
    let streaks = Noise::new(rng.next_u64());
    let gaps = Noise::new(rng.next_u64());

    let opacity_at = |t: f32| {
        let x = t.clamp(0.0, 1.0) * (knots.len() - 1) as f32;
        let i = (x.floor() as usize).min(knots.len() - 2);
        let f = x - i as f32;
        let f = f * f * (3.0 - 2.0 * f);
        knots[i] + (knots[i + 1] - knots[i]) * f
    };

    // Box: the outline's, grown by the largest edge displacement.
    let margin = brush.raggedness * width + 2.0;
    let (mut x0, mut y0, mut x1, mut y1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
    for p in outline.iter().flatten() {
        (x0, y0, x1, y1) = (x0.min(p[0]), y0.min(p[1]), x1.max(p[0]), y1.max(p[1]));
    }
    let bx0 = (x0 - margin).floor().max(0.0) as usize;
    let by0 = (y0 - margin).floor().max(0.0) as usize;
    let bx1 = ((x1 + margin).ceil().max(0.0) as usize).min(w);
    let by1 = ((y1 + margin).ceil().max(0.0) as usize).min(h);
    if bx0 >= bx1 || by0 >= by1 {
        return None;
    }
    let bw = bx1 - bx0;
    let mut alpha = vec![0.0f32; bw * (by1 - by0)];
    for y in by0..by1 {
        for x in bx0..bx1 {
            let p = [x as f32 + 0.5, y as f32 + 0.5];
            let sd = signed_distance(outline, p);
            if sd < -margin {
                continue;
            }
            let (a, s) = stroke_coords(median, &cum, p);
            let (au, su) = (a / width, s / width);
            let t = a / length;
            // Ragged fibrous edge: fibres along the stroke plus pixel jitter.
            let fib = (fibres.fbm(au * 1.2, su * 30.0, 2) - 0.5) * 2.0;
            let jit = (jitter.at(p[0] * 0.8, p[1] * 0.8) - 0.5) * 2.0;
            let edge = smoothstep(-0.7, 0.7, sd + brush.raggedness * width * fib + 0.6 * jit);
            if edge <= 0.0 {
                continue;
            }
            // Bristle streaks.
            let streak = streaks.fbm(au * 0.8, su * 20.0, 2);
            let bristle = 1.0 - brush.bristles * streak * streak;
            // Flying white: gaps open along the dry end.
            let level = dryness * smoothstep(dry_from, 1.0, t);
            let g = gaps.fbm(au * 0.35, su * 9.0, 2);
            let open = 1.0 - smoothstep(level - 0.05, level + 0.05, g);
            let dry_factor = 1.0 - (1.0 - brush.gap_opacity) * if level > 0.0 { open } else { 0.0 };
            let v = edge * opacity_at(t) * bristle * dry_factor;
            alpha[(y - by0) * bw + (x - bx0)] = v.clamp(0.0, 1.0);
        }
    }
    Some(AlphaPatch {
        origin: [bx0, by0],
        width: bw,
        alpha,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bar() -> (Vec<Vec<[f32; 2]>>, Vec<[f32; 2]>) {
        // A horizontal bar 80 px long, 12 px thick.
        let outline = vec![vec![[10.0, 20.0], [90.0, 20.0], [90.0, 32.0], [10.0, 32.0]]];
        let median = vec![[12.0, 26.0], [50.0, 26.0], [88.0, 26.0]];
        (outline, median)
    }

    #[test]
    fn a_bar_is_opaque_inside_empty_outside_and_streaky() {
        let (o, m) = bar();
        let p = ink_stroke(&o, &m, &InkBrush::default(), 1, 100, 50).unwrap();
        let at = |x: usize, y: usize| p.alpha[(y - p.origin[1]) * p.width + x - p.origin[0]];
        // Far outside: nothing; the middle of the bar's first half: ink of opacity ≥ 0.4.
        assert_eq!(at(p.origin[0], p.origin[1]), 0.0);
        for x in 15..45 {
            assert!(at(x, 26) > 0.4, "x={x}: {}", at(x, 26));
        }
        // Bristles: opacity varies across the stroke.
        let across: Vec<f32> = (22..31).map(|y| at(30, y)).collect();
        let (lo, hi) = across
            .iter()
            .fold((1.0f32, 0.0f32), |(l, h), &v| (l.min(v), h.max(v)));
        assert!(hi - lo > 0.02, "{across:?}");
        // Deterministic.
        assert_eq!(
            p,
            ink_stroke(&o, &m, &InkBrush::default(), 1, 100, 50).unwrap()
        );
        assert_ne!(
            p,
            ink_stroke(&o, &m, &InkBrush::default(), 2, 100, 50).unwrap()
        );
    }

    #[test]
    fn dry_strokes_open_gaps_towards_the_end() {
        let (o, m) = bar();
        let brush = InkBrush {
            dry_share: 1.0,
            dryness: [0.7, 0.7],
            dry_from: [0.4, 0.4],
            ..InkBrush::default()
        };
        let p = ink_stroke(&o, &m, &brush, 5, 100, 50).unwrap();
        let at = |x: usize, y: usize| p.alpha[(y - p.origin[1]) * p.width + x - p.origin[0]];
        let faint = |xs: std::ops::Range<usize>| {
            xs.flat_map(|x| (22..31).map(move |y| (x, y)))
                .filter(|&(x, y)| at(x, y) < 0.2)
                .count()
        };
        assert!(
            faint(75..88) > 3 * faint(15..28).max(1),
            "{} vs {}",
            faint(75..88),
            faint(15..28)
        );
    }

    #[test]
    fn outside_the_painting_is_none() {
        let (o, m) = bar();
        let shifted: Vec<Vec<[f32; 2]>> = o
            .iter()
            .map(|r| r.iter().map(|p| [p[0] + 500.0, p[1]]).collect())
            .collect();
        let ms: Vec<[f32; 2]> = m.iter().map(|p| [p[0] + 500.0, p[1]]).collect();
        assert!(ink_stroke(&shifted, &ms, &InkBrush::default(), 1, 100, 50).is_none());
        assert!(ink_stroke(&o, &m[..1], &InkBrush::default(), 1, 100, 50).is_none());
    }
}
