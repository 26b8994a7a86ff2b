//! Scene images for Algorithm 2 (`S`: the sample image a painting is made from; the thesis
//! used 1000 StockSnap photos): bundled public-domain paintings, any folder of images, and
//! procedural scenes (smooth random colour fields, gradients with blobs, wavy colour bands), so
//! that no download is needed.

pub(crate) use relievo_nodes_image::gray::to_rgb;
use std::path::Path;

use relievo_nodes_image::io::{self, ChannelMode, DecodeOptions};
use relievo_nodes_image::resize::{self, Filter};
use relievo_nodes_image::srgb;
use relievo_types::Image;

use crate::SynthError;
use crate::library::list_files;
use crate::rng::{Fnv, Rng};

/// The paintings of `data/paintings/`, compiled in.
const BUNDLED: &[(&str, &[u8])] = &[
    (
        "almond_blossom_small.png",
        include_bytes!("../../../data/paintings/almond_blossom_small.png"),
    ),
    (
        "irises_small.png",
        include_bytes!("../../../data/paintings/irises_small.png"),
    ),
    (
        "starry_night_small.png",
        include_bytes!("../../../data/paintings/starry_night_small.png"),
    ),
    (
        "sunflowers_1889_small.png",
        include_bytes!("../../../data/paintings/sunflowers_1889_small.png"),
    ),
];

/// Where scenes come from: a list of images (linear RGB) and the share of procedural scenes.
#[derive(Clone, Debug)]
pub struct Scenes {
    images: Vec<(String, Image)>,
    procedural_share: f32,
}

impl Default for Scenes {
    fn default() -> Self {
        Scenes::procedural_only()
    }
}

impl Scenes {
    /// Only procedural scenes.
    #[must_use]
    pub fn procedural_only() -> Self {
        Scenes {
            images: Vec::new(),
            procedural_share: 1.0,
        }
    }

    /// The given images (any channel count: grey is replicated, alpha dropped), half of the
    /// scenes procedural.
    #[must_use]
    pub fn from_images(images: Vec<(String, Image)>) -> Self {
        Scenes {
            images: images.into_iter().map(|(n, i)| (n, to_rgb(&i))).collect(),
            procedural_share: 0.5,
        }
    }

    /// The four public-domain paintings bundled from `data/paintings/` (van Gogh), half of the
    /// scenes procedural.
    ///
    /// # Panics
    /// Never for the files shipped (a test decodes them).
    #[must_use]
    pub fn bundled() -> Self {
        let images = BUNDLED
            .iter()
            .map(|(n, b)| {
                let img = io::decode(
                    b,
                    &DecodeOptions {
                        channels: ChannelMode::Rgb,
                        ..DecodeOptions::default()
                    },
                )
                .expect("bundled paintings decode");
                ((*n).to_owned(), img)
            })
            .collect();
        Scenes {
            images,
            procedural_share: 0.5,
        }
    }

    /// Every PNG, JPEG or TIFF under `dir` (sub-folders included, sorted), half of the scenes
    /// procedural.
    ///
    /// # Errors
    /// [`SynthError::ReadDir`], a decoding error naming the file, or
    /// [`SynthError::NoImages`].
    pub fn load_dir(dir: &Path) -> Result<Self, SynthError> {
        let mut files = Vec::new();
        list_files(dir, &mut files, &|p| {
            p.extension().is_some_and(|e| {
                let e = e.to_string_lossy().to_ascii_lowercase();
                matches!(e.as_str(), "png" | "jpg" | "jpeg" | "tif" | "tiff")
            })
        })?;
        if files.is_empty() {
            return Err(SynthError::NoImages(dir.to_owned()));
        }
        let images = files
            .iter()
            .map(|f| {
                let img = io::load(
                    f,
                    &DecodeOptions {
                        channels: ChannelMode::Rgb,
                        ..DecodeOptions::default()
                    },
                )?;
                let name = f
                    .strip_prefix(dir)
                    .unwrap_or(f)
                    .to_string_lossy()
                    .into_owned();
                Ok((name, img))
            })
            .collect::<Result<Vec<_>, SynthError>>()?;
        Ok(Scenes {
            images,
            procedural_share: 0.5,
        })
    }

    /// The same images with another share of procedural scenes (`0` = images only, `1` =
    /// procedural only; clamped; with no image every scene is procedural).
    #[must_use]
    pub fn with_procedural_share(mut self, share: f32) -> Self {
        self.procedural_share = if share.is_nan() {
            0.5
        } else {
            share.clamp(0.0, 1.0)
        };
        self
    }

    /// The images.
    #[must_use]
    pub fn images(&self) -> &[(String, Image)] {
        &self.images
    }

    /// A 64-bit fingerprint of the scenes (names, pixels and the procedural share; FNV-1a).
    #[must_use]
    pub fn fingerprint(&self) -> u64 {
        let mut h = Fnv::new();
        h.bytes(&self.procedural_share.to_bits().to_le_bytes())
            .u64(self.images.len() as u64);
        for (name, img) in &self.images {
            h.str(name)
                .u64(img.width() as u64)
                .u64(img.height() as u64)
                .f32s(img.as_slice());
        }
        h.finish()
    }

    /// A `size × size` linear RGB scene drawn with `rng`: a procedural one, or a random square
    /// crop (half to all of the shorter side) of a random image, resampled.
    pub(crate) fn draw(&self, rng: &mut Rng, size: usize) -> Result<(String, Image), SynthError> {
        if self.images.is_empty() || rng.chance(self.procedural_share) {
            return Ok(procedural_scene(rng, size));
        }
        let (name, img) = &self.images[rng.below(self.images.len())];
        let (w, h) = (img.width(), img.height());
        let side = ((w.min(h) as f32 * rng.uniform(0.5, 1.0)).round() as usize).clamp(1, w.min(h));
        let x0 = rng.below(w - side + 1);
        let y0 = rng.below(h - side + 1);
        let src = img.as_slice();
        let mut crop = Vec::with_capacity(side * side * 3);
        for y in y0..y0 + side {
            crop.extend_from_slice(&src[(y * w + x0) * 3..(y * w + x0 + side) * 3]);
        }
        let crop = Image::from_vec(side, side, 3, crop)?;
        let out = resize::resize(&crop, size, size, Filter::Triangle)?;
        Ok((format!("{name}@{x0},{y0}+{side}"), out))
    }
}

/// A random colour, uniform in sRGB code space, as linear RGB.
fn colour(rng: &mut Rng) -> [f32; 3] {
    [
        srgb::eotf(rng.f32()),
        srgb::eotf(rng.f32()),
        srgb::eotf(rng.f32()),
    ]
}

fn smooth(t: f32) -> f32 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// A procedural scene, `size × size` linear RGB.
pub(crate) fn procedural_scene(rng: &mut Rng, size: usize) -> (String, Image) {
    let n = size.max(1);
    let mut px = vec![0.0f32; n * n * 3];
    let kind = rng.below(3);
    let name = match kind {
        0 => {
            // Smooth random colour field: a coarse grid of colours, smoothly interpolated.
            let g = 2 + rng.below(5);
            let grid: Vec<[f32; 3]> = (0..(g + 1) * (g + 1)).map(|_| colour(rng)).collect();
            for y in 0..n {
                for x in 0..n {
                    let fx = (x as f32 + 0.5) / n as f32 * g as f32;
                    let fy = (y as f32 + 0.5) / n as f32 * g as f32;
                    let (ix, iy) = ((fx as usize).min(g - 1), (fy as usize).min(g - 1));
                    let (tx, ty) = (smooth(fx - ix as f32), smooth(fy - iy as f32));
                    let at = |i: usize, j: usize| grid[j * (g + 1) + i];
                    for c in 0..3 {
                        let top = at(ix, iy)[c] * (1.0 - tx) + at(ix + 1, iy)[c] * tx;
                        let bot = at(ix, iy + 1)[c] * (1.0 - tx) + at(ix + 1, iy + 1)[c] * tx;
                        px[(y * n + x) * 3 + c] = top * (1.0 - ty) + bot * ty;
                    }
                }
            }
            "procedural/field"
        }
        1 => {
            // A linear gradient with elliptic blobs over it, hard- or soft-edged.
            let (a, b) = (colour(rng), colour(rng));
            let dir = rng.angle();
            let (dx, dy) = (dir.cos(), dir.sin());
            for y in 0..n {
                for x in 0..n {
                    let u = ((x as f32 + 0.5) / n as f32 - 0.5) * dx
                        + ((y as f32 + 0.5) / n as f32 - 0.5) * dy;
                    let t = smooth(u + 0.5);
                    for c in 0..3 {
                        px[(y * n + x) * 3 + c] = a[c] * (1.0 - t) + b[c] * t;
                    }
                }
            }
            let blobs = 3 + rng.below(8);
            for _ in 0..blobs {
                let col = colour(rng);
                let (cx, cy) = (rng.f32() * n as f32, rng.f32() * n as f32);
                let rx = rng.uniform(0.05, 0.3) * n as f32;
                let ry = rng.uniform(0.05, 0.3) * n as f32;
                let th = rng.angle();
                let (ct, st) = (th.cos(), th.sin());
                let soft = rng.uniform(0.02, 0.5);
                for y in 0..n {
                    for x in 0..n {
                        let (ddx, ddy) = (x as f32 + 0.5 - cx, y as f32 + 0.5 - cy);
                        let (u, v) = ((ct * ddx + st * ddy) / rx, (-st * ddx + ct * ddy) / ry);
                        let r = (u * u + v * v).sqrt();
                        let m = 1.0 - smooth((r - 1.0) / soft + 0.5);
                        if m > 0.0 {
                            for c in 0..3 {
                                let p = &mut px[(y * n + x) * 3 + c];
                                *p = col[c] * m + *p * (1.0 - m);
                            }
                        }
                    }
                }
            }
            "procedural/blobs"
        }
        _ => {
            // Wavy colour bands (swirls): a palette indexed by a sum of waves.
            let k = 2 + rng.below(4);
            let palette: Vec<[f32; 3]> = (0..k).map(|_| colour(rng)).collect();
            let waves: Vec<[f32; 4]> = (0..3)
                .map(|_| {
                    let th = rng.angle();
                    let f = rng.uniform(0.5, 3.0);
                    [
                        th.cos() * f,
                        th.sin() * f,
                        rng.angle(),
                        rng.uniform(0.3, 1.0),
                    ]
                })
                .collect();
            let bands = rng.uniform(2.0, 6.0);
            let soft = rng.uniform(0.05, 0.4);
            for y in 0..n {
                for x in 0..n {
                    let (u, v) = ((x as f32 + 0.5) / n as f32, (y as f32 + 0.5) / n as f32);
                    let mut f = 0.0;
                    for w in &waves {
                        f += w[3] * (std::f32::consts::TAU * (w[0] * u + w[1] * v) + w[2]).sin();
                    }
                    let s = (f * bands).rem_euclid(k as f32);
                    let i = (s as usize).min(k - 1);
                    let t = smooth(((s - i as f32) - (1.0 - soft)) / soft.max(1e-3));
                    let (p0, p1) = (palette[i], palette[(i + 1) % k]);
                    for c in 0..3 {
                        px[(y * n + x) * 3 + c] = p0[c] * (1.0 - t) + p1[c] * t;
                    }
                }
            }
            "procedural/bands"
        }
    };
    let img = Image::from_vec(n, n, 3, px).expect("n ≥ 1, 3 channels");
    (name.to_owned(), img)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bundled_paintings_decode() {
        let s = Scenes::bundled();
        assert_eq!(s.images().len(), 4);
        let mut rng = Rng::new(1);
        for _ in 0..8 {
            let (_, img) = s.draw(&mut rng, 32).unwrap();
            assert_eq!((img.width(), img.height(), img.channels()), (32, 32, 3));
        }
    }

    #[test]
    fn procedural_scenes_are_deterministic_and_in_range() {
        for seed in 0..6 {
            let (na, a) = procedural_scene(&mut Rng::new(seed), 24);
            let (nb, b) = procedural_scene(&mut Rng::new(seed), 24);
            assert_eq!((na, &a), (nb, &b));
            assert!(a.as_slice().iter().all(|v| (0.0..=1.0).contains(v)));
        }
    }

    #[test]
    fn fingerprint_follows_images_and_share() {
        let g = Image::from_vec(2, 1, 1, vec![0.2, 0.4]).unwrap();
        let a = Scenes::from_images(vec![("g".into(), g.clone())]);
        assert_eq!(
            a.fingerprint(),
            Scenes::from_images(vec![("g".into(), g.clone())]).fingerprint()
        );
        assert_ne!(
            a.fingerprint(),
            a.clone().with_procedural_share(0.0).fingerprint()
        );
        assert_ne!(a.fingerprint(), Scenes::procedural_only().fingerprint());
    }

    #[test]
    fn grey_and_alpha_scenes_become_rgb() {
        let g = Image::from_vec(2, 1, 1, vec![0.2, 0.4]).unwrap();
        assert_eq!(to_rgb(&g).as_slice(), &[0.2, 0.2, 0.2, 0.4, 0.4, 0.4]);
        let rgba = Image::from_vec(1, 1, 4, vec![0.1, 0.2, 0.3, 0.0]).unwrap();
        assert_eq!(to_rgb(&rgba).as_slice(), &[0.1, 0.2, 0.3]);
        let s = Scenes::from_images(vec![("g".into(), g)]).with_procedural_share(0.0);
        let (_, img) = s.draw(&mut Rng::new(0), 5).unwrap();
        assert_eq!(img.channels(), 3);
    }
}
