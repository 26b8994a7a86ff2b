//! The raster toolkit: the one implementation of each low-level raster helper that node
//! crates share. Use these; do not write new ones in a node crate.
//!
//! - [`Grid`] / [`GridMut`]: a borrowed row-major `width × height` view (checked once when
//!   made), the type these functions take instead of `(slice, width, height)`.
//! - [`components`]: connected-component labelling (4- or 8-connected) of a mask or of any
//!   "same region" relation between neighbours, and [`find_root`], the union–find `find`.
//! - [`sobel`] (from [`crate::gradient`]): the Sobel gradient.
//! - [`boxsum`]: box sums of any radius by separable running sums (`O(N)`).
//! - [`distance`]: the exact Euclidean distance and feature transforms (Felzenszwalb &
//!   Huttenlocher).
//! - [`rng`]: the seeded generators and hash mixers (SplitMix64, xoshiro256\*\*, the MMIX
//!   linear congruential step, xorshift64\*, FNV-1a), fixed algorithms whose streams are part
//!   of relievo's outputs.

pub mod boxsum;
pub mod components;
pub mod distance;
mod grid;
pub mod rng;

pub use crate::gradient::sobel;
pub use boxsum::{box_sum, box_sum_rows};
pub use components::{
    Components, Connectivity, ForestIndex, find_root, label_components, label_components_by,
};
pub use distance::{NO_SITE, distance_transform, feature_transform};
pub use grid::{Grid, GridError, GridMut};
