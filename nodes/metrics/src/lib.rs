//! Stroke extraction metrics for relievo: how well a predicted [`relievo_types::StrokeSet`]
//! matches a true one.
//!
//! [`evaluate`] computes every metric of [`StrokeMetrics`] from one pass over the two label
//! maps ([`intersections`]) plus, for the alpha error, one pass over each predicted stroke's
//! box; the `metrics.strokes` node ([`nodes`]) wraps it.

#![deny(missing_docs)]

pub mod edges;
pub mod eval;
pub mod nodes;
pub mod regions;
pub mod strokes;

pub use edges::{EdgeCounts, EdgeScore, edge_score};
pub use nodes::register;
pub use regions::{Cover, HARD_ALPHA, Regions};
pub use strokes::{
    MetricsError, StrokeMetrics, evaluate, evaluate_matched, evaluate_with, intersections,
};
