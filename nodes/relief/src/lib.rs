//! High relief from brush strokes (thesis ch. 6).
//!
//! - [`fmm`]: fast marching for `|∇T| = F`, first and second order.

pub mod fmm;
