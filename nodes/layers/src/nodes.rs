//! The graph nodes of this crate: thin adapters over [`crate::solve`] and
//! [`crate::coherent_rmse`], plus saving a stack as PNGs.

use crate::coherent::{CoherentRmse, coherent_rmse};
use crate::order::search_order;
pub use crate::solve::OrderChoice;
use crate::solve::{SolveInput, SolveParams, solve};
use crate::stack::LayerStack;
use relievo_node::{Io, Node, NodeError, Ports, Registry};
use relievo_nodes_flow::FlowField;
use relievo_nodes_image::io::{EncodeOptions, encode_png};
use relievo_nodes_image::srgb::{eotf, oetf};
use relievo_nodes_palette::Palette;
use relievo_types::Image;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// Registers `layers.solve`, `layers.save`, `layers.coherent_rmse`, `layers.grow_palette` and
/// `layers.inpaint`.
pub fn register(r: &mut Registry) {
    r.add::<Solve>().add::<Save>().add::<CoherentRmseNode>();
    crate::nodes_grow::register_growth(r);
}

/// The painting as sRGB-encoded RGB triples (the space Tan et al. and the palette work in).
fn srgb_pixels(img: &Image) -> Result<Vec<[f32; 3]>, NodeError> {
    let c = img.channels();
    let s = img.as_slice();
    match c {
        1 | 2 => Ok(s.chunks_exact(c).map(|p| [oetf(p[0]); 3]).collect()),
        3 | 4 => Ok(s
            .chunks_exact(c)
            .map(|p| [oetf(p[0]), oetf(p[1]), oetf(p[2])])
            .collect()),
        _ => Err(NodeError::msg(format!(
            "layers.solve: images with {c} channels are not supported"
        ))),
    }
}

fn linear_image(width: usize, height: usize, px: &[[f32; 3]]) -> Image {
    let data: Vec<f32> = px.iter().flat_map(|p| p.map(eotf)).collect();
    Image::from_vec(width, height, 3, data).expect("sizes agree")
}

/// The painting, flow and lines of a solve, checked against the parameters: what
/// `layers.solve` and `layers.grow_palette` both read from their ports.
pub(crate) struct SolveInputs<'a> {
    width: usize,
    height: usize,
    pixels: Vec<[f32; 3]>,
    tangents: Option<&'a [[f32; 2]]>,
    mask: Option<Vec<bool>>,
}

impl<'a> SolveInputs<'a> {
    /// Reads the `image`, `flow` and `lines` ports. `prefix` names where the weights live in
    /// the node's parameters (`""` or `"solve."`), for the error messages.
    pub(crate) fn gather(
        io: &'a Io<'_>,
        params: &SolveParams,
        prefix: &str,
    ) -> Result<Self, NodeError> {
        let img = io.input::<Image>("image")?;
        let flow = io.optional_input::<FlowField>("flow")?;
        let lines = io.optional_input::<Image>("lines")?;
        let (w, h) = (img.width(), img.height());
        if params.w_flow != 0.0 && flow.is_none() {
            return Err(NodeError::msg(format!(
                "{prefix}w_flow = {} but no `flow` input: connect a flow.etf output, or set {prefix}w_flow: 0 (Eq. 4.3)",
                params.w_flow
            )));
        }
        if params.w_edge != 0.0 && lines.is_none() {
            return Err(NodeError::msg(format!(
                "{prefix}w_edge = {} but no `lines` input: connect a flow.coherent_lines output, or set {prefix}w_edge: 0 (Eq. 4.3)",
                params.w_edge
            )));
        }
        let tangents = match flow {
            Some(f) if f.size() != (w, h) => {
                let (fw, fh) = f.size();
                return Err(NodeError::msg(format!(
                    "the flow is {fw}x{fh} but the image is {w}x{h}"
                )));
            }
            Some(f) => Some(f.tangents()),
            None => None,
        };
        let mask = match lines {
            Some(l) if (l.width(), l.height()) != (w, h) => {
                return Err(NodeError::msg(format!(
                    "the lines are {}x{} but the image is {w}x{h}",
                    l.width(),
                    l.height()
                )));
            }
            Some(l) => Some(relievo_nodes_flow::lines_mask(l)),
            None => None,
        };
        Ok(SolveInputs {
            width: w,
            height: h,
            pixels: srgb_pixels(img)?,
            tangents,
            mask,
        })
    }

    /// The solver's input with `palette`.
    pub(crate) fn input<'b>(&'b self, palette: &'b [[f32; 3]]) -> SolveInput<'b> {
        SolveInput {
            width: self.width,
            height: self.height,
            image: &self.pixels,
            palette,
            flow: self.tangents,
            lines: self.mask.as_deref(),
        }
    }
}

/// The layer order `params.order` asks for: the palette's, or the searched one.
pub(crate) fn ordered(
    given: &SolveInput<'_>,
    params: &SolveParams,
) -> Result<Vec<usize>, NodeError> {
    match params.order {
        OrderChoice::Given => Ok((0..given.palette.len()).collect()),
        OrderChoice::Search => search_order(given, params, params.order_side, 4)
            .map_err(|e| NodeError::msg(e.to_string())),
    }
}

/// `layers.solve`.
pub struct Solve;
impl Node for Solve {
    const KIND: &'static str = "layers.solve";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Per-pixel opacities of single-colour layers (thesis §4.1.2–4.1.3).\n\
        Explains the painting as the palette's colours composited \"over\" an opaque background \
        (Eq. 4.1/4.2) and minimises E = ω_p E_polynomial + ω_o E_opaque + ω_s E_spatial + \
        ω_f E_flow + ω_e E_edge (Eq. 4.3 / 4.9) over α ∈ [0, 1] with a bounded quasi-Newton \
        method (projected L-BFGS, analytic gradients) on an image pyramid, each level starting \
        from the upsampled coarser solution. Defaults: Eq. 4.9. E_opaque carries Tan et al.'s \
        minus sign (it rewards transparent layers: sparse opacities). Colours are compared \
        sRGB-encoded, as the palette is built. The layers composite in the palette's order \
        unless `order: Search`. `preview` stops at a low resolution.";
    type Params = SolveParams;
    fn ports(p: &mut Ports) {
        p.input::<Image>("image", "the painting (linear light; grey or colour)")
            .input::<Palette>("palette", "layer colours, background first (palette.hull)")
            .optional_input::<FlowField>("flow", "edge tangent flow for E_flow (flow.etf)")
            .optional_input::<Image>("lines", "coherent lines for E_edge (flow.coherent_lines)")
            .output::<LayerStack>(
                "layers",
                "the palette in compositing order and every layer's opacity",
            )
            .output::<Image>("recomposite", "the layers composited (Eq. 4.2), linear RGB")
            .output::<Image>(
                "error",
                "per-pixel RMS reconstruction error, sRGB [0, 1] units, 1 channel",
            )
            .output::<String>(
                "report",
                "RMSE (0–255), palette and per-level solver figures as JSON",
            );
    }
    fn run(params: &SolveParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let palette = io.input::<Palette>("palette")?;
        let inputs = SolveInputs::gather(io, params, "")?;
        let given = inputs.input(palette.colors());
        let order = ordered(&given, params)?;
        let colors: Vec<[f32; 3]> = order.iter().map(|&i| palette.colors()[i]).collect();
        let input = SolveInput {
            palette: &colors,
            ..given
        };
        let out = solve(&input, params).map_err(|e| NodeError::msg(e.to_string()))?;
        let report = serde_json::json!({
            "width": out.width,
            "height": out.height,
            "layers": palette.len(),
            "rmse_0_255": out.rmse_255,
            "palette_srgb_0_255": order.iter().map(|&i| palette.to_u8()[i]).collect::<Vec<_>>(),
            "order": order,
            "levels": out.levels,
        });
        let stack = LayerStack {
            width: out.width,
            height: out.height,
            palette: colors,
            alphas: out.alphas,
        };
        io.set(
            "report",
            serde_json::to_string_pretty(&report).expect("report serialises"),
        );
        io.set(
            "recomposite",
            linear_image(out.width, out.height, &out.recomposite),
        );
        io.set(
            "error",
            Image::from_vec(out.width, out.height, 1, out.error).expect("sizes agree"),
        );
        io.set("layers", stack);
        Ok(())
    }
}

/// Parameters of `layers.save`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct SaveParams {
    /// Output directory, relative to the graph file. Writes `layer_0.png` … (RGBA: the layer's
    /// colour with its opacity as alpha; layer 0 is the opaque background), `alpha_1.png` …
    /// (opacity as grey) and `layers.png`, a contact sheet of every layer over a checkerboard.
    #[schemars(length(min = 1), extend("x-relievo-output" = "folder"))]
    pub dir: String,
}

/// `layers.save`.
pub struct Save;
impl Node for Save {
    const KIND: &'static str = "layers.save";
    // 2: the folder is written (and recorded in the cache) as a whole.
    const VERSION: u32 = 2;
    const DOC: &'static str = "Saves a layer stack as PNGs: one RGBA image per layer, each opacity \
        map as grey, and a contact sheet (every layer over a checkerboard, side by side).\n\
        The folder is replaced as a whole, so no file of an earlier, larger stack stays behind; \
        the node owns the folder (other outputs belong elsewhere).";
    type Params = SaveParams;
    fn ports(p: &mut Ports) {
        p.input::<LayerStack>("layers", "the layers to save");
    }
    fn run(params: &SaveParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        if params.dir.is_empty() {
            return Err(NodeError::msg("layers.save needs `dir`"));
        }
        let stack = io.input::<LayerStack>("layers")?;
        let opts = EncodeOptions::default();
        let mut files = Vec::with_capacity(2 * stack.len());
        for i in 0..stack.len() {
            files.push((format!("layer_{i}.png"), encode_png(&stack.rgba(i), &opts)?));
            if i > 0 {
                let linear = EncodeOptions {
                    transfer: relievo_nodes_image::io::Transfer::Linear,
                    ..opts
                };
                files.push((
                    format!("alpha_{i}.png"),
                    encode_png(&stack.alpha_image(i), &linear)?,
                ));
            }
        }
        files.push((
            "layers.png".to_string(),
            encode_png(&contact_sheet(stack), &opts)?,
        ));
        // The folder is replaced whole: no layer file of an earlier, larger stack stays.
        io.write_folder(&io.resolve(&params.dir), &files)
    }
}

/// Every layer over a light checkerboard, side by side with a 4-pixel gap (linear RGB).
#[must_use]
pub fn contact_sheet(stack: &LayerStack) -> Image {
    let (w, h, n) = (stack.width, stack.height, stack.len());
    let gap = 4;
    let sw = n * w + (n.saturating_sub(1)) * gap;
    let mut data = vec![1.0f32; sw * h * 3];
    for i in 0..n {
        let col = stack.palette[i].map(eotf);
        let a = stack.alpha(i);
        for y in 0..h {
            for x in 0..w {
                let check = if ((x / 8) + (y / 8)) % 2 == 0 {
                    0.8
                } else {
                    0.55
                };
                let al = a[y * w + x];
                let o = (y * sw + i * (w + gap) + x) * 3;
                for c in 0..3 {
                    data[o + c] = al * col[c] + (1.0 - al) * check;
                }
            }
        }
    }
    Image::from_vec(sw, h, 3, data).expect("sizes agree")
}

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
        p.input::<LayerStack>("layers", "the layers to score")
            .optional_input::<LayerStack>(
                "baseline",
                "layers to compare against, same palette size",
            )
            .input::<Image>(
                "lines",
                "coherent lines (flow.coherent_lines), the stack's size",
            )
            .optional_input::<Image>(
                "painting",
                "the painting, to report each stack's reconstruction RMSE too",
            )
            .output::<String>("table", "the Table 4.1 comparison as readable text")
            .output::<String>(
                "report",
                "the same figures as JSON: per-layer RMSE and their mean for `layers` (and `baseline`), reconstruction RMSE (0–255) when the painting is given",
            );
    }
    fn run(params: &CoherentRmseParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let stack = io.input::<LayerStack>("layers")?;
        let baseline = io.optional_input::<LayerStack>("baseline")?;
        let lines = io.input::<Image>("lines")?;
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
        let (csv, mut table) = table_4_1(params, stack.len(), &a, b.as_ref());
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
        if let Some(p) = io.optional_input::<Image>("painting")? {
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
            let label = if params.label.is_empty() {
                "layers"
            } else {
                &params.label
            };
            let _ = write!(
                table,
                "reconstruction RMSE (0–255): {label} {:.3}",
                rmse(stack)?
            );
            if let Some(b) = baseline {
                let base = if params.baseline_label.is_empty() {
                    "baseline"
                } else {
                    &params.baseline_label
                };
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
        io.set("table", table);
        io.set(
            "report",
            serde_json::to_string_pretty(&report).expect("report serialises"),
        );
        Ok(())
    }
}

/// The CSV and the readable table of Table 4.1 for one painting.
fn table_4_1(
    p: &CoherentRmseParams,
    n: usize,
    a: &CoherentRmse,
    b: Option<&CoherentRmse>,
) -> (String, String) {
    let label = if p.label.is_empty() {
        "layers"
    } else {
        &p.label
    };
    let base = if p.baseline_label.is_empty() {
        "baseline"
    } else {
        &p.baseline_label
    };
    let painting = if p.painting.is_empty() {
        "painting"
    } else {
        &p.painting
    };
    let mut csv = String::from("painting,layers,layer");
    let mut table = format!(
        "Opacity RMSE of coherent lines on layers ({} lines, {} pixels)\n\n",
        a.lines, a.line_pixels
    );
    let _ = write!(table, "{:<20} {:>6} {:>5}", "painting", "layers", "layer");
    if b.is_some() {
        let _ = write!(csv, ",{base}");
        let _ = write!(table, " {base:>12}");
    }
    let _ = writeln!(csv, ",{label}");
    let _ = writeln!(table, " {label:>12}");
    let mut lower = 0;
    for (i, va) in a.per_layer.iter().enumerate() {
        let _ = write!(csv, "{painting},{n},{}", i + 1);
        let _ = write!(table, "{painting:<20} {n:>6} {:>5}", i + 1);
        if let Some(b) = b {
            let vb = b.per_layer[i];
            lower += usize::from(*va < vb);
            let _ = write!(csv, ",{vb:.4}");
            let _ = write!(table, " {vb:>12.4}");
        }
        let _ = writeln!(csv, ",{va:.4}");
        let _ = writeln!(table, " {va:>12.4}");
    }
    if b.is_some() {
        let _ = writeln!(
            table,
            "\n{label} is lower than {base} on {lower} of {} layers",
            a.per_layer.len()
        );
    }
    (csv, table)
}

#[cfg(test)]
mod tests {
    use super::*;
    use relievo_node::{AnyValue, MemoryEnv};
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
        register(&mut r);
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
