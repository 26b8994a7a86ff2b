//! Plain image algorithms for relievo: file decoding and PNG encoding with exact sRGB
//! handling ([`io`]), resampling ([`resize`]), luminance ([`gray`]) and gradients ([`gradient`]:
//! Sobel, the initial edge tangents), and the raster toolkit every node crate shares
//! ([`raster`]: a borrowed 2-D view, connected components, box sums, distance transforms,
//! seeded generators and hash mixers).
//!
//! # Colour conventions
//!
//! Every [`relievo_types::Image`] these functions take or return holds **linear-light**
//! `f32` samples (not sRGB-encoded) with **straight** (non-premultiplied) alpha, in the
//! layout `(height, width, channels)` with 1 (grey), 2 (grey + alpha), 3 (RGB) or 4 (RGBA)
//! channels. RGB uses the sRGB / Rec. 709 primaries.
//!
//! - sRGB encoding exists only at the file boundary: [`io::decode`] applies the sRGB EOTF
//!   ([`srgb::eotf`]) to integer colour samples, [`io::encode_png`] the OETF
//!   ([`srgb::oetf`]); both can be turned off for data maps. Alpha is never gamma-coded.
//! - Filtering ([`resize::resize`]) works on linear values with alpha premultiplied
//!   internally, and returns straight alpha again.
//! - Luminance ([`gray::gray`]) is `Y = 0.2126 R + 0.7152 G + 0.0722 B` of linear RGB.
//!
//! Bad input files give errors, never panics.

#![deny(missing_docs)]

pub mod gradient;
pub mod gray;
pub mod io;
pub mod nodes;
pub mod raster;
pub mod resize;
pub mod srgb;

pub use nodes::register;
