//! The graph nodes of this crate: `segment.trapped_ball`, `segment.merge` and
//! `segment.soft_guided`, thin adapters over [`crate::segment_edges`],
//! [`crate::merge_regions`] and [`crate::soft_segment`].

use crate::merge::{MergeParams, merge_regions};
use crate::soft::{SoftParams, soft_segment};
use crate::trapped_ball::{TrappedBallParams, labels_to_regions, regions_to_labels, segment_edges};
use relievo_node::{Io, Node, NodeError, Ports, Registry};
use relievo_nodes_strokeset::Regions;
use relievo_nodes_strokeset::overlay::overlay_color;
use relievo_types::{Image, StrokeSet};

/// Registers `segment.trapped_ball`, `segment.merge` and `segment.soft_guided`.
pub fn register(r: &mut Registry) {
    r.add::<TrappedBall>().add::<Merge>().add::<SoftGuided>();
}

/// Region colours, edge pixels darkened.
fn preview(labels: &[u32], edge: &[bool], w: usize, h: usize) -> Image {
    let data = labels
        .iter()
        .zip(edge)
        .flat_map(|(&l, &e)| {
            let c = overlay_color(l);
            if e { c.map(|v| 0.25 * v) } else { c }
        })
        .collect();
    Image::from_vec(w, h, 3, data).expect("sizes agree")
}

relievo_node::inputs! {
    /// The inputs of `segment.trapped_ball`.
    pub struct TrappedBallIn {
        /// edge map (white = edge), e.g. edges.predict or edges.png
        edges: Image,
        /// the painting (linear RGB), whose colour steps `color_step` adds to the edges
        painting: Option<Image>,
    }
}
relievo_node::outputs! {
    /// The outputs of `segment.trapped_ball`.
    pub struct TrappedBallOut {
        /// the regions, a partition of the image (layer NO_LAYER, stability 0)
        regions: Regions,
        /// regions in overlay colours, edges darkened
        preview: Image,
    }
}

/// `segment.trapped_ball`.
pub struct TrappedBall;
impl Node for TrappedBall {
    const KIND: &'static str = "segment.trapped_ball";
    // 2: the painting's colour steps (`color_step`, `weak`).
    const VERSION: u32 = 2;
    const DOC: &'static str = "Hard stroke regions from an edge map by trapped-ball segmentation \
        (thesis 5.3, Zhang et al. 2009).\n\
        For each radius, the free pixels are eroded by the ball (exact distance transform), \
        the trapped components dilated back and kept when large enough; then the rest is \
        flood-filled, edge pixels go to the region that reaches them first, and small regions \
        are merged into their longest-border neighbour. Every pixel ends in exactly one \
        4-connected region; region k of the output is stroke id k + 1. With `color_step` \
        above 0 and the painting wired in, the painting's colour steps are edges too.";
    type Params = TrappedBallParams;
    fn ports(p: &mut Ports) {
        TrappedBallIn::declare(p);
        TrappedBallOut::declare(p);
    }
    fn run(params: &TrappedBallParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let inputs = TrappedBallIn::read(io)?;
        let edges = inputs.edges;
        let (w, h) = (edges.width(), edges.height());
        if params.color_step > 0.0 && inputs.painting.is_none() {
            return Err(NodeError::msg(
                "color_step needs the painting: wire it to the `painting` input",
            ));
        }
        let (labels, mask) = segment_edges(edges, inputs.painting, params)?;
        TrappedBallOut {
            preview: preview(&labels, &mask, w, h),
            regions: labels_to_regions(&labels, w as u32, h as u32),
        }
        .write(io);
        Ok(())
    }
}

relievo_node::inputs! {
    /// The inputs of `segment.merge`.
    pub struct MergeIn {
        /// the painting (linear RGB)
        painting: Image,
        /// edge probability, e.g. edges.predict's edges
        edges: Image,
        /// hard regions, e.g. segment.trapped_ball
        regions: Regions,
    }
}
relievo_node::outputs! {
    /// The outputs of `segment.merge`.
    pub struct MergeOut {
        /// the merged stroke regions; background pixels are in none
        regions: Regions,
        /// regions in overlay colours, background black
        preview: Image,
    }
}

/// `segment.merge`.
pub struct Merge;
impl Node for Merge {
    const KIND: &'static str = "segment.merge";
    // 2: no merging along the painting's colour steps (`color_step`, `step_share`, `contrast`).
    const VERSION: u32 = 2;
    const DOC: &'static str = "Strokes kept whole: trapped-ball regions merged on their \
        adjacency graph, and the background removed (DStroke beyond the thesis).\n\
        With `split` above 0, regions whose colours fall into two flat paints are first cut \
        along them (`split_by_paint`), and the cuts are not merged back by affinity. \
        Adjacent regions are merged, most affine pair first, while a logistic affinity of \
        the pair (edge-net probability along the shared boundary, colour of bands on either \
        side, texture, texture flow, shape) is at least `threshold`; specks under \
        `min_share` of the image join their most affine neighbour; no pair is merged by \
        affinity across a boundary that runs along the painting's thin colour steps \
        (`color_step`, `step_share`). Then regions a logistic \
        background model rates as paper or canvas are dropped (label 0: no stroke). Region k \
        of the output is stroke id k + 1.";
    type Params = MergeParams;
    fn ports(p: &mut Ports) {
        MergeIn::declare(p);
        MergeOut::declare(p);
    }
    fn run(params: &MergeParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let MergeIn {
            painting,
            edges,
            regions,
        } = MergeIn::read(io)?;
        let (w, h) = (painting.width(), painting.height());
        if (regions.width as usize, regions.height as usize) != (w, h)
            || (edges.width(), edges.height()) != (w, h)
        {
            return Err(NodeError::msg(format!(
                "the painting is {w}x{h} but the edges are {}x{} and the regions {}x{}",
                edges.width(),
                edges.height(),
                regions.width,
                regions.height
            )));
        }
        let labels = regions_to_labels(regions)?;
        let merged = merge_regions(painting, edges, &labels, params)?;
        let pv = merged
            .iter()
            .flat_map(|&l| if l == 0 { [0.0; 3] } else { overlay_color(l) })
            .collect();
        MergeOut {
            preview: Image::from_vec(w, h, 3, pv).expect("sizes agree"),
            regions: labels_to_regions(&merged, w as u32, h as u32),
        }
        .write(io);
        Ok(())
    }
}

relievo_node::inputs! {
    /// The inputs of `segment.soft_guided`.
    pub struct SoftGuidedIn {
        /// the painting (linear RGB), guide of the filter
        painting: Image,
        /// hard regions, e.g. segment.trapped_ball
        regions: Regions,
    }
}
relievo_node::outputs! {
    /// The outputs of `segment.soft_guided`.
    pub struct SoftGuidedOut {
        /// strokes with soft alpha, hard labels, painting
        strokes: StrokeSet,
    }
}

/// `segment.soft_guided`.
pub struct SoftGuided;
impl Node for SoftGuided {
    const KIND: &'static str = "segment.soft_guided";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Soft strokes from hard regions by the guided filter (thesis Eq. \
        5.5, He et al. 2013).\n\
        Each region's binary mask is filtered with the painting as colour guide (3x3 \
        covariance per window) in its box grown by 2·radius; the clamped result is the \
        stroke's alpha, the region's mean colour its colour. Region k is stroke id k + 1; the \
        label map is the regions'.";
    type Params = SoftParams;
    fn ports(p: &mut Ports) {
        SoftGuidedIn::declare(p);
        SoftGuidedOut::declare(p);
    }
    fn run(params: &SoftParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let SoftGuidedIn { painting, regions } = SoftGuidedIn::read(io)?;
        if (regions.width as usize, regions.height as usize)
            != (painting.width(), painting.height())
        {
            return Err(NodeError::msg(format!(
                "the regions are {}x{} but the painting is {}x{}",
                regions.width,
                regions.height,
                painting.width(),
                painting.height()
            )));
        }
        let labels = regions_to_labels(regions)?;
        SoftGuidedOut {
            strokes: soft_segment(painting, &labels, params)?,
        }
        .write(io);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use relievo_node::{AnyValue, MemoryEnv};
    use std::collections::BTreeMap;

    #[test]
    fn edges_to_regions_to_soft_strokes_through_the_nodes() {
        let mut r = Registry::new();
        register(&mut r);
        assert_eq!(
            r.names(),
            [
                "segment.merge",
                "segment.soft_guided",
                "segment.trapped_ball"
            ]
        );
        let env = MemoryEnv::default();

        // A 24x12 painting: red left, blue right; the edge map marks x = 12.
        let (w, h) = (24usize, 12usize);
        let edges = Image::from_vec(
            w,
            h,
            1,
            (0..w * h)
                .map(|i| if i % w == 12 { 1.0 } else { 0.0 })
                .collect(),
        )
        .unwrap();
        let painting = Image::from_vec(
            w,
            h,
            3,
            (0..w * h)
                .flat_map(|i| {
                    if i % w < 12 {
                        [0.8, 0.1, 0.1]
                    } else {
                        [0.1, 0.1, 0.8]
                    }
                })
                .collect(),
        )
        .unwrap();

        let kind = r.get("segment.trapped_ball").unwrap();
        let mut inputs = BTreeMap::new();
        inputs.insert("edges", AnyValue::new(edges));
        let mut io = Io::new("tb", &inputs, &kind.outputs, &env);
        TrappedBall::run(&TrappedBallParams::default(), &mut io).unwrap();
        let out = io.into_outputs();
        let regions = out["regions"].downcast_ref::<Regions>().unwrap().clone();
        assert_eq!(regions.regions.len(), 2);
        assert_eq!(
            regions
                .regions
                .iter()
                .map(|r| r.pixels.len())
                .sum::<usize>(),
            w * h
        );
        assert!(out["preview"].downcast_ref::<Image>().is_some());

        let kind = r.get("segment.soft_guided").unwrap();
        let mut inputs = BTreeMap::new();
        inputs.insert("painting", AnyValue::new(painting));
        inputs.insert("regions", AnyValue::new(regions));
        let mut io = Io::new("sg", &inputs, &kind.outputs, &env);
        SoftGuided::run(&SoftParams::default(), &mut io).unwrap();
        let out = io.into_outputs();
        let set = out["strokes"].downcast_ref::<StrokeSet>().unwrap();
        assert_eq!(set.strokes.len(), 2);
        assert_eq!(set.strokes[0].id, 1);
        assert!(set.strokes[0].alpha_at(2, 2) > 0.99);
        assert!(env.files().is_empty());

        // `color_step` without the painting is an error that says what to wire.
        let kind = r.get("segment.trapped_ball").unwrap();
        let mut tb_in = BTreeMap::new();
        tb_in.insert(
            "edges",
            AnyValue::new(Image::from_vec(w, h, 1, vec![0.0; w * h]).unwrap()),
        );
        let stepped = TrappedBallParams {
            color_step: 0.02,
            ..TrappedBallParams::default()
        };
        let mut io = Io::new("tb", &tb_in, &kind.outputs, &env);
        let e = TrappedBall::run(&stepped, &mut io).unwrap_err();
        assert!(e.message().contains("painting"), "{e}");
        // With it, the red/blue step parts an empty edge map in two.
        tb_in.insert("painting", inputs["painting"].clone());
        let mut io = Io::new("tb", &tb_in, &kind.outputs, &env);
        TrappedBall::run(&stepped, &mut io).unwrap();
        let out = io.into_outputs();
        assert_eq!(
            out["regions"]
                .downcast_ref::<Regions>()
                .unwrap()
                .regions
                .len(),
            2
        );

        // A painting of another size is an error, not a panic.
        let mut inputs2 = BTreeMap::new();
        inputs2.insert("painting", AnyValue::new(Image::filled(5, 5, 3, 0.5)));
        inputs2.insert("regions", inputs["regions"].clone());
        let mut io = Io::new("sg", &inputs2, &kind.outputs, &env);
        let e = SoftGuided::run(&SoftParams::default(), &mut io).unwrap_err();
        assert!(e.message().contains("5x5"), "{e}");
    }
}
