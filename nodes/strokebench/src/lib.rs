//! A stroke benchmark with exact per-stroke truth (issue 12's "The benchmark"), made by
//! renderers of its own — not the thesis's Algorithm 2, which DStroke trains on.
//!
//! | module | what |
//! |---|---|
//! | [`hanzi`] | real Chinese character stroke geometry (outlines, medians), shipped in `data/hanzi/` |
//! | [`brush`] | the calligraphy brush model: bristle streaks, ragged fibrous edges, flying white, opacity 0.6–1.0 along the stroke ([`ink_stroke`]) |
//! | [`calligraphy`] | a character written stroke by stroke on mottled paper, one ink or 3–5 distinct inks |
//! | [`scenes`] | references for the painter: procedural scenes and public-domain painting crops, posterised to a distinct palette or a narrow ramp |
//! | [`painter`] | a layered curved-stroke painter after Hertzmann (1998), stamping real brush tips |
//! | [`paper`] | paper and canvas backgrounds |
//! | [`compose`] | a painting as background + strokes: compositing, label map, visibility, the true stroke set |
//! | [`sets`] | the four sets, each sample a pure function of (set, index, size, seed), cached on disk |
//! | [`bench`] | running graphs on the sets, scoring (amodal regions), tables, JSON, CSV |
//! | [`sheet`] | contact sheets: painting, truth, predictions coloured by their matched true stroke |
//!
//! Truth: each stroke's full (amodal) soft opacity; its region is opacity > 0.5. Scores use
//! [`relievo_nodes_metrics::Regions::Amodal`] on both sides.
//!
//! Determinism: every random choice comes from [`rng::Rng`] streams derived from the seed and
//! the sample's name; nothing depends on thread count or order.

#![deny(missing_docs)]

pub mod bench;
pub mod brush;
pub mod calligraphy;
pub mod compose;
pub mod hanzi;
pub mod noise;
pub mod painter;
pub mod paper;
pub mod rng;
pub mod scenes;
pub mod sets;
pub mod sheet;

pub use bench::{BenchConfig, BenchReport, Progress, Quiet, Runner, Summary, run_bench};
pub use brush::{AlphaPatch, InkBrush, ink_stroke};
pub use compose::{Blend, Layered};
pub use sets::{DEFAULT_SEED, SetKind, sample};
