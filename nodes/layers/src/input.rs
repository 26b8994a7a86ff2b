//! What a decomposition starts from: the painting, its palette, and the flow and lines the
//! energy's terms read (the input of [`crate::solve()`] and of [`crate::Energy`]).

/// What to decompose.
#[derive(Clone, Copy, Debug)]
pub struct SolveInput<'a> {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// The painting, sRGB in `[0, 1]`, row-major.
    pub image: &'a [[f32; 3]],
    /// Layer colours in layer order, sRGB in `[0, 1]`; `palette[0]` is the opaque background.
    pub palette: &'a [[f32; 3]],
    /// Edge tangent flow per pixel (unit or zero vectors), for `E_flow`.
    pub flow: Option<&'a [[f32; 2]]>,
    /// Coherent-line pixels, for `E_edge`.
    pub lines: Option<&'a [bool]>,
}
