//! Domain types that cross node families, with their [`relievo_value::Value`] encodings.
//!
//! They live here, not in the node crates, so that e.g. `nodes/relief` can read a stroke set
//! without depending on `nodes/strokes`, and the engine never needs to know them.

pub mod flow;
mod image;
mod relief;
mod strokes;

pub use flow::{FieldError, FlowField};
pub use image::{Image, ImageError};
pub use relief::{Relief, ReliefError};
pub use strokes::{Stroke, StrokeSet, StrokeSetError};
