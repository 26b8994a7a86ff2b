//! Type-erased node kinds and the registry of all of them.

use crate::Node;
use crate::io::{Io, NodeError};
use crate::params::{self, ParamError, ParamSpec, ParsedParams};
use crate::ports::{PortSpec, Ports};
use std::collections::BTreeMap;
use std::sync::Arc;

/// An output file or folder named by a node's parameters ([`NodeKind::output_paths`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OutputPath {
    /// The parameter.
    pub param: String,
    /// Its value, as written (relative to the graph file, or absolute).
    pub path: String,
    /// A folder the node replaces as a whole (else one file).
    pub folder: bool,
}

type ParseFn = fn(
    Option<&relievo_ron::Node>,
    &[ParamSpec],
    &serde_json::Value,
) -> Result<ParsedParams, ParamError>;
type DefaultFn = fn() -> ParsedParams;
type RunFn = fn(&ParsedParams, &mut Io<'_>) -> Result<(), NodeError>;
type ReadsFn = fn(&ParsedParams) -> Vec<String>;

/// A node kind with its types erased: what the graph checker and the executor use.
pub struct NodeKind {
    /// [`Node::KIND`].
    pub kind: &'static str,
    /// [`Node::VERSION`].
    pub version: u32,
    /// [`Node::DOC`].
    pub doc: &'static str,
    /// Input ports.
    pub inputs: Vec<PortSpec>,
    /// Output ports.
    pub outputs: Vec<PortSpec>,
    /// Documented parameters.
    pub params: Vec<ParamSpec>,
    /// The parameter struct's own doc comment (how the parameters work together).
    pub params_doc: String,
    /// The parameter struct's JSON schema (where the constraints are declared).
    pub params_schema: serde_json::Value,
    parse: ParseFn,
    default: DefaultFn,
    run: RunFn,
    reads: ReadsFn,
}

impl std::fmt::Debug for NodeKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "NodeKind({} v{})", self.kind, self.version)
    }
}

impl NodeKind {
    fn of<N: Node>() -> Self {
        let mut ports = Ports::default();
        N::ports(&mut ports);
        let schema = params::schema::<N::Params>();
        NodeKind {
            kind: N::KIND,
            version: N::VERSION,
            doc: N::DOC,
            inputs: ports.inputs,
            outputs: ports.outputs,
            params: params::specs::<N::Params>(&schema),
            params_doc: params::struct_doc::<N::Params>(),
            params_schema: schema,
            parse: params::parse::<N::Params>,
            default: || ParsedParams::new(N::Params::default()),
            run: |p, io| N::run(p.get::<N::Params>(), io),
            reads: |p| N::reads(p.get::<N::Params>()),
        }
    }

    /// Parses this kind's parameters from the `params` value of a graph node (`None`: all
    /// defaults) and checks them against the constraints of the schema.
    ///
    /// # Errors
    /// [`ParamError`] at the offending span (none for a default that breaks a constraint,
    /// such as a required path left empty).
    pub fn parse_params(
        &self,
        node: Option<&relievo_ron::Node>,
    ) -> Result<ParsedParams, ParamError> {
        (self.parse)(node, &self.params, &self.params_schema)
    }

    /// Default parameters, unchecked (a required parameter may be empty).
    #[must_use]
    pub fn default_params(&self) -> ParsedParams {
        (self.default)()
    }

    /// Runs the node.
    ///
    /// # Errors
    /// The node's error.
    pub fn run(&self, params: &ParsedParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        (self.run)(params, io)
    }

    /// The files the node reads with these parameters, as written.
    #[must_use]
    pub fn reads(&self, params: &ParsedParams) -> Vec<String> {
        (self.reads)(params)
    }

    /// The output files and folders these parameters name, as written: every top-level
    /// parameter whose schema says `"x-relievo-output": "file"` or `"folder"` (declared on the
    /// field with `#[schemars(extend("x-relievo-output" = "file"))]`) and whose value is a
    /// non-empty string. The graph checker uses them to refuse two nodes writing one file, or a
    /// file inside a folder another node replaces as a whole.
    #[must_use]
    pub fn output_paths(&self, params: &ParsedParams) -> Vec<OutputPath> {
        let Some(props) = self
            .params_schema
            .get("properties")
            .and_then(serde_json::Value::as_object)
        else {
            return Vec::new();
        };
        props
            .iter()
            .filter_map(|(name, sub)| {
                let folder = match sub.get("x-relievo-output")?.as_str()? {
                    "file" => false,
                    "folder" => true,
                    _ => return None,
                };
                let path = params.json().get(name)?.as_str()?;
                (!path.is_empty()).then(|| OutputPath {
                    param: name.clone(),
                    path: path.to_string(),
                    folder,
                })
            })
            .collect()
    }

    /// The input port named `name`.
    #[must_use]
    pub fn input(&self, name: &str) -> Option<&PortSpec> {
        self.inputs.iter().find(|p| p.name == name)
    }

    /// The output port named `name`.
    #[must_use]
    pub fn output(&self, name: &str) -> Option<&PortSpec> {
        self.outputs.iter().find(|p| p.name == name)
    }

    /// The first line of the doc text.
    #[must_use]
    pub fn summary(&self) -> &'static str {
        self.doc.lines().next().unwrap_or("").trim()
    }
}

/// Every node kind the program knows, by name.
#[derive(Default, Debug, Clone)]
pub struct Registry {
    kinds: BTreeMap<&'static str, Arc<NodeKind>>,
}

impl Registry {
    /// An empty registry.
    #[must_use]
    pub fn new() -> Self {
        Registry::default()
    }

    /// Registers node kind `N`.
    ///
    /// # Panics
    /// When the kind name is already taken or is not of the form `family.verb` (lower-case
    /// ASCII, digits and `_`), or when two ports share a name: programming errors.
    pub fn add<N: Node>(&mut self) -> &mut Self {
        let k = NodeKind::of::<N>();
        assert!(
            valid_kind_name(k.kind),
            "node kind `{}` is not `family.verb`",
            k.kind
        );
        for ports in [&k.inputs, &k.outputs] {
            for (i, p) in ports.iter().enumerate() {
                assert!(
                    !ports[..i].iter().any(|q| q.name == p.name),
                    "node kind `{}` declares port `{}` twice",
                    k.kind,
                    p.name
                );
            }
        }
        let prev = self.kinds.insert(k.kind, Arc::new(k));
        assert!(prev.is_none(), "node kind `{}` registered twice", N::KIND);
        self
    }

    /// The kind named `name`.
    #[must_use]
    pub fn get(&self, name: &str) -> Option<&Arc<NodeKind>> {
        self.kinds.get(name)
    }

    /// All kinds, sorted by name.
    pub fn kinds(&self) -> impl Iterator<Item = &Arc<NodeKind>> {
        self.kinds.values()
    }

    /// All kind names, sorted.
    #[must_use]
    pub fn names(&self) -> Vec<&'static str> {
        self.kinds.keys().copied().collect()
    }
}

fn valid_kind_name(s: &str) -> bool {
    let mut parts = s.split('.');
    let ok = |p: &str| {
        !p.is_empty()
            && p.chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
    };
    matches!((parts.next(), parts.next(), parts.next()), (Some(a), Some(b), None) if ok(a) && ok(b))
}

#[cfg(test)]
mod tests {
    use super::*;
    use schemars::JsonSchema;
    use serde::{Deserialize, Serialize};

    /// Parameters of the test node.
    #[derive(Clone, Debug, Default, Serialize, Deserialize, JsonSchema)]
    #[serde(default, deny_unknown_fields)]
    struct BlurParams {
        /// Radius in pixels.
        radius: u32,
        /// Standard deviation.
        sigma: f64,
        /// Border handling.
        border: Border,
        /// Optional cap.
        cap: Option<f64>,
    }
    #[derive(Clone, Debug, Default, Serialize, Deserialize, JsonSchema)]
    enum Border {
        #[default]
        Clamp,
        Wrap,
    }

    struct Blur;
    impl Node for Blur {
        const KIND: &'static str = "test.blur";
        const VERSION: u32 = 3;
        const DOC: &'static str = "Blurs.\nMore text.";
        type Params = BlurParams;
        fn ports(p: &mut Ports) {
            p.input::<f64>("x", "in").output::<f64>("y", "out");
        }
        fn run(_: &BlurParams, io: &mut Io<'_>) -> Result<(), NodeError> {
            let x = *io.input::<f64>("x")?;
            io.set("y", x);
            Ok(())
        }
    }

    fn kind() -> Arc<NodeKind> {
        let mut r = Registry::new();
        r.add::<Blur>();
        r.get("test.blur").unwrap().clone()
    }

    #[test]
    fn params_are_documented_with_types_and_defaults() {
        let k = kind();
        let names: Vec<&str> = k.params.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, ["radius", "sigma", "border", "cap"]);
        assert_eq!(k.params[0].ty, "u32");
        assert_eq!(k.params[0].doc, "Radius in pixels.");
        assert_eq!(k.params[1].ty, "f64");
        assert_eq!(k.params[1].default, "0.0");
        assert_eq!(k.params[2].ty, "Clamp | Wrap");
        assert_eq!(k.params[2].default, "Clamp");
        assert_eq!(k.params[3].ty, "Option<f64>");
        assert_eq!(k.summary(), "Blurs.");
    }

    #[test]
    fn explicit_defaults_give_the_same_canonical_bytes() {
        let k = kind();
        let a = k.default_params();
        let src = "(radius: 0, border: Clamp)";
        let b = k
            .parse_params(Some(&relievo_ron::parse(src).unwrap()))
            .unwrap();
        assert_eq!(a.canonical(), b.canonical());
    }

    #[test]
    fn unknown_parameter_suggests_the_closest() {
        let k = kind();
        let src = "(radus: 2)";
        let e = k
            .parse_params(Some(&relievo_ron::parse(src).unwrap()))
            .unwrap_err();
        assert_eq!(e.help.as_deref(), Some("did you mean `radius`?"));
        let s = e.span.unwrap();
        assert_eq!(&src[s.start..s.end], "radus");
    }

    #[test]
    #[should_panic(expected = "registered twice")]
    fn duplicate_kind_panics() {
        let mut r = Registry::new();
        r.add::<Blur>().add::<Blur>();
    }

    #[test]
    fn kind_names_are_family_dot_verb() {
        assert!(valid_kind_name("image.load"));
        assert!(valid_kind_name("layers.coherent_rmse"));
        assert!(!valid_kind_name("image"));
        assert!(!valid_kind_name("Image.Load"));
        assert!(!valid_kind_name("a.b.c"));
    }
}
