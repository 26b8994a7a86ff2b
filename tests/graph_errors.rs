//! Every kind of graph error names the file, line, column and node, with a suggestion where
//! one is close.

mod common;
use common::Harness;

/// Loads `src`; returns its single error's Display (asserting there is exactly one).
fn one_error(src: &str) -> String {
    let h = Harness::new();
    let errs = h.load(src).expect_err("graph should be invalid");
    assert_eq!(errs.len(), 1, "expected one error, got {errs:#?}");
    errs[0].to_string()
}

#[test]
fn syntax_error() {
    let e = one_error("Graph(\n  nodes: {\n    \"a\": (kind: \"test.source\"\n  },\n)");
    assert!(e.starts_with("test.ron:4:3: syntax error"), "{e}");
}

#[test]
fn unknown_kind_suggests_the_closest() {
    let e = one_error("Graph(nodes: {\n  \"p\": (kind: \"image.lod\"),\n})");
    assert_eq!(
        e,
        "test.ron:2:15: node `p`: unknown node kind `image.lod` (did you mean `image.load`?)"
    );
}

#[test]
fn unknown_parameter_suggests_the_closest() {
    let e =
        one_error("Graph(nodes: {\n  \"s\": (kind: \"test.source\", params: (valeu: 1.0)),\n})");
    assert_eq!(
        e,
        "test.ron:2:39: node `s`: parameter error (test.source): unknown parameter `valeu` (did you mean `value`?)"
    );
}

#[test]
fn ill_typed_parameter_points_at_the_value() {
    let e = one_error(
        "Graph(nodes: {\n  \"s\": (kind: \"test.source\", params: (value: \"one\")),\n})",
    );
    assert!(e.starts_with("test.ron:2:46: node `s`: parameter error (test.source): invalid type: string \"one\", expected f64"), "{e}");
}

#[test]
fn bad_enum_variant_lists_the_choices() {
    let e = one_error(
        "Graph(nodes: {\n  \"p\": (kind: \"image.load\", params: (path: \"x.png\")),\n  \"r\": (kind: \"image.resize\", params: (scale: 0.5, filter: Lanczos), inputs: {\"image\": \"p.image\"}),\n})",
    );
    assert!(e.starts_with("test.ron:3:60: node `r`:"), "{e}");
    assert!(
        e.contains("unknown variant `Lanczos`") && e.contains("Lanczos3"),
        "{e}"
    );
}

#[test]
fn unknown_input_port() {
    let e = one_error(
        "Graph(nodes: {\n  \"a\": (kind: \"test.source\"),\n  \"b\": (kind: \"test.add\", inputs: {\"x\": \"a.y\", \"x3\": \"a.y\"}),\n})",
    );
    assert_eq!(
        e,
        "test.ron:3:48: node `b`: test.add has no input port `x3` (did you mean `x2`?)"
    );
}

#[test]
fn unknown_source_node() {
    let e = one_error(
        "Graph(nodes: {\n  \"painting\": (kind: \"test.source\"),\n  \"b\": (kind: \"test.add\", inputs: {\"x\": \"paintng.y\"}),\n})",
    );
    assert_eq!(
        e,
        "test.ron:3:41: node `b`: input `x` reads from unknown node `paintng` (did you mean `painting`?)"
    );
}

#[test]
fn unknown_output_port() {
    let e = one_error(
        "Graph(nodes: {\n  \"a\": (kind: \"test.source\"),\n  \"b\": (kind: \"test.add\", inputs: {\"x\": \"a.z\"}),\n})",
    );
    assert_eq!(
        e,
        "test.ron:3:41: node `b`: node `a` (test.source) has no output `z` (did you mean `a.y`?)"
    );
}

#[test]
fn type_mismatch_between_ports() {
    let e = one_error(
        "Graph(nodes: {\n  \"a\": (kind: \"test.source\"),\n  \"g\": (kind: \"image.gray\", inputs: {\"image\": \"a.y\"}),\n})",
    );
    assert_eq!(
        e,
        "test.ron:3:47: node `g`: type mismatch: input `image` of image.gray takes Image, but `a.y` is f64"
    );
}

#[test]
fn missing_required_input() {
    let e = one_error("Graph(nodes: {\n  \"b\": (kind: \"test.add\"),\n})");
    assert_eq!(
        e,
        "test.ron:2:3: node `b`: required input `x` (f64) of test.add is not connected (add `inputs: {\"x\": \"node.port\"}`)"
    );
}

#[test]
fn cycle_names_its_nodes() {
    let e = one_error(
        "Graph(nodes: {\n  \"a\": (kind: \"test.add\", inputs: {\"x\": \"c.y\"}),\n  \"b\": (kind: \"test.add\", inputs: {\"x\": \"a.y\"}),\n  \"c\": (kind: \"test.add\", inputs: {\"x\": \"b.y\"}),\n})",
    );
    assert!(
        e.starts_with("test.ron:2:41: node `a`: cycle: a → b → c → a"),
        "{e}"
    );
}

#[test]
fn self_loop_is_a_cycle() {
    let e =
        one_error("Graph(nodes: {\n  \"a\": (kind: \"test.add\", inputs: {\"x\": \"a.y\"}),\n})");
    assert!(e.contains("cycle: a → a"), "{e}");
}

#[test]
fn duplicate_node_id() {
    let e = one_error(
        "Graph(nodes: {\n  \"a\": (kind: \"test.source\"),\n  \"a\": (kind: \"test.source\"),\n})",
    );
    assert_eq!(e, "test.ron:3:3: node `a`: node id `a` is used twice");
}

#[test]
fn unknown_node_field() {
    let e = one_error("Graph(nodes: {\n  \"a\": (kind: \"test.source\", parms: (value: 1.0)),\n})");
    assert_eq!(
        e,
        "test.ron:2:30: node `a`: unknown node field `parms` (did you mean `params`?)"
    );
}

#[test]
fn every_error_is_reported_not_just_the_first() {
    let h = Harness::new();
    let errs = h
        .load("Graph(nodes: {\n  \"a\": (kind: \"nope.x\"),\n  \"b\": (kind: \"test.source\", params: (v: 1)),\n})")
        .unwrap_err();
    assert_eq!(errs.len(), 2);
    assert_eq!((errs[0].line, errs[1].line), (2, 3));
}

#[test]
fn override_of_unknown_node() {
    let h = Harness::new();
    let errs = h
        .load_with(
            "Graph(nodes: {\"source\": (kind: \"test.source\")})",
            &["sourc.value=2.0"],
        )
        .unwrap_err();
    assert_eq!(errs.len(), 1);
    assert_eq!(
        errs[0].to_string(),
        "--set:1:1: node `sourc`: `--set sourc.value=2.0`: the graph has no node `sourc` (did you mean `source`?)"
    );
}

#[test]
fn ill_typed_override_points_into_the_override() {
    let h = Harness::new();
    let errs = h
        .load_with(
            "Graph(nodes: {\"s\": (kind: \"test.source\")})",
            &["s.value=true"],
        )
        .unwrap_err();
    assert_eq!(errs.len(), 1);
    let e = errs[0].to_string();
    assert!(e.starts_with("--set:1:9: node `s`: `--set s.value=true`: parameter error (test.source): invalid type: boolean `true`, expected f64"), "{e}");
}

#[test]
fn unknown_override_parameter() {
    let h = Harness::new();
    let errs = h
        .load_with(
            "Graph(nodes: {\"s\": (kind: \"test.source\")})",
            &["s.vale=1.0"],
        )
        .unwrap_err();
    let e = errs[0].to_string();
    assert!(
        e.starts_with("--set:1:3: node `s`:") && e.contains("did you mean `value`?"),
        "{e}"
    );
}

#[test]
fn rendered_diagnostic_shows_the_source_line() {
    let h = Harness::new();
    let errs = h
        .load("Graph(nodes: {\n  \"p\": (kind: \"image.lod\"),\n})")
        .unwrap_err();
    let s = errs[0].snippet_source.clone();
    assert!(s.contains("image.lod"));
    let span = errs[0].span;
    assert_eq!(&s[span.start..span.end], "\"image.lod\"");
}

/// A required path left out is refused when the graph loads, at its node, by the schema's
/// `length(min = 1)`: the nodes that read or write one no longer check it when they run.
#[test]
fn a_required_path_left_out_is_refused_at_its_node() {
    let h = Harness::new();
    for (kind, param) in [
        ("image.load", "path"),
        ("image.save", "path"),
        ("layers.save", "dir"),
        ("strokes.save", "dir"),
        ("strokes.load", "dir"),
        ("relief.save_heightmap", "path"),
        ("mesh.save_obj", "path"),
        ("mesh.save_glb", "path"),
        ("mesh.save_stl", "path"),
        ("edit.animate", "glb"),
    ] {
        for params in ["", ", params: ()", &format!(", params: ({param}: \"\")")] {
            let src = format!("Graph(nodes: {{\n  \"n\": (kind: \"{kind}\"{params}),\n}})");
            let errs = h.load(&src).expect_err(kind);
            let want = format!("node `n`: parameter error ({kind}): `{param}` is required");
            assert!(
                errs.iter()
                    .any(|e| e.to_string().starts_with("test.ron:2:")
                        && e.to_string().contains(&want)),
                "{kind} {params}: {errs:#?}"
            );
        }
    }
}
