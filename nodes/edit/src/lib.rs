//! Stroke applications (thesis ch. 7): what the extracted strokes are for.
//!
//! - [`select`]: which strokes an edit applies to — by id, by layer, by colour distance, by the
//!   strokes under given pixels, or by a mask image. An empty or out-of-range selection is an
//!   error naming the selector, never a silent no-op.
//! - [`recolor`] (§7.1): new RGB for the selected strokes, opacity kept, recomposited with
//!   Eq. 4.1 in layer order — on the LStroke layers when they are given (the stroke's pixels of
//!   its layer take the new colour), else on the strokes themselves (DStroke).
//! - [`insert`] (§7.2): an RGBA object placed between strokes at a chosen paint order; the
//!   strokes above stay translucent over it (Fig. 7.2 (d), not the paste of (c)); the object
//!   becomes a stroke of the set, so `relief.compose` gives it its place in the relief.
//! - [`animate`] (§7.3): keyframed rigid motions of the selected strokes' relief pieces (turns
//!   about their attachment points, translations, sway with phase offsets, a paint-it build-up
//!   in paint order) as a glTF 2.0 binary with one node per stroke and TRS animation channels
//!   (written by the mesh crate's exporter), and frames rendered by relievo's renderer.
//!
//! Colours are composited **sRGB-encoded** in `[0, 1]`, as the layer decomposition does
//! (`relievo_nodes_layers::composite`). The graph nodes are in [`nodes`].

#![deny(missing_docs)]

pub mod animate;
pub mod composite;
pub mod insert;
pub mod nodes;
pub mod recolor;
pub mod select;

pub use nodes::register;
pub use select::{Selector, select};

/// Why an edit could not be made.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum EditError {
    /// A selector that selects nothing or names what does not exist.
    #[error("selector {selector}: {reason}")]
    Selection {
        /// The selector, as written.
        selector: String,
        /// What is wrong with it.
        reason: String,
    },
    /// Inputs or parameters that do not fit together.
    #[error("{0}")]
    Invalid(String),
    /// Building, exporting or rendering the mesh failed.
    #[error(transparent)]
    Mesh(#[from] relievo_nodes_mesh::MeshError),
}
