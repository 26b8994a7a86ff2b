//! Chinese character stroke geometry: the characters shipped in `data/hanzi/strokes.json`
//! (hanzi-writer-data, derived from Make Me a Hanzi; Arphic Public License, see
//! `data/hanzi/README.md`): per stroke, the filled outline and the median polyline.

use std::sync::OnceLock;

use serde::Deserialize;

/// The shipped file, compiled in.
const SHIPPED: &str = include_str!("../../../data/hanzi/strokes.json");

/// One stroke in unit coordinates (the em square mapped to `[0, 1]²`, y down).
#[derive(Clone, Debug, PartialEq)]
pub struct GlyphStroke {
    /// Closed outline rings (usually one), curves flattened; filled by the even-odd rule.
    pub outline: Vec<Vec<[f32; 2]>>,
    /// The stroke's median (centre line), in writing direction.
    pub median: Vec<[f32; 2]>,
}

/// One character: its strokes in writing order.
#[derive(Clone, Debug, PartialEq)]
pub struct Glyph {
    /// The character.
    pub ch: char,
    /// Its strokes.
    pub strokes: Vec<GlyphStroke>,
}

#[derive(Deserialize)]
struct Raw {
    #[serde(rename = "char")]
    ch: String,
    strokes: Vec<String>,
    medians: Vec<Vec<[f32; 2]>>,
}

/// Em units per unit coordinate, and the top of the em box (hanzi-writer's y is up, with the
/// box spanning `y ∈ [-124, 900]`).
const EM: f32 = 1024.0;
const TOP: f32 = 900.0;

fn to_unit(x: f32, y: f32) -> [f32; 2] {
    [x / EM, (TOP - y) / EM]
}

/// Parses an SVG path of absolute `M`, `L`, `Q`, `C` and `Z` commands (what the data uses)
/// into closed rings in unit coordinates; curves become 8 segments each.
///
/// # Errors
/// A message naming the first token that does not parse.
pub fn parse_path(d: &str) -> Result<Vec<Vec<[f32; 2]>>, String> {
    let mut rings: Vec<Vec<[f32; 2]>> = Vec::new();
    let mut cur: Vec<[f32; 2]> = Vec::new();
    let mut toks = d.split_ascii_whitespace().peekable();
    let mut pos = [0.0f32, 0.0];
    let num = |t: Option<&str>| -> Result<f32, String> {
        t.ok_or_else(|| "path ends inside a command".to_string())?
            .parse::<f32>()
            .map_err(|e| format!("bad number in path: {e}"))
    };
    const SEG: usize = 8;
    while let Some(cmd) = toks.next() {
        match cmd {
            "M" => {
                if cur.len() > 2 {
                    rings.push(std::mem::take(&mut cur));
                }
                cur.clear();
                pos = [num(toks.next())?, num(toks.next())?];
                cur.push(pos);
            }
            "L" => {
                pos = [num(toks.next())?, num(toks.next())?];
                cur.push(pos);
            }
            "Q" => {
                let c = [num(toks.next())?, num(toks.next())?];
                let e = [num(toks.next())?, num(toks.next())?];
                for i in 1..=SEG {
                    let t = i as f32 / SEG as f32;
                    let u = 1.0 - t;
                    cur.push([
                        u * u * pos[0] + 2.0 * u * t * c[0] + t * t * e[0],
                        u * u * pos[1] + 2.0 * u * t * c[1] + t * t * e[1],
                    ]);
                }
                pos = e;
            }
            "C" => {
                let c1 = [num(toks.next())?, num(toks.next())?];
                let c2 = [num(toks.next())?, num(toks.next())?];
                let e = [num(toks.next())?, num(toks.next())?];
                for i in 1..=SEG {
                    let t = i as f32 / SEG as f32;
                    let u = 1.0 - t;
                    let (a, b, c, dd) = (u * u * u, 3.0 * u * u * t, 3.0 * u * t * t, t * t * t);
                    cur.push([
                        a * pos[0] + b * c1[0] + c * c2[0] + dd * e[0],
                        a * pos[1] + b * c1[1] + c * c2[1] + dd * e[1],
                    ]);
                }
                pos = e;
            }
            "Z" | "z" => {
                if cur.len() > 2 {
                    rings.push(std::mem::take(&mut cur));
                }
                cur.clear();
            }
            other => return Err(format!("unsupported path command `{other}`")),
        }
    }
    if cur.len() > 2 {
        rings.push(cur);
    }
    Ok(rings
        .into_iter()
        .map(|r| r.into_iter().map(|[x, y]| to_unit(x, y)).collect())
        .collect())
}

/// Every shipped character, parsed once per process, in file order.
///
/// # Panics
/// Never for the shipped file (a test parses it all).
#[must_use]
pub fn glyphs() -> &'static [Glyph] {
    static G: OnceLock<Vec<Glyph>> = OnceLock::new();
    G.get_or_init(|| {
        let raw: Vec<Raw> = serde_json::from_str(SHIPPED).expect("shipped hanzi data parses");
        raw.into_iter()
            .map(|r| Glyph {
                ch: r.ch.chars().next().unwrap_or('?'),
                strokes: r
                    .strokes
                    .iter()
                    .zip(&r.medians)
                    .map(|(d, m)| GlyphStroke {
                        outline: parse_path(d).expect("shipped outlines parse"),
                        median: m.iter().map(|&[x, y]| to_unit(x, y)).collect(),
                    })
                    .collect(),
            })
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_glyphs_parse_with_4_to_16_strokes_inside_the_em_box() {
        let g = glyphs();
        assert_eq!(g.len(), 320);
        for glyph in g {
            assert!((4..=16).contains(&glyph.strokes.len()), "{}", glyph.ch);
            for s in &glyph.strokes {
                assert!(!s.outline.is_empty() && s.median.len() >= 2, "{}", glyph.ch);
                for p in s.outline.iter().flatten().chain(&s.median) {
                    assert!(
                        p.iter().all(|v| (-0.05..=1.05).contains(v)),
                        "{} {p:?}",
                        glyph.ch
                    );
                }
            }
        }
    }

    #[test]
    fn path_commands() {
        let r = parse_path("M 0 900 L 1024 900 Q 1024 0 0 0 Z").unwrap();
        assert_eq!(r.len(), 1);
        assert_eq!(r[0][0], [0.0, 0.0]);
        assert_eq!(r[0][1], [1.0, 0.0]);
        assert_eq!(r[0].len(), 2 + 8);
        assert!(parse_path("M 0 0 X 1").is_err());
        assert!(parse_path("M 0").is_err());
    }
}
