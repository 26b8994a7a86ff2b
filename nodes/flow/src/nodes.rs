//! The graph nodes of this crate: thin adapters over [`crate::edge_tangent_flow`],
//! [`crate::coherent_lines`] and the previews.

use crate::etf::{EtfParams, edge_tangent_flow};
use crate::fdog::{FdogParams, coherent_lines, lines_preview};
use crate::field::FlowField;
use crate::preview::flow_preview;
use relievo_node::{Io, Node, NodeError, Ports, Registry};
use relievo_types::Image;

/// Registers `flow.etf` and `flow.coherent_lines`.
pub fn register(r: &mut Registry) {
    r.add::<Etf>().add::<CoherentLines>();
}

relievo_node::inputs! {
    /// The inputs of `flow.etf`.
    pub struct EtfIn {
        /// a colour or grey image (linear light)
        image: Image,
    }
}
relievo_node::outputs! {
    /// The outputs of `flow.etf`.
    pub struct EtfOut {
        /// unit edge tangents (zero where there is no gradient) and normalised gradient magnitude
        flow: FlowField,
        /// LIC picture of the flow, 1 channel
        preview: Image,
    }
}

/// `flow.etf`.
pub struct Etf;
impl Node for Etf {
    const KIND: &'static str = "flow.etf";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Edge tangent flow of an image (thesis Eq. 4.4, Kang et al. 2007).\n\
        Sobel gradient of the grey image turned by 90°, smoothed `iterations` times over a \
        disc of radius `radius` with the magnitude, direction and sign weights of Eq. 4.4–4.5. \
        Colour input is reduced to luminance. The preview is a line integral convolution.";
    type Params = EtfParams;
    fn ports(p: &mut Ports) {
        EtfIn::declare(p);
        EtfOut::declare(p);
    }
    fn run(params: &EtfParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let flow = edge_tangent_flow(EtfIn::read(io)?.image, params)?;
        EtfOut {
            preview: flow_preview(&flow),
            flow,
        }
        .write(io);
        Ok(())
    }
}

relievo_node::inputs! {
    /// The inputs of `flow.coherent_lines`.
    pub struct CoherentLinesIn {
        /// the image the flow was computed from
        image: Image,
        /// its edge tangent flow (flow.etf)
        flow: FlowField,
    }
}
relievo_node::outputs! {
    /// The outputs of `flow.coherent_lines`.
    pub struct CoherentLinesOut {
        /// 1 channel: 1.0 on line pixels, 0.0 elsewhere
        lines: Image,
        /// 1 channel: black lines on white
        preview: Image,
    }
}

/// `flow.coherent_lines`.
pub struct CoherentLines;
impl Node for CoherentLines {
    const KIND: &'static str = "flow.coherent_lines";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Coherent lines by the flow-based DoG (thesis Eq. 4.7, Kang et al. 2007).\n\
        A difference of Gaussians across the flow (σ_c, σ_s = 1.6 σ_c, ρ), accumulated along \
        the traced flow lines (σ_m) and thresholded: a line where H < 0 and 1 + tanh(H) < τ. \
        `lines` is 1.0 on lines and 0.0 elsewhere; `preview` is black lines on white.";
    type Params = FdogParams;
    fn ports(p: &mut Ports) {
        CoherentLinesIn::declare(p);
        CoherentLinesOut::declare(p);
    }
    fn run(params: &FdogParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let i = CoherentLinesIn::read(io)?;
        let lines = coherent_lines(i.image, i.flow, params)?;
        CoherentLinesOut {
            preview: lines_preview(&lines),
            lines,
        }
        .write(io);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use relievo_node::{AnyValue, MemoryEnv};
    use std::collections::BTreeMap;

    fn square() -> Image {
        let (w, h) = (24, 24);
        let data = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                if (6..18).contains(&x) && (6..18).contains(&y) {
                    0.0
                } else {
                    1.0
                }
            })
            .collect();
        Image::from_vec(w, h, 1, data).unwrap()
    }

    #[test]
    fn registers_two_kinds_with_thesis_defaults() {
        let mut r = Registry::new();
        register(&mut r);
        assert_eq!(r.names(), ["flow.coherent_lines", "flow.etf"]);
        let etf = r.get("flow.etf").unwrap();
        let radius = etf.params.iter().find(|p| p.name == "radius").unwrap();
        assert_eq!(radius.default, "5");
        let cl = r.get("flow.coherent_lines").unwrap();
        assert!(cl.input("flow").is_some() && cl.output("preview").is_some());
    }

    #[test]
    fn nodes_chain() {
        let mut r = Registry::new();
        register(&mut r);
        let etf = r.get("flow.etf").unwrap();
        let cl = r.get("flow.coherent_lines").unwrap();
        let img = square();
        let mut inputs = BTreeMap::new();
        inputs.insert("image", AnyValue::new(img.clone()));
        let env = MemoryEnv::default();
        let mut io = Io::new("etf", &inputs, &etf.outputs, &env);
        Etf::run(&EtfParams::default(), &mut io).unwrap();
        let out = io.into_outputs();
        let flow = out["flow"].clone();
        assert!(out["preview"].downcast_ref::<Image>().is_some());

        inputs.insert("flow", flow);
        let env = MemoryEnv::default();
        let mut io = Io::new("cl", &inputs, &cl.outputs, &env);
        CoherentLines::run(&FdogParams::default(), &mut io).unwrap();
        let out = io.into_outputs();
        let lines = out["lines"].downcast_ref::<Image>().unwrap();
        let preview = out["preview"].downcast_ref::<Image>().unwrap();
        assert!(lines.as_slice().contains(&1.0));
        for (l, p) in lines.as_slice().iter().zip(preview.as_slice()) {
            assert_eq!(l + p, 1.0);
        }

        // A flow of another size: an error, not a panic.
        let other = edge_tangent_flow(&Image::filled(3, 3, 1, 0.5), &EtfParams::default()).unwrap();
        inputs.insert("flow", AnyValue::new(other));
        let env = MemoryEnv::default();
        let mut io = Io::new("cl", &inputs, &cl.outputs, &env);
        let e = CoherentLines::run(&FdogParams::default(), &mut io).unwrap_err();
        assert!(e.message().contains("3x3"), "{e}");
    }
}
