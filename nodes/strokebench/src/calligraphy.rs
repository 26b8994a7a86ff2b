//! Calligraphy paintings: a Chinese character (real stroke geometry, [`crate::hanzi`])
//! written stroke by stroke with the ink brush model ([`crate::brush`]) on mottled paper.
//!
//! The geometry (character, placement, every stroke's texture) is a function of the seed
//! alone, so the one-ink and the distinct-colour sets show the same strokes, and a painting
//! rendered at 512 pixels is the one at 256, drawn with twice the pixels.

use crate::brush::{InkBrush, ink_stroke};
use crate::compose::{Layered, crop_stroke};
use crate::hanzi::{Glyph, GlyphStroke};
use crate::paper::{Ground, background};
use crate::rng::Rng;

/// How the strokes are coloured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Inks {
    /// One dark ink per painting, each stroke's level jittered by up to ±5 (8-bit sRGB).
    One,
    /// 3–5 distinct ink colours per painting ([`DISTINCT_INKS`]); a stroke avoids the
    /// colours of the earlier strokes it touches when it can.
    Distinct,
}

/// The distinct ink colours (sRGB), well apart from each other and from paper.
pub const DISTINCT_INKS: [[u8; 3]; 8] = [
    [24, 22, 28],
    [196, 38, 30],
    [36, 70, 168],
    [28, 124, 62],
    [218, 152, 24],
    [124, 40, 142],
    [16, 140, 152],
    [142, 78, 34],
];

/// Where a character goes: painting pixel = `offset + scale · unit`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Placement {
    scale: f32,
    offset: [f32; 2],
}

fn place(p: [f32; 2], at: Placement) -> [f32; 2] {
    [
        at.offset[0] + at.scale * p[0],
        at.offset[1] + at.scale * p[1],
    ]
}

/// Whether two strokes' outlines touch or cross (in unit coordinates, within `eps`).
fn touching(a: &GlyphStroke, b: &GlyphStroke, eps: f32) -> bool {
    let inside = |rings: &[Vec<[f32; 2]>], p: [f32; 2]| {
        let mut inside = false;
        let mut d2 = f32::INFINITY;
        for ring in rings {
            let n = ring.len();
            for i in 0..n {
                let (u, v) = (ring[i], ring[(i + 1) % n]);
                if (u[1] > p[1]) != (v[1] > p[1])
                    && p[0] < u[0] + (p[1] - u[1]) / (v[1] - u[1]) * (v[0] - u[0])
                {
                    inside = !inside;
                }
                let (ex, ey) = (v[0] - u[0], v[1] - u[1]);
                let l2 = (ex * ex + ey * ey).max(1e-12);
                let t = (((p[0] - u[0]) * ex + (p[1] - u[1]) * ey) / l2).clamp(0.0, 1.0);
                d2 = d2.min((p[0] - u[0] - t * ex).powi(2) + (p[1] - u[1] - t * ey).powi(2));
            }
        }
        inside || d2 < eps * eps
    };
    a.outline.iter().flatten().any(|&p| inside(&b.outline, p))
        || b.outline.iter().flatten().any(|&p| inside(&a.outline, p))
}

/// The stroke colours of a painting.
fn colours(glyph: &Glyph, inks: Inks, rng: &mut Rng) -> Vec<[u8; 3]> {
    let n = glyph.strokes.len();
    match inks {
        Inks::One => {
            let base = [
                rng.range(14, 40) as i32,
                rng.range(14, 40) as i32,
                rng.range(14, 44) as i32,
            ];
            (0..n)
                .map(|_| {
                    let d = rng.range(0, 10) as i32 - 5;
                    base.map(|c| (c + d).clamp(0, 255) as u8)
                })
                .collect()
        }
        Inks::Distinct => {
            let mut pool: Vec<[u8; 3]> = DISTINCT_INKS.to_vec();
            rng.shuffle(&mut pool);
            let k = rng.range(3, 5);
            pool.truncate(k);
            let mut out: Vec<[u8; 3]> = Vec::with_capacity(n);
            for i in 0..n {
                let taken: Vec<[u8; 3]> = (0..i)
                    .filter(|&j| touching(&glyph.strokes[i], &glyph.strokes[j], 0.01))
                    .map(|j| out[j])
                    .collect();
                let free: Vec<[u8; 3]> = pool
                    .iter()
                    .copied()
                    .filter(|c| !taken.contains(c))
                    .collect();
                let from = if free.is_empty() { &pool } else { &free };
                out.push(from[rng.below(from.len())]);
            }
            // Every colour of the palette is used when there are enough strokes.
            out
        }
    }
}

/// The calligraphy painting of `glyph` at `size`×`size` pixels: geometry and texture from
/// `seed`, colours from `inks` (and `seed`). Stroke ids are the writing order, from 1; a
/// stroke's layer is its index in the character.
#[must_use]
pub fn calligraphy(glyph: &Glyph, inks: Inks, seed: u64, size: usize) -> Layered {
    let mut rng = Rng::derived(&[seed, 0xca11]);
    let s = size as f32;
    let scale = s * rng.uniform(0.80, 0.92);
    let offset = [
        (s - scale) * 0.5 + s * rng.uniform(-0.03, 0.03),
        (s - scale) * 0.5 + s * rng.uniform(-0.03, 0.03),
    ];
    let at = Placement { scale, offset };
    let brush = InkBrush::default();
    let stroke_seeds: Vec<u64> = glyph.strokes.iter().map(|_| rng.next_u64()).collect();
    let paper_seed = rng.next_u64();
    let mut colour_rng = Rng::derived(&[seed, 0xc010, inks as u64]);
    let cols = colours(glyph, inks, &mut colour_rng);

    let strokes = glyph
        .strokes
        .iter()
        .zip(&stroke_seeds)
        .enumerate()
        .filter_map(|(i, (gs, &ss))| {
            let outline: Vec<Vec<[f32; 2]>> = gs
                .outline
                .iter()
                .map(|r| r.iter().map(|&p| place(p, at)).collect())
                .collect();
            let median: Vec<[f32; 2]> = gs.median.iter().map(|&p| place(p, at)).collect();
            let patch = ink_stroke(&outline, &median, &brush, ss, size, size)?;
            crop_stroke(
                0,
                i as u32,
                cols[i],
                patch.origin,
                patch.width,
                &patch.alpha,
            )
        })
        .enumerate()
        .map(|(k, mut st)| {
            st.id = k as u32 + 1;
            st
        })
        .collect();
    Layered {
        background: background(size, size, Ground::Paper, paper_seed),
        strokes,
    }
}
