//! `relief.save_heightmap`: the relief as a 16-bit grey PNG (white = high) with a JSON sidecar
//! giving the physical scale, for CNC, displacement maps in 3D tools, or a quick look.

use relievo_types::{Image, Relief};

/// The heights normalised to `[0, 1]` over the relief's own range (`z_min..z_max`, both in mm;
/// a flat relief maps to 0), as a 1-channel image, and that range.
#[must_use]
pub fn normalised(relief: &Relief) -> (Image, f32, f32) {
    let lo = relief.z_mm.iter().copied().fold(f32::INFINITY, f32::min);
    let hi = relief
        .z_mm
        .iter()
        .copied()
        .fold(f32::NEG_INFINITY, f32::max);
    let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 0.0) };
    let span = hi - lo;
    let data = relief
        .z_mm
        .iter()
        .map(|&z| if span > 0.0 { (z - lo) / span } else { 0.0 })
        .collect();
    let img = Image::from_vec(relief.width as usize, relief.height as usize, 1, data)
        .expect("sizes agree");
    (img, lo, hi)
}

/// The sidecar describing a height-map PNG: how to turn its 16-bit codes back into millimetres,
/// `z = z_min_mm + code / 65535 · (z_max_mm − z_min_mm)`.
#[must_use]
pub fn sidecar(relief: &Relief, lo: f32, hi: f32, png: &str) -> serde_json::Value {
    serde_json::json!({
        "image": png,
        "width_px": relief.width,
        "height_px": relief.height,
        "mm_per_px": relief.mm_per_px,
        "z_min_mm": lo,
        "z_max_mm": hi,
        "encoding": "16-bit grey, linear: z = z_min_mm + code / 65535 * (z_max_mm - z_min_mm); white = high",
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use relievo_nodes_image::io::{
        BitDepth, ChannelMode, DecodeOptions, EncodeOptions, Transfer, decode, encode_png,
    };

    #[test]
    fn png_round_trips_the_heights_within_one_code() {
        let z: Vec<f32> = (0..60)
            .map(|i| 0.5 + (i as f32 * 0.37).sin().abs() * 7.0)
            .collect();
        let r = Relief {
            width: 10,
            height: 6,
            mm_per_px: 0.25,
            z_mm: z.clone(),
            labels: vec![1; 60],
        };
        let (img, lo, hi) = normalised(&r);
        let png = encode_png(
            &img,
            &EncodeOptions {
                bit_depth: BitDepth::Sixteen,
                transfer: Transfer::Linear,
            },
        )
        .unwrap();
        let back = decode(
            &png,
            &DecodeOptions {
                linearize: false,
                channels: ChannelMode::Keep,
                ..DecodeOptions::default()
            },
        )
        .unwrap();
        let span = hi - lo;
        for (b, z) in back.as_slice().iter().zip(&z) {
            let zz = lo + b * span;
            assert!((zz - z).abs() <= span / 65535.0 + 1e-6, "{zz} vs {z}");
        }
        let s = sidecar(&r, lo, hi, "h.png");
        assert_eq!(s["mm_per_px"], 0.25);
        assert_eq!(s["z_max_mm"].as_f64().unwrap() as f32, hi);
    }

    #[test]
    fn a_flat_relief_is_black() {
        let r = Relief {
            width: 2,
            height: 2,
            mm_per_px: 1.0,
            z_mm: vec![0.0; 4],
            labels: vec![0; 4],
        };
        let (img, lo, hi) = normalised(&r);
        assert!(img.as_slice().iter().all(|&v| v == 0.0));
        assert_eq!((lo, hi), (0.0, 0.0));
    }
}
