//! The graph node of this crate: `baseline.kmeans_cc`, a thin adapter over
//! [`crate::kmeans_cc`].

use relievo_node::{Io, Node, NodeError, Ports, Registry};
use relievo_types::{Image, StrokeSet};

use crate::KmeansCcParams;

/// Registers `baseline.kmeans_cc`.
pub fn register(r: &mut Registry) {
    r.add::<KmeansCc>();
}

relievo_node::inputs! {
    /// The inputs of `baseline.kmeans_cc`.
    pub struct KmeansCcIn {
        /// the painting
        painting: Image,
    }
}
relievo_node::outputs! {
    /// The outputs of `baseline.kmeans_cc`.
    pub struct KmeansCcOut {
        /// one stroke per component, binary alpha
        strokes: StrokeSet,
    }
}

/// `baseline.kmeans_cc`.
pub struct KmeansCc;
impl Node for KmeansCc {
    const KIND: &'static str = "baseline.kmeans_cc";
    const VERSION: u32 = 1;
    const DOC: &'static str = "The naive stroke floor: colour k-means + connected components.\n\
        k-means (k = 6 by default; deterministic seeding, the expectation of k-means++, on the \
        5-bit colour histogram of the 8-bit sRGB colours), then every 8-connected component of \
        each cluster is one stroke with a binary alpha and its mean colour. The cluster nearest \
        the paper colour is dropped — the paper colour being the dominant colour of the image \
        border (heaviest histogram bin of the outer `border` band) — and so are components \
        under `min_area` of the image (0.03 %).";
    type Params = KmeansCcParams;
    fn ports(p: &mut Ports) {
        KmeansCcIn::declare(p);
        KmeansCcOut::declare(p);
    }
    fn run(params: &KmeansCcParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let i = KmeansCcIn::read(io)?;
        KmeansCcOut {
            strokes: crate::kmeans_cc(i.painting, params)?,
        }
        .write(io);
        Ok(())
    }
}
