//! A picture of a flow field for people: line integral convolution (LIC, Cabral and Leedom
//! 1993), the way Kang et al. and the thesis (Fig. 4.3b) show edge tangent flow.

use crate::field::FlowField;
use crate::trace::{bilinear, trace};
use rayon::prelude::*;
use relievo_types::Image;

/// Steps of 1 px traced each way from every pixel.
const LIC_STEPS: usize = 10;
/// Contrast gain applied to the averaged noise around mid-grey.
const LIC_GAIN: f32 = 3.0;

/// Line integral convolution of a fixed white-noise texture along the flow: streaks follow
/// the tangents. Pixels without flow (`t = 0`) are flat mid-grey.
///
/// The result is a 1-channel linear-light [`Image`] whose sRGB encoding is the LIC value, so
/// `image.save` (sRGB) shows mid-grey as 50 %. Deterministic: the noise is a hash of the pixel
/// position.
#[must_use]
pub fn flow_preview(flow: &FlowField) -> Image {
    let (w, h) = (flow.width.max(1), flow.height.max(1));
    if flow.validate().is_err() {
        // Not a drawable field: a flat grey picture of its size rather than a panic.
        return Image::filled(w, h, 1, relievo_nodes_image::srgb::eotf(0.5));
    }
    let noise: Vec<f32> = (0..w * h).map(|i| hash01(i as u64)).collect();
    let mut out = vec![0.0f32; w * h];
    out.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        for (x, o) in row.iter_mut().enumerate() {
            let v = if flow.tangent[y * w + x] == [0.0, 0.0] {
                0.5
            } else {
                let mut sum = noise[y * w + x];
                let mut n = 1.0f32;
                for sign in [1.0f32, -1.0] {
                    trace(flow, x, y, sign, LIC_STEPS, |_, px, py| {
                        sum += bilinear(&noise, w, h, px, py);
                        n += 1.0;
                    });
                }
                (0.5 + LIC_GAIN * (sum / n - 0.5)).clamp(0.0, 1.0)
            };
            *o = relievo_nodes_image::srgb::eotf(v);
        }
    });
    Image::from_vec(w, h, 1, out).expect("non-zero size")
}

/// A uniform value in `[0, 1)` from an integer (splitmix64 finaliser).
fn hash01(i: u64) -> f32 {
    use relievo_nodes_image::raster::rng::{GOLDEN_GAMMA, splitmix_mix};
    let z = splitmix_mix(i.wrapping_add(GOLDEN_GAMMA));
    (z >> 40) as f32 / (1u64 << 24) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streaks_follow_the_flow() {
        // Horizontal flow: neighbours along a row are much more alike than across rows.
        let (w, h) = (40, 40);
        let flow = FlowField::new(w, h, vec![[1.0, 0.0]; w * h], vec![1.0; w * h]).unwrap();
        let img = flow_preview(&flow);
        let p = img.as_slice();
        let (mut along, mut across) = (0.0f32, 0.0f32);
        for y in 10..30 {
            for x in 10..30 {
                along += (p[y * w + x] - p[y * w + x + 1]).abs();
                across += (p[y * w + x] - p[(y + 1) * w + x]).abs();
            }
        }
        assert!(along * 3.0 < across, "along {along} across {across}");
    }

    #[test]
    fn no_flow_is_flat_grey_and_bad_fields_do_not_panic() {
        let flow = FlowField::new(3, 2, vec![[0.0, 0.0]; 6], vec![0.0; 6]).unwrap();
        let img = flow_preview(&flow);
        assert_eq!((img.width(), img.height(), img.channels()), (3, 2, 1));
        assert!(img.as_slice().iter().all(|&v| v == img.as_slice()[0]));
        let bad = FlowField {
            width: 0,
            height: 3,
            tangent: vec![],
            magnitude: vec![],
        };
        assert_eq!(flow_preview(&bad).width(), 1);
    }
}
