//! DStroke edge net (thesis §5.2): a pix2pix U-Net that maps a painting to the edges of its
//! brush strokes, trained on synthetic paintings with ground truth (Algorithm 2, `relievo
//! synth`), in burn on the flex CPU backend.
//!
//! - [`data`]: training paintings from the stroke benchmark's renderers on other sources,
//!   with edge maps of the strokes' marked shapes;
//! - [`net`]: the generator `G` (U-Net) and the 70×70 PatchGAN discriminator `D`;
//! - [`train`]: the cGAN + λ·L1 objective (Eq. 5.1–5.4), checkpoints and resume;
//! - [`predict`]: inference on any image size;
//! - [`nodes`]: the `edges.predict` node, which ships trained CPU weights.

#![deny(missing_docs)]

pub mod data;
pub mod net;
pub mod nodes;
pub mod predict;
pub mod train;

use std::path::{Path, PathBuf};

pub use net::{Discriminator, Generator, NetConfig};
pub use nodes::register;
pub use predict::{EdgeNet, WeightsInfo};
pub use train::{Losses, Pair, TrainConfig, TrainState, Trainer, load_pair, load_pairs};

/// What can go wrong in the edge net.
#[derive(Debug, thiserror::Error)]
pub enum EdgeNetError {
    /// A bad size or parameter.
    #[error("{0}")]
    Config(String),
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A weights or checkpoint file is corrupt or of another network.
    #[error("{0}: {1}")]
    Record(PathBuf, String),
    /// Weights that do not load.
    #[error("edge net weights: {0}")]
    Weights(String),
    /// An image that does not decode.
    #[error("{0}")]
    Image(String),
}

impl EdgeNetError {
    fn io(path: &Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.to_owned(),
            source,
        }
    }
}
