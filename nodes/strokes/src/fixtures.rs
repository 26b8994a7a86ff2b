//! Small layered test paintings whose true strokes are known: soft brush strokes of a few
//! colours composited "over" (Eq. 4.1) on mottled paper, each stroke's full (amodal) soft alpha
//! kept as the truth. Used by the unit tests of the LStroke stages (palette, layers, regions,
//! collection) and by `examples/lstroke_fixtures.rs`; not a benchmark (that is
//! `relievo bench-strokes`).
//!
//! Geometry is given in units of the painting's side, so the same fixture renders at any
//! size (the tests compare 128, 256 and 512 px renders of one fixture).
//!
//! A stroke is a quadratic Bézier centre line with a width that tapers at both ends; its
//! opacity across the stroke is flat with a soft rim (about 1 px at 256 px), varies slowly
//! along it between `alpha.0` and `alpha.1`, and carries faint bristle streaks (±6 % along the
//! stroke). Compositing is in sRGB-encoded space, as the layer model of `relievo-nodes-layers`
//! assumes.

use relievo_nodes_image::srgb::eotf;
use relievo_types::{Image, Stroke, StrokeSet};

/// One brush stroke of a fixture, in units of the painting's side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FixtureStroke {
    /// Start, control and end point of the quadratic Bézier centre line, `[x, y]` in `[0, 1]`.
    pub path: [[f32; 2]; 3],
    /// Full width at the middle, in units of the side.
    pub width: f32,
    /// Paint colour, sRGB 0–255.
    pub color: [u8; 3],
    /// Opacity at the start and at the end of the stroke (varies linearly along it).
    pub alpha: (f32, f32),
}

/// A fixture: paper colour and strokes in paint order.
#[derive(Clone, Debug, PartialEq)]
pub struct Fixture {
    /// Paper colour, sRGB 0–255 (mottled by ±3 levels).
    pub paper: [u8; 3],
    /// The strokes, first painted first.
    pub strokes: Vec<FixtureStroke>,
}

use relievo_nodes_image::raster::rng::lowbias32 as hash;

/// Value noise in `[-1, 1]` on a lattice of `cell` units, smooth in between.
fn value_noise(x: f32, y: f32, cell: f32, seed: u32) -> f32 {
    let (fx, fy) = (x / cell, y / cell);
    let (ix, iy) = (fx.floor(), fy.floor());
    let (tx, ty) = (fx - ix, fy - iy);
    let s = |t: f32| t * t * (3.0 - 2.0 * t);
    let at = |i: f32, j: f32| {
        let h = hash(
            (i as i32 as u32)
                .wrapping_mul(73_856_093)
                .wrapping_add((j as i32 as u32).wrapping_mul(19_349_663))
                .wrapping_add(seed.wrapping_mul(83_492_791)),
        );
        (h as f32 / u32::MAX as f32) * 2.0 - 1.0
    };
    let a = at(ix, iy) + (at(ix + 1.0, iy) - at(ix, iy)) * s(tx);
    let b = at(ix, iy + 1.0) + (at(ix + 1.0, iy + 1.0) - at(ix, iy + 1.0)) * s(tx);
    a + (b - a) * s(ty)
}

impl FixtureStroke {
    fn point(&self, t: f32) -> [f32; 2] {
        let [a, b, c] = self.path;
        let u = 1.0 - t;
        [
            u * u * a[0] + 2.0 * u * t * b[0] + t * t * c[0],
            u * u * a[1] + 2.0 * u * t * b[1] + t * t * c[1],
        ]
    }

    /// Opacity of the stroke at `(x, y)` (units of the side) for a painting of `side` pixels.
    fn alpha_at(&self, x: f32, y: f32, side: f32, index: u32) -> f32 {
        // Nearest point of the centre line by dense sampling (fixtures are small).
        const SAMPLES: usize = 96;
        let mut best = (f32::MAX, 0.0f32, 0.0f32);
        let mut prev = self.point(0.0);
        for k in 1..=SAMPLES {
            let t1 = k as f32 / SAMPLES as f32;
            let cur = self.point(t1);
            let (dx, dy) = (cur[0] - prev[0], cur[1] - prev[1]);
            let l2 = (dx * dx + dy * dy).max(1e-12);
            let u = (((x - prev[0]) * dx + (y - prev[1]) * dy) / l2).clamp(0.0, 1.0);
            let (px, py) = (prev[0] + u * dx, prev[1] + u * dy);
            let d2 = (x - px).powi(2) + (y - py).powi(2);
            if d2 < best.0 {
                let t = (k as f32 - 1.0 + u) / SAMPLES as f32;
                // Signed offset across the stroke, for the streaks.
                let across = ((x - px) * -dy + (y - py) * dx) / l2.sqrt();
                best = (d2, t, across);
            }
            prev = cur;
        }
        let (d2, t, across) = best;
        // Taper: full width in the middle, round-ish ends.
        let half = 0.5 * self.width * (0.35 + 0.65 * (std::f32::consts::PI * t).sin().sqrt());
        let d = d2.sqrt();
        // Soft rim of ~1 px at 256 px: width in units of the side.
        let rim = 1.2 / 256.0;
        let edge = ((half - d) / rim).clamp(-1.0, 1.0) * 0.5 + 0.5;
        if edge <= 0.0 {
            return 0.0;
        }
        let a = self.alpha.0 + (self.alpha.1 - self.alpha.0) * t;
        let streak =
            1.0 - 0.06 * (0.5 + 0.5 * value_noise(across * 256.0 / 2.5, t * 4.0, 1.0, index));
        let _ = side;
        (a * streak * edge).clamp(0.0, 1.0)
    }
}

impl Fixture {
    /// Renders the fixture at `side × side` pixels: the painting (linear light, as relievo
    /// images are) and the true stroke set (full soft alphas, labels = the topmost stroke
    /// whose opacity exceeds 0.5).
    #[must_use]
    pub fn render(&self, side: usize) -> StrokeSet {
        let n = side * side;
        let s = side as f32;
        let mut rgb = vec![[0.0f32; 3]; n];
        for y in 0..side {
            for x in 0..side {
                let (u, v) = ((x as f32 + 0.5) / s, (y as f32 + 0.5) / s);
                let m = 3.0 * value_noise(u, v, 0.08, 7) + 1.0 * value_noise(u, v, 0.01, 11);
                rgb[y * side + x] = self
                    .paper
                    .map(|c| ((f32::from(c) + m) / 255.0).clamp(0.0, 1.0));
            }
        }
        let mut labels = vec![0u32; n];
        let mut strokes = Vec::with_capacity(self.strokes.len());
        for (k, st) in self.strokes.iter().enumerate() {
            let id = k as u32 + 1;
            let mut a = vec![0.0f32; n];
            let (mut x0, mut y0, mut x1, mut y1) = (side, side, 0, 0);
            for y in 0..side {
                for x in 0..side {
                    let (u, v) = ((x as f32 + 0.5) / s, (y as f32 + 0.5) / s);
                    let al = st.alpha_at(u, v, s, id);
                    if al > 0.0 {
                        a[y * side + x] = al;
                        x0 = x0.min(x);
                        y0 = y0.min(y);
                        x1 = x1.max(x + 1);
                        y1 = y1.max(y + 1);
                        let c = st.color.map(|c| f32::from(c) / 255.0);
                        let p = &mut rgb[y * side + x];
                        for ch in 0..3 {
                            p[ch] = al * c[ch] + (1.0 - al) * p[ch];
                        }
                        if al > 0.5 {
                            labels[y * side + x] = id;
                        }
                    }
                }
            }
            if x1 <= x0 {
                continue;
            }
            let bw = x1 - x0;
            let mut alpha = Vec::with_capacity(bw * (y1 - y0));
            for y in y0..y1 {
                alpha.extend_from_slice(&a[y * side + x0..y * side + x1]);
            }
            strokes.push(Stroke {
                id,
                layer: id,
                color: st.color,
                bbox: [x0 as u32, y0 as u32, x1 as u32, y1 as u32],
                alpha,
            });
        }
        let data: Vec<f32> = rgb.iter().flat_map(|p| p.map(eotf)).collect();
        let painting = Image::from_vec(side, side, 3, data).expect("sizes agree");
        StrokeSet {
            width: side as u32,
            height: side as u32,
            strokes,
            labels,
            painting,
        }
    }

    /// Three strokes of three distinct colours that overlap pairwise (no two of one colour).
    #[must_use]
    pub fn three_colours() -> Fixture {
        Fixture {
            paper: [238, 232, 218],
            strokes: vec![
                FixtureStroke {
                    path: [[0.15, 0.25], [0.5, 0.15], [0.85, 0.3]],
                    width: 0.09,
                    color: [200, 40, 30],
                    alpha: (0.95, 0.75),
                },
                FixtureStroke {
                    path: [[0.3, 0.1], [0.35, 0.5], [0.25, 0.9]],
                    width: 0.08,
                    color: [30, 60, 170],
                    alpha: (0.9, 0.8),
                },
                FixtureStroke {
                    path: [[0.2, 0.7], [0.6, 0.55], [0.9, 0.8]],
                    width: 0.1,
                    color: [40, 140, 60],
                    alpha: (0.8, 1.0),
                },
            ],
        }
    }

    /// Four strokes of one dark ink: two cross, one touches another end to end at a corner,
    /// one stands alone.
    #[must_use]
    pub fn one_ink() -> Fixture {
        let ink = [28, 26, 30];
        Fixture {
            paper: [240, 236, 226],
            strokes: vec![
                FixtureStroke {
                    path: [[0.1, 0.3], [0.45, 0.27], [0.8, 0.3]],
                    width: 0.07,
                    color: ink,
                    alpha: (0.95, 0.8),
                },
                FixtureStroke {
                    path: [[0.45, 0.08], [0.47, 0.45], [0.44, 0.85]],
                    width: 0.07,
                    color: ink,
                    alpha: (0.85, 0.95),
                },
                FixtureStroke {
                    path: [[0.62, 0.55], [0.75, 0.62], [0.88, 0.9]],
                    width: 0.06,
                    color: ink,
                    alpha: (0.9, 0.7),
                },
                FixtureStroke {
                    path: [[0.1, 0.6], [0.15, 0.75], [0.12, 0.9]],
                    width: 0.06,
                    color: ink,
                    alpha: (0.8, 0.95),
                },
            ],
        }
    }

    /// Five strokes in two colours on paper: strokes of one colour touch side by side.
    #[must_use]
    pub fn two_colours_touching() -> Fixture {
        let (red, blue) = ([190, 50, 40], [40, 70, 160]);
        Fixture {
            paper: [236, 230, 214],
            strokes: vec![
                FixtureStroke {
                    path: [[0.1, 0.2], [0.5, 0.12], [0.9, 0.2]],
                    width: 0.08,
                    color: red,
                    alpha: (0.9, 0.9),
                },
                FixtureStroke {
                    path: [[0.1, 0.3], [0.5, 0.24], [0.9, 0.31]],
                    width: 0.08,
                    color: red,
                    alpha: (0.75, 0.95),
                },
                FixtureStroke {
                    path: [[0.2, 0.5], [0.25, 0.7], [0.2, 0.92]],
                    width: 0.09,
                    color: blue,
                    alpha: (0.95, 0.85),
                },
                FixtureStroke {
                    path: [[0.55, 0.45], [0.7, 0.7], [0.9, 0.9]],
                    width: 0.09,
                    color: blue,
                    alpha: (0.85, 0.95),
                },
                FixtureStroke {
                    path: [[0.1, 0.8], [0.5, 0.7], [0.85, 0.6]],
                    width: 0.07,
                    color: red,
                    alpha: (0.9, 0.8),
                },
            ],
        }
    }
}
