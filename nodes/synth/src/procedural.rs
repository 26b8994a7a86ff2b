//! Procedural stroke alpha maps, for variety beside the scanned ones: tapered flat and round
//! brushes along cubic Bézier paths, C and S strokes (the basic strokes of Rosemaling), and dry
//! brush with bristle gaps; pressure (width) and opacity vary along the path.
//!
//! A stroke is a path `P(t)`, `t ∈ [0, 1]` by arc length, a half-width `w(t)` and an opacity
//! `o(t)`. Each pixel finds its nearest path point, giving `t` and the signed distance `d`
//! across the stroke; its alpha is `edge(w(t) − |d|) · o(t) · bristles(d / w(t), t)`, with a
//! one-pixel anti-aliased edge. Bristles are a random 1-D profile across the stroke (streaks
//! along it); for dry brush the profile is thresholded by a level that rises along the path, so
//! gaps open as the paint runs out.

use ndarray::Array2;

use crate::library::{StrokeLibrary, StrokeTemplate};
use crate::rng::{Rng, stream};

/// The kinds of procedural stroke, made in turn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Flat,
    Round,
    C,
    S,
    Dry,
}

const KINDS: [Kind; 5] = [Kind::Flat, Kind::Round, Kind::C, Kind::S, Kind::Dry];

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::Flat => "flat",
            Kind::Round => "round",
            Kind::C => "c",
            Kind::S => "s",
            Kind::Dry => "dry",
        }
    }
}

/// Points of a cubic Bézier curve.
fn bezier(p: [[f32; 2]; 4], n: usize) -> Vec<[f32; 2]> {
    (0..=n)
        .map(|i| {
            let t = i as f32 / n as f32;
            let u = 1.0 - t;
            let (a, b, c, d) = (u * u * u, 3.0 * u * u * t, 3.0 * u * t * t, t * t * t);
            [
                a * p[0][0] + b * p[1][0] + c * p[2][0] + d * p[3][0],
                a * p[0][1] + b * p[1][1] + c * p[2][1] + d * p[3][1],
            ]
        })
        .collect()
}

fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The `i`-th procedural template of the library seeded by `seed`, longer side in `lo..=hi`.
pub(crate) fn template(seed: u64, i: usize, lo: usize, hi: usize) -> StrokeTemplate {
    let mut rng = Rng::derived(&[seed, stream::LIBRARY, i as u64]);
    let kind = KINDS[i % KINDS.len()];
    let side = lo + rng.below(hi - lo + 1);
    let alpha = render(kind, &mut rng, side);
    let name = format!("procedural/{}-{i:03}", kind.name());
    StrokeTemplate::new(name, alpha).unwrap_or_else(|_| {
        // Cannot happen (every path has a solid middle), but never fail: a plain dab.
        let mut a = Array2::zeros((3, 6));
        a.fill(1.0);
        StrokeTemplate::new(format!("procedural/dab-{i:03}"), a).expect("non-empty")
    })
}

/// Renders one stroke whose bounding box has longer side `side` pixels.
fn render(kind: Kind, rng: &mut Rng, side: usize) -> Array2<f32> {
    // Path in unit coordinates, roughly along x, length about 1.
    let path = match kind {
        Kind::Flat | Kind::Round | Kind::Dry => {
            let c1 = rng.uniform(-0.25, 0.25);
            let c2 = rng.uniform(-0.25, 0.25);
            bezier([[0.0, 0.0], [0.33, c1], [0.67, c2], [1.0, 0.0]], 48)
        }
        Kind::S => {
            let k = rng.uniform(0.25, 0.45) * if rng.chance(0.5) { 1.0 } else { -1.0 };
            bezier([[0.0, 0.0], [0.35, k], [0.65, -k], [1.0, 0.0]], 48)
        }
        Kind::C => {
            let span = rng.uniform(2.4, 3.8); // radians
            let start = -std::f32::consts::FRAC_PI_2 - span / 2.0;
            (0..=48)
                .map(|j| {
                    let a = start + span * j as f32 / 48.0;
                    [0.5 * a.cos(), 0.5 * a.sin()]
                })
                .collect()
        }
    };
    // Cumulative arc length → t.
    let mut cum = vec![0.0f32; path.len()];
    for j in 1..path.len() {
        let (dx, dy) = (path[j][0] - path[j - 1][0], path[j][1] - path[j - 1][1]);
        cum[j] = cum[j - 1] + (dx * dx + dy * dy).sqrt();
    }
    let total = cum[path.len() - 1].max(1e-6);
    let ts: Vec<f32> = cum.iter().map(|c| c / total).collect();

    // Half-width profile (pressure) relative to the path length, and opacity.
    let aspect = match kind {
        Kind::C | Kind::S => rng.uniform(4.0, 8.0),
        Kind::Round => rng.uniform(4.0, 9.0),
        Kind::Flat | Kind::Dry => rng.uniform(2.5, 6.0),
    };
    let half = 0.5 * total / aspect;
    let end_taper = rng.uniform(0.1, 0.35);
    let skew = rng.uniform(0.6, 1.6);
    let press = rng.uniform(0.0, 0.25);
    let press_freq = rng.uniform(0.5, 2.0);
    let press_phase = rng.angle();
    let width = move |t: f32| -> f32 {
        let shape = match kind {
            Kind::Flat | Kind::Dry => {
                let start = 0.7 + 0.3 * smoothstep(0.0, 0.08, t);
                let end = ((1.0 - t) / end_taper).clamp(0.0, 1.0).powf(0.6);
                start * end.max(0.15)
            }
            Kind::Round => (t.powf(1.0 / skew) * std::f32::consts::PI)
                .sin()
                .max(0.0)
                .powf(0.6),
            Kind::C | Kind::S => (t * std::f32::consts::PI).sin().max(0.0).powf(0.8),
        };
        let wobble = 1.0 + press * (std::f32::consts::TAU * press_freq * t + press_phase).sin();
        (half * shape * wobble).max(0.0)
    };
    let base = rng.uniform(0.8, 1.0);
    let fade = rng.uniform(0.0, 0.35);
    let opacity = move |t: f32| -> f32 { (base * (1.0 - fade * t * t)).clamp(0.0, 1.0) };

    // Bristle profile across the stroke.
    let nb = 8 + rng.below(20);
    let bristles: Vec<f32> = (0..nb).map(|_| rng.f32()).collect();
    let streak = match kind {
        Kind::Dry => 0.0,
        _ => rng.uniform(0.05, 0.3),
    };
    let dry_start = rng.uniform(0.1, 0.35);
    let dry_end = rng.uniform(0.5, 0.85);
    let profile = |v: f32| -> f32 {
        let x = ((v.clamp(-1.0, 1.0) + 1.0) * 0.5) * (nb - 1) as f32;
        let i = (x.floor() as usize).min(nb - 2);
        let f = x - i as f32;
        bristles[i] * (1.0 - f) + bristles[i + 1] * f
    };
    let bristle = |v: f32, t: f32| -> f32 {
        let b = profile(v);
        match kind {
            Kind::Dry => {
                let level = dry_start + (dry_end - dry_start) * t.powf(1.5);
                smoothstep(level - 0.12, level + 0.12, b)
            }
            _ => 1.0 - streak * (1.0 - b),
        }
    };

    // Fit the path and its width into `side` pixels (one pixel of margin each side).
    let (mut x0, mut y0, mut x1, mut y1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
    for (p, &t) in path.iter().zip(&ts) {
        let r = width(t);
        x0 = x0.min(p[0] - r);
        y0 = y0.min(p[1] - r);
        x1 = x1.max(p[0] + r);
        y1 = y1.max(p[1] + r);
    }
    let span = (x1 - x0).max(y1 - y0).max(1e-6);
    let scale = (side as f32 - 2.0).max(2.0) / span;
    let w = (((x1 - x0) * scale).ceil() as usize + 2).clamp(3, side.max(3));
    let h = (((y1 - y0) * scale).ceil() as usize + 2).clamp(3, side.max(3));
    let pts: Vec<[f32; 2]> = path
        .iter()
        .map(|p| [(p[0] - x0) * scale + 1.0, (p[1] - y0) * scale + 1.0])
        .collect();

    let mut alpha = Array2::<f32>::zeros((h, w));
    for ((y, x), out) in alpha.indexed_iter_mut() {
        let (px, py) = (x as f32 + 0.5, y as f32 + 0.5);
        let mut best = (f32::MAX, 0.0f32, 0.0f32); // (d², t, signed d)
        for j in 0..pts.len() - 1 {
            let (a, b) = (pts[j], pts[j + 1]);
            let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
            let len2 = (ex * ex + ey * ey).max(1e-12);
            let s = (((px - a[0]) * ex + (py - a[1]) * ey) / len2).clamp(0.0, 1.0);
            let (qx, qy) = (a[0] + s * ex, a[1] + s * ey);
            let d2 = (px - qx).powi(2) + (py - qy).powi(2);
            if d2 < best.0 {
                let side_sign = if ex * (py - a[1]) - ey * (px - a[0]) >= 0.0 {
                    1.0
                } else {
                    -1.0
                };
                best = (d2, ts[j] + s * (ts[j + 1] - ts[j]), side_sign * d2.sqrt());
            }
        }
        let (_, t, d) = best;
        let r = width(t) * scale;
        if r <= 0.0 {
            continue;
        }
        let edge = (r - d.abs() + 0.5).clamp(0.0, 1.0);
        if edge <= 0.0 {
            continue;
        }
        let v = d / r;
        let dome = match kind {
            Kind::Round => 1.0 - 0.25 * v * v,
            _ => 1.0,
        };
        *out = (edge * dome * opacity(t) * bristle(v, t)).clamp(0.0, 1.0);
    }
    alpha
}

impl StrokeLibrary {
    /// `count` procedural strokes, a deterministic function of `seed`: tapered flat and round
    /// brushes along curved (Bézier) paths, C and S strokes (as in Rosemaling) and dry-brush
    /// strokes with bristle gaps, each with pressure (width) and opacity varying along the
    /// path. The longer side of each lies in `size_range` (pixels, inclusive; clamped to at
    /// least 4).
    #[must_use]
    pub fn procedural(seed: u64, count: usize, size_range: (usize, usize)) -> Self {
        let lo = size_range.0.max(4);
        let hi = size_range.1.max(lo);
        let templates = (0..count).map(|i| template(seed, i, lo, hi)).collect();
        StrokeLibrary { templates }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_paints_within_its_size() {
        for i in 0..10 {
            let t = template(11, i, 20, 48);
            let a = t.alpha();
            assert!(
                a.dim().0.max(a.dim().1) <= 48,
                "{} is {:?}",
                t.name(),
                a.dim()
            );
            let solid = a.iter().filter(|&&v| v > 0.5).count();
            assert!(solid > 10, "{} has {solid} solid pixels", t.name());
            assert!(t.length() > 8.0, "{}", t.name());
        }
    }

    /// Share of the painted pixels (alpha > 0) that are faint (alpha < 0.3), over the
    /// templates of `kind` among the first 40.
    fn faint_share(kind: Kind) -> f32 {
        let (mut faint, mut painted) = (0usize, 0usize);
        for i in (0..40).filter(|i| KINDS[i % KINDS.len()] == kind) {
            let t = template(5, i, 32, 48);
            painted += t.alpha().iter().filter(|&&v| v > 0.0).count();
            faint += t.alpha().iter().filter(|&&v| v > 0.0 && v < 0.3).count();
        }
        faint as f32 / painted as f32
    }

    #[test]
    fn dry_brush_strokes_have_bristle_gaps() {
        let (dry, flat) = (faint_share(Kind::Dry), faint_share(Kind::Flat));
        assert!(dry > 2.0 * flat, "dry {dry}, flat {flat}");
    }

    #[test]
    fn c_strokes_are_hollow_inside_the_arc() {
        // The arc bulges upwards, so the middle of its lower part is empty.
        for i in (0..40).filter(|i| KINDS[i % KINDS.len()] == Kind::C) {
            let t = template(5, i, 32, 48);
            let (h, w) = t.alpha().dim();
            assert!(t.alpha()[[h - 1 - h / 8, w / 2]] < 0.5, "{}", t.name());
        }
    }

    #[test]
    fn pressure_varies_the_width_along_the_path() {
        // Tapered ends: the first and last solid columns of a round stroke are narrower
        // than its widest one (columns of the unrotated template run across the path).
        for i in (0..40).filter(|i| KINDS[i % KINDS.len()] == Kind::Round) {
            let t = template(5, i, 32, 48);
            let widths: Vec<usize> = t
                .alpha()
                .columns()
                .into_iter()
                .map(|c| c.iter().filter(|&&v| v > 0.5).count())
                .filter(|&n| n > 0)
                .collect();
            let max = *widths.iter().max().unwrap();
            let (first, last) = (widths[0], widths[widths.len() - 1]);
            assert!(first < max && last < max, "{}: {widths:?}", t.name());
        }
    }
}
