//! Relief → textured meshes, exports, renders and previews (thesis ch. 6.2, "texture-mapped
//! high relief").
//!
//! - [`surface::build_surface`] triangulates a [`relievo_types::Relief`] as one continuous
//!   height field cut into per-stroke pieces along smooth outlines
//!   ([`outline::GuidedOutline`]: the strokes' masks upsampled to the painting and guided by
//!   it), every piece coming down to what lies beneath it.
//! - [`build_mesh`] turns that into a [`Mesh`]: the plate and one group per stroke, creased
//!   normals, and a texture atlas that holds the painting (at full resolution) wherever each
//!   piece is seen from the front.
//! - [`obj::write_obj`], [`glb::write_glb`] export it (OBJ + MTL + PNG; glTF 2.0 binary).
//! - [`stl::write_stl`] closes the same surface into a watertight solid for printing.
//! - [`render::render`] is relievo's own rasteriser for such meshes (unlit or lit, any turn and
//!   tilt); [`preview::render_preview`] and [`preview::render_turntable`] use it.
//!
//! The graph nodes (`mesh.build`, `mesh.save_obj`, `mesh.save_glb`, `mesh.save_stl`,
//! `render.preview`) are in [`nodes`].

#![deny(missing_docs)]

pub mod glb;
pub mod mesh;
pub mod nodes;
pub mod obj;
pub mod outline;
pub mod preview;
pub mod render;
pub mod stl;
pub mod surface;

#[cfg(test)]
mod gltf_validator_tests;

pub use mesh::{BuildOptions, Mesh, MeshGroup, build_mesh};
pub use nodes::register;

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
