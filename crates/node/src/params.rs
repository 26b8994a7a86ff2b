//! Parsing and describing node parameters.

use crate::Params;
use crate::validate::resolve_ref;
use relievo_ron::Span;
use serde_json::Value as Json;
use std::any::Any;
use std::sync::Arc;

/// One documented parameter of a node kind, as shown by `relievo nodes`.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamSpec {
    /// Field name.
    pub name: String,
    /// Readable type, e.g. `f64`, `u32`, `string`, `Lanczos3 | Nearest`.
    pub ty: String,
    /// The default value, in RON syntax.
    pub default: String,
    /// The field's doc comment.
    pub doc: String,
    /// The allowed values, from the schema (e.g. `1 ..= 64`, `> 0`, `non-empty`); empty when
    /// any value of the type is allowed. Checked when a graph is loaded.
    pub constraint: String,
}

/// A parameter problem, at a span of the graph text.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamError {
    /// What is wrong.
    pub message: String,
    /// Where (None: the parameter block as a whole).
    pub span: Option<Span>,
    /// A hint, e.g. "did you mean `radius`?".
    pub help: Option<String>,
    /// The parameter it is about (`solve.w_polynomial`, `radii[2]`), when known.
    pub param: Option<String>,
}

impl std::fmt::Display for ParamError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)?;
        if let Some(h) = &self.help {
            write!(f, " ({h})")?;
        }
        Ok(())
    }
}

impl std::error::Error for ParamError {}

/// Parameters after parsing: the typed struct plus its canonical encoding.
#[derive(Clone)]
pub struct ParsedParams {
    value: Arc<dyn Any + Send + Sync>,
    canonical: Arc<Vec<u8>>,
    json: Arc<Json>,
}

impl std::fmt::Debug for ParsedParams {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "ParsedParams({})", self.json)
    }
}

impl ParsedParams {
    /// Wraps typed parameters.
    ///
    /// # Panics
    /// When `P` cannot serialise to JSON (a non-string map key, say): a bug in the node.
    pub fn new<P: Params>(p: P) -> Self {
        let json = serde_json::to_value(&p).expect("node parameters serialise to JSON");
        let canonical = serde_json::to_vec(&json).expect("JSON serialises");
        ParsedParams {
            value: Arc::new(p),
            canonical: Arc::new(canonical),
            json: Arc::new(json),
        }
    }
    /// The typed parameters.
    ///
    /// # Panics
    /// When `P` is not the type these were parsed as (an engine bug).
    #[must_use]
    pub fn get<P: Params>(&self) -> &P {
        self.value
            .downcast_ref::<P>()
            .expect("parameters parsed for this node kind")
    }
    /// Canonical bytes hashed into the cache key: JSON of the full struct, defaults included,
    /// fields in declaration order.
    #[must_use]
    pub fn canonical(&self) -> &[u8] {
        &self.canonical
    }
    /// The parameters as JSON (for run records).
    #[must_use]
    pub fn json(&self) -> &Json {
        &self.json
    }
}

/// Parses parameters of type `P` from a RON node (`None`: all defaults).
///
/// Unknown fields are rejected here, with a "did you mean", even if the struct forgot
/// `deny_unknown_fields`.
///
/// Then the constraints the schema declares (ranges, allowed values, lengths) and finite
/// numbers are checked ([`crate::validate`]), the defaults of fields not written included.
pub(crate) fn parse<P: Params>(
    node: Option<&relievo_ron::Node>,
    specs: &[ParamSpec],
    schema: &Json,
) -> Result<ParsedParams, ParamError> {
    let parsed = parse_unchecked::<P>(node, specs)?;
    crate::validate::check(parsed.json(), schema, node)?;
    Ok(parsed)
}

fn parse_unchecked<P: Params>(
    node: Option<&relievo_ron::Node>,
    specs: &[ParamSpec],
) -> Result<ParsedParams, ParamError> {
    let Some(node) = node else {
        return Ok(ParsedParams::new(P::default()));
    };
    let Some(fields) = node.as_fields() else {
        return Err(ParamError {
            message: format!(
                "`params` must be a struct like `(name: value, ..)`, found {}",
                node.value.describe()
            ),
            span: Some(node.span),
            help: None,
            param: None,
        });
    };
    for (name, _) in &fields {
        if !specs.iter().any(|s| s.name == name.name) {
            let names: Vec<&str> = specs.iter().map(|s| s.name.as_str()).collect();
            let help = match did_you_mean(&name.name, &names) {
                Some(s) => Some(format!("did you mean `{s}`?")),
                None if names.is_empty() => Some("this node takes no parameters".to_string()),
                None => Some(format!("parameters: {}", names.join(", "))),
            };
            return Err(ParamError {
                message: format!("unknown parameter `{}`", name.name),
                span: Some(name.span),
                help,
                param: Some(name.name.clone()),
            });
        }
    }
    let p: P = relievo_ron::from_node(node).map_err(|e| ParamError {
        message: e.message,
        span: e.span,
        help: None,
        param: None,
    })?;
    Ok(ParsedParams::new(p))
}

/// The closest candidate to `word`, for "did you mean" hints: the smallest edit distance
/// (at most a third of the word, at least 1), then the closest length, then the highest
/// Jaro-Winkler similarity; or, failing that, a Jaro-Winkler similarity of at least 0.85.
#[must_use]
pub fn did_you_mean<'a>(word: &str, candidates: &[&'a str]) -> Option<&'a str> {
    let max_edits = (word.chars().count() / 3).max(1);
    let by_edits = candidates
        .iter()
        .map(|c| {
            let lev = strsim::levenshtein(word, c);
            let len_diff = word.len().abs_diff(c.len());
            (lev, len_diff, -strsim::jaro_winkler(word, c), *c)
        })
        .filter(|(lev, ..)| *lev <= max_edits)
        .min_by(|a, b| (a.0, a.1).cmp(&(b.0, b.1)).then(a.2.total_cmp(&b.2)));
    if let Some((.., c)) = by_edits {
        return Some(c);
    }
    candidates
        .iter()
        .map(|c| (strsim::jaro_winkler(word, c), *c))
        .filter(|(s, _)| *s >= 0.85)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, c)| c)
}

/// The doc comment of the parameter struct `P` itself.
pub(crate) fn struct_doc<P: Params>() -> String {
    let schema = schemars::schema_for!(P);
    schema
        .as_value()
        .get("description")
        .and_then(Json::as_str)
        .unwrap_or("")
        .to_string()
}

/// The JSON schema of `P`.
pub(crate) fn schema<P: Params>() -> Json {
    schemars::schema_for!(P).as_value().clone()
}

/// Documents the fields of `P` from its JSON schema and its `Default`.
pub(crate) fn specs<P: Params>(root: &Json) -> Vec<ParamSpec> {
    let defaults = serde_json::to_value(P::default()).unwrap_or(Json::Null);
    let Some(props) = root.get("properties").and_then(Json::as_object) else {
        return Vec::new();
    };
    props
        .iter()
        .map(|(name, sub)| {
            let default = defaults
                .get(name)
                .map_or_else(|| "-".to_string(), json_to_ron);
            ParamSpec {
                name: name.clone(),
                ty: describe_type(sub, root),
                default,
                doc: sub
                    .get("description")
                    .and_then(Json::as_str)
                    .unwrap_or("")
                    .to_string(),
                constraint: crate::validate::describe(sub, root),
            }
        })
        .collect()
}

fn describe_type(s: &Json, root: &Json) -> String {
    let s = resolve_ref(s, root);
    if let Some(e) = s.get("enum").and_then(Json::as_array) {
        return e.iter().map(json_to_ron).collect::<Vec<_>>().join(" | ");
    }
    if let Some(c) = s.get("const") {
        return json_to_ron(c);
    }
    for key in ["oneOf", "anyOf"] {
        if let Some(alts) = s.get(key).and_then(Json::as_array) {
            let parts: Vec<String> = alts
                .iter()
                .map(|a| {
                    let a = resolve_ref(a, root);
                    // An enum variant with data: `{"type":"object","properties":{"Fixed":…}}`.
                    if let Some(props) = a.get("properties").and_then(Json::as_object)
                        && props.len() == 1
                        && a.get("required").is_some()
                    {
                        let (k, v) = props.iter().next().expect("one property");
                        return format!("{k}({})", describe_type(v, root));
                    }
                    describe_type(a, root)
                })
                .collect();
            return parts.join(" | ");
        }
    }
    let format = s.get("format").and_then(Json::as_str);
    let ty = match s.get("type") {
        Some(Json::String(t)) => t.clone(),
        Some(Json::Array(ts)) => {
            // `["number", "null"]` is an Option.
            let non_null: Vec<&str> = ts
                .iter()
                .filter_map(Json::as_str)
                .filter(|t| *t != "null")
                .collect();
            if non_null.len() == 1 {
                let inner = primitive(non_null[0], format);
                return format!("Option<{inner}>");
            }
            return non_null.join(" | ");
        }
        _ => return "value".to_string(),
    };
    match ty.as_str() {
        "array" => {
            if let Some(items) = s.get("prefixItems").and_then(Json::as_array) {
                let parts: Vec<String> = items.iter().map(|i| describe_type(i, root)).collect();
                return format!("({})", parts.join(", "));
            }
            match s.get("items") {
                Some(i) => format!("[{}]", describe_type(i, root)),
                None => "list".to_string(),
            }
        }
        "object" => "struct".to_string(),
        other => primitive(other, format),
    }
}

fn primitive(ty: &str, format: Option<&str>) -> String {
    match (ty, format) {
        ("number", Some("double")) => "f64".into(),
        ("number", Some("float")) => "f32".into(),
        ("integer", Some(f)) => match f {
            "uint" => "usize".into(),
            "int" => "isize".into(),
            "uint8" => "u8".into(),
            "uint16" => "u16".into(),
            "uint32" => "u32".into(),
            "uint64" => "u64".into(),
            "int32" => "i32".into(),
            "int64" => "i64".into(),
            other => other.into(),
        },
        ("string", _) => "string".into(),
        ("boolean", _) => "bool".into(),
        (t, _) => t.into(),
    }
}

/// Renders a JSON value in RON syntax (for defaults).
#[must_use]
pub fn json_to_ron(v: &Json) -> String {
    match v {
        Json::Null => "None".into(),
        Json::Bool(b) => b.to_string(),
        Json::Number(n) => {
            if n.is_f64() {
                let f = n.as_f64().unwrap_or(0.0);
                if f.fract() == 0.0 && f.abs() < 1e15 {
                    format!("{f:.1}")
                } else {
                    f.to_string()
                }
            } else {
                n.to_string()
            }
        }
        Json::String(s) => {
            // Unit enum variants serialise as strings; they are written bare in RON.
            if !s.is_empty()
                && s.chars().next().is_some_and(|c| c.is_ascii_uppercase())
                && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
            {
                s.clone()
            } else {
                format!("{s:?}")
            }
        }
        Json::Array(a) => format!(
            "[{}]",
            a.iter().map(json_to_ron).collect::<Vec<_>>().join(", ")
        ),
        Json::Object(m) => {
            if m.len() == 1 {
                let (k, v) = m.iter().next().expect("one entry");
                if k.chars().next().is_some_and(|c| c.is_ascii_uppercase()) {
                    return format!("{k}({})", json_to_ron(v));
                }
            }
            format!(
                "({})",
                m.iter()
                    .map(|(k, v)| format!("{k}: {}", json_to_ron(v)))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }
    }
}
