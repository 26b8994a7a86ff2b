//! LStroke layer decomposition (thesis §4.1.2–4.1.3, after Tan, Lien & Gingold 2016).
//!
//! A painting is explained as `n` single-colour layers composited with Porter–Duff "over"
//! (Eq. 4.1/4.2) on an opaque background layer; [`solve`] finds each layer's per-pixel opacity
//! by minimising Eq. 4.3 (polynomial + opaque + spatial terms) or Eq. 4.9 (spatial replaced by
//! the edge-tangent-flow term, plus the coherent-line Laplacian), under the box constraints
//! `α ∈ [0, 1]`, with a bounded quasi-Newton method (projected L-BFGS, [`lbfgs`]) on a resolution pyramid.
//!
//! # Colour space
//!
//! As in Tan et al., colours are **sRGB-encoded** values in `[0, 1]` (not linear light): the
//! palette comes from the hull of the painting's sRGB colours and the reconstruction error is
//! measured there (RMSE on the 0–255 scale in reports).

#![deny(missing_docs)]
// The solver loops index pixels and layers as the equations do.
#![allow(clippy::needless_range_loop)]

pub mod coherent;
pub mod composite;
pub mod energy;
pub mod grow;
pub mod inpaint;
pub mod input;
pub mod lbfgs;
pub mod nodes;
pub mod order;
pub mod report;
pub mod solve;
pub mod stack;

pub use coherent::{CoherentRmse, coherent_rmse, line_components};
pub use composite::{composite_pixel, recomposite};
pub use energy::{EdgeForm, EdgeNorm, Energy, Terms, Weights};
pub use grow::{
    GrowError, GrowOutput, GrowParams, GrowStep, Insert, SharedRegion, StopReason, grow_palette,
    shared_regions,
};
pub use inpaint::{InpaintError, InpaintParams, InpaintReport, inpaint};
pub use nodes::register;
pub use order::search_order;
pub use report::{contact_sheet, table_4_1};
pub use solve::{Init, LayersError, OrderChoice, SolveInput, SolveOutput, SolveParams, solve};
pub use stack::LayerStack;
