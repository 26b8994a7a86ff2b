//! The stroke-set folder format of relievo, and the `strokes.save` / `strokes.load` nodes.
//!
//! A [`relievo_types::StrokeSet`] is stored as a folder that people can look at and tools can
//! read back bit-exactly; see [`folder`] for the exact layout and precision of each file, and
//! [`overlay`] for the human-readable `overlay.png`. [`Regions`] is the graph value every
//! stroke extractor (LStroke's MSER, DStroke's segmentation) hands to the stroke collector.
//!
//! This crate is the format only: it depends on no algorithm crate, so every node family
//! (LStroke, DStroke, the synthetic data, the benchmark) can read and write stroke sets
//! without compiling another family's solvers.

#![deny(missing_docs)]

pub mod folder;
pub mod nodes;
pub mod overlay;
pub mod regions;

pub use folder::{
    LABELS_FILE, MANIFEST_FILE, MAX_STROKE_ID, OVERLAY_FILE, PAINTING_FILE, StrokesIoError,
    encode_folder, folder_files, load_folder, save_folder, save_folder_fs, stroke_file_name,
};
pub use nodes::register;
pub use regions::{NO_LAYER, Region, RegionEntry, Regions};
