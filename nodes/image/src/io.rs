//! Decoding image files into linear-light [`Image`]s and encoding them back to PNG.
//!
//! The file formats are handled by the `image` crate (PNG, JPEG and TIFF are compiled in);
//! this module does the colour handling around it:
//!
//! - **Decoding**: integer samples are normalised to `[0, 1]` (`k / 255` or `k / 65535`) and,
//!   when [`DecodeOptions::linearize`] is set, sent through the exact sRGB EOTF
//!   ([`crate::srgb::eotf`]) by table lookup (256 entries for 8-bit data, 65536 for 16-bit).
//!   Alpha is never gamma-decoded. Embedded ICC profiles and PNG `gAMA`/`cHRM` chunks are
//!   ignored: integer files are taken to be sRGB-encoded (or raw data when `linearize` is
//!   off). Floating-point TIFFs are by convention already linear and may hold values outside
//!   `[0, 1]`, so their samples are taken as they are, whatever `linearize` says.
//!   An EXIF orientation tag (common in camera JPEGs) is applied, so the image comes out the
//!   way up it is meant to be viewed.
//! - **Encoding**: samples are optionally sRGB-encoded ([`Transfer::Srgb`], colour channels
//!   only), clamped to `[0, 1]`, scaled and rounded to the nearest code. The same image always
//!   gives the same bytes.

use std::io::Cursor;
use std::path::{Path, PathBuf};

use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::error::{LimitError, LimitErrorKind, UnsupportedErrorKind};
use image::metadata::Orientation;
use image::{DynamicImage, ExtendedColorType, ImageDecoder, ImageEncoder, ImageReader, Limits};
use rayon::prelude::*;
use relievo_types::Image;
use thiserror::Error;

use crate::gray::luminance;
use crate::srgb;

/// Default for [`DecodeOptions::max_pixels`]: 2²⁸ pixels (e.g. 16384 × 16384).
pub const DEFAULT_MAX_PIXELS: u64 = relievo_node::MAX_PIXELS;

/// Which channels a decoded image has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum ChannelMode {
    /// What the file has: grey (1), grey + alpha (2), RGB (3) or RGBA (4).
    #[default]
    Keep,
    /// RGB: grey is replicated into R, G and B; alpha, if any, is dropped (not composited).
    Rgb,
    /// RGBA: grey is replicated; a missing alpha channel is filled with 1 (opaque).
    Rgba,
    /// One channel of linear luminance `Y = 0.2126 R + 0.7152 G + 0.0722 B` (Rec. 709, see
    /// [`crate::gray::luminance`]); computed after linearisation. Alpha is dropped.
    Gray,
}

/// How [`decode`] and [`load`] interpret a file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct DecodeOptions {
    /// Convert integer colour samples from sRGB to linear light with the sRGB EOTF
    /// (default `true`). Turn it off for data maps (masks, height maps) stored linearly.
    pub linearize: bool,
    /// Which channels the result has (default [`ChannelMode::Keep`]).
    pub channels: ChannelMode,
    /// Largest accepted `width × height`; bigger images are refused from their header,
    /// before the pixel buffer is allocated (default [`DEFAULT_MAX_PIXELS`]).
    pub max_pixels: u64,
}

impl Default for DecodeOptions {
    fn default() -> Self {
        DecodeOptions {
            linearize: true,
            channels: ChannelMode::Keep,
            max_pixels: DEFAULT_MAX_PIXELS,
        }
    }
}

/// Bits per sample of an encoded PNG.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum BitDepth {
    /// 8 bits per sample (default).
    #[default]
    Eight,
    /// 16 bits per sample.
    Sixteen,
}

/// The transfer function applied to colour samples when encoding.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Transfer {
    /// sRGB OETF on the colour channels (not alpha) — for pictures (default).
    #[default]
    Srgb,
    /// Samples written as they are — for data maps such as alpha masks or height maps.
    Linear,
}

/// How [`encode_png`] writes an image.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct EncodeOptions {
    /// Bits per sample (default [`BitDepth::Eight`]).
    pub bit_depth: BitDepth,
    /// Transfer function for colour channels (default [`Transfer::Srgb`]).
    pub transfer: Transfer,
}

/// Why an image could not be read or written. Variants carry the file's path when known
/// ([`load`], [`save_png`]); [`decode`] and [`encode_png`] work on bytes and leave it `None`.
#[derive(Debug, Error)]
pub enum ImageIoError {
    /// The file could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The file could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The bytes are not in a supported format (PNG, JPEG, TIFF).
    #[error("{}unsupported image format (expected PNG, JPEG or TIFF): {detail}", at(.path))]
    UnsupportedFormat {
        /// The file, when known.
        path: Option<PathBuf>,
        /// What was found.
        detail: String,
    },
    /// The bytes look like a supported format but do not decode (corrupt or truncated).
    #[error("{}cannot decode image: {source}", at(.path))]
    Decode {
        /// The file, when known.
        path: Option<PathBuf>,
        /// The decoder's error.
        #[source]
        source: image::ImageError,
    },
    /// The image decodes to a pixel layout this crate does not handle.
    #[error("{}unsupported pixel layout {layout}", at(.path))]
    UnsupportedLayout {
        /// The file, when known.
        path: Option<PathBuf>,
        /// The layout, as the `image` crate names it.
        layout: String,
    },
    /// The image has more pixels than [`DecodeOptions::max_pixels`].
    #[error(
        "{}image is {width}x{height} pixels, above the limit of {max_pixels} pixels",
        at(.path)
    )]
    TooLarge {
        /// The file, when known.
        path: Option<PathBuf>,
        /// Width in pixels.
        width: u64,
        /// Height in pixels.
        height: u64,
        /// The limit.
        max_pixels: u64,
    },
    /// The image has zero width or height.
    #[error("{}image has zero size ({width}x{height})", at(.path))]
    Empty {
        /// The file, when known.
        path: Option<PathBuf>,
        /// Width in pixels.
        width: u64,
        /// Height in pixels.
        height: u64,
    },
    /// PNG encoding failed (e.g. dimensions beyond what PNG allows).
    #[error("{}cannot encode PNG: {source}", at(.path))]
    Encode {
        /// The file, when known.
        path: Option<PathBuf>,
        /// The encoder's error.
        #[source]
        source: image::ImageError,
    },
}

fn at(path: &Option<PathBuf>) -> String {
    path.as_ref()
        .map(|p| format!("{}: ", p.display()))
        .unwrap_or_default()
}

impl ImageIoError {
    /// The file the error is about, when known.
    #[must_use]
    pub fn path(&self) -> Option<&Path> {
        match self {
            ImageIoError::Read { path, .. } | ImageIoError::Write { path, .. } => Some(path),
            ImageIoError::UnsupportedFormat { path, .. }
            | ImageIoError::Decode { path, .. }
            | ImageIoError::UnsupportedLayout { path, .. }
            | ImageIoError::TooLarge { path, .. }
            | ImageIoError::Empty { path, .. }
            | ImageIoError::Encode { path, .. } => path.as_deref(),
        }
    }

    /// The same error, naming `path` (e.g. after [`decode`]-ing bytes read from that file).
    #[must_use]
    pub fn with_path(mut self, file: &Path) -> Self {
        match &mut self {
            ImageIoError::Read { path, .. } | ImageIoError::Write { path, .. } => {
                *path = file.to_owned();
            }
            ImageIoError::UnsupportedFormat { path, .. }
            | ImageIoError::Decode { path, .. }
            | ImageIoError::UnsupportedLayout { path, .. }
            | ImageIoError::TooLarge { path, .. }
            | ImageIoError::Empty { path, .. }
            | ImageIoError::Encode { path, .. } => *path = Some(file.to_owned()),
        }
        self
    }
}

/// Sorts an `image` decoding error into our variants.
fn decode_error(e: image::ImageError) -> ImageIoError {
    match e {
        image::ImageError::Unsupported(u) => match u.kind() {
            UnsupportedErrorKind::Format(hint) => ImageIoError::UnsupportedFormat {
                path: None,
                detail: hint.to_string(),
            },
            UnsupportedErrorKind::Color(c) | UnsupportedErrorKind::ColorLayout(c) => {
                ImageIoError::UnsupportedLayout {
                    path: None,
                    layout: format!("{c:?}"),
                }
            }
            _ => ImageIoError::Decode {
                path: None,
                source: image::ImageError::Unsupported(u),
            },
        },
        source => ImageIoError::Decode { path: None, source },
    }
}

/// Decodes a PNG, JPEG or TIFF file held in memory (format guessed from the bytes) into a
/// linear-light, straight-alpha [`Image`].
///
/// Accepted: 8- and 16-bit grey, grey + alpha, RGB and RGBA (palette and low-bit-depth PNGs
/// are expanded to 8 bits by the decoder; CMYK JPEG/TIFF is converted to RGB by it), and
/// 32-bit float RGB/RGBA TIFF. Integer samples become `k / max` and, when
/// `opts.linearize`, go through the sRGB EOTF
/// `c <= 0.04045 ? c / 12.92 : ((c + 0.055) / 1.055)^2.4` (IEC 61966-2-1); alpha is only
/// normalised. Float samples are kept as they are (already linear by convention). The result
/// then gets the channels asked for by `opts.channels` (see [`ChannelMode`]), and the file's
/// EXIF orientation, if any, is applied.
///
/// # Errors
/// - [`ImageIoError::UnsupportedFormat`]: not PNG, JPEG or TIFF (including empty or random
///   bytes).
/// - [`ImageIoError::TooLarge`]: `width × height > opts.max_pixels`, detected from the header
///   before any pixel buffer is allocated.
/// - [`ImageIoError::Empty`]: zero width or height.
/// - [`ImageIoError::UnsupportedLayout`]: a pixel layout other than the above.
/// - [`ImageIoError::Decode`]: corrupt or truncated data, or the decoder's own memory limit
///   (scaled from `max_pixels`) exceeded.
pub fn decode(bytes: &[u8], opts: &DecodeOptions) -> Result<Image, ImageIoError> {
    let mut reader = ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| decode_error(image::ImageError::IoError(e)))?;
    if reader.format().is_none() {
        return Err(ImageIoError::UnsupportedFormat {
            path: None,
            detail: "unrecognised content".to_owned(),
        });
    }
    // The decoders' own allocations scale with the image: up to 16 bytes per pixel covers
    // RGBA f32, with a floor for fixed-size working buffers.
    let mut limits = Limits::default();
    limits.max_alloc = Some(opts.max_pixels.saturating_mul(16).max(64 << 20));
    reader.limits(limits);

    let mut decoder = reader.into_decoder().map_err(decode_error)?;
    let (w, h) = decoder.dimensions();
    let (w64, h64) = (u64::from(w), u64::from(h));
    if w == 0 || h == 0 {
        return Err(ImageIoError::Empty {
            path: None,
            width: w64,
            height: h64,
        });
    }
    if w64 * h64 > opts.max_pixels {
        return Err(ImageIoError::TooLarge {
            path: None,
            width: w64,
            height: h64,
            max_pixels: opts.max_pixels,
        });
    }
    // A malformed EXIF block only loses the orientation, not the picture.
    let orientation = decoder.orientation().unwrap_or(Orientation::NoTransforms);
    let mut dynimg = DynamicImage::from_decoder(decoder).map_err(decode_error)?;
    dynimg.apply_orientation(orientation);

    let (src_c, data) = normalised_samples(&dynimg, opts.linearize)?;
    let (width, height) = (dynimg.width() as usize, dynimg.height() as usize);
    drop(dynimg);
    let (c, data) = convert_channels(data, src_c, opts.channels);
    Image::from_vec(width, height, c, data).map_err(|_| ImageIoError::Empty {
        path: None,
        width: w64,
        height: h64,
    })
}

/// Reads the file at `path` and [`decode`]s it.
///
/// # Errors
/// [`ImageIoError::Read`] when the file cannot be read; otherwise those of [`decode`], all
/// naming `path`.
pub fn load(path: &Path, opts: &DecodeOptions) -> Result<Image, ImageIoError> {
    let bytes = std::fs::read(path).map_err(|source| ImageIoError::Read {
        path: path.to_owned(),
        source,
    })?;
    decode(&bytes, opts).map_err(|e| e.with_path(path))
}

/// The interleaved samples of a decoded image as normalised (and, for integer data and
/// `linearize`, sRGB-decoded) `f32`, with the channel count.
fn normalised_samples(
    img: &DynamicImage,
    linearize: bool,
) -> Result<(usize, Vec<f32>), ImageIoError> {
    let t8 = || (srgb::table_u8(linearize), srgb::table_u8(false));
    let t16 = || (srgb::table_u16(linearize), srgb::table_u16(false));
    Ok(match img {
        DynamicImage::ImageLuma8(b) => (1, by_table(b.as_raw(), 1, t8())),
        DynamicImage::ImageLumaA8(b) => (2, by_table(b.as_raw(), 2, t8())),
        DynamicImage::ImageRgb8(b) => (3, by_table(b.as_raw(), 3, t8())),
        DynamicImage::ImageRgba8(b) => (4, by_table(b.as_raw(), 4, t8())),
        DynamicImage::ImageLuma16(b) => (1, by_table(b.as_raw(), 1, t16())),
        DynamicImage::ImageLumaA16(b) => (2, by_table(b.as_raw(), 2, t16())),
        DynamicImage::ImageRgb16(b) => (3, by_table(b.as_raw(), 3, t16())),
        DynamicImage::ImageRgba16(b) => (4, by_table(b.as_raw(), 4, t16())),
        DynamicImage::ImageRgb32F(b) => (3, b.as_raw().clone()),
        DynamicImage::ImageRgba32F(b) => (4, b.as_raw().clone()),
        other => {
            return Err(ImageIoError::UnsupportedLayout {
                path: None,
                layout: format!("{:?}", other.color()),
            });
        }
    })
}

/// Maps integer codes through lookup tables: `colour` for colour channels, `alpha` for the
/// alpha channel (the last one of 2- and 4-channel data).
fn by_table<T>(raw: &[T], c: usize, (colour, alpha): (&[f32], &[f32])) -> Vec<f32>
where
    T: Copy + Into<usize> + Sync,
{
    let alpha_at = if c == 2 || c == 4 { c - 1 } else { usize::MAX };
    let mut out = vec![0.0f32; raw.len()];
    out.par_chunks_mut(c)
        .zip(raw.par_chunks(c))
        .for_each(|(o, s)| {
            for (k, (o, &s)) in o.iter_mut().zip(s).enumerate() {
                let t = if k == alpha_at { alpha } else { colour };
                *o = t[s.into()];
            }
        });
    out
}

/// Converts interleaved linear samples from `src_c` channels to what `mode` asks for.
fn convert_channels(data: Vec<f32>, src_c: usize, mode: ChannelMode) -> (usize, Vec<f32>) {
    let dst_c = match (mode, src_c) {
        (ChannelMode::Keep, _) => return (src_c, data),
        (ChannelMode::Gray, _) => 1,
        (ChannelMode::Rgb, _) => 3,
        (ChannelMode::Rgba, _) => 4,
    };
    if dst_c == src_c {
        return (src_c, data);
    }
    let n = data.len() / src_c;
    let mut out = vec![0.0f32; n * dst_c];
    out.par_chunks_mut(dst_c)
        .zip(data.par_chunks(src_c))
        .for_each(|(o, s)| {
            // Straight alpha: colour does not depend on alpha, so dropping it is exact.
            let (r, g, b, a) = match *s {
                [v] => (v, v, v, 1.0),
                [v, a] => (v, v, v, a),
                [r, g, b] => (r, g, b, 1.0),
                [r, g, b, a] => (r, g, b, a),
                _ => unreachable!("1 to 4 channels"),
            };
            match o {
                [y] => *y = if src_c <= 2 { r } else { luminance(r, g, b) },
                [or, og, ob] => (*or, *og, *ob) = (r, g, b),
                [or, og, ob, oa] => (*or, *og, *ob, *oa) = (r, g, b, a),
                _ => unreachable!("1, 3 or 4 channels"),
            }
        });
    (dst_c, out)
}

/// Encodes an image as a PNG: grey → `L`, grey + alpha → `LA`, RGB → `RGB`, RGBA → `RGBA`,
/// at `opts.bit_depth` bits per sample.
///
/// Each sample is, for colour channels with [`Transfer::Srgb`], sent through the sRGB OETF
/// `l <= 0.0031308 ? 12.92 l : 1.055 l^(1/2.4) − 0.055`; alpha, and every channel with
/// [`Transfer::Linear`], is written as it is. Then it is clamped to `[0, 1]`, multiplied by
/// 255 or 65535 and rounded to the nearest integer. **NaN samples are written as 0**;
/// ±infinity clamp like any other out-of-range value. No colour chunks (`sRGB`, `gAMA`,
/// `iCCP`) are written. The output is deterministic: the same image and options always give
/// the same bytes.
///
/// # Errors
/// [`ImageIoError::Encode`] when the encoder fails, e.g. for dimensions PNG cannot hold
/// (more than 2³¹ − 1 pixels a side).
pub fn encode_png(img: &Image, opts: &EncodeOptions) -> Result<Vec<u8>, ImageIoError> {
    let too_big = || ImageIoError::Encode {
        path: None,
        source: image::ImageError::Limits(LimitError::from_kind(LimitErrorKind::DimensionError)),
    };
    let w = u32::try_from(img.width()).map_err(|_| too_big())?;
    let h = u32::try_from(img.height()).map_err(|_| too_big())?;
    let c = img.channels();
    let srgb = opts.transfer == Transfer::Srgb;
    let alpha_at = if img.has_alpha() { c - 1 } else { usize::MAX };
    let src = img.as_slice();

    let (bytes, color) = match opts.bit_depth {
        BitDepth::Eight => {
            let mut out = vec![0u8; src.len()];
            out.par_chunks_mut(c)
                .zip(src.par_chunks(c))
                .for_each(|(o, s)| {
                    for (k, (o, &v)) in o.iter_mut().zip(s).enumerate() {
                        // quantize() returns at most 255 here.
                        *o = srgb::quantize(v, 255, srgb && k != alpha_at) as u8;
                    }
                });
            let color = [
                ExtendedColorType::L8,
                ExtendedColorType::La8,
                ExtendedColorType::Rgb8,
                ExtendedColorType::Rgba8,
            ][c - 1];
            (out, color)
        }
        BitDepth::Sixteen => {
            // `PngEncoder` takes 16-bit samples in native byte order.
            let mut out = vec![0u8; src.len() * 2];
            out.par_chunks_mut(2 * c)
                .zip(src.par_chunks(c))
                .for_each(|(o, s)| {
                    for (k, (o, &v)) in o.chunks_exact_mut(2).zip(s).enumerate() {
                        let q = srgb::quantize(v, 65535, srgb && k != alpha_at) as u16;
                        o.copy_from_slice(&q.to_ne_bytes());
                    }
                });
            let color = [
                ExtendedColorType::L16,
                ExtendedColorType::La16,
                ExtendedColorType::Rgb16,
                ExtendedColorType::Rgba16,
            ][c - 1];
            (out, color)
        }
    };

    let mut png = Vec::new();
    // `Fast` (fdeflate) rather than miniz's default level: deflate was a fifth of LStroke's
    // whole run at 512 px (perf), and `layers.save` went from 1.2–1.8 s to 0.34–0.37 s for
    // files 17–24 % larger. Still lossless and deterministic.
    PngEncoder::new_with_quality(&mut png, CompressionType::Fast, FilterType::Adaptive)
        .write_image(&bytes, w, h, color)
        .map_err(|source| ImageIoError::Encode { path: None, source })?;
    Ok(png)
}

/// [`encode_png`]s an image and writes it to `path` (replacing any file there).
///
/// # Errors
/// Those of [`encode_png`], naming `path`, and [`ImageIoError::Write`] when the file cannot
/// be written.
pub fn save_png(img: &Image, path: &Path, opts: &EncodeOptions) -> Result<(), ImageIoError> {
    let png = encode_png(img, opts).map_err(|e| e.with_path(path))?;
    std::fs::write(path, png).map_err(|source| ImageIoError::Write {
        path: path.to_owned(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::{ImageBuffer, ImageFormat, Luma, Rgb, Rgba};

    /// `n` codes in `0..=max`, always including 0 and `max`.
    fn codes(n: usize, max: u32, seed: u64) -> Vec<u32> {
        let mut rng = crate::raster::rng::XorShift64Star::from_state(seed);
        let mut v: Vec<u32> = (0..n)
            .map(|_| (rng.next_u64() % (u64::from(max) + 1)) as u32)
            .collect();
        v[0] = 0;
        v[n - 1] = max;
        v
    }

    fn opts(linearize: bool, channels: ChannelMode) -> DecodeOptions {
        DecodeOptions {
            linearize,
            channels,
            ..DecodeOptions::default()
        }
    }

    fn encode_with(img: &DynamicImage, format: ImageFormat) -> Vec<u8> {
        let mut out = Cursor::new(Vec::new());
        img.write_to(&mut out, format).unwrap();
        out.into_inner()
    }

    fn small_png() -> Vec<u8> {
        let img = Image::from_vec(4, 3, 3, (0..36).map(|i| i as f32 / 35.0).collect()).unwrap();
        encode_png(&img, &EncodeOptions::default()).unwrap()
    }

    /// Every combination of depth, transfer and channel count: codes → image → PNG → image
    /// gives the same samples, and the PNG holds exactly the original codes.
    #[test]
    fn encode_decode_round_trip_is_bit_exact_at_code_level() {
        for depth in [BitDepth::Eight, BitDepth::Sixteen] {
            for transfer in [Transfer::Srgb, Transfer::Linear] {
                for c in 1..=4usize {
                    let (w, h) = (7, 5);
                    let max = if depth == BitDepth::Eight { 255 } else { 65535 };
                    let k = codes(w * h * c, max, 17 + c as u64);
                    let lin = transfer == Transfer::Srgb;
                    let alpha_at = if c % 2 == 0 { c - 1 } else { usize::MAX };
                    let samples: Vec<f32> = k
                        .iter()
                        .enumerate()
                        .map(|(i, &k)| {
                            let t = if depth == BitDepth::Eight {
                                srgb::table_u8(lin && i % c != alpha_at)
                            } else {
                                srgb::table_u16(lin && i % c != alpha_at)
                            };
                            t[k as usize]
                        })
                        .collect();
                    let img = Image::from_vec(w, h, c, samples).unwrap();
                    let png = encode_png(
                        &img,
                        &EncodeOptions {
                            bit_depth: depth,
                            transfer,
                        },
                    )
                    .unwrap();

                    let raw: Vec<u32> = match image::load_from_memory(&png).unwrap() {
                        DynamicImage::ImageLuma8(b) => {
                            b.into_raw().into_iter().map(u32::from).collect()
                        }
                        DynamicImage::ImageLumaA8(b) => {
                            b.into_raw().into_iter().map(u32::from).collect()
                        }
                        DynamicImage::ImageRgb8(b) => {
                            b.into_raw().into_iter().map(u32::from).collect()
                        }
                        DynamicImage::ImageRgba8(b) => {
                            b.into_raw().into_iter().map(u32::from).collect()
                        }
                        DynamicImage::ImageLuma16(b) => {
                            b.into_raw().into_iter().map(u32::from).collect()
                        }
                        DynamicImage::ImageLumaA16(b) => {
                            b.into_raw().into_iter().map(u32::from).collect()
                        }
                        DynamicImage::ImageRgb16(b) => {
                            b.into_raw().into_iter().map(u32::from).collect()
                        }
                        DynamicImage::ImageRgba16(b) => {
                            b.into_raw().into_iter().map(u32::from).collect()
                        }
                        other => panic!("unexpected layout {:?}", other.color()),
                    };
                    assert_eq!(raw, k, "{depth:?} {transfer:?} {c} channels: codes");

                    let back = decode(&png, &opts(lin, ChannelMode::Keep)).unwrap();
                    assert_eq!(back, img, "{depth:?} {transfer:?} {c} channels: samples");
                }
            }
        }
    }

    #[test]
    fn png_layout_follows_channel_count_and_depth() {
        let expect = [
            (1, BitDepth::Eight, image::ColorType::L8),
            (2, BitDepth::Eight, image::ColorType::La8),
            (3, BitDepth::Eight, image::ColorType::Rgb8),
            (4, BitDepth::Eight, image::ColorType::Rgba8),
            (1, BitDepth::Sixteen, image::ColorType::L16),
            (2, BitDepth::Sixteen, image::ColorType::La16),
            (3, BitDepth::Sixteen, image::ColorType::Rgb16),
            (4, BitDepth::Sixteen, image::ColorType::Rgba16),
        ];
        for (c, bit_depth, color) in expect {
            let img = Image::filled(2, 2, c, 0.5);
            let png = encode_png(
                &img,
                &EncodeOptions {
                    bit_depth,
                    ..EncodeOptions::default()
                },
            )
            .unwrap();
            assert_eq!(image::load_from_memory(&png).unwrap().color(), color);
        }
    }

    #[test]
    fn encoding_is_deterministic() {
        let img = Image::from_vec(
            5,
            4,
            4,
            (0..80).map(|i| (i as f32 * 0.37).fract()).collect(),
        )
        .unwrap();
        let o = EncodeOptions::default();
        assert_eq!(encode_png(&img, &o).unwrap(), encode_png(&img, &o).unwrap());
    }

    #[test]
    fn srgb_transfer_encodes_colour_but_not_alpha() {
        // Linear 0.5 is sRGB code 188 (0.7354 × 255 = 187.5 → 188); alpha 0.5 is code 128.
        let img = Image::from_vec(1, 1, 4, vec![0.5, 0.5, 0.5, 0.5]).unwrap();
        let png = encode_png(&img, &EncodeOptions::default()).unwrap();
        let raw = image::load_from_memory(&png)
            .unwrap()
            .into_rgba8()
            .into_raw();
        assert_eq!(raw, vec![188, 188, 188, 128]);
    }

    #[test]
    fn linear_transfer_writes_samples_as_is() {
        let img = Image::from_vec(2, 1, 1, vec![0.5, 0.2]).unwrap();
        let png = encode_png(
            &img,
            &EncodeOptions {
                transfer: Transfer::Linear,
                ..EncodeOptions::default()
            },
        )
        .unwrap();
        let raw = image::load_from_memory(&png)
            .unwrap()
            .into_luma8()
            .into_raw();
        assert_eq!(raw, vec![128, 51]);
    }

    #[test]
    fn nan_writes_zero_and_out_of_range_clamps() {
        let img = Image::from_vec(4, 1, 1, vec![f32::NAN, -1.0, 2.0, f32::INFINITY]).unwrap();
        let png = encode_png(&img, &EncodeOptions::default()).unwrap();
        let raw = image::load_from_memory(&png)
            .unwrap()
            .into_luma8()
            .into_raw();
        assert_eq!(raw, vec![0, 0, 255, 255]);
    }

    #[test]
    fn decode_linearizes_colour_and_not_alpha() {
        let buf: ImageBuffer<Rgba<u8>, _> =
            ImageBuffer::from_raw(1, 1, vec![128u8, 0, 255, 128]).unwrap();
        let png = encode_with(&DynamicImage::ImageRgba8(buf), ImageFormat::Png);
        let img = decode(&png, &DecodeOptions::default()).unwrap();
        let s = img.as_slice();
        assert!((s[0] - srgb::eotf(128.0 / 255.0)).abs() < 1e-7);
        assert_eq!(s[1], 0.0);
        assert_eq!(s[2], 1.0);
        assert!((s[3] - 128.0 / 255.0).abs() < 1e-7);
    }

    #[test]
    fn decode_without_linearize_normalises_only() {
        let buf: ImageBuffer<Luma<u8>, _> = ImageBuffer::from_raw(2, 1, vec![51u8, 255]).unwrap();
        let png = encode_with(&DynamicImage::ImageLuma8(buf), ImageFormat::Png);
        let img = decode(&png, &opts(false, ChannelMode::Keep)).unwrap();
        assert_eq!(img.as_slice(), &[0.2, 1.0]);
    }

    #[test]
    fn gray_mode_gives_rec709_luminance_of_linear_rgb() {
        let buf: ImageBuffer<Rgb<u8>, _> =
            ImageBuffer::from_raw(3, 1, vec![255u8, 0, 0, 0, 255, 0, 0, 0, 255]).unwrap();
        let png = encode_with(&DynamicImage::ImageRgb8(buf), ImageFormat::Png);
        let img = decode(&png, &opts(true, ChannelMode::Gray)).unwrap();
        assert_eq!(img.channels(), 1);
        assert_eq!(img.as_slice(), &[0.2126, 0.7152, 0.0722]);
    }

    #[test]
    fn rgba_mode_replicates_grey_and_adds_opaque_alpha() {
        let buf: ImageBuffer<Luma<u8>, _> = ImageBuffer::from_raw(1, 1, vec![51u8]).unwrap();
        let png = encode_with(&DynamicImage::ImageLuma8(buf), ImageFormat::Png);
        let img = decode(&png, &opts(false, ChannelMode::Rgba)).unwrap();
        assert_eq!(img.as_slice(), &[0.2, 0.2, 0.2, 1.0]);
    }

    #[test]
    fn rgb_mode_drops_alpha() {
        let img = Image::from_vec(1, 1, 4, vec![0.2, 0.4, 0.6, 0.0]).unwrap();
        let o = EncodeOptions {
            transfer: Transfer::Linear,
            ..EncodeOptions::default()
        };
        let png = encode_png(&img, &o).unwrap();
        let back = decode(&png, &opts(false, ChannelMode::Rgb)).unwrap();
        assert_eq!(back.channels(), 3);
        assert_eq!(back.as_slice(), &[0.2, 0.4, 0.6]);
    }

    #[test]
    fn keep_mode_keeps_grey_alpha() {
        let img = Image::from_vec(1, 1, 2, vec![0.2, 0.6]).unwrap();
        let png = encode_png(&img, &EncodeOptions::default()).unwrap();
        assert_eq!(
            decode(&png, &DecodeOptions::default()).unwrap().channels(),
            2
        );
    }

    #[test]
    fn decodes_a_jpeg() {
        let buf: ImageBuffer<Rgb<u8>, _> =
            ImageBuffer::from_fn(16, 8, |_, _| Rgb([200u8, 100, 50]));
        let mut jpg = Vec::new();
        image::codecs::jpeg::JpegEncoder::new_with_quality(&mut jpg, 100)
            .encode_image(&buf)
            .unwrap();
        let img = decode(&jpg, &DecodeOptions::default()).unwrap();
        assert_eq!((img.width(), img.height(), img.channels()), (16, 8, 3));
        for p in img.as_slice().chunks_exact(3) {
            for (v, code) in p.iter().zip([200.0f32, 100.0, 50.0]) {
                // Lossy codec: within 3 codes of the original, after linearisation.
                let tol = srgb::eotf((code + 3.0) / 255.0) - srgb::eotf(code / 255.0);
                assert!(
                    (v - srgb::eotf(code / 255.0)).abs() <= tol,
                    "{v} vs code {code}"
                );
            }
        }
    }

    #[test]
    fn decodes_a_16_bit_tiff_exactly() {
        let k = codes(6 * 4 * 4, 65535, 5);
        let raw: Vec<u16> = k.iter().map(|&k| k as u16).collect();
        let buf: ImageBuffer<Rgba<u16>, _> = ImageBuffer::from_raw(6, 4, raw).unwrap();
        let tif = encode_with(&DynamicImage::ImageRgba16(buf), ImageFormat::Tiff);
        let img = decode(&tif, &DecodeOptions::default()).unwrap();
        assert_eq!((img.width(), img.height(), img.channels()), (6, 4, 4));
        for (i, (&v, &k)) in img.as_slice().iter().zip(&k).enumerate() {
            let lin = i % 4 != 3;
            assert_eq!(v, srgb::table_u16(lin)[k as usize]);
        }
    }

    #[test]
    fn float_tiff_samples_are_taken_as_linear() {
        let raw = vec![0.5f32, 2.0, -0.25, 0.0, 1.0, 0.125];
        let buf: ImageBuffer<Rgb<f32>, _> = ImageBuffer::from_raw(2, 1, raw.clone()).unwrap();
        let tif = encode_with(&DynamicImage::ImageRgb32F(buf), ImageFormat::Tiff);
        let img = decode(&tif, &DecodeOptions::default()).unwrap();
        assert_eq!(img.as_slice(), raw.as_slice());
    }

    #[test]
    fn images_above_max_pixels_are_refused() {
        let png = small_png(); // 4 × 3 = 12 pixels
        let limit = |max_pixels| DecodeOptions {
            max_pixels,
            ..DecodeOptions::default()
        };
        assert!(matches!(
            decode(&png, &limit(11)),
            Err(ImageIoError::TooLarge {
                width: 4,
                height: 3,
                max_pixels: 11,
                ..
            })
        ));
        assert!(decode(&png, &limit(12)).is_ok());
    }

    #[test]
    fn huge_header_is_refused_before_allocation() {
        // A PNG header claiming 2^20 × 2^20 pixels, with no data behind it.
        let png = png_with_header(1 << 20, 1 << 20);
        assert!(matches!(
            decode(&png, &DecodeOptions::default()),
            Err(ImageIoError::TooLarge { .. })
        ));
    }

    #[test]
    fn random_bytes_are_an_error() {
        let mut rng = crate::raster::rng::XorShift64Star::from_state(99);
        assert!(matches!(
            decode(&[], &DecodeOptions::default()),
            Err(ImageIoError::UnsupportedFormat { .. })
        ));
        for len in [1usize, 7, 64, 1000] {
            let bytes: Vec<u8> = (0..len).map(|_| rng.next_u64() as u8).collect();
            assert!(decode(&bytes, &DecodeOptions::default()).is_err());
        }
    }

    #[test]
    fn garbage_after_a_valid_signature_is_an_error() {
        let mut rng = crate::raster::rng::XorShift64Star::from_state(7);
        let magics: [&[u8]; 4] = [b"\x89PNG\r\n\x1a\n", b"\xff\xd8\xff", b"II*\0", b"MM\0*"];
        for magic in magics {
            for _ in 0..20 {
                let mut bytes = magic.to_vec();
                bytes.extend((0..200).map(|_| rng.next_u64() as u8));
                // JPEG decoders may tolerate junk; what matters is that nothing panics.
                let r = decode(&bytes, &DecodeOptions::default());
                if magic[0] != 0xff {
                    assert!(r.is_err());
                }
            }
        }
    }

    #[test]
    fn truncated_png_is_an_error() {
        let png = small_png();
        // Everything short of the 12-byte IEND chunk cuts into required data.
        for len in 0..png.len() - 12 {
            assert!(
                decode(&png[..len], &DecodeOptions::default()).is_err(),
                "truncated to {len} bytes"
            );
        }
    }

    #[test]
    fn truncated_jpeg_and_tiff_do_not_panic() {
        let buf: ImageBuffer<Rgb<u8>, _> =
            ImageBuffer::from_fn(8, 8, |x, y| Rgb([(x * 30) as u8, (y * 30) as u8, 7]));
        let dynimg = DynamicImage::ImageRgb8(buf);
        for format in [ImageFormat::Jpeg, ImageFormat::Tiff] {
            let bytes = encode_with(&dynimg, format);
            for len in 0..bytes.len() {
                let _ = decode(&bytes[..len], &DecodeOptions::default());
            }
        }
    }

    #[test]
    fn zero_size_png_is_an_error() {
        for (w, h) in [(0, 4), (4, 0), (0, 0)] {
            assert!(decode(&png_with_header(w, h), &DecodeOptions::default()).is_err());
        }
    }

    #[test]
    fn load_names_the_path_in_errors() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("missing.png");
        let e = load(&missing, &DecodeOptions::default()).unwrap_err();
        assert!(matches!(e, ImageIoError::Read { .. }));
        assert!(e.to_string().contains("missing.png"), "{e}");

        let junk = dir.path().join("junk.png");
        std::fs::write(&junk, b"not an image").unwrap();
        let e = load(&junk, &DecodeOptions::default()).unwrap_err();
        assert!(matches!(e, ImageIoError::UnsupportedFormat { .. }));
        assert_eq!(e.path(), Some(junk.as_path()));
        assert!(e.to_string().contains("junk.png"), "{e}");
    }

    #[test]
    fn save_then_load_round_trips() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("img.png");
        let img = Image::from_vec(2, 2, 1, vec![0.0, 0.2, 0.4, 1.0]).unwrap();
        let o = EncodeOptions {
            transfer: Transfer::Linear,
            ..EncodeOptions::default()
        };
        save_png(&img, &path, &o).unwrap();
        let back = load(&path, &opts(false, ChannelMode::Keep)).unwrap();
        assert_eq!(back, img);
    }

    /// A PNG signature and IHDR chunk (8-bit RGB) for the given size, with correct CRCs,
    /// followed by an empty IDAT and IEND: a valid header with no pixel data.
    fn png_with_header(w: u32, h: u32) -> Vec<u8> {
        fn crc32(bytes: &[u8]) -> u32 {
            let mut crc = !0u32;
            for &b in bytes {
                crc ^= u32::from(b);
                for _ in 0..8 {
                    crc = if crc & 1 == 1 {
                        (crc >> 1) ^ 0xedb8_8320
                    } else {
                        crc >> 1
                    };
                }
            }
            !crc
        }
        let mut chunk = b"IHDR".to_vec();
        chunk.extend(w.to_be_bytes());
        chunk.extend(h.to_be_bytes());
        chunk.extend([8, 2, 0, 0, 0]);
        let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
        png.extend(13u32.to_be_bytes());
        png.extend(&chunk);
        png.extend(crc32(&chunk).to_be_bytes());
        for empty in [b"IDAT", b"IEND"] {
            png.extend(0u32.to_be_bytes());
            png.extend(empty);
            png.extend(crc32(empty).to_be_bytes());
        }
        png
    }
}
