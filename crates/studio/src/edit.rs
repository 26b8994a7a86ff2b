//! Rewriting one parameter of a graph file in place.
//!
//! The studio's edits go through the graph file, so that the file stays the one truth a
//! person edits by hand too. A rewrite replaces the bytes of one value (located by the spans
//! `relievo-ron` keeps) and nothing else: comments, layout and every other value are kept
//! byte for byte. A parameter not written yet is inserted after the last one written (or as a
//! new `params: (…)` after the node's `kind`).

use relievo_ron::{Node, Span, Value};

/// Where one node of a graph file is written.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NodeSpans {
    /// The node id.
    pub id: String,
    /// The whole `(kind: …, …)` body.
    pub body: Span,
    /// Each written parameter: name and the span of its value.
    pub params: Vec<(String, Span)>,
}

/// The nodes of a graph file and where their parameters are written; `None` when the text
/// does not parse as `Graph(nodes: {…})`.
#[must_use]
pub fn locate(src: &str) -> Option<Vec<NodeSpans>> {
    let root = relievo_ron::parse(src).ok()?;
    let mut out = Vec::new();
    for (id, body) in node_entries(&root)? {
        let mut params = Vec::new();
        if let Some(fields) = body.as_fields() {
            for (k, v) in fields {
                if k.name == "params"
                    && let Some(pf) = v.as_fields()
                {
                    params.extend(pf.into_iter().map(|(pk, pv)| (pk.name, pv.span)));
                }
            }
        }
        out.push(NodeSpans {
            id,
            body: body.span,
            params,
        });
    }
    Some(out)
}

/// The parameter whose written value holds byte `offset`, for placing an error beside its
/// control.
#[must_use]
pub fn param_at(spans: &[NodeSpans], node: &str, offset: usize) -> Option<String> {
    let n = spans.iter().find(|n| n.id == node)?;
    n.params
        .iter()
        .find(|(_, s)| s.start <= offset && offset <= s.end)
        .map(|(name, _)| name.clone())
}

fn node_entries(root: &Node) -> Option<Vec<(String, &Node)>> {
    let top = match &root.value {
        Value::Struct { fields, .. } => fields,
        _ => return None,
    };
    let nodes = &top.iter().find(|(k, _)| k.name == "nodes")?.1;
    match &nodes.value {
        Value::Map(entries) => Some(
            entries
                .iter()
                .filter_map(|(k, v)| match &k.value {
                    Value::Str(s) | Value::Ident(s) => Some((s.clone(), v)),
                    _ => None,
                })
                .collect(),
        ),
        Value::Struct { fields, .. } => {
            Some(fields.iter().map(|(k, v)| (k.name.clone(), v)).collect())
        }
        _ => None,
    }
}

/// `src` with parameter `param` of node `node` set to the RON text `value`.
///
/// # Errors
/// When the text does not parse, has no such node, or the node is not written as a struct.
pub fn set_param(src: &str, node: &str, param: &str, value: &str) -> Result<String, String> {
    if !is_field_name(param) {
        return Err(format!("`{param}` is not a parameter name"));
    }
    let root =
        relievo_ron::parse(src).map_err(|e| format!("the graph does not parse: {}", e.message))?;
    let entries = node_entries(&root).ok_or("the file is not a `Graph(nodes: {…})`")?;
    let (_, body) = entries
        .iter()
        .find(|(id, _)| id == node)
        .ok_or_else(|| format!("the graph has no node `{node}`"))?;
    let Value::Struct { fields, .. } = &body.value else {
        return Err(format!("node `{node}` is not written as `(kind: …)`"));
    };
    let splice = |span: Span, text: &str| {
        let mut s = String::with_capacity(src.len() + text.len());
        s.push_str(&src[..span.start]);
        s.push_str(text);
        s.push_str(&src[span.end..]);
        s
    };
    if let Some((_, params)) = fields.iter().find(|(k, _)| k.name == "params") {
        match &params.value {
            Value::Struct { fields: pf, .. } => {
                if let Some((_, v)) = pf.iter().find(|(k, _)| k.name == param) {
                    return Ok(splice(v.span, value));
                }
                return Ok(match pf.last() {
                    Some((_, last)) => splice(
                        Span::new(last.span.end, last.span.end),
                        &format!(", {param}: {value}"),
                    ),
                    None => splice(
                        Span::new(params.span.start + 1, params.span.start + 1),
                        &format!("{param}: {value}"),
                    ),
                });
            }
            Value::Unit => return Ok(splice(params.span, &format!("({param}: {value})"))),
            _ => return Err(format!("node `{node}`: `params` is not written as `(…)`")),
        }
    }
    let (_, kind) = fields
        .iter()
        .find(|(k, _)| k.name == "kind")
        .ok_or_else(|| format!("node `{node}` has no `kind`"))?;
    Ok(splice(
        Span::new(kind.span.end, kind.span.end),
        &format!(", params: ({param}: {value})"),
    ))
}

fn is_field_name(s: &str) -> bool {
    let mut c = s.chars();
    c.next()
        .is_some_and(|f| f.is_ascii_alphabetic() || f == '_')
        && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
}

/// A RON string literal holding `s`.
#[must_use]
pub fn ron_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for ch in s.chars() {
        match ch {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            '\r' => out.push_str("\\r"),
            c if c.is_control() => out.push_str(&format!("\\u{{{:x}}}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const SRC: &str = r#"// a comment
Graph(
    nodes: {
        "a": (kind: "image.load", params: (path: "x.png", channels: Rgb)), // keep me
        "b": (
            kind: "relief.compose",
            params: (depth_mm: 12,   width_mm: 200),
        ),
        "c": (kind: "render.preview", inputs: {"mesh": "m.mesh"}),
        "d": (kind: "x.y", params: ()),
    },
)
"#;

    #[test]
    fn replaces_only_the_value() {
        let out = set_param(SRC, "b", "depth_mm", "8.5").unwrap();
        assert_eq!(out, SRC.replace("depth_mm: 12,", "depth_mm: 8.5,"));
        let out = set_param(SRC, "a", "path", "\"y z.png\"").unwrap();
        assert_eq!(out, SRC.replace("\"x.png\"", "\"y z.png\""));
    }

    #[test]
    fn inserts_missing_parameters() {
        let out = set_param(SRC, "b", "base_mm", "2").unwrap();
        assert!(out.contains("params: (depth_mm: 12,   width_mm: 200, base_mm: 2),"));
        let out = set_param(SRC, "c", "width", "64").unwrap();
        assert!(out.contains(r#""c": (kind: "render.preview", params: (width: 64), inputs"#));
        let out = set_param(SRC, "d", "k", "1").unwrap();
        assert!(out.contains(r#""d": (kind: "x.y", params: (k: 1)),"#));
        // Everything else is byte for byte the same.
        assert_eq!(out.replace("(k: 1)", "()"), SRC);
    }

    #[test]
    fn refuses_unknown_nodes_and_odd_names() {
        assert!(
            set_param(SRC, "zz", "p", "1")
                .unwrap_err()
                .contains("no node `zz`")
        );
        assert!(set_param(SRC, "a", "p: 1, q", "1").is_err());
        assert!(set_param("Graph(", "a", "p", "1").is_err());
    }

    #[test]
    fn locates_parameters() {
        let spans = locate(SRC).unwrap();
        let at = SRC.find("200").unwrap();
        assert_eq!(param_at(&spans, "b", at).as_deref(), Some("width_mm"));
        assert_eq!(param_at(&spans, "a", at), None);
    }

    #[test]
    fn strings_round_trip_through_the_parser() {
        for s in [
            "plain",
            "with \"quotes\" and \\ slashes",
            "tab\tnew\nline",
            "é ∇",
        ] {
            let node = relievo_ron::parse(&ron_string(s)).unwrap();
            assert_eq!(node.as_str(), Some(s));
        }
    }
}
