//! Relief → meshes, exports and a preview (thesis ch. 6.2, "texture-mapped high relief").
//!
//! - [`build_mesh`] turns a [`relievo_types::Relief`] and its [`relievo_types::StrokeSet`] into
//!   a [`Mesh`]: one triangle mesh per stroke on the pixel-corner grid of its mask, the
//!   background plate, and a texture atlas of the strokes' own colour and opacity.
//! - [`obj::write_obj`], [`glb::write_glb`] export it (OBJ + MTL + PNG; glTF 2.0 binary).
//! - [`stl::write_stl`] exports the union height field as a watertight solid for printing.
//! - [`preview::render_preview`] shades the relief from the front and from both sides.
//!
//! The graph nodes (`mesh.build`, `mesh.save_obj`, `mesh.save_glb`, `mesh.save_stl`,
//! `render.preview`) are in [`nodes`].

pub mod glb;
pub mod mesh;
pub mod nodes;
pub mod obj;
pub mod preview;
pub mod stl;

#[cfg(test)]
mod gltf_validator_tests;

pub use mesh::{BuildOptions, Mesh, MeshGroup, build_mesh};

/// Why a mesh could not be built, exported or rendered.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum MeshError {
    /// Inputs or parameters that do not make sense.
    #[error("{0}")]
    Invalid(String),
    /// More than the format or index type can hold.
    #[error("too large: {0}")]
    TooLarge(String),
    /// Encoding an image or file failed.
    #[error("encoding failed: {0}")]
    Encode(String),
}
