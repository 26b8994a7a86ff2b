//! The graph nodes of this crate: thin adapters over [`crate::displacement()`] and
//! [`crate::inflation()`].

use crate::{ComposeParams, DisplacementParams, InflateParams, compose, displacement, inflation};
use relievo_node::{Io, Node, NodeError, Ports, Registry};
use relievo_types::{Image, Relief, StrokeSet};

/// Registers `relief.displacement`, `relief.inflate` and `relief.compose`.
pub fn register(r: &mut Registry) {
    r.add::<Displacement>().add::<Inflate>().add::<Compose>();
}

/// `relief.displacement`.
pub struct Displacement;
impl Node for Displacement {
    const KIND: &'static str = "relief.displacement";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Per-stroke displacement map of thesis Eq. 6.3.\n\
        On each stroke's hard mask, |∇h| = √(1/α² − 1 + Δ) with h = 0 on the mask boundary, \
        solved by fast marching (α clamped to [alpha_min, 1]); the stroke maps are merged by \
        the label map. Heights in pixels, 0 on the background.";
    type Params = DisplacementParams;
    fn ports(p: &mut Ports) {
        p.input::<StrokeSet>("strokes", "the strokes (hard labels and soft opacities)")
            .output::<Image>("displacement", "1 channel, heights in pixels");
    }
    fn run(params: &DisplacementParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let d = displacement(io.input::<StrokeSet>("strokes")?, params)?;
        io.set("displacement", d);
        Ok(())
    }
}

/// `relief.inflate`.
pub struct Inflate;
impl Node for Inflate {
    const KIND: &'static str = "relief.inflate";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Round per-stroke surfaces by Poisson inflation.\n\
        On each stroke's hard mask, −∇²f = 2 with f = 0 around it (sparse Cholesky), and \
        z = height_scale · √f: a strip of width w gets a semicircular cross-section of peak \
        w/2 · height_scale. Heights in pixels, 0 on the background.";
    type Params = InflateParams;
    fn ports(p: &mut Ports) {
        p.input::<StrokeSet>("strokes", "the strokes (hard labels)")
            .output::<Image>("inflation", "1 channel, heights in pixels");
    }
    fn run(params: &InflateParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let z = inflation(io.input::<StrokeSet>("strokes")?, params)?;
        io.set("inflation", z);
        Ok(())
    }
}

/// `relief.compose`.
pub struct Compose;
impl Node for Compose {
    const KIND: &'static str = "relief.compose";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Stacks the stroke surfaces into one high relief (mm).\n\
        Surface = inflation_weight · inflation + displacement_weight · displacement on the \
        pixels each stroke owns; a stroke drawn over another (later in (layer, paint) order, \
        over its opacity) sits layer_step_mm above all of it; the surfaces are scaled so the \
        highest point is depth_mm; the background stays at 0.";
    type Params = ComposeParams;
    fn ports(p: &mut Ports) {
        p.input::<StrokeSet>("strokes", "the strokes")
            .input::<Image>("inflation", "relief.inflate's map")
            .input::<Image>("displacement", "relief.displacement's map")
            .output::<Relief>("relief", "heights in mm and the owning stroke per pixel");
    }
    fn run(params: &ComposeParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let r = compose(
            io.input::<StrokeSet>("strokes")?,
            io.input::<Image>("inflation")?,
            io.input::<Image>("displacement")?,
            params,
        )?;
        io.set("relief", r);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn registers_with_defaults() {
        let mut r = Registry::new();
        register(&mut r);
        assert_eq!(
            r.names(),
            ["relief.compose", "relief.displacement", "relief.inflate"]
        );
        let d = r.get("relief.displacement").unwrap();
        let delta = d.params.iter().find(|p| p.name == "delta").unwrap();
        assert_eq!(delta.default, "0.2");
        assert!(d.input("strokes").is_some() && d.output("displacement").is_some());
        let i = r.get("relief.inflate").unwrap();
        assert!(i.input("strokes").is_some() && i.output("inflation").is_some());
    }
}
