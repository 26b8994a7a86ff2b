//! The graph nodes of this crate: `metrics.strokes` and `metrics.edges`, thin adapters over
//! [`crate::evaluate_with`] and [`crate::edges::edge_score`].

use relievo_node::{Io, Node, NodeError, Ports, Registry};
use relievo_types::{Image, StrokeSet};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Registers `metrics.strokes` and `metrics.edges`.
pub fn register(r: &mut Registry) {
    r.add::<Strokes>().add::<Edges>();
}

/// The metrics as pretty JSON, also written (with a final newline) to `report` unless empty.
fn report<T: Serialize>(io: &Io<'_>, metrics: &T, report: &str) -> Result<String, NodeError> {
    let json = serde_json::to_string_pretty(metrics)?;
    if !report.is_empty() {
        let mut bytes = json.clone().into_bytes();
        bytes.push(b'\n');
        io.write_file(&io.resolve(report), &bytes)?;
    }
    Ok(json)
}

/// Parameters of `metrics.strokes`.
#[derive(Clone, Debug, Default, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct StrokesParams {
    /// Optional JSON report file, relative to the graph file; empty: write none.
    #[schemars(extend("x-relievo-output" = "file"))]
    pub report: String,
    /// Which pixels make a stroke's region: `Labels` (the label map's visible, disjoint
    /// regions; the thesis's reading) or `Amodal` (each stroke's own opacity above 0.5,
    /// hidden parts included, so regions may overlap; label pixels outside the stroke's box
    /// count too). Stroke benchmarks with amodal truth (`relievo bench-strokes`) use `Amodal`.
    pub regions: crate::Regions,
}

relievo_node::inputs! {
    /// The inputs of `metrics.strokes`.
    pub struct StrokesIn {
        /// the predicted (extracted) strokes
        pred: StrokeSet,
        /// the true strokes, same size
        truth: StrokeSet,
    }
}
relievo_node::outputs! {
    /// The outputs of `metrics.strokes`.
    pub struct StrokesOut {
        /// the metrics as pretty-printed JSON
        metrics: String,
    }
}

/// `metrics.strokes`.
pub struct Strokes;
impl Node for Strokes {
    const KIND: &'static str = "metrics.strokes";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Scores predicted strokes against true ones.\n\
        Valid rate and detection rate (thesis 4.3, 80 % coverage), mean IoU (Eq. 5.6) of each \
        true stroke with its best-matching prediction, pixel accuracy, alpha MSE (Eq. 5.7) of \
        each prediction against its best-matching true stroke, and precision / recall / F1 of \
        the one-to-one matching at IoU > 0.5 (greedy by IoU). Regions come from the label maps \
        (`regions: Labels`) or from each stroke's opacity above 0.5 (`regions: Amodal`); ids \
        need not agree. Output: the metrics as pretty JSON, also written to `report` when given.";
    type Params = StrokesParams;
    fn ports(p: &mut Ports) {
        StrokesIn::declare(p);
        StrokesOut::declare(p);
    }
    fn run(params: &StrokesParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let i = StrokesIn::read(io)?;
        let m = crate::evaluate_with(i.pred, i.truth, params.regions)?;
        let metrics = report(io, &m, &params.report)?;
        StrokesOut { metrics }.write(io);
        Ok(())
    }
}

/// Parameters of `metrics.edges`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct EdgesParams {
    /// A pixel of `pred` is an edge where its value exceeds this (edge probability).
    #[schemars(range(min = 0, max = 1))]
    pub threshold: f32,
    /// Optional JSON report file, relative to the graph file; empty: write none.
    #[schemars(extend("x-relievo-output" = "file"))]
    pub report: String,
}

impl Default for EdgesParams {
    fn default() -> Self {
        EdgesParams {
            threshold: 0.5,
            report: String::new(),
        }
    }
}

relievo_node::inputs! {
    /// The inputs of `metrics.edges`.
    pub struct EdgesIn {
        /// predicted edge probability (first channel), e.g. edges.predict's edges
        pred: Image,
        /// the true edge map (first channel, edges above 0.5), e.g. synth.paint's edges
        truth: Image,
    }
}
relievo_node::outputs! {
    /// The outputs of `metrics.edges`.
    pub struct EdgesOut {
        /// precision, recall and F-score as pretty-printed JSON
        metrics: String,
    }
}

/// The first channel of `img`, row-major.
fn first_channel(img: &Image) -> impl Iterator<Item = f32> + '_ {
    img.as_slice()
        .iter()
        .step_by(img.channels().max(1))
        .copied()
}

/// `metrics.edges`.
pub struct Edges;
impl Node for Edges {
    const KIND: &'static str = "metrics.edges";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Scores a predicted edge map against the true one (DStroke's edge \
        net, thesis 5.2).\n\
        Pixel precision, recall and F-score of `pred` thresholded at `threshold`, with a \
        one-pixel tolerance: a predicted (true) edge pixel is correct when a true (predicted) \
        edge pixel is the same pixel or one of its 4 neighbours. Output: the scores as pretty \
        JSON, also written to `report` when given.";
    type Params = EdgesParams;
    fn ports(p: &mut Ports) {
        EdgesIn::declare(p);
        EdgesOut::declare(p);
    }
    fn run(params: &EdgesParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let EdgesIn { pred, truth } = EdgesIn::read(io)?;
        let (w, h) = (pred.width(), pred.height());
        if (truth.width(), truth.height()) != (w, h) {
            return Err(NodeError::msg(format!(
                "the predicted edges are {w}x{h} but the true edges {}x{}",
                truth.width(),
                truth.height()
            )));
        }
        let p: Vec<f32> = first_channel(pred).collect();
        let t: Vec<bool> = first_channel(truth).map(|v| v > 0.5).collect();
        let score = crate::edges::edge_score(&p, &t, w, h, params.threshold)?;
        let metrics = report(io, &score, &params.report)?;
        EdgesOut { metrics }.write(io);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use relievo_node::{AnyValue, NodeEnv, Progress};
    use relievo_types::{Image, Stroke};
    use std::collections::BTreeMap;
    use std::path::{Path, PathBuf};

    struct Env(PathBuf);
    impl NodeEnv for Env {
        fn resolve(&self, path: &str) -> PathBuf {
            self.0.join(path)
        }
        fn write_file(&self, path: &Path, bytes: &[u8]) -> std::io::Result<()> {
            std::fs::create_dir_all(path.parent().unwrap())?;
            std::fs::write(path, bytes)
        }
        fn progress(&self, _: &str, _: u64) -> Progress {
            Progress::hidden()
        }
    }

    fn one(w: u32) -> StrokeSet {
        StrokeSet {
            width: w,
            height: 1,
            strokes: vec![Stroke {
                id: 1,
                layer: 0,
                color: [0, 0, 0],
                bbox: [0, 0, w, 1],
                alpha: vec![1.0; w as usize],
            }],
            labels: vec![1; w as usize],
            painting: Image::filled(w as usize, 1, 3, 0.0),
        }
    }

    #[test]
    fn node_outputs_json_and_writes_the_report() {
        let mut r = Registry::new();
        register(&mut r);
        assert_eq!(r.names(), ["metrics.edges", "metrics.strokes"]);
        let kind = r.get("metrics.strokes").unwrap();
        let tmp = tempfile::tempdir().unwrap();
        let env = Env(tmp.path().to_owned());
        let mut inputs = BTreeMap::new();
        inputs.insert("pred", AnyValue::new(one(3)));
        inputs.insert("truth", AnyValue::new(one(3)));
        let params = StrokesParams {
            report: "out/metrics.json".to_owned(),
            ..StrokesParams::default()
        };
        let mut io = Io::new("m", &inputs, &kind.outputs, &env);
        Strokes::run(&params, &mut io).unwrap();
        let out = io.into_outputs();
        let json = out["metrics"].downcast_ref::<String>().unwrap();
        let v: serde_json::Value = serde_json::from_str(json).unwrap();
        assert_eq!(v["mean_iou"], 1.0);
        assert_eq!(v["n_true"], 1);
        let file = std::fs::read_to_string(tmp.path().join("out/metrics.json")).unwrap();
        assert_eq!(file, format!("{json}\n"));

        // Different sizes: an error, not a panic; no report written.
        let mut inputs = BTreeMap::new();
        inputs.insert("pred", AnyValue::new(one(3)));
        inputs.insert("truth", AnyValue::new(one(4)));
        let mut io = Io::new("m", &inputs, &kind.outputs, &env);
        let e = Strokes::run(&StrokesParams::default(), &mut io).unwrap_err();
        assert!(e.message().contains("3x1"), "{e}");
    }

    #[test]
    fn edges_node_scores_a_shifted_edge_and_refuses_other_sizes() {
        let mut r = Registry::new();
        register(&mut r);
        let kind = r.get("metrics.edges").unwrap();
        let tmp = tempfile::tempdir().unwrap();
        let env = Env(tmp.path().to_owned());
        let (w, h) = (6, 3);
        let col = |c: usize| {
            Image::from_vec(
                w,
                h,
                1,
                (0..w * h)
                    .map(|i| f32::from(u8::from(i % w == c)))
                    .collect(),
            )
            .unwrap()
        };
        let mut inputs = BTreeMap::new();
        inputs.insert("pred", AnyValue::new(col(2)));
        inputs.insert("truth", AnyValue::new(col(1)));
        let params = EdgesParams {
            report: "edges.json".into(),
            ..EdgesParams::default()
        };
        let mut io = Io::new("e", &inputs, &kind.outputs, &env);
        Edges::run(&params, &mut io).unwrap();
        let out = io.into_outputs();
        let v: serde_json::Value =
            serde_json::from_str(out["metrics"].downcast_ref::<String>().unwrap()).unwrap();
        assert_eq!(v["f_score"], 1.0);
        assert!(tmp.path().join("edges.json").exists());
        inputs.insert("truth", AnyValue::new(Image::filled(w + 1, h, 1, 0.0)));
        let mut io = Io::new("e", &inputs, &kind.outputs, &env);
        let e = Edges::run(&EdgesParams::default(), &mut io).unwrap_err();
        assert!(e.message().contains("7x3"), "{e}");
    }
}
