//! What `layers.solve` and `layers.grow_palette` share: the painting, flow and lines checked
//! against the parameters, and the layer order.

use crate::order::search_order;
use crate::solve::{OrderChoice, SolveInput, SolveParams};
use relievo_node::NodeError;
use relievo_nodes_flow::FlowField;
use relievo_nodes_image::srgb::{eotf, oetf};
use relievo_types::Image;

/// The painting as sRGB-encoded RGB triples (the space Tan et al. and the palette work in).
pub(crate) fn srgb_pixels(img: &Image) -> Result<Vec<[f32; 3]>, NodeError> {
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

pub(crate) fn linear_image(width: usize, height: usize, px: &[[f32; 3]]) -> Image {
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
    /// Checks the `image`, `flow` and `lines` inputs against the parameters. `prefix` names
    /// where the weights live in the node's parameters (`""` or `"solve."`), for the error
    /// messages.
    pub(crate) fn gather(
        img: &Image,
        flow: Option<&'a FlowField>,
        lines: Option<&Image>,
        params: &SolveParams,
        prefix: &str,
    ) -> Result<Self, NodeError> {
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
        OrderChoice::Search => Ok(search_order(given, params, params.order_side, 4)?),
    }
}
