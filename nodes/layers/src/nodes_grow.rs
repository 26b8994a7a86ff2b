//! Graph nodes for palette growth (thesis §4.1.4, Algorithm 1; [`crate::grow_palette`]) and
//! brush-stroke completion (thesis §4.1.5; [`crate::inpaint`]).

use crate::grow::{GrowParams, grow_palette};
use crate::inpaint::{InpaintParams, inpaint};
use crate::nodes::{SolveInputs, ordered};
use crate::solve::SolveInput;
use crate::stack::LayerStack;
use relievo_node::{Io, Node, NodeError, Ports, Registry};
use relievo_nodes_flow::FlowField;
use relievo_nodes_palette::{ColorSet, Hull, Palette};
use relievo_types::Image;

/// Registers `layers.grow_palette` and `layers.inpaint`.
pub fn register_growth(r: &mut Registry) {
    r.add::<GrowPalette>().add::<Inpaint>();
}

/// `layers.grow_palette`.
pub struct GrowPalette;
impl Node for GrowPalette {
    const KIND: &'static str = "layers.grow_palette";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Grows the palette by the iterative scheme of thesis §4.1.4 \
        (Algorithm 1): solve the layers (Eq. 4.9, as layers.solve), binarise them by opacity, \
        find the shared regions (visible in two or more layers) and among them the isolated ones \
        (merged into no layer's larger foreground), add the mean painting colour of the largest \
        isolated region as a new layer colour and re-solve; repeat until no isolated region is \
        left or `max_new` colours were added. The new colour's place in the layer order is \
        chosen by preview solves (`insert`). Outputs the final layers, the grown palette and a \
        JSON report of every iteration (colour, region area, RMSE before and after).";
    type Params = GrowParams;
    fn ports(p: &mut Ports) {
        p.input::<Image>("image", "the painting (linear light; grey or colour)")
            .input::<Palette>(
                "palette",
                "layer colours to start from, background first (palette.hull)",
            )
            .optional_input::<FlowField>("flow", "edge tangent flow for E_flow (flow.etf)")
            .optional_input::<Image>("lines", "coherent lines for E_edge (flow.coherent_lines)")
            .output::<LayerStack>(
                "layers",
                "the final layers, grown palette in compositing order",
            )
            .output::<Palette>("palette", "the grown palette, in compositing order")
            .output::<String>(
                "report",
                "JSON: every iteration's colour, region, position and RMSE before/after",
            );
    }
    fn run(params: &GrowParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let img = io.input::<Image>("image")?;
        let palette = io.input::<Palette>("palette")?;
        let sp = &params.solve;
        let inputs = SolveInputs::gather(io, sp, "solve.")?;
        let given = inputs.input(palette.colors());
        let order = ordered(&given, sp)?;
        let colors: Vec<[f32; 3]> = order.iter().map(|&i| palette.colors()[i]).collect();
        let input = SolveInput {
            palette: &colors,
            ..given
        };
        let out = grow_palette(&input, sp, params).map_err(|e| NodeError::msg(e.to_string()))?;
        let grown = out.stack.palette.clone();
        // The containment figures of the grown palette, as palette.hull reports them.
        let pts: Vec<[f64; 3]> = grown.iter().map(|c| c.map(f64::from)).collect();
        let (rms, volume) = match (ColorSet::from_image(img), Hull::from_points(&pts)) {
            (Ok(cs), Ok(hull)) => (cs.rms_outside(&hull), hull.volume()),
            _ => (f64::NAN, f64::NAN),
        };
        let new_palette = Palette {
            colors: grown.clone(),
            rms_outside: rms as f32,
            hull_volume: volume as f32,
        };
        let report = serde_json::json!({
            "initial_order": order,
            "initial_layers": palette.len(),
            "layers": grown.len(),
            "added": out.steps.len(),
            "stop": out.stop,
            "rmse_0_255": out.solve.rmse_255,
            "palette_srgb_0_255": new_palette.to_u8(),
            "iterations": out.steps,
        });
        io.set(
            "report",
            serde_json::to_string_pretty(&report).map_err(|e| NodeError::msg(e.to_string()))?,
        );
        io.set("palette", new_palette);
        io.set("layers", out.stack);
        Ok(())
    }
}

/// `layers.inpaint`.
pub struct Inpaint;
impl Node for Inpaint {
    const KIND: &'static str = "layers.inpaint";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Brush-stroke completion (thesis §4.1.5, Fig. 4.7; Xu & Sun 2010 \
        patch sparsity): fills the opacities of every layer inside the gap given by `mask` \
        (pixels where a colour channel is non-zero; alpha is ignored) from patches outside it. \
        The fill goes from the gap's boundary inward, the most structured patch first (Xu & \
        Sun's structure sparsity times confidence), each from its nearest dictionary patch, \
        followed by `passes` rounds of nearest-patch projection. Without a mask the layers pass \
        through unchanged.";
    type Params = InpaintParams;
    fn ports(p: &mut Ports) {
        p.input::<LayerStack>("layers", "the layers to complete (layers.solve)")
            .optional_input::<Image>(
                "mask",
                "the gap: non-zero pixels, the layers' size (none: identity)",
            )
            .output::<LayerStack>("layers", "the layers with the gap filled");
    }
    fn run(params: &InpaintParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let stack = io.input::<LayerStack>("layers")?;
        let mask = io.optional_input::<Image>("mask")?;
        let gap: Option<Vec<bool>> = match mask {
            None => None,
            Some(m) if (m.width(), m.height()) != (stack.width, stack.height) => {
                return Err(NodeError::msg(format!(
                    "layers.inpaint: the mask is {}x{} but the layers are {}x{}",
                    m.width(),
                    m.height(),
                    stack.width,
                    stack.height
                )));
            }
            Some(m) => {
                let c = m.channels().max(1);
                let colour = match c {
                    2 => 1,
                    4 => 3,
                    _ => c,
                };
                Some(
                    m.as_slice()
                        .chunks_exact(c)
                        .map(|p| p[..colour].iter().any(|&v| v != 0.0))
                        .collect(),
                )
            }
        };
        let (out, _) =
            inpaint(stack, gap.as_deref(), params).map_err(|e| NodeError::msg(e.to_string()))?;
        io.set("layers", out);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nodes::OrderChoice;
    use relievo_node::MemoryEnv;
    use relievo_value::AnyValue;
    use std::collections::BTreeMap;

    fn registry() -> Registry {
        let mut r = Registry::new();
        register_growth(&mut r);
        r
    }

    /// A 32×24 painting (linear light) of red, blue and their mix on white, and the palette
    /// without the mix.
    fn painting() -> (Image, Palette) {
        let (w, h) = (32, 24);
        let white = [1.0f32; 3];
        let red = [0.85, 0.1, 0.1];
        let blue = [0.1, 0.2, 0.8];
        let mix = [0.45, 0.12, 0.5];
        let mut px = vec![white; w * h];
        for (c, (x0, y0, x1, y1)) in [
            (red, (2, 2, 14, 10)),
            (blue, (18, 2, 30, 10)),
            (mix, (8, 13, 24, 22)),
        ] {
            for y in y0..y1 {
                for x in x0..x1 {
                    px[y * w + x] = c;
                }
            }
        }
        let data: Vec<f32> = px
            .iter()
            .flat_map(|p| p.map(relievo_nodes_image::srgb::eotf))
            .collect();
        let img = Image::from_vec(w, h, 3, data).unwrap();
        let pal = Palette {
            colors: vec![white, red, blue],
            rms_outside: 0.0,
            hull_volume: 0.0,
        };
        (img, pal)
    }

    fn eq_4_3() -> GrowParams {
        let mut p = GrowParams::default();
        p.solve.w_spatial = 10.0;
        p.solve.w_flow = 0.0;
        p.solve.w_edge = 0.0;
        p.solve.order = OrderChoice::Given;
        p
    }

    #[test]
    fn grow_palette_node_adds_the_mix_and_reports_it() {
        let r = registry();
        let kind = r.get("layers.grow_palette").unwrap();
        let (img, pal) = painting();
        let mut inputs = BTreeMap::new();
        inputs.insert("image", AnyValue::new(img));
        inputs.insert("palette", AnyValue::new(pal));
        let env = MemoryEnv::default();
        let mut io = Io::new("g", &inputs, &kind.outputs, &env);
        GrowPalette::run(&eq_4_3(), &mut io).unwrap();
        let out = io.into_outputs();
        let stack = out["layers"].downcast_ref::<LayerStack>().unwrap();
        let grown = out["palette"].downcast_ref::<Palette>().unwrap();
        assert_eq!(stack.len(), 4);
        assert_eq!(grown.colors, stack.palette);
        let report: serde_json::Value =
            serde_json::from_str(out["report"].downcast_ref::<String>().unwrap()).unwrap();
        assert_eq!(report["added"], 1);
        assert_eq!(report["iterations"].as_array().unwrap().len(), 1);
    }

    #[test]
    fn grow_palette_node_errors_instead_of_panicking() {
        let r = registry();
        let kind = r.get("layers.grow_palette").unwrap();
        let (img, pal) = painting();
        let mut inputs = BTreeMap::new();
        inputs.insert("image", AnyValue::new(img));
        inputs.insert("palette", AnyValue::new(pal));
        // Eq. 4.9 defaults without flow and lines.
        let env = MemoryEnv::default();
        let mut io = Io::new("g", &inputs, &kind.outputs, &env);
        assert!(GrowPalette::run(&GrowParams::default(), &mut io).is_err());
        let bad = GrowParams {
            threshold: 2.0,
            ..eq_4_3()
        };
        let env = MemoryEnv::default();
        let mut io = Io::new("g", &inputs, &kind.outputs, &env);
        assert!(GrowPalette::run(&bad, &mut io).is_err());
    }

    #[test]
    fn inpaint_node_fills_under_the_mask_and_checks_its_size() {
        let r = registry();
        let kind = r.get("layers.inpaint").unwrap();
        let (w, h) = (30, 30);
        let alphas: Vec<f32> = (0..w * h)
            .map(|p| if (p % w / 3) % 2 == 0 { 1.0 } else { 0.0 })
            .collect();
        let stack = LayerStack {
            width: w,
            height: h,
            palette: vec![[1.0; 3], [0.0; 3]],
            alphas: alphas.clone(),
        };
        let mut damaged = stack.clone();
        let mut mask = vec![0.0f32; w * h];
        for y in 12..18 {
            for x in 12..18 {
                mask[y * w + x] = 1.0;
                damaged.alphas[y * w + x] = 0.5;
            }
        }
        let mut inputs = BTreeMap::new();
        inputs.insert("layers", AnyValue::new(damaged.clone()));
        let env = MemoryEnv::default();
        let mut io = Io::new("i", &inputs, &kind.outputs, &env);
        Inpaint::run(&InpaintParams::default(), &mut io).unwrap();
        let out = io.into_outputs();
        assert_eq!(out["layers"].downcast_ref::<LayerStack>(), Some(&damaged));

        inputs.insert(
            "mask",
            AnyValue::new(Image::from_vec(w, h, 1, mask).unwrap()),
        );
        let env = MemoryEnv::default();
        let mut io = Io::new("i", &inputs, &kind.outputs, &env);
        Inpaint::run(&InpaintParams::default(), &mut io).unwrap();
        let out = io.into_outputs();
        let filled = out["layers"].downcast_ref::<LayerStack>().unwrap();
        let err: f32 = filled
            .alphas
            .iter()
            .zip(&alphas)
            .map(|(a, b)| (a - b).abs())
            .sum();
        assert!(err / 36.0 < 0.1, "{err}");

        inputs.insert("mask", AnyValue::new(Image::filled(w + 1, h, 1, 1.0)));
        let env = MemoryEnv::default();
        let mut io = Io::new("i", &inputs, &kind.outputs, &env);
        assert!(Inpaint::run(&InpaintParams::default(), &mut io).is_err());
    }
}
