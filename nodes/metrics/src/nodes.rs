//! The graph node of this crate: a thin adapter over [`crate::evaluate`].

use relievo_node::{Io, Node, NodeError, Ports, Registry};
use relievo_types::StrokeSet;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Registers `metrics.strokes`.
pub fn register(r: &mut Registry) {
    r.add::<Strokes>();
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
        p.input::<StrokeSet>("pred", "the predicted (extracted) strokes")
            .input::<StrokeSet>("truth", "the true strokes, same size")
            .output::<String>("metrics", "the metrics as pretty-printed JSON");
    }
    fn run(params: &StrokesParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let pred = io.input::<StrokeSet>("pred")?;
        let truth = io.input::<StrokeSet>("truth")?;
        let m = crate::evaluate_with(pred, truth, params.regions)?;
        let json = serde_json::to_string_pretty(&m).expect("metrics serialise");
        if !params.report.is_empty() {
            let mut bytes = json.clone().into_bytes();
            bytes.push(b'\n');
            io.write_file(&io.resolve(&params.report), &bytes)?;
        }
        io.set("metrics", json);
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
        assert_eq!(r.names(), ["metrics.strokes"]);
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
}
