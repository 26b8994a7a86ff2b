//! [`StrokeSet`]: the brush strokes extracted from (or painted into) one painting.
//!
//! This is the type LStroke and DStroke produce and the relief, metrics and editing nodes
//! consume. Its folder form (`manifest.json`, `stroke_00001.png`…, `labels.png`,
//! `painting.png`, `overlay.png`) is written and read by the `strokes.save` / `strokes.load`
//! nodes.

use crate::Image;
use relievo_value::{DecodeError, Reader, Value, Writer};

/// One brush stroke.
#[derive(Clone, Debug, PartialEq)]
pub struct Stroke {
    /// Identifier, from 1, unique in its set (0 means "no stroke" in label maps).
    pub id: u32,
    /// Index of the colour layer the stroke belongs to (LStroke), or its paint order (synth).
    pub layer: u32,
    /// Paint colour, sRGB 0–255.
    pub color: [u8; 3],
    /// Bounding box `[x0, y0, x1, y1]` in painting pixels, `x1`/`y1` exclusive.
    pub bbox: [u32; 4],
    /// Soft opacity over the bounding box, row-major, `(x1-x0)·(y1-y0)` values in `[0, 1]`.
    pub alpha: Vec<f32>,
}

impl Stroke {
    /// Width of the bounding box.
    #[must_use]
    pub fn width(&self) -> usize {
        (self.bbox[2] - self.bbox[0]) as usize
    }
    /// Height of the bounding box.
    #[must_use]
    pub fn height(&self) -> usize {
        (self.bbox[3] - self.bbox[1]) as usize
    }
    /// Opacity at painting pixel `(x, y)` (0 outside the box).
    #[must_use]
    pub fn alpha_at(&self, x: u32, y: u32) -> f32 {
        let [x0, y0, x1, y1] = self.bbox;
        if x < x0 || y < y0 || x >= x1 || y >= y1 {
            return 0.0;
        }
        self.alpha[(y - y0) as usize * self.width() + (x - x0) as usize]
    }
}

/// The strokes of one painting, with the painting and the hard label map.
#[derive(Clone, Debug, PartialEq)]
pub struct StrokeSet {
    /// Painting width in pixels.
    pub width: u32,
    /// Painting height in pixels.
    pub height: u32,
    /// The strokes, in paint order (later strokes lie over earlier ones).
    pub strokes: Vec<Stroke>,
    /// Hard label map, row-major `width·height`: 0 = no stroke, else the id of the stroke that
    /// owns the pixel. A stroke's hard mask is `labels == id`.
    pub labels: Vec<u32>,
    /// The painting the strokes belong to.
    pub painting: Image,
}

/// A stroke set whose parts do not fit together.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("invalid stroke set: {0}")]
pub struct StrokeSetError(pub String);

impl StrokeSet {
    /// Checks sizes, bounding boxes, alpha lengths and ranges, id uniqueness and labels.
    ///
    /// # Errors
    /// [`StrokeSetError`] naming the first problem.
    pub fn validate(&self) -> Result<(), StrokeSetError> {
        let (w, h) = (self.width, self.height);
        if self.painting.width() != w as usize || self.painting.height() != h as usize {
            return Err(StrokeSetError(format!(
                "painting is {}x{}, set is {w}x{h}",
                self.painting.width(),
                self.painting.height()
            )));
        }
        if self.labels.len() != (w as usize) * (h as usize) {
            return Err(StrokeSetError(format!(
                "labels has {} entries, expected {}",
                self.labels.len(),
                w as usize * h as usize
            )));
        }
        let mut ids = std::collections::HashSet::new();
        for s in &self.strokes {
            let [x0, y0, x1, y1] = s.bbox;
            if s.id == 0 || !ids.insert(s.id) {
                return Err(StrokeSetError(format!(
                    "stroke id {} is 0 or repeated",
                    s.id
                )));
            }
            if x0 >= x1 || y0 >= y1 || x1 > w || y1 > h {
                return Err(StrokeSetError(format!(
                    "stroke {} has bbox {:?} outside {w}x{h}",
                    s.id, s.bbox
                )));
            }
            if s.alpha.len() != s.width() * s.height() {
                return Err(StrokeSetError(format!(
                    "stroke {} has {} alpha values for a {}x{} box",
                    s.id,
                    s.alpha.len(),
                    s.width(),
                    s.height()
                )));
            }
            if s.alpha.iter().any(|a| !(0.0..=1.0).contains(a)) {
                return Err(StrokeSetError(format!(
                    "stroke {} has alpha outside [0, 1]",
                    s.id
                )));
            }
        }
        if let Some(&l) = self.labels.iter().find(|&&l| l != 0 && !ids.contains(&l)) {
            return Err(StrokeSetError(format!(
                "labels name stroke {l}, which is not in the set"
            )));
        }
        Ok(())
    }

    /// Hard-mask area (pixels labelled with each stroke's id), in stroke order.
    #[must_use]
    pub fn areas(&self) -> Vec<u64> {
        let mut by_id = std::collections::HashMap::<u32, u64>::new();
        for &l in &self.labels {
            if l != 0 {
                *by_id.entry(l).or_default() += 1;
            }
        }
        self.strokes
            .iter()
            .map(|s| by_id.get(&s.id).copied().unwrap_or(0))
            .collect()
    }
}

impl Value for StrokeSet {
    const TYPE_NAME: &'static str = "StrokeSet";
    const ENCODING_VERSION: u32 = 1;
    fn encode(&self, w: &mut Writer) {
        w.u32(self.width);
        w.u32(self.height);
        w.len(self.strokes.len());
        for s in &self.strokes {
            w.u32(s.id);
            w.u32(s.layer);
            w.raw(&s.color);
            for b in s.bbox {
                w.u32(b);
            }
            w.f32s(&s.alpha);
        }
        w.u32s(&self.labels);
        self.painting.encode(w);
    }
    fn decode(r: &mut Reader<'_>) -> Result<Self, DecodeError> {
        let width = r.u32()?;
        let height = r.u32()?;
        let n = r.len(4 * 7)?;
        let mut strokes = Vec::with_capacity(n);
        for _ in 0..n {
            let id = r.u32()?;
            let layer = r.u32()?;
            let c = r.raw(3)?;
            let color = [c[0], c[1], c[2]];
            let bbox = [r.u32()?, r.u32()?, r.u32()?, r.u32()?];
            let alpha = r.f32s()?;
            strokes.push(Stroke {
                id,
                layer,
                color,
                bbox,
                alpha,
            });
        }
        let labels = r.u32s()?;
        let painting = Image::decode(r)?;
        let set = StrokeSet {
            width,
            height,
            strokes,
            labels,
            painting,
        };
        set.validate()
            .map_err(|e| DecodeError::new(e.to_string()))?;
        Ok(set)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use relievo_value::{AnyValue, ValueType, decode_stream};

    fn tiny() -> StrokeSet {
        StrokeSet {
            width: 4,
            height: 3,
            strokes: vec![Stroke {
                id: 1,
                layer: 0,
                color: [200, 10, 30],
                bbox: [1, 0, 3, 2],
                alpha: vec![0.5, 1.0, 0.25, 0.0],
            }],
            labels: vec![0, 1, 1, 0, 0, 1, 0, 0, 0, 0, 0, 0],
            painting: Image::filled(4, 3, 3, 0.5),
        }
    }

    #[test]
    fn encoding_round_trips() {
        let s = tiny();
        s.validate().unwrap();
        let v = AnyValue::new(s.clone());
        let back = decode_stream(&ValueType::of::<StrokeSet>(), &v.to_stream()).unwrap();
        assert_eq!(back.downcast_ref::<StrokeSet>(), Some(&s));
    }

    #[test]
    fn validate_catches_bad_parts() {
        let mut s = tiny();
        s.strokes[0].bbox = [1, 0, 5, 2];
        assert!(s.validate().is_err());
        let mut s = tiny();
        s.labels[0] = 7;
        assert!(s.validate().is_err());
        let mut s = tiny();
        s.strokes[0].alpha[0] = 1.5;
        assert!(s.validate().is_err());
    }

    #[test]
    fn alpha_at_and_areas() {
        let s = tiny();
        assert_eq!(s.strokes[0].alpha_at(2, 1), 0.0);
        assert_eq!(s.strokes[0].alpha_at(1, 1), 0.25);
        assert_eq!(s.strokes[0].alpha_at(0, 0), 0.0);
        assert_eq!(s.areas(), vec![3]);
    }
}
