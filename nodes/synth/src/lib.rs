//! Synthetic training paintings with exact ground truth, after section 5.1 of the thesis
//! ("Training Dataset Generation", Algorithm 2, Figs. 5.3–5.6).
//!
//! | thesis | here |
//! |---|---|
//! | stroke library `SA` (kylebrush, Fig. 5.6) | [`StrokeLibrary`]: bundled real strokes ([`StrokeLibrary::bundled`]), any folder ([`StrokeLibrary::load_dir`]), procedural strokes ([`StrokeLibrary::procedural`]) |
//! | sample images `S` (StockSnap) | [`Scenes`]: bundled paintings, any folder, procedural scenes |
//! | lines 1–20: ROI, colour, rotated stroke, keep if `dis2 < dis1`, until covered | [`paint`] (the loop is in `paint.rs`) with [`PaintParams`] |
//! | lines 12–15: edge map `E`, thickness `ST = SA`, `H[S] = Avg(H[S]); H = H + ST` | derived from the kept strokes (`truth.rs`), see [`Sample`] |
//! | line 21: rendering under a light | Lambert + ambient from the normals of `H` ([`PaintParams::light`], [`PaintParams::relief`]) |
//! | line 21: data augmentation (Fig. 5.5) | [`AugmentParams`]: geometric ones warp every stroke, photometric ones the painting only |
//! | a data set of many paintings | [`sample`] / [`sample_with`]: sample `index` of data set `seed`, identical bytes at any thread count; [`Dataset`] writes sample folders ([`encode_sample`]) atomically and resumably |
//!
//! # Conventions
//! - Images are linear light ([`relievo_types::Image`]); stroke colours are 8-bit sRGB, and
//!   compositing uses their linear values ([`srgb_to_linear`]): `C = α·colour + (1 − α)·C`
//!   over a white canvas, in paint order.
//! - Stroke alphas are multiples of 1/255, so 8- and 16-bit files hold them exactly.
//! - A stroke owns a pixel (hard mask, label map) when its alpha there exceeds
//!   [`HARD_ALPHA`] and no later stroke's does: the label of a pixel is the topmost stroke
//!   with alpha > 0.5 there, 0 if none.
//! - The edge map is 1 on labelled pixels with a 4-neighbour of another label.
//! - Every random choice comes from a fixed generator (xoshiro256\*\*) seeded from the seed
//!   and, for [`sample`], the index; nothing depends on thread count or scheduling.

#![deny(missing_docs)]

mod augment;
mod dataset;
mod library;
mod nodes;
mod paint;
mod procedural;
mod render;
mod rng;
mod sample;
mod scenes;
mod stroke;
mod texture;
mod truth;

use std::path::{Path, PathBuf};

pub use augment::AugmentParams;
pub use dataset::{Dataset, FORMAT, Origin, Outcome, Summary, TEMP_PREFIX, sample_dir_name};
pub use library::{STANDARD_PROCEDURAL, StrokeLibrary, StrokeTemplate};
pub use nodes::{Library, Paint, SynthPaintParams, register};
pub use paint::{PaintParams, PaintStats, StopReason, srgb_to_linear};
pub use sample::{
    CANVAS_FILE, EDGES_FILE, HEIGHT_FILE, SAMPLE_FILE, Sample, encode_sample, paint, sample,
    sample_with, write_sample,
};
pub use scenes::Scenes;
pub use texture::TextureParams;
pub use truth::{HARD_ALPHA, edges as edge_map};

use relievo_nodes_image::io::ImageIoError;

/// What can go wrong making synthetic paintings.
#[derive(Debug, thiserror::Error)]
pub enum SynthError {
    /// The stroke library has no template.
    #[error("the stroke library is empty")]
    EmptyLibrary,
    /// A stroke image has no painted pixel.
    #[error("stroke `{0}` has no painted pixel (white = paint)")]
    EmptyStroke(String),
    /// A folder holds no usable image.
    #[error("no images in {}", .0.display())]
    NoImages(PathBuf),
    /// A folder or file cannot be read.
    #[error("cannot read {}: {source}", path.display())]
    ReadDir {
        /// The folder or file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A file cannot be written.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The sample size is 0.
    #[error("sample size must be at least 1 pixel, got {0}")]
    Size(usize),
    /// A parameter is out of range.
    #[error("invalid parameter: {0}")]
    Params(String),
    /// An image cannot be decoded or encoded.
    #[error(transparent)]
    Image(#[from] ImageIoError),
    /// An image cannot be resampled.
    #[error(transparent)]
    Resize(#[from] relievo_nodes_image::resize::ResizeError),
    /// The ground-truth stroke set cannot be written.
    #[error(transparent)]
    Strokes(#[from] relievo_nodes_strokeset::folder::StrokesIoError),
    /// The worker threads cannot be started.
    #[error("cannot start worker threads: {0}")]
    Threads(String),
    /// An image cannot be built.
    #[error(transparent)]
    Shape(#[from] relievo_types::ImageError),
}

impl SynthError {
    /// The same error, naming `path` when it is about a decoded file.
    pub(crate) fn in_file(self, path: &Path) -> Self {
        match self {
            SynthError::Image(e) => SynthError::Image(e.with_path(path)),
            other => other,
        }
    }
}
