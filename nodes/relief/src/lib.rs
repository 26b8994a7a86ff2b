//! High relief from brush strokes (thesis ch. 6).
//!
//! - [`fmm`]: fast marching for `|∇T| = F`, first and second order.
//! - [`displacement()`]: the per-stroke displacement map of Eq. 6.3, `|∇h| = √(1/α² − 1 + Δ)`.
//! - [`inflation()`]: round cross-sections, `z = √f` with `−∇²f = 2` per stroke region.
//! - [`inflation_with_cues()`]: per-stroke surfaces shaped by slope and curvature cues (Yeh et
//!   al. 2017; see [`cues`]).
//! - [`compose()`]: the stroke surfaces stacked into one relief in mm.

#![deny(missing_docs)]

mod cholesky;
mod compose;
pub mod cues;
mod displacement;
mod error;
pub mod fmm;
mod inflate;
mod regions;

pub use compose::{ComposeParams, StackInfo, Stacking, compose, compose_with_info};
pub use cues::{Cues, CurvatureCue, SlopeCue, inflation_with_cues};
pub use displacement::{DisplacementParams, displace_mask, displacement, slope};
pub use error::ReliefError;
pub use inflate::{InflateParams, PRESSURE, PoissonSolver, inflate_mask, inflation};

pub mod heightmap;
pub mod nodes;

pub use nodes::register;
#[cfg(test)]
mod tests;
