//! Reading and writing `relief.inflate`'s cue file (`Cues(slopes: […], curvatures: […])`).
//!
//! The studio reads the file generically (through `relievo-ron`, no dependency on the relief
//! crate) into JSON for the page, and writes it back whole from the page's list: the comment
//! lines before `Cues(` are kept, the body is regenerated. `relief.inflate` itself checks the
//! cues against the strokes (a cue on the background is its located error).

use relievo_ron::{Node, Value};
use serde_json::{Value as Json, json};

/// Most cues of either kind a file written by the studio may hold.
pub const MAX_CUES: usize = 10_000;

/// The cues of `text` as `{"slopes": [{x, y, slope: [a, b], stroke?}], "curvatures": [{x, y,
/// curvature, stroke?}]}`.
///
/// # Errors
/// When the text is not a `Cues(…)` value of that shape.
pub fn read(text: &str) -> Result<Json, String> {
    let root = relievo_ron::parse(text).map_err(|e| {
        let (l, c) = relievo_ron::line_col(text, e.span.start);
        format!("{l}:{c}: {}", e.message)
    })?;
    let Value::Struct { fields, .. } = &root.value else {
        return Err("a cue file holds `Cues(slopes: […], curvatures: […])`".into());
    };
    let mut slopes = Vec::new();
    let mut curvatures = Vec::new();
    for (k, v) in fields {
        let Value::List(items) = &v.value else {
            return Err(format!("`{}` must be a list", k.name));
        };
        for item in items {
            let f = item
                .as_fields()
                .ok_or_else(|| format!("a `{}` entry must be `(x: …, y: …, …)`", k.name))?;
            let mut cue = serde_json::Map::new();
            for (fk, fv) in f {
                let val = match (fk.name.as_str(), &fv.value) {
                    ("slope", Value::Tuple(ab) | Value::List(ab)) if ab.len() == 2 => {
                        json!([number(&ab[0])?, number(&ab[1])?])
                    }
                    ("stroke", Value::Option(Some(inner))) => match inner.value {
                        Value::Int(i) if (0..=i128::from(u32::MAX)).contains(&i) => json!(i as u64),
                        _ => return Err("`stroke` must be `Some(id)`".into()),
                    },
                    ("stroke", Value::Option(None)) => continue,
                    _ => json!(number(fv)?),
                };
                cue.insert(fk.name.clone(), val);
            }
            match k.name.as_str() {
                "slopes" => slopes.push(Json::Object(cue)),
                "curvatures" => curvatures.push(Json::Object(cue)),
                other => return Err(format!("unknown cue list `{other}`")),
            }
        }
    }
    Ok(json!({ "slopes": slopes, "curvatures": curvatures }))
}

fn number(n: &Node) -> Result<f64, String> {
    match n.value {
        Value::Int(i) => Ok(i as f64),
        Value::Float(f) => Ok(f),
        ref other => Err(format!("expected a number, found {}", other.describe())),
    }
}

fn num(v: &Json, what: &str) -> Result<f64, String> {
    let f = v
        .as_f64()
        .ok_or_else(|| format!("`{what}` must be a number"))?;
    if !f.is_finite() || f.abs() > 1e9 {
        return Err(format!("`{what}` must be a finite number, found {f}"));
    }
    Ok(f)
}

/// A number as short RON text (four decimals at most).
fn fmt(f: f64) -> String {
    let r = (f * 1e4).round() / 1e4;
    let r = if r == 0.0 { 0.0 } else { r };
    format!("{r}")
}

fn stroke(c: &Json) -> Result<String, String> {
    match c.get("stroke") {
        None | Some(Json::Null) => Ok(String::new()),
        Some(s) => match s.as_u64().or_else(|| {
            s.as_f64()
                .filter(|f| f.fract() == 0.0 && *f >= 0.0)
                .map(|f| f as u64)
        }) {
            Some(id) if id <= u64::from(u32::MAX) => Ok(format!(", stroke: Some({id})")),
            _ => Err("`stroke` must be a stroke id".into()),
        },
    }
}

/// The cue file text for the page's `cues` (same JSON shape as [`read`]), after the comment
/// header `header`.
///
/// # Errors
/// When an entry is missing a field, holds a non-finite number, or there are too many.
pub fn write(header: &str, cues: &Json) -> Result<String, String> {
    let list = |name: &str| -> Result<&Vec<Json>, String> {
        match cues.get(name) {
            None => Err(format!("missing `{name}`")),
            Some(v) => v
                .as_array()
                .ok_or_else(|| format!("`{name}` must be a list")),
        }
    };
    let slopes = list("slopes")?;
    let curvatures = list("curvatures")?;
    if slopes.len() > MAX_CUES || curvatures.len() > MAX_CUES {
        return Err(format!("at most {MAX_CUES} cues of each kind"));
    }
    let mut out = String::from(header);
    out.push_str("Cues(\n    slopes: [\n");
    for c in slopes {
        let s = c.get("slope").and_then(Json::as_array);
        let (a, b) = match s.map(Vec::as_slice) {
            Some([a, b]) => (num(a, "slope")?, num(b, "slope")?),
            _ => return Err("a slope cue needs `slope: [dz/dx, dz/dy]`".into()),
        };
        out.push_str(&format!(
            "        (x: {}, y: {}, slope: ({}, {}){}),\n",
            fmt(num(&c["x"], "x")?),
            fmt(num(&c["y"], "y")?),
            fmt(a),
            fmt(b),
            stroke(c)?
        ));
    }
    out.push_str("    ],\n    curvatures: [\n");
    for c in curvatures {
        out.push_str(&format!(
            "        (x: {}, y: {}, curvature: {}{}),\n",
            fmt(num(&c["x"], "x")?),
            fmt(num(&c["y"], "y")?),
            fmt(num(&c["curvature"], "curvature")?),
            stroke(c)?
        ));
    }
    out.push_str("    ],\n)\n");
    Ok(out)
}

/// The comment lines (and blank lines) before the `Cues(` value of a cue file.
#[must_use]
pub fn header(text: &str) -> String {
    let mut out = String::new();
    for line in text.lines() {
        let t = line.trim_start();
        if t.starts_with("//") || t.is_empty() {
            out.push_str(line);
            out.push('\n');
        } else {
            break;
        }
    }
    out
}

/// The header of a cue file the studio creates.
pub const NEW_HEADER: &str = "// Markup cues for relief.inflate (thesis 6.2 after Yeh et al. 2017), placed in relievo studio.\n\
// slopes: (x, y, slope: (dz/dx, dz/dy)) in pixels of the stroke set, +y down the image;\n\
// curvatures: (x, y, curvature: H), mean curvature per pixel, H > 0 bulges out.\n";

#[cfg(test)]
mod tests {
    use super::*;

    const FILE: &str = "// head\n// two\nCues(\n    slopes: [\n        // c\n        (x: 30, y: 50, slope: (0.6, 0.0)),\n    ],\n    curvatures: [(x: 80.5, y: 40, curvature: -0.4, stroke: Some(7))],\n)\n";

    #[test]
    fn reads_and_writes_back() {
        let cues = read(FILE).unwrap();
        assert_eq!(cues["slopes"][0]["slope"], json!([0.6, 0.0]));
        assert_eq!(cues["curvatures"][0]["stroke"], json!(7));
        let text = write(&header(FILE), &cues).unwrap();
        assert!(text.starts_with("// head\n// two\nCues(\n"));
        assert!(text.contains("(x: 30, y: 50, slope: (0.6, 0)),"));
        assert!(text.contains("(x: 80.5, y: 40, curvature: -0.4, stroke: Some(7)),"));
        assert_eq!(read(&text).unwrap(), cues);
    }

    #[test]
    fn refuses_bad_cues() {
        let bad = json!({"slopes": [{"x": 1, "y": 2}], "curvatures": []});
        assert!(write("", &bad).unwrap_err().contains("slope"));
        let bad = json!({"slopes": [], "curvatures": [{"x": 1, "y": "a", "curvature": 1}]});
        assert!(write("", &bad).is_err());
        assert!(read("Graph(nodes: {})").is_err());
    }
}
