//! Parameter constraints, read from the parameter struct's JSON schema.
//!
//! A node declares each parameter's constraint once, on the field, with schemars attributes:
//!
//! - `#[schemars(range(min = 1, max = 64))]`: inclusive bounds (`minimum` / `maximum`);
//! - `#[schemars(extend("exclusiveMinimum" = 0))]` (and `exclusiveMaximum`): strict bounds;
//! - `#[schemars(extend("enum" = [8, 16]))]`: the allowed values;
//! - `#[schemars(length(min = 1))]`: a string that must not be empty, or a list's item count;
//! - `#[schemars(inner(range(min = 1)))]`: bounds on every item of a list.
//!
//! [`check`] applies them to parsed parameters when a graph is loaded, so `relievo check`
//! reports a value out of range at its line and column before anything runs, and
//! [`describe`] turns them into the text `relievo nodes` shows. Every floating-point number must
//! also be finite, with no attribute needed: NaN and infinities are refused wherever they are
//! written (they would also all hash to the same cache key, as JSON has no spelling for them).

use crate::params::{ParamError, json_to_ron};
use relievo_ron::{Node as RonNode, Value as RonValue};
use serde_json::Value as Json;

/// Follows a local `$ref` (`#/$defs/Name`) to its schema.
pub(crate) fn resolve_ref<'a>(s: &'a Json, root: &'a Json) -> &'a Json {
    if let Some(r) = s.get("$ref").and_then(Json::as_str)
        && let Some(path) = r.strip_prefix("#/")
    {
        let mut cur = root;
        for part in path.split('/') {
            match cur.get(part) {
                Some(c) => cur = c,
                None => return s,
            }
        }
        return cur;
    }
    s
}

/// The readable constraint of one parameter's schema, e.g. `1 ..= 64`, `> 0`, `non-empty`,
/// `1 to 8 items, each ≥ 1`; empty when it has none.
#[must_use]
pub(crate) fn describe(schema: &Json, root: &Json) -> String {
    let mut depth = 0;
    describe_at(schema, root, &mut depth)
}

fn describe_at(schema: &Json, root: &Json, depth: &mut usize) -> String {
    *depth += 1;
    if *depth > 16 {
        return String::new();
    }
    let s = resolve_ref(schema, root);
    let mut parts: Vec<String> = Vec::new();
    // The bounds of the integer type itself (schemars writes them for u8, …) say nothing.
    let (type_lo, type_hi) = type_range(s);
    let num = |k: &str, natural: Option<f64>| {
        s.get(k)
            .and_then(Json::as_f64)
            .filter(|v| Some(*v) != natural)
            .map(fmt_num)
    };
    if s.get("enum").is_none() {
        match (num("minimum", type_lo), num("maximum", type_hi)) {
            (Some(lo), Some(hi)) => parts.push(format!("{lo} ..= {hi}")),
            (Some(lo), None) => parts.push(format!("≥ {lo}")),
            (None, Some(hi)) => parts.push(format!("≤ {hi}")),
            _ => {}
        }
    }
    if let Some(lo) = num("exclusiveMinimum", None) {
        parts.push(format!("> {lo}"));
    }
    if let Some(hi) = num("exclusiveMaximum", None) {
        parts.push(format!("< {hi}"));
    }
    match (
        s.get("minLength").and_then(Json::as_u64),
        s.get("maxLength").and_then(Json::as_u64),
    ) {
        (Some(1), None) => parts.push("non-empty".into()),
        (Some(lo), None) => parts.push(format!("at least {lo} characters")),
        (lo, Some(hi)) => parts.push(format!("{} to {hi} characters", lo.unwrap_or(0))),
        (None, None) => {}
    }
    let fixed = s.get("prefixItems").is_some();
    match (
        s.get("minItems").and_then(Json::as_u64),
        s.get("maxItems").and_then(Json::as_u64),
    ) {
        (Some(lo), Some(hi)) if lo == hi && fixed => {}
        (Some(lo), Some(hi)) if lo == hi => parts.push(format!("{lo} items")),
        (Some(lo), Some(hi)) => parts.push(format!("{lo} to {hi} items")),
        (Some(lo), None) => parts.push(format!("at least {lo} item{}", plural(lo))),
        (None, Some(hi)) => parts.push(format!("at most {hi} item{}", plural(hi))),
        (None, None) => {}
    }
    if let Some(items) = s.get("items") {
        let inner = describe_at(items, root, depth);
        if !inner.is_empty() {
            parts.push(format!("each {inner}"));
        }
    }
    if let Some(items) = s.get("prefixItems").and_then(Json::as_array) {
        let inner: Vec<String> = items.iter().map(|i| describe_at(i, root, depth)).collect();
        if inner.iter().any(|i| !i.is_empty()) {
            let shown: Vec<&str> = inner
                .iter()
                .map(|i| if i.is_empty() { "any" } else { i.as_str() })
                .collect();
            parts.push(format!("({})", shown.join(", ")));
        }
    }
    // An `Option` (`anyOf: [T, null]`): the constraint of `T`.
    for key in ["anyOf", "oneOf"] {
        if let Some(alts) = s.get(key).and_then(Json::as_array) {
            let non_null: Vec<&Json> = alts
                .iter()
                .filter(|a| a.get("type").and_then(Json::as_str) != Some("null"))
                .collect();
            if non_null.len() == 1 {
                let inner = describe_at(non_null[0], root, depth);
                if !inner.is_empty() {
                    parts.push(inner);
                }
            }
        }
    }
    parts.join(", ")
}

fn plural(n: u64) -> &'static str {
    if n == 1 { "" } else { "s" }
}

/// The range of the integer type a schema's `format` names.
fn type_range(s: &Json) -> (Option<f64>, Option<f64>) {
    match s.get("format").and_then(Json::as_str) {
        Some("uint8") => (Some(0.0), Some(255.0)),
        Some("uint16") => (Some(0.0), Some(65_535.0)),
        Some("int8") => (Some(-128.0), Some(127.0)),
        Some("int16") => (Some(-32_768.0), Some(32_767.0)),
        Some(f) if f.starts_with("uint") => (Some(0.0), None),
        _ => (None, None),
    }
}

fn fmt_num(x: f64) -> String {
    if x.fract() == 0.0 && x.abs() < 1e15 {
        format!("{x:.0}")
    } else {
        format!("{x}")
    }
}

/// One step of the path from the parameter block to a value.
#[derive(Clone, Debug)]
enum Seg {
    Field(String),
    Index(usize),
}

fn path_text(path: &[Seg]) -> String {
    let mut out = String::new();
    for seg in path {
        match seg {
            Seg::Field(f) if out.is_empty() => out.push_str(f),
            Seg::Field(f) => {
                out.push('.');
                out.push_str(f);
            }
            Seg::Index(i) => out.push_str(&format!("[{i}]")),
        }
    }
    out
}

/// Checks the parameters `json` (their serialisation, defaults included) against `schema` (the
/// parameter struct's JSON schema), with `ron` the parameter block as written (for positions
/// and for non-finite numbers, which JSON cannot hold). The first violation is returned, at the
/// span of the offending value as written, or with no span when it is a default.
pub(crate) fn check(json: &Json, schema: &Json, ron: Option<&RonNode>) -> Result<(), ParamError> {
    let mut path = Vec::new();
    let mut w = Walk {
        root: schema,
        depth: 0,
        from_text: true,
    };
    w.value(json, schema, ron, &mut path)
}

/// Checks typed parameters against the constraints of their schema: the check a graph load
/// makes, for algorithm entry points that are called with parameters built in code.
///
/// # Errors
/// The first violation, as a [`ParamError`] without a span.
pub fn check_params<P: crate::Params>(params: &P) -> Result<(), ParamError> {
    let Ok(json) = serde_json::to_value(params) else {
        return Ok(());
    };
    let schema = crate::params::schema::<P>();
    let mut w = Walk {
        root: &schema,
        depth: 0,
        from_text: false,
    };
    w.value(&json, &schema, None, &mut Vec::new())
}

struct Walk<'a> {
    root: &'a Json,
    depth: usize,
    /// Parameters parsed from graph text: a value not written there is a default.
    from_text: bool,
}

/// The sub-node of `ron` that wrote field `name` (a struct field, or a map's string key).
fn field<'r>(ron: Option<&'r RonNode>, name: &str) -> Option<&'r RonNode> {
    let ron = unwrap_option(ron?);
    match &ron.value {
        RonValue::Struct { fields, .. } => {
            fields.iter().find(|(k, _)| k.name == name).map(|f| &f.1)
        }
        RonValue::Map(entries) => entries
            .iter()
            .find(|(k, _)| matches!(&k.value, RonValue::Str(s) | RonValue::Ident(s) if s == name))
            .map(|e| &e.1),
        // An enum variant with data, `Fixed(5)`: its payload.
        RonValue::Named { name: n, items } if n.name == name && items.len() == 1 => Some(&items[0]),
        RonValue::Named { name: n, .. } if n.name == name => Some(ron),
        _ => None,
    }
}

/// The sub-node of `ron` that wrote item `i` of a list or tuple.
fn item(ron: Option<&RonNode>, i: usize) -> Option<&RonNode> {
    let ron = unwrap_option(ron?);
    match &ron.value {
        RonValue::List(items) | RonValue::Tuple(items) | RonValue::Named { items, .. } => {
            items.get(i)
        }
        _ => None,
    }
}

/// `Some(x)` written for an optional value stands for `x`.
fn unwrap_option(ron: &RonNode) -> &RonNode {
    match &ron.value {
        RonValue::Option(Some(inner)) => unwrap_option(inner),
        _ => ron,
    }
}

fn types(s: &Json) -> Vec<&str> {
    match s.get("type") {
        Some(Json::String(t)) => vec![t.as_str()],
        Some(Json::Array(ts)) => ts.iter().filter_map(Json::as_str).collect(),
        _ => Vec::new(),
    }
}

/// Whether `v` has the shape an `anyOf`/`oneOf` alternative describes (its type, and for an
/// enum variant with data its one key).
fn shape_matches(v: &Json, alt: &Json) -> bool {
    let ts = types(alt);
    let type_ok = ts.is_empty()
        || ts.iter().any(|t| match (*t, v) {
            ("null", Json::Null) | ("boolean", Json::Bool(_)) => true,
            ("number", Json::Number(_)) | ("string", Json::String(_)) => true,
            ("integer", Json::Number(n)) => n.is_i64() || n.is_u64(),
            ("array", Json::Array(_)) | ("object", Json::Object(_)) => true,
            _ => false,
        });
    if !type_ok {
        return false;
    }
    if let Some(c) = alt.get("const") {
        return c == v;
    }
    if let Some(e) = alt.get("enum").and_then(Json::as_array)
        && ts.contains(&"string")
    {
        return e.contains(v);
    }
    if let (Some(req), Json::Object(m)) = (alt.get("required").and_then(Json::as_array), v) {
        return req
            .iter()
            .filter_map(Json::as_str)
            .all(|k| m.contains_key(k));
    }
    true
}

impl Walk<'_> {
    fn fail(
        &self,
        path: &[Seg],
        ron: Option<&RonNode>,
        v: &Json,
        what: String,
    ) -> Result<(), ParamError> {
        let name = path_text(path);
        let shown = match ron.map(|r| &r.value) {
            Some(RonValue::Float(f)) => format_float(*f),
            _ => json_to_ron(v),
        };
        let default = if ron.is_none() && self.from_text {
            " (the default)"
        } else {
            ""
        };
        // "is required" says all there is to say about an empty value.
        let not = if what.starts_with("is required") {
            String::new()
        } else {
            format!(", not {shown}{default}")
        };
        let message = if name.is_empty() {
            format!("the parameters {what}{not}")
        } else {
            format!("`{name}` {what}{not}")
        };
        Err(ParamError {
            message,
            span: ron.map(|r| r.span),
            help: None,
            param: (!name.is_empty()).then_some(name),
        })
    }

    fn value(
        &mut self,
        v: &Json,
        schema: &Json,
        ron: Option<&RonNode>,
        path: &mut Vec<Seg>,
    ) -> Result<(), ParamError> {
        self.depth += 1;
        if self.depth > 64 {
            // Schemas of parameter structs are shallow; a recursive one is not checked deeper.
            self.depth -= 1;
            return Ok(());
        }
        let r = self.value_inner(v, schema, ron, path);
        self.depth -= 1;
        r
    }

    fn value_inner(
        &mut self,
        v: &Json,
        schema: &Json,
        ron: Option<&RonNode>,
        path: &mut Vec<Seg>,
    ) -> Result<(), ParamError> {
        let s = resolve_ref(schema, self.root);
        let written = ron.map(unwrap_option);
        // Non-finite numbers: seen in the text (JSON turns them into null).
        if let Some(RonValue::Float(f)) = written.map(|r| &r.value)
            && !f.is_finite()
        {
            return self.fail(path, written, v, "must be a finite number".into());
        }
        if let Some(RonValue::Float(f)) = written.map(|r| &r.value)
            && s.get("format").and_then(Json::as_str) == Some("float")
            && f.abs() > f64::from(f32::MAX)
        {
            return self.fail(
                path,
                written,
                v,
                format!("must be a finite 32-bit float (at most {:e})", f32::MAX),
            );
        }
        let ts = types(s);
        if v.is_null()
            && !ts.is_empty()
            && !ts.contains(&"null")
            && (ts.contains(&"number") || ts.contains(&"integer"))
        {
            // serde_json writes NaN and ±inf as null.
            return self.fail(path, written, v, "must be a finite number".into());
        }
        for key in ["anyOf", "oneOf"] {
            if let Some(alts) = s.get(key).and_then(Json::as_array)
                && let Some(alt) = alts
                    .iter()
                    .map(|a| resolve_ref(a, self.root))
                    .find(|a| shape_matches(v, a))
            {
                self.value(v, alt, ron, path)?;
            }
        }
        if let Some(allowed) = s.get("enum").and_then(Json::as_array)
            && !allowed.iter().any(|a| json_eq(a, v))
        {
            let list: Vec<String> = allowed.iter().map(json_to_ron).collect();
            return self.fail(path, written, v, format!("must be {}", one_of(&list)));
        }
        if let Some(x) = v.as_f64() {
            // An f32 parameter is compared in f32, so `1.01` written for a bound of 1.01 passes.
            let single = s.get("format").and_then(Json::as_str) == Some("float");
            let round = |b: f64| if single { f64::from(b as f32) } else { b };
            let x = round(x);
            let raw = |k: &str| s.get(k).and_then(Json::as_f64);
            let bound = |k: &str| raw(k).map(|b| (round(b), fmt_num(b)));
            if let Some((lo, text)) = bound("minimum")
                && x < lo
            {
                return self.fail(path, written, v, format!("must be ≥ {text}"));
            }
            if let Some((hi, text)) = bound("maximum")
                && x > hi
            {
                return self.fail(path, written, v, format!("must be ≤ {text}"));
            }
            if let Some((lo, text)) = bound("exclusiveMinimum")
                && x <= lo
            {
                return self.fail(path, written, v, format!("must be > {text}"));
            }
            if let Some((hi, text)) = bound("exclusiveMaximum")
                && x >= hi
            {
                return self.fail(path, written, v, format!("must be < {text}"));
            }
        }
        if let Some(text) = v.as_str() {
            let n = text.chars().count() as u64;
            if let Some(lo) = s.get("minLength").and_then(Json::as_u64)
                && n < lo
            {
                let what = if lo == 1 {
                    "is required (it must not be empty)".to_string()
                } else {
                    format!("must have at least {lo} characters")
                };
                return self.fail(path, written, v, what);
            }
            if let Some(hi) = s.get("maxLength").and_then(Json::as_u64)
                && n > hi
            {
                return self.fail(
                    path,
                    written,
                    v,
                    format!("must have at most {hi} characters"),
                );
            }
        }
        if let Some(items) = v.as_array() {
            let n = items.len() as u64;
            if let Some(lo) = s.get("minItems").and_then(Json::as_u64)
                && n < lo
            {
                return self.fail(
                    path,
                    written,
                    v,
                    format!("must have at least {lo} item{}", plural(lo)),
                );
            }
            if let Some(hi) = s.get("maxItems").and_then(Json::as_u64)
                && n > hi
            {
                return self.fail(
                    path,
                    written,
                    v,
                    format!("must have at most {hi} item{}", plural(hi)),
                );
            }
            let prefix = s.get("prefixItems").and_then(Json::as_array);
            for (i, x) in items.iter().enumerate() {
                let sub = prefix.and_then(|p| p.get(i)).or_else(|| s.get("items"));
                if let Some(sub) = sub {
                    path.push(Seg::Index(i));
                    self.value(x, sub, item(ron, i), path)?;
                    path.pop();
                }
            }
        }
        if let (Some(obj), Some(props)) = (v.as_object(), s.get("properties")) {
            for (k, x) in obj {
                if let Some(sub) = props.get(k) {
                    path.push(Seg::Field(k.clone()));
                    self.value(x, sub, field(ron, k), path)?;
                    path.pop();
                }
            }
        }
        Ok(())
    }
}

fn one_of(list: &[String]) -> String {
    match list {
        [] => "nothing (no value is allowed)".into(),
        [a] => a.clone(),
        [init @ .., last] => format!("{} or {last}", init.join(", ")),
    }
}

/// Numbers compare by value (`8` equals `8.0`), everything else structurally.
fn json_eq(a: &Json, b: &Json) -> bool {
    match (a.as_f64(), b.as_f64()) {
        (Some(x), Some(y)) => x == y,
        _ => a == b,
    }
}

fn format_float(f: f64) -> String {
    if f.is_nan() {
        "NaN".into()
    } else if f.is_infinite() {
        if f > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        f.to_string()
    }
}

#[cfg(test)]
mod tests {
    use crate::params::{parse, schema, specs};
    use crate::{ParamError, Params, check_params};
    use schemars::JsonSchema;
    use serde::{Deserialize, Serialize};

    #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
    #[serde(default, deny_unknown_fields)]
    struct Inner {
        /// A weight.
        #[schemars(range(min = 0))]
        w: f64,
    }

    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
    #[serde(default, deny_unknown_fields)]
    struct P {
        /// Radius.
        #[schemars(range(min = 1, max = 64))]
        radius: u32,
        /// Depth.
        #[schemars(extend("enum" = [8, 16]))]
        depth: u8,
        /// Required path.
        #[schemars(length(min = 1))]
        path: String,
        /// Optional side.
        #[schemars(range(min = 1, max = 100))]
        side: Option<usize>,
        /// Strictly positive.
        #[schemars(extend("exclusiveMinimum" = 0))]
        scale: f64,
        /// An f32 with a bound that f32 cannot hold exactly.
        #[schemars(range(min = 1.01, max = 10))]
        ratio: f32,
        /// Radii.
        #[schemars(length(min = 1), inner(range(min = 1, max = 9)))]
        radii: Vec<u32>,
        /// Nested.
        inner: Inner,
        /// Unconstrained.
        free: f64,
    }

    impl Default for P {
        fn default() -> Self {
            P {
                radius: 5,
                depth: 8,
                path: "a.png".into(),
                side: None,
                scale: 1.0,
                ratio: 1.6,
                radii: vec![4],
                inner: Inner::default(),
                free: 0.0,
            }
        }
    }

    fn parse_text<T: Params>(src: &str) -> Result<(), ParamError> {
        let node = relievo_ron::parse(src).unwrap();
        let s = schema::<T>();
        parse::<T>(Some(&node), &specs::<T>(&s), &s).map(|_| ())
    }

    fn err(src: &str) -> (String, String) {
        let e = parse_text::<P>(src).unwrap_err();
        let span = e
            .span
            .map_or(String::new(), |s| src[s.start..s.end].to_string());
        (e.message, span)
    }

    #[test]
    fn values_within_the_constraints_pass() {
        for ok in [
            "()",
            "(radius: 1, depth: 16, side: 100, scale: 1e-9, ratio: 1.01, radii: [1, 9])",
            "(radius: 64, side: Some(1), ratio: 10.0, inner: (w: 0.0), free: -5.0)",
        ] {
            parse_text::<P>(ok).unwrap_or_else(|e| panic!("{ok}: {e:?}"));
        }
    }

    #[test]
    fn violations_are_located_and_name_the_parameter() {
        assert_eq!(
            err("(radius: 1000)"),
            ("`radius` must be ≤ 64, not 1000".into(), "1000".into())
        );
        assert_eq!(
            err("(radius: 0)"),
            ("`radius` must be ≥ 1, not 0".into(), "0".into())
        );
        assert_eq!(
            err("(depth: 12)"),
            ("`depth` must be 8 or 16, not 12".into(), "12".into())
        );
        assert_eq!(err("(side: 0)").1, "0");
        assert_eq!(err("(side: Some(500))").1, "500");
        assert_eq!(
            err("(scale: 0.0)"),
            ("`scale` must be > 0, not 0".into(), "0.0".into())
        );
        assert_eq!(err("(ratio: 1.0)").0, "`ratio` must be ≥ 1.01, not 1");
        assert_eq!(
            err("(radii: [3, 10])"),
            ("`radii[1]` must be ≤ 9, not 10".into(), "10".into())
        );
        assert_eq!(
            err("(radii: [])").0,
            "`radii` must have at least 1 item, not []"
        );
        assert_eq!(
            err("(inner: (w: -1.0))"),
            ("`inner.w` must be ≥ 0, not -1".into(), "-1.0".into())
        );
        let (m, span) = err("(path: \"\")");
        assert!(m.starts_with("`path` is required"), "{m}");
        assert_eq!(span, "\"\"");
    }

    #[test]
    fn non_finite_numbers_are_refused_everywhere() {
        for (src, at) in [
            ("(free: NaN)", "NaN"),
            ("(scale: inf)", "inf"),
            ("(free: -inf)", "-inf"),
            ("(inner: (w: NaN))", "NaN"),
            ("(ratio: 1e39)", "1e39"),
        ] {
            let (m, span) = err(src);
            assert!(m.contains("finite"), "{src}: {m}");
            assert_eq!(span, at, "{src}");
        }
    }

    #[test]
    fn a_default_that_breaks_a_constraint_is_reported_as_the_default() {
        #[derive(Clone, Debug, Default, Serialize, Deserialize, JsonSchema)]
        #[serde(default)]
        struct Q {
            /// Count.
            #[schemars(range(min = 1))]
            n: u32,
        }
        #[derive(Clone, Debug, Default, Serialize, Deserialize, JsonSchema)]
        #[serde(default)]
        struct R {
            /// Required.
            #[schemars(length(min = 1))]
            path: String,
        }
        let s = schema::<Q>();
        let e = parse::<Q>(None, &specs::<Q>(&s), &s).unwrap_err();
        assert_eq!(e.message, "`n` must be ≥ 1, not 0 (the default)");
        assert_eq!(e.span, None);
        assert_eq!(e.param.as_deref(), Some("n"));
        let s = schema::<R>();
        let e = parse::<R>(None, &specs::<R>(&s), &s).unwrap_err();
        assert_eq!(e.message, "`path` is required (it must not be empty)");
    }

    #[test]
    fn typed_parameters_are_checked_the_same_way() {
        assert!(check_params(&P::default()).is_ok());
        let e = check_params(&P {
            scale: f64::NAN,
            ..P::default()
        })
        .unwrap_err();
        assert_eq!(e.param.as_deref(), Some("scale"));
        assert!(e.message.contains("finite"), "{}", e.message);
        assert!(!e.message.contains("default"), "{}", e.message);
    }

    #[test]
    fn constraints_are_described_for_the_docs() {
        let s = schema::<P>();
        let c: Vec<(String, String)> = specs::<P>(&s)
            .into_iter()
            .map(|p| (p.name, p.constraint))
            .collect();
        let get = |n: &str| c.iter().find(|(k, _)| k == n).unwrap().1.clone();
        assert_eq!(get("radius"), "1 ..= 64");
        assert_eq!(get("path"), "non-empty");
        assert_eq!(get("side"), "1 ..= 100");
        assert_eq!(get("scale"), "> 0");
        assert_eq!(get("radii"), "at least 1 item, each 1 ..= 9");
        assert_eq!(get("free"), "");
        let depth = specs::<P>(&s)
            .into_iter()
            .find(|p| p.name == "depth")
            .unwrap();
        assert_eq!(depth.ty, "8 | 16");
    }
}
