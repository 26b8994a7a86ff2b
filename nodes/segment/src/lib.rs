//! DStroke segmentation (thesis §5.3): trapped-ball segmentation of a stroke edge map into hard
//! stroke regions, and guided-filter soft segmentation (Eq. 5.5) of those regions into strokes.
//!
//! - [`trapped_ball`]: edge mask → label map (every pixel in a region), node
//!   `segment.trapped_ball`.
//! - [`merge`]: the trapped-ball regions merged on their adjacency graph by a learned
//!   affinity, and the background (paper, canvas) removed, node `segment.merge`.
//! - [`split`]: regions cut where their colours fall into well-separated paints (before
//!   merging, in `segment.merge`'s `split`).
//! - [`guided`]: He et al.'s guided filter, grey and colour guides, `O(N)` box filters.
//! - [`soft_segment`]: painting + hard labels → [`relievo_types::StrokeSet`] with soft alphas,
//!   node `segment.soft_guided`.

#![deny(missing_docs)]

pub mod guided;
pub mod merge;
pub mod nodes;
pub mod soft;
pub mod split;
pub mod trapped_ball;

pub use guided::{ColorGuide, box_sum, guided_filter_color, guided_filter_gray};
pub use merge::{
    Logistic, MergeParams, PAIR_FEATURES, REGION_FEATURES, Rag, fit_logistic, lab, merge_greedy,
    merge_greedy_gated, merge_regions, oracle_pairs, paper_gaps, prepare_rag,
};
pub use nodes::register;
pub use soft::{GuideSpace, SoftParams, hard_strokes, soft_segment};
pub use split::split_by_paint;
pub use trapped_ball::{
    SegmentError, TrappedBallParams, edge_mask, edge_mask_hysteresis, fuse_color_edges,
    labels_to_regions, one_sided_boundaries, px_at_size, regions_to_labels, segment_edges,
    trapped_ball,
};
