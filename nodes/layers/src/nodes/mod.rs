//! The graph nodes of this crate, one module each: `layers.solve` ([`solve`]), `layers.save`
//! ([`save`]), `layers.coherent_rmse` ([`coherent_rmse`]), `layers.grow_palette` ([`grow`])
//! and `layers.inpaint` ([`inpaint`]); what the two solving nodes share is in `inputs`.

pub mod coherent_rmse;
pub mod grow;
pub mod inpaint;
mod inputs;
pub mod save;
pub mod solve;

pub use crate::solve::OrderChoice;
pub use coherent_rmse::{CoherentRmseNode, CoherentRmseParams};
pub use grow::GrowPalette;
pub use inpaint::Inpaint;
pub use save::{Save, SaveParams};
pub use solve::Solve;

use relievo_node::Registry;

/// Registers `layers.solve`, `layers.save`, `layers.coherent_rmse`, `layers.grow_palette` and
/// `layers.inpaint`.
pub fn register(r: &mut Registry) {
    r.add::<Solve>()
        .add::<Save>()
        .add::<CoherentRmseNode>()
        .add::<GrowPalette>()
        .add::<Inpaint>();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grow::GrowParams;
    use crate::inpaint::InpaintParams;
    use crate::stack::LayerStack;
    use relievo_node::MemoryEnv;
    use relievo_node::{Io, Node};
    use relievo_nodes_palette::Palette;
    use relievo_types::Image;
    use relievo_value::AnyValue;
    use std::collections::BTreeMap;

    fn registry() -> Registry {
        let mut r = Registry::new();
        register(&mut r);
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

    /// `painting()` wired to the `image` and `palette` inputs.
    fn painting_inputs() -> BTreeMap<&'static str, AnyValue> {
        let (img, pal) = painting();
        BTreeMap::from([
            ("image", AnyValue::new(img)),
            ("palette", AnyValue::new(pal)),
        ])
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
        let inputs = painting_inputs();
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
        let inputs = painting_inputs();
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
