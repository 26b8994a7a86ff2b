//! Luminance (greyscale conversion) of linear-light images.

use rayon::prelude::*;
use relievo_types::Image;

/// Rec. 709 / sRGB-primaries luminance weights for linear `R`, `G`, `B`.
pub const REC709_WEIGHTS: [f32; 3] = [0.2126, 0.7152, 0.0722];

/// Relative luminance `Y = 0.2126 R + 0.7152 G + 0.0722 B` of one linear-light RGB triple
/// (ITU-R BT.709, the primaries sRGB shares).
///
/// Only meaningful on linear samples; applied to sRGB-encoded values it gives "luma", which is
/// not what this crate computes.
#[must_use]
#[inline]
pub fn luminance(r: f32, g: f32, b: f32) -> f32 {
    let [wr, wg, wb] = REC709_WEIGHTS;
    wr * r + wg * g + wb * b
}

/// Converts an image to one channel of linear luminance.
///
/// - RGB and RGBA: `Y` per [`luminance`], on the (linear, straight-alpha) colour samples.
/// - Grey: passes through unchanged.
/// - Grey + alpha: the grey channel.
///
/// **Alpha is dropped**, not composited: the result is the colour of each pixel as if it were
/// opaque. Callers that want "over black" or "over white" should composite before calling
/// this. Keep the alpha separately (e.g. [`Image::channel`]) if it is needed as a mask.
#[must_use]
pub fn gray(img: &Image) -> Image {
    let c = img.channels();
    let src = img.as_slice();
    let data: Vec<f32> = match c {
        1 => return img.clone(),
        2 => src.par_chunks_exact(2).map(|p| p[0]).collect(),
        _ => src
            .par_chunks_exact(c)
            .map(|p| luminance(p[0], p[1], p[2]))
            .collect(),
    };
    Image::from_vec(img.width(), img.height(), 1, data)
        .expect("same non-zero size as the input, one channel")
}

/// An image as RGB: grey replicated into the three channels, alpha dropped (not composited).
/// A 3-channel image is returned as it is.
#[must_use]
pub fn to_rgb(img: &Image) -> Image {
    let c = img.channels();
    if c == 3 {
        return img.clone();
    }
    let data: Vec<f32> = img
        .as_slice()
        .chunks_exact(c)
        .flat_map(|p| match *p {
            [g] | [g, _] => [g, g, g],
            [r, g, b, _] => [r, g, b],
            _ => [0.0; 3],
        })
        .collect();
    Image::from_vec(img.width(), img.height(), 3, data).expect("same size, 3 channels")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn px(rgb: &[f32]) -> Image {
        Image::from_vec(1, 1, rgb.len(), rgb.to_vec()).unwrap()
    }

    #[test]
    fn primaries_give_rec709_weights() {
        assert_eq!(gray(&px(&[1.0, 0.0, 0.0])).as_slice(), &[0.2126]);
        assert_eq!(gray(&px(&[0.0, 1.0, 0.0])).as_slice(), &[0.7152]);
        assert_eq!(gray(&px(&[0.0, 0.0, 1.0])).as_slice(), &[0.0722]);
    }

    #[test]
    fn weights_sum_to_one_so_white_stays_white() {
        let y = gray(&px(&[1.0, 1.0, 1.0])).as_slice()[0];
        assert!((y - 1.0).abs() < 1e-6);
    }

    #[test]
    fn grey_input_passes_through() {
        let img = Image::from_vec(2, 1, 1, vec![0.25, 0.75]).unwrap();
        assert_eq!(gray(&img), img);
    }

    #[test]
    fn alpha_is_dropped() {
        let la = Image::from_vec(2, 1, 2, vec![0.3, 0.0, 0.6, 1.0]).unwrap();
        assert_eq!(gray(&la).as_slice(), &[0.3, 0.6]);
        let rgba = px(&[1.0, 0.0, 0.0, 0.5]);
        let g = gray(&rgba);
        assert_eq!(g.channels(), 1);
        assert_eq!(g.as_slice(), &[0.2126]);
    }

    #[test]
    fn keeps_size_and_pixel_order() {
        let img = Image::from_vec(3, 2, 3, (0..18).map(|i| i as f32).collect()).unwrap();
        let g = gray(&img);
        assert_eq!((g.width(), g.height(), g.channels()), (3, 2, 1));
        for (i, y) in g.as_slice().iter().enumerate() {
            let base = (i * 3) as f32;
            assert!((y - luminance(base, base + 1.0, base + 2.0)).abs() < 1e-4);
        }
    }
}
