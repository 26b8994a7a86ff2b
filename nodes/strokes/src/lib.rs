//! The stroke-set folder format of relievo, and the `strokes.save` / `strokes.load` nodes.
//!
//! A [`relievo_types::StrokeSet`] is stored as a folder that people can look at and tools can
//! read back bit-exactly; see [`folder`] for the exact layout and precision of each file, and
//! [`overlay`] for the human-readable `overlay.png`.

pub mod collect;
pub mod crossing;
pub mod extent;
pub mod fixtures;
pub mod folder;
pub mod mser;
pub mod mser_coherent;
pub mod nodes;
pub mod nodes_lstroke;
pub mod overlay;
pub mod regions;

pub use collect::{CollectError, CollectParams, GrownParams, collect, collect_grown};
pub use extent::{
    ExtentParams, LayerStroke, SeedParams, bottom_is_ground, bottom_visible, grow_to_extent,
    persistence_seeds, with_lines,
};
pub use folder::{
    LABELS_FILE, MANIFEST_FILE, MAX_STROKE_ID, OVERLAY_FILE, PAINTING_FILE, StrokesIoError,
    encode_folder, folder_files, load_folder, save_folder, save_folder_fs, stroke_file_name,
};
pub use mser::{MserError, MserParams, Polarity, Region, mser};
pub use mser_coherent::{CoherentMserParams, CoverageTerm, mser_coherent};
pub use nodes::register;
pub use nodes_lstroke::register_lstroke;
pub use regions::{NO_LAYER, RegionEntry, Regions};
