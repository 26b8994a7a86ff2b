//! `layers.coherent_rmse`: thesis Table 4.1 over [`crate::coherent_rmse`].

use super::inputs::srgb_pixels;
use crate::coherent::{CoherentRmse, coherent_rmse};
use crate::report::table_4_1;
use crate::stack::LayerStack;
use relievo_node::{Io, Node, NodeError, Ports};
use relievo_types::Image;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// Parameters of `layers.coherent_rmse`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct CoherentRmseParams {
    /// Name of the painting in the table.
    pub painting: String,
    /// Label of the `layers` column (e.g. `Eq. 4.9`).
    pub label: String,
    /// Label of the `baseline` column (e.g. `Eq. 4.3`).
    pub baseline_label: String,
    /// Optional CSV file (relative to the graph file): painting, layers, layer, one column per stack.
    #[schemars(extend("x-relievo-output" = "file"))]
    pub csv: String,
    /// Optional text file with the readable table.
    #[schemars(extend("x-relievo-output" = "file"))]
    pub table: String,
}

relievo_node::inputs! {
    /// The inputs of `layers.coherent_rmse`.
    pub struct CoherentRmseIn {
        /// the layers to score
        layers: LayerStack,
        /// layers to compare against, same palette size
        baseline: Option<LayerStack>,
        /// coherent lines (flow.coherent_lines), the stack's size
        lines: Image,
        /// the painting, to report each stack's reconstruction RMSE too
        painting: Option<Image>,
    }
}
relievo_node::outputs! {
    /// The outputs of `layers.coherent_rmse`.
    pub struct CoherentRmseOut {
        /// the Table 4.1 comparison as readable text
        table: String,
        /// the same figures as JSON: per-layer RMSE and their mean for `layers` (and
        /// `baseline`), reconstruction RMSE (0–255) when the painting is given
        report: String,
    }
}

/// `layers.coherent_rmse`.
pub struct CoherentRmseNode;
impl Node for CoherentRmseNode {
    const KIND: &'static str = "layers.coherent_rmse";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Opacity RMSE of coherent lines on layers (thesis Table 4.1).\n\
        Per layer (background excluded), RMSE = Σ_l sqrt(Σ_j (α_{l,j} − ᾱ_l)² / n_l) over the \
        coherent lines l (8-connected components of the line mask). With a `baseline` stack \
        (e.g. Eq. 4.3 beside Eq. 4.9) both columns are reported and the layers where `layers` \
        is lower are counted. Output: the readable table; optionally CSV and text files.";
    type Params = CoherentRmseParams;
    fn ports(p: &mut Ports) {
        CoherentRmseIn::declare(p);
        CoherentRmseOut::declare(p);
    }
    fn run(params: &CoherentRmseParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let CoherentRmseIn {
            layers: stack,
            baseline,
            lines,
            painting,
        } = CoherentRmseIn::read(io)?;
        let score = |s: &LayerStack| -> Result<CoherentRmse, NodeError> {
            if (lines.width(), lines.height()) != (s.width, s.height) {
                return Err(NodeError::msg(format!(
                    "the lines are {}x{} but the layers are {}x{} (a preview solve is smaller: score full solves)",
                    lines.width(),
                    lines.height(),
                    s.width,
                    s.height
                )));
            }
            Ok(coherent_rmse(
                &s.alphas,
                s.len() - 1,
                &relievo_nodes_flow::lines_mask(lines),
                s.width,
                s.height,
            ))
        };
        let a = score(stack)?;
        let b = baseline.map(|b| {
            if b.palette != stack.palette {
                return Err(NodeError::msg(
                    "the baseline's palette or layer order differs from the stack's: Table 4.1 compares \
                     layer by layer, so solve both with the same palette and `order: Given`",
                ));
            }
            score(b)
        });
        let b = b.transpose()?;
        let label = if params.label.is_empty() {
            "layers"
        } else {
            &params.label
        };
        let base = if params.baseline_label.is_empty() {
            "baseline"
        } else {
            &params.baseline_label
        };
        let painting_name = if params.painting.is_empty() {
            "painting"
        } else {
            &params.painting
        };
        let (csv, mut table) = table_4_1(painting_name, label, base, stack.len(), &a, b.as_ref());
        // Means over the layers (background excluded), so sweeps can plot one figure per stack.
        let mean = |s: &CoherentRmse| {
            if s.per_layer.is_empty() {
                0.0
            } else {
                s.per_layer.iter().sum::<f64>() / s.per_layer.len() as f64
            }
        };
        let mut report = serde_json::json!({
            "lines": a.lines,
            "line_pixels": a.line_pixels,
            "coherent_rmse": mean(&a),
            "coherent_rmse_per_layer": a.per_layer,
        });
        if let Some(b) = &b {
            report["baseline_coherent_rmse"] = serde_json::json!(mean(b));
            report["baseline_coherent_rmse_per_layer"] = serde_json::json!(b.per_layer);
        }
        if let Some(p) = painting {
            let px = srgb_pixels(p)?;
            let rmse = |s: &LayerStack| -> Result<f64, NodeError> {
                if px.len() != s.width * s.height {
                    return Err(NodeError::msg(format!(
                        "the painting is {}x{} but the layers are {}x{}",
                        p.width(),
                        p.height(),
                        s.width,
                        s.height
                    )));
                }
                let sq: f64 = s
                    .composite_srgb()
                    .iter()
                    .zip(&px)
                    .map(|(c, q)| (0..3).map(|k| f64::from(c[k] - q[k]).powi(2)).sum::<f64>())
                    .sum();
                Ok((sq / (3 * px.len()) as f64).sqrt() * 255.0)
            };
            let _ = write!(
                table,
                "reconstruction RMSE (0–255): {label} {:.3}",
                rmse(stack)?
            );
            if let Some(b) = baseline {
                let _ = write!(table, ", {base} {:.3}", rmse(b)?);
                report["baseline_reconstruction_rmse"] = serde_json::json!(rmse(b)?);
            }
            report["reconstruction_rmse"] = serde_json::json!(rmse(stack)?);
            table.push('\n');
        }
        if !params.csv.is_empty() {
            io.write_file(&io.resolve(&params.csv), csv.as_bytes())?;
        }
        if !params.table.is_empty() {
            io.write_file(&io.resolve(&params.table), table.as_bytes())?;
        }
        CoherentRmseOut {
            table,
            report: serde_json::to_string_pretty(&report).expect("report serialises"),
        }
        .write(io);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use relievo_node::{AnyValue, MemoryEnv, Registry};
    use std::collections::BTreeMap;

    fn stack(palette: Vec<[f32; 3]>, alphas: Vec<f32>) -> LayerStack {
        LayerStack {
            width: 3,
            height: 1,
            palette,
            alphas,
        }
    }

    fn table(layers: LayerStack, baseline: LayerStack) -> Result<String, NodeError> {
        let mut r = Registry::new();
        super::super::register(&mut r);
        let kind = r.get("layers.coherent_rmse").unwrap();
        let mut inputs = BTreeMap::new();
        inputs.insert("layers", AnyValue::new(layers));
        inputs.insert("baseline", AnyValue::new(baseline));
        inputs.insert(
            "lines",
            AnyValue::new(Image::from_vec(3, 1, 1, vec![1.0, 1.0, 0.0]).unwrap()),
        );
        let env = MemoryEnv::default();
        let mut io = Io::new("t", &inputs, &kind.outputs, &env);
        CoherentRmseNode::run(&CoherentRmseParams::default(), &mut io)?;
        Ok(io.into_outputs()["table"]
            .downcast_ref::<String>()
            .unwrap()
            .clone())
    }

    #[test]
    fn table_4_1_counts_the_layers_where_the_lines_are_more_uniform() {
        let pal = vec![[1.0; 3], [1.0, 0.0, 0.0]];
        // One line of two pixels: opacities (0.2, 0.8) in the baseline, (0.5, 0.5) in the stack.
        let t = table(
            stack(pal.clone(), vec![0.5, 0.5, 0.0]),
            stack(pal, vec![0.2, 0.8, 0.0]),
        )
        .unwrap();
        assert!(t.contains("lower than baseline on 1 of 1 layers"), "{t}");
    }

    #[test]
    fn table_4_1_refuses_stacks_in_different_orders() {
        let a = stack(
            vec![[1.0; 3], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
            vec![0.0; 6],
        );
        let b = stack(
            vec![[1.0; 3], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]],
            vec![0.0; 6],
        );
        let e = table(a, b).unwrap_err();
        assert!(e.message().contains("order: Given"), "{e}");
    }
}
