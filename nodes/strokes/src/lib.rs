//! LStroke's region extraction (thesis §4.2): MSER (OpenCV-exact) and the modified MSER on
//! layer opacity (Eq. 4.10/4.11), stroke seeds grown to their extent, crossing strokes split,
//! optionally large strokes split by their shape, and regions collected into a stroke set;
//! nodes `strokes.mser`, `strokes.mser_coherent`, `strokes.collect`.
//!
//! The stroke-set folder format (`strokes.save` / `strokes.load`), the overlay and
//! [`Regions`] live in `relievo-nodes-strokeset`; they are re-exported here at their old
//! paths (`relievo_nodes_strokes::folder`, `::overlay`, `::regions`).

#![deny(missing_docs)]

pub mod collect;
pub mod crossed;
pub mod crossing;
pub mod extent;
pub mod fixtures;
pub mod mser;
pub mod mser_coherent;
pub mod nodes;
pub mod shape;

pub use relievo_nodes_strokeset::{folder, overlay, regions};

pub use collect::{CollectError, CollectMode, CollectParams, GrownParams, collect, collect_grown};
pub use crossed::{JoinParams, join_crossed};
pub use extent::{
    ExtentParams, LayerStroke, SeedParams, bottom_is_ground, bottom_visible, grow_to_extent,
    persistence_seeds, with_lines,
};
pub use folder::{
    LABELS_FILE, MANIFEST_FILE, MAX_STROKE_ID, OVERLAY_FILE, PAINTING_FILE, StrokesIoError,
    encode_folder, folder_files, load_folder, save_folder, save_folder_fs, stroke_file_name,
};
pub use mser::{MserError, MserParams, Polarity, Region, mser};
pub use mser_coherent::{CoherentMserParams, CoverageTerm, Select, mser_coherent};
pub use nodes::register;
pub use regions::{NO_LAYER, RegionEntry, Regions};
pub use shape::{ShapeParams, split_by_shape};
