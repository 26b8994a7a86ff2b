//! The sRGB transfer functions (IEC 61966-2-1), exact piecewise form.
//!
//! Code values are normalised to `[0, 1]`. The functions are computed in `f64` and rounded to
//! `f32` once, so that quantising [`eotf`]`(k / max)` back through [`oetf`] recovers `k` exactly
//! for every 8- and 16-bit code.

use std::sync::OnceLock;

/// sRGB EOTF (decoding): encoded value `c` → linear light.
///
/// `c <= 0.04045 ? c / 12.92 : ((c + 0.055) / 1.055)^2.4`. Negative inputs are mirrored
/// (`-eotf(-c)`) so the function is odd and monotonic; NaN stays NaN.
#[must_use]
pub fn eotf(c: f32) -> f32 {
    eotf_f64(f64::from(c)) as f32
}

/// sRGB OETF (encoding, inverse of [`eotf`]): linear light `l` → encoded value.
///
/// `l <= 0.0031308 ? 12.92 l : 1.055 l^(1/2.4) − 0.055`. Negative inputs are mirrored; NaN
/// stays NaN.
#[must_use]
pub fn oetf(l: f32) -> f32 {
    oetf_f64(f64::from(l)) as f32
}

pub(crate) fn eotf_f64(c: f64) -> f64 {
    let a = c.abs();
    let v = if a <= 0.04045 {
        a / 12.92
    } else {
        ((a + 0.055) / 1.055).powf(2.4)
    };
    v.copysign(c)
}

pub(crate) fn oetf_f64(l: f64) -> f64 {
    let a = l.abs();
    let v = if a <= 0.003_130_8 {
        a * 12.92
    } else {
        1.055 * a.powf(1.0 / 2.4) - 0.055
    };
    v.copysign(l)
}

/// Lookup table from an integer code `0..=max` to a normalised `f32`, optionally sRGB-decoded.
fn build_table(max: u32, linearize: bool) -> Box<[f32]> {
    let m = f64::from(max);
    (0..=max)
        .map(|k| {
            let c = f64::from(k) / m;
            (if linearize { eotf_f64(c) } else { c }) as f32
        })
        .collect()
}

/// 256-entry table: 8-bit code → `f32` (`linearize`: through the sRGB EOTF, else `k / 255`).
pub(crate) fn table_u8(linearize: bool) -> &'static [f32] {
    static LIN: OnceLock<Box<[f32]>> = OnceLock::new();
    static RAW: OnceLock<Box<[f32]>> = OnceLock::new();
    let cell = if linearize { &LIN } else { &RAW };
    cell.get_or_init(|| build_table(u32::from(u8::MAX), linearize))
}

/// 65536-entry table: 16-bit code → `f32` (`linearize`: through the sRGB EOTF, else `k / 65535`).
pub(crate) fn table_u16(linearize: bool) -> &'static [f32] {
    static LIN: OnceLock<Box<[f32]>> = OnceLock::new();
    static RAW: OnceLock<Box<[f32]>> = OnceLock::new();
    let cell = if linearize { &LIN } else { &RAW };
    cell.get_or_init(|| build_table(u32::from(u16::MAX), linearize))
}

/// Quantises a sample to an integer code in `0..=max`: optionally sRGB-encodes (`srgb`),
/// clamps to `[0, 1]`, scales by `max` and rounds to nearest. NaN → 0.
pub(crate) fn quantize(v: f32, max: u32, srgb: bool) -> u32 {
    if v.is_nan() {
        return 0;
    }
    let v = f64::from(v).clamp(0.0, 1.0);
    let e = if srgb { oetf_f64(v) } else { v };
    // `e` is in [0, 1], so the product is in [0, max] and the cast cannot saturate.
    (e * f64::from(max)).round() as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_8_bit_code_round_trips_through_eotf_and_oetf() {
        let t = table_u8(true);
        for k in 0..=255u32 {
            assert_eq!(quantize(t[k as usize], 255, true), k, "code {k}");
        }
    }

    #[test]
    fn every_16_bit_code_round_trips_through_eotf_and_oetf() {
        let t = table_u16(true);
        for k in 0..=65535u32 {
            assert_eq!(quantize(t[k as usize], 65535, true), k, "code {k}");
        }
    }

    #[test]
    fn public_f32_functions_round_trip_every_8_bit_code() {
        for k in 0..=255u32 {
            let c = k as f32 / 255.0;
            let back = (oetf(eotf(c)) * 255.0).round() as u32;
            assert_eq!(back, k);
        }
    }

    #[test]
    fn eotf_matches_known_values() {
        assert_eq!(eotf(0.0), 0.0);
        assert_eq!(eotf(1.0), 1.0);
        // Linear segment.
        assert!((eotf(0.04) - 0.04 / 12.92).abs() < 1e-9);
        // Mid grey: sRGB 0.5 ≈ 0.214 041 linear.
        assert!((eotf(0.5) - 0.214_041_14).abs() < 1e-6);
        // The two pieces meet (continuity at the breakpoint).
        assert!((eotf_f64(0.04045) - eotf_f64(0.040_450_001)).abs() < 1e-8);
    }

    #[test]
    fn quantize_clamps_and_maps_nan_to_zero() {
        assert_eq!(quantize(f32::NAN, 255, true), 0);
        assert_eq!(quantize(-3.0, 255, false), 0);
        assert_eq!(quantize(7.0, 65535, true), 65535);
        assert_eq!(quantize(f32::INFINITY, 255, true), 255);
        assert_eq!(quantize(0.5, 255, false), 128);
    }

    #[test]
    fn raw_tables_are_plain_normalisation() {
        assert_eq!(table_u8(false)[255], 1.0);
        assert_eq!(table_u8(false)[51], 0.2);
        assert_eq!(table_u16(false)[65535], 1.0);
    }
}
