//! [`Relief`]: a high relief as a height field over the painting, with the stroke that owns
//! each pixel (thesis ch. 6). Produced by `relief.compose`, consumed by the mesh, export and
//! preview nodes.

use relievo_value::{DecodeError, Reader, Value, Writer};

/// A high relief: heights in millimetres on the painting's pixel grid, and for every pixel the
/// id of the stroke whose surface it shows (0 = the flat background plate).
#[derive(Clone, Debug, PartialEq)]
pub struct Relief {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Physical size of one pixel, millimetres.
    pub mm_per_px: f32,
    /// Height above the background plane, millimetres, row-major `width · height` (≥ 0).
    pub z_mm: Vec<f32>,
    /// Stroke id per pixel, row-major (the ids of the stroke set the relief was made from).
    pub labels: Vec<u32>,
}

/// A relief whose parts do not fit together.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("invalid relief: {0}")]
pub struct ReliefError(pub String);

impl Relief {
    /// Checks sizes, the pixel size and that heights are finite.
    ///
    /// # Errors
    /// [`ReliefError`] naming the first problem.
    pub fn validate(&self) -> Result<(), ReliefError> {
        let n = self.width as usize * self.height as usize;
        if self.z_mm.len() != n || self.labels.len() != n {
            return Err(ReliefError(format!(
                "{}x{} needs {n} heights and labels, got {} and {}",
                self.width,
                self.height,
                self.z_mm.len(),
                self.labels.len()
            )));
        }
        if !(self.mm_per_px.is_finite() && self.mm_per_px > 0.0) {
            return Err(ReliefError(format!(
                "mm_per_px must be positive, got {}",
                self.mm_per_px
            )));
        }
        if let Some(i) = self.z_mm.iter().position(|z| !z.is_finite()) {
            return Err(ReliefError(format!("height {i} is not finite")));
        }
        Ok(())
    }

    /// The highest point, millimetres (0 for an empty relief).
    #[must_use]
    pub fn max_z(&self) -> f32 {
        self.z_mm.iter().copied().fold(0.0, f32::max)
    }
}

impl Value for Relief {
    const TYPE_NAME: &'static str = "Relief";
    const ENCODING_VERSION: u32 = 1;
    fn encode(&self, w: &mut Writer) {
        w.u32(self.width);
        w.u32(self.height);
        w.f32(self.mm_per_px);
        w.f32s(&self.z_mm);
        w.u32s(&self.labels);
    }
    fn decode(r: &mut Reader<'_>) -> Result<Self, DecodeError> {
        let relief = Relief {
            width: r.u32()?,
            height: r.u32()?,
            mm_per_px: r.f32()?,
            z_mm: r.f32s()?,
            labels: r.u32s()?,
        };
        relief
            .validate()
            .map_err(|e| DecodeError::new(e.to_string()))?;
        Ok(relief)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use relievo_value::{AnyValue, ValueType, decode_stream};

    #[test]
    fn round_trips_and_validates() {
        let r = Relief {
            width: 2,
            height: 1,
            mm_per_px: 0.5,
            z_mm: vec![0.0, 1.5],
            labels: vec![0, 3],
        };
        let v = AnyValue::new(r.clone());
        let back = decode_stream(&ValueType::of::<Relief>(), &v.to_stream()).unwrap();
        assert_eq!(back.downcast_ref::<Relief>(), Some(&r));
        assert_eq!(r.max_z(), 1.5);
        let bad = Relief {
            z_mm: vec![0.0],
            ..r
        };
        assert!(bad.validate().is_err());
    }
}
