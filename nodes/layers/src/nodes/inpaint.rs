//! `layers.inpaint`: a thin adapter over [`crate::inpaint`] (thesis §4.1.5).

use crate::inpaint::{InpaintParams, inpaint};
use crate::stack::LayerStack;
use relievo_node::{Io, Node, NodeError, Ports};
use relievo_types::Image;

relievo_node::inputs! {
    /// The inputs of `layers.inpaint`.
    pub struct InpaintIn {
        /// the layers to complete (layers.solve)
        layers: LayerStack,
        /// the gap: non-zero pixels, the layers' size (none: identity)
        mask: Option<Image>,
    }
}
relievo_node::outputs! {
    /// The outputs of `layers.inpaint`.
    pub struct InpaintOut {
        /// the layers with the gap filled
        layers: LayerStack,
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
        InpaintIn::declare(p);
        InpaintOut::declare(p);
    }
    fn run(params: &InpaintParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let InpaintIn {
            layers: stack,
            mask,
        } = InpaintIn::read(io)?;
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
        let (out, _) = inpaint(stack, gap.as_deref(), params)?;
        InpaintOut { layers: out }.write(io);
        Ok(())
    }
}
