//! Naive stroke-extraction floors: what any stroke extractor must beat.
//!
//! [`kmeans_cc`]: colour k-means, then every 8-connected component of each colour cluster is
//! one stroke with a binary alpha; the cluster of the paper's colour is dropped, and so are
//! tiny components. Node `baseline.kmeans_cc` ([`nodes`]).

#![deny(missing_docs)]

pub mod kmeans;
pub mod nodes;

pub use kmeans::{KmeansCcParams, KmeansError, border_colour, kmeans, kmeans_cc};
pub use nodes::register;
