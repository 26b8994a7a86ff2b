//! [`FlowField`]: an edge tangent flow (ETF) field, the value `flow.etf` outputs and the layer
//! solver and DStroke's region merging read (so it lives here, not in `nodes/flow`).

use relievo_value::{DecodeError, Reader, Value, Writer};
use thiserror::Error;

/// How far from 1 the length of a non-zero tangent may be before [`FlowField::validate`]
/// rejects it.
pub const UNIT_TOLERANCE: f32 = 1e-3;

/// An edge tangent flow field (thesis §4.1.3, Eq. 4.4; Kang et al. 2007).
///
/// Per pixel, in row-major order (`index = y * width + x`, `x` to the right, `y` down):
///
/// - `tangent`: the edge tangent `t(x) = (t_x, t_y)`, a **unit** vector, or `[0.0, 0.0]` where
///   the image has no gradient (a constant neighbourhood). Tangents are lines, not arrows:
///   `t` and `−t` mean the same flow.
/// - `magnitude`: the normalised gradient magnitude `ĝ(x) = |∇I(x)| / max_y |∇I(y)|` in
///   `[0, 1]` (all zero for a constant image), the `ĝ` of the magnitude weight `w_m`.
#[derive(Clone, Debug, PartialEq)]
pub struct FlowField {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Unit tangent vectors `[t_x, t_y]`, zero where there is no gradient; `width * height`.
    pub tangent: Vec<[f32; 2]>,
    /// Normalised gradient magnitude `ĝ` in `[0, 1]`; `width * height`.
    pub magnitude: Vec<f32>,
}

/// A [`FlowField`] whose parts do not fit together.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum FieldError {
    /// Zero width or height.
    #[error("flow field has zero size ({width}x{height})")]
    Empty {
        /// Width in pixels.
        width: usize,
        /// Height in pixels.
        height: usize,
    },
    /// A per-pixel vector does not have `width * height` entries.
    #[error("flow field {what} has {got} entries, expected {expected}")]
    Length {
        /// `"tangent"` or `"magnitude"`.
        what: &'static str,
        /// `width * height`.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A tangent is not finite, or neither zero nor of unit length.
    #[error("flow field tangent at ({x}, {y}) is {t:?}: not a unit or zero vector")]
    Tangent {
        /// Column.
        x: usize,
        /// Row.
        y: usize,
        /// The offending vector.
        t: [f32; 2],
    },
    /// A magnitude is not a finite number in `[0, 1]`.
    #[error("flow field magnitude at ({x}, {y}) is {m}, not in [0, 1]")]
    Magnitude {
        /// Column.
        x: usize,
        /// Row.
        y: usize,
        /// The offending value.
        m: f32,
    },
}

impl FlowField {
    /// Builds a field, checking it with [`FlowField::validate`].
    ///
    /// # Errors
    /// [`FieldError`] when the sizes do not match or a value is out of range.
    pub fn new(
        width: usize,
        height: usize,
        tangent: Vec<[f32; 2]>,
        magnitude: Vec<f32>,
    ) -> Result<Self, FieldError> {
        let f = FlowField {
            width,
            height,
            tangent,
            magnitude,
        };
        f.validate()?;
        Ok(f)
    }

    /// Checks the invariants: non-zero size, `width * height` entries in both vectors, every
    /// tangent zero or of unit length (within [`UNIT_TOLERANCE`]), every magnitude in `[0, 1]`.
    ///
    /// # Errors
    /// The first violation found, in pixel order.
    pub fn validate(&self) -> Result<(), FieldError> {
        let (w, h) = (self.width, self.height);
        if w == 0 || h == 0 {
            return Err(FieldError::Empty {
                width: w,
                height: h,
            });
        }
        let n = w.saturating_mul(h);
        for (what, got) in [
            ("tangent", self.tangent.len()),
            ("magnitude", self.magnitude.len()),
        ] {
            if got != n {
                return Err(FieldError::Length {
                    what,
                    expected: n,
                    got,
                });
            }
        }
        for (i, &t) in self.tangent.iter().enumerate() {
            let len = t[0].hypot(t[1]);
            let zero = t[0] == 0.0 && t[1] == 0.0;
            // Written so that a NaN length is rejected too.
            let unit = (len - 1.0).abs() <= UNIT_TOLERANCE;
            if !zero && !unit {
                return Err(FieldError::Tangent {
                    x: i % w,
                    y: i / w,
                    t,
                });
            }
        }
        for (i, &m) in self.magnitude.iter().enumerate() {
            if !(0.0..=1.0).contains(&m) {
                return Err(FieldError::Magnitude {
                    x: i % w,
                    y: i / w,
                    m,
                });
            }
        }
        Ok(())
    }

    /// The unit (or zero) tangents `[t_x, t_y]`, row-major (`index = y * width + x`),
    /// `width * height` of them: the `t^new` that `E_flow` (Eq. 4.6) weights by its norm.
    #[must_use]
    pub fn tangents(&self) -> &[[f32; 2]] {
        &self.tangent
    }

    /// The normalised gradient magnitudes `ĝ` in `[0, 1]`, row-major, `width * height`.
    #[must_use]
    pub fn magnitudes(&self) -> &[f32] {
        &self.magnitude
    }

    /// `(width, height)`.
    #[must_use]
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// The tangent at column `x`, row `y`.
    ///
    /// # Panics
    /// When `(x, y)` is outside the field.
    #[must_use]
    pub fn tangent_at(&self, x: usize, y: usize) -> [f32; 2] {
        assert!(x < self.width && y < self.height, "({x}, {y}) outside");
        self.tangent[y * self.width + x]
    }
}

impl Value for FlowField {
    const TYPE_NAME: &'static str = "FlowField";
    const ENCODING_VERSION: u32 = 1;

    /// `u32` width, `u32` height, the tangents as a length-prefixed `f32` slice
    /// (`t_x, t_y` interleaved, row-major), the magnitudes as a length-prefixed `f32` slice.
    fn encode(&self, w: &mut Writer) {
        w.u32(u32::try_from(self.width).expect("width fits u32"));
        w.u32(u32::try_from(self.height).expect("height fits u32"));
        w.f32s(self.tangent.as_flattened());
        w.f32s(&self.magnitude);
    }

    fn decode(r: &mut Reader<'_>) -> Result<Self, DecodeError> {
        let width = r.u32()? as usize;
        let height = r.u32()? as usize;
        let flat = r.f32s()?;
        if flat.len() % 2 != 0 {
            return Err(DecodeError::new(format!(
                "flow field tangent data has an odd number ({}) of components",
                flat.len()
            )));
        }
        let tangent = flat.chunks_exact(2).map(|c| [c[0], c[1]]).collect();
        let magnitude = r.f32s()?;
        FlowField::new(width, height, tangent, magnitude)
            .map_err(|e| DecodeError::new(e.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use relievo_value::{AnyValue, ValueType, decode_stream};

    fn sample() -> FlowField {
        let s = std::f32::consts::FRAC_1_SQRT_2;
        FlowField::new(
            3,
            2,
            vec![
                [1.0, 0.0],
                [0.0, 0.0],
                [s, -s],
                [0.0, 1.0],
                [-0.6, 0.8],
                [0.0, -1.0],
            ],
            vec![1.0, 0.0, 0.25, 0.5, 0.75, 0.125],
        )
        .unwrap()
    }

    #[test]
    fn encoding_round_trips() {
        let f = sample();
        let v = AnyValue::new(f.clone());
        assert_eq!(v.value_type().name, "FlowField");
        let back = decode_stream(&ValueType::of::<FlowField>(), &v.to_stream()).unwrap();
        assert_eq!(back.downcast_ref::<FlowField>(), Some(&f));
        // Same value, same hash.
        assert_eq!(v.content_hash(), AnyValue::new(sample()).content_hash());
    }

    #[test]
    fn truncated_or_inconsistent_streams_are_errors() {
        let s = AnyValue::new(sample()).to_stream();
        let ty = ValueType::of::<FlowField>();
        assert!(decode_stream(&ty, &s[..s.len() - 1]).is_err());
        // A field claiming another size.
        let mut w = Writer::new();
        w.u32(4);
        w.u32(2);
        w.f32s(sample().tangent.as_flattened());
        w.f32s(&sample().magnitude);
        assert!(ty.decode_payload(&w.into_bytes()).is_err());
    }

    #[test]
    fn validate_rejects_bad_fields() {
        assert!(matches!(
            FlowField::new(0, 1, vec![], vec![]),
            Err(FieldError::Empty { .. })
        ));
        assert!(matches!(
            FlowField::new(1, 1, vec![], vec![0.0]),
            Err(FieldError::Length {
                what: "tangent",
                ..
            })
        ));
        assert!(matches!(
            FlowField::new(1, 1, vec![[0.5, 0.0]], vec![0.0]),
            Err(FieldError::Tangent { .. })
        ));
        assert!(matches!(
            FlowField::new(1, 1, vec![[f32::NAN, 0.0]], vec![0.0]),
            Err(FieldError::Tangent { .. })
        ));
        assert!(matches!(
            FlowField::new(1, 1, vec![[1.0, 0.0]], vec![f32::NAN]),
            Err(FieldError::Magnitude { .. })
        ));
        assert!(matches!(
            FlowField::new(1, 1, vec![[1.0, 0.0]], vec![1.5]),
            Err(FieldError::Magnitude { .. })
        ));
    }
}
