//! Previews of the textured relief, rendered with [`crate::render`]: a contact sheet of three
//! lit views (turned by `−angle`, 0 and `+angle` about the vertical axis, all tilted by `tilt`,
//! thesis Fig. 6.2d shows a 30° view), and a turntable — frames swinging between `−swing` and
//! `+swing` — written as an animated PNG.
//!
//! The views show what a user opening the OBJ or GLB gets: the painting's colours on the
//! strokes and the plate (the mesh's atlas), shaded by Lambert's law with ambient light from the
//! mesh's normals. All views of one preview share one scale (millimetres per pixel).

use crate::render::{RenderOptions, Shading, View, fit_window, render};
use crate::{Mesh, MeshError};
use rayon::prelude::*;
use relievo_nodes_image::srgb::oetf;
use relievo_types::Image;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Options of [`render_preview`] and the parameters of `render.preview` (one struct: the
/// node's schema, docs and defaults are these). The `turntable*` fields choose the optional
/// turntable the node writes; [`PreviewOptions::turntable_options`] turns them into the
/// [`TurntableOptions`] of [`render_turntable`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct PreviewOptions {
    /// Longer side of the front view, pixels (at most 4096).
    #[schemars(range(min = 1, max = 4096))]
    pub size: u32,
    /// Turn of the two side views about the vertical axis, degrees (0–80).
    #[schemars(range(min = 0, max = 80))]
    pub angle_deg: f32,
    /// Tilt of every view, degrees (−80–80; positive: seen from above).
    #[schemars(range(min = -80, max = 80))]
    pub tilt_deg: f32,
    /// Ambient light fraction in [0, 1].
    #[schemars(range(min = 0, max = 1))]
    pub ambient: f32,
    /// Gap between the views, pixels.
    #[schemars(range(max = 1024))]
    pub gap: u32,
    /// Optional turntable: an animated PNG written here (relative to the graph file), the
    /// relief swinging left and right; empty for none.
    #[schemars(extend("x-relievo-output" = "file"))]
    pub turntable: String,
    /// Frames of the turntable (2–360).
    #[schemars(range(min = 2, max = 360))]
    pub turntable_frames: u32,
    /// Longer side of the turntable's frames, pixels (at most 4096).
    #[schemars(range(min = 1, max = 4096))]
    pub turntable_size: u32,
    /// The turntable swings between −this and +this, degrees (0–80).
    #[schemars(range(min = 0, max = 80))]
    pub turntable_swing_deg: f32,
    /// Time per turntable frame, milliseconds.
    pub turntable_delay_ms: u16,
}

impl Default for PreviewOptions {
    fn default() -> Self {
        let t = TurntableOptions::default();
        PreviewOptions {
            size: 512,
            angle_deg: 45.0,
            tilt_deg: 20.0,
            ambient: 0.25,
            gap: 4,
            turntable: String::new(),
            turntable_frames: t.frames,
            turntable_size: t.size,
            turntable_swing_deg: t.swing_deg,
            turntable_delay_ms: 80,
        }
    }
}

impl PreviewOptions {
    /// The turntable these options ask for: its own size, frames and swing, the views' tilt
    /// and ambient light, and [`TurntableOptions`]' default supersampling.
    #[must_use]
    pub fn turntable_options(&self) -> TurntableOptions {
        TurntableOptions {
            size: self.turntable_size,
            frames: self.turntable_frames,
            swing_deg: self.turntable_swing_deg,
            tilt_deg: self.tilt_deg,
            ambient: self.ambient,
            ..TurntableOptions::default()
        }
    }
}

/// Linear grey behind the relief.
pub const CANVAS_GREY: f32 = 0.08;
/// Margin round each view, as a fraction of its larger side.
const MARGIN: f32 = 0.03;

fn check(opts: &PreviewOptions) -> Result<(), MeshError> {
    if !(1..=8192).contains(&opts.size) {
        return Err(MeshError::Invalid(format!(
            "size must be 1–8192, got {}",
            opts.size
        )));
    }
    if !(0.0..=80.0).contains(&opts.angle_deg)
        || !(-80.0..=80.0).contains(&opts.tilt_deg)
        || !(0.0..=1.0).contains(&opts.ambient)
    {
        return Err(MeshError::Invalid(
            "angle_deg must be in [0, 80], tilt_deg in [−80, 80] and ambient in [0, 1]".into(),
        ));
    }
    if opts.gap > 1024 {
        return Err(MeshError::Invalid("gap must be at most 1024".into()));
    }
    Ok(())
}

/// Renders views of `mesh`, each window fitted to its view (or `window`), at `px_per_mm`
/// with `supersample²` samples a pixel.
fn views(
    mesh: &Mesh,
    views: &[View],
    px_per_mm: f32,
    ambient: f32,
    window: Option<[f32; 4]>,
    supersample: u32,
) -> Result<Vec<Image>, MeshError> {
    views
        .par_iter()
        .map(|v| {
            let win = window.unwrap_or_else(|| fit_window(mesh, v, MARGIN));
            let w = (((win[2] - win[0]) * px_per_mm).round() as u32).clamp(1, 16384);
            let h = (((win[3] - win[1]) * px_per_mm).round() as u32).clamp(1, 16384);
            render(
                mesh,
                v,
                &RenderOptions {
                    width: w,
                    height: h,
                    window: win,
                    shading: Shading::Lit { ambient },
                    background: [CANVAS_GREY; 3],
                    supersample,
                },
            )
        })
        .collect()
}

/// Renders the three views side by side (left view, front, right view), top-aligned on the
/// canvas grey; a linear RGB image.
///
/// # Errors
/// [`MeshError::Invalid`] for an invalid or empty mesh or options out of range.
pub fn render_preview(mesh: &Mesh, opts: &PreviewOptions) -> Result<Image, MeshError> {
    mesh.validate()?;
    check(opts)?;
    if mesh.triangles.is_empty() {
        return Err(MeshError::Invalid("empty mesh".into()));
    }
    let (a, t) = (opts.angle_deg, opts.tilt_deg);
    let vs = [
        View {
            yaw_deg: -a,
            pitch_deg: t,
        },
        View {
            yaw_deg: 0.0,
            pitch_deg: t,
        },
        View {
            yaw_deg: a,
            pitch_deg: t,
        },
    ];
    let front = fit_window(mesh, &vs[1], MARGIN);
    let px_per_mm = opts.size as f32 / (front[2] - front[0]).max(front[3] - front[1]);
    let imgs = views(mesh, &vs, px_per_mm, opts.ambient, None, 2)?;
    let gap = opts.gap as usize;
    let sheet_w = imgs.iter().map(Image::width).sum::<usize>() + 2 * gap;
    let sheet_h = imgs.iter().map(Image::height).max().unwrap_or(1);
    let mut out = vec![CANVAS_GREY; sheet_w * sheet_h * 3];
    let mut x0 = 0;
    for img in &imgs {
        let w = img.width();
        for (y, row) in img.as_slice().chunks_exact(3 * w).enumerate() {
            let o = (y * sheet_w + x0) * 3;
            out[o..o + 3 * w].copy_from_slice(row);
        }
        x0 += w + gap;
    }
    Image::from_vec(sheet_w, sheet_h, 3, out).map_err(|e| MeshError::Invalid(e.to_string()))
}

/// Options of [`render_turntable`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TurntableOptions {
    /// Longer side of each frame, pixels.
    pub size: u32,
    /// Number of frames (2–360).
    pub frames: u32,
    /// The relief swings between `−swing_deg` and `+swing_deg` (0–80).
    pub swing_deg: f32,
    /// Tilt of every frame, degrees (−80–80).
    pub tilt_deg: f32,
    /// Ambient light fraction in `[0, 1]`.
    pub ambient: f32,
    /// Samples per pixel along each axis (1–4).
    pub supersample: u32,
}

impl Default for TurntableOptions {
    fn default() -> Self {
        TurntableOptions {
            size: 320,
            frames: 24,
            swing_deg: 45.0,
            tilt_deg: 20.0,
            ambient: 0.25,
            supersample: 1,
        }
    }
}

/// Renders the turntable frames: frame `k` is turned by `swing · sin(2πk / frames)`; all frames
/// share one window (the union of the views' fits), so the relief does not jump.
///
/// # Errors
/// [`MeshError::Invalid`] for an invalid or empty mesh or options out of range.
pub fn render_turntable(mesh: &Mesh, opts: &TurntableOptions) -> Result<Vec<Image>, MeshError> {
    mesh.validate()?;
    if mesh.triangles.is_empty() {
        return Err(MeshError::Invalid("empty mesh".into()));
    }
    if !(1..=4096).contains(&opts.size)
        || !(2..=360).contains(&opts.frames)
        || !(0.0..=80.0).contains(&opts.swing_deg)
        || !(-80.0..=80.0).contains(&opts.tilt_deg)
        || !(0.0..=1.0).contains(&opts.ambient)
        || !(1..=4).contains(&opts.supersample)
    {
        return Err(MeshError::Invalid(format!(
            "turntable: size must be 1–4096, frames 2–360, swing_deg 0–80, tilt_deg −80–80, \
             ambient 0–1 and supersample 1–4, got {opts:?}"
        )));
    }
    let vs: Vec<View> = (0..opts.frames)
        .map(|k| View {
            yaw_deg: opts.swing_deg * (std::f32::consts::TAU * k as f32 / opts.frames as f32).sin(),
            pitch_deg: opts.tilt_deg,
        })
        .collect();
    let mut win = [
        f32::INFINITY,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::NEG_INFINITY,
    ];
    for v in &vs {
        let f = fit_window(mesh, v, MARGIN);
        win = [
            win[0].min(f[0]),
            win[1].min(f[1]),
            win[2].max(f[2]),
            win[3].max(f[3]),
        ];
    }
    let px_per_mm = opts.size as f32 / (win[2] - win[0]).max(win[3] - win[1]);
    views(
        mesh,
        &vs,
        px_per_mm,
        opts.ambient,
        Some(win),
        opts.supersample,
    )
}

/// Encodes frames (linear RGB, one size) as an animated PNG, 8-bit sRGB, looping forever,
/// `delay_ms` per frame. Deterministic.
///
/// # Errors
/// [`MeshError::Invalid`] for no frames or frames of different sizes or channels;
/// [`MeshError::Encode`] when encoding fails.
pub fn encode_apng(frames: &[Image], delay_ms: u16) -> Result<Vec<u8>, MeshError> {
    let Some(first) = frames.first() else {
        return Err(MeshError::Invalid("no frames".into()));
    };
    let (w, h) = (first.width(), first.height());
    if frames
        .iter()
        .any(|f| (f.width(), f.height(), f.channels()) != (w, h, 3))
    {
        return Err(MeshError::Invalid(
            "turntable frames must be RGB of one size".into(),
        ));
    }
    let enc = |e: png::EncodingError| MeshError::Encode(e.to_string());
    let (w32, h32) = (
        u32::try_from(w).map_err(|_| MeshError::TooLarge("frame width".into()))?,
        u32::try_from(h).map_err(|_| MeshError::TooLarge("frame height".into()))?,
    );
    let mut out = Vec::new();
    {
        let mut e = png::Encoder::new(&mut out, w32, h32);
        e.set_color(png::ColorType::Rgb);
        e.set_depth(png::BitDepth::Eight);
        e.set_animated(frames.len() as u32, 0).map_err(enc)?;
        e.set_frame_delay(delay_ms, 1000).map_err(enc)?;
        let mut wr = e.write_header().map_err(enc)?;
        for f in frames {
            let bytes: Vec<u8> = f
                .as_slice()
                .iter()
                .map(|&v| {
                    (oetf(if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) }) * 255.0).round() as u8
                })
                .collect();
            wr.write_image_data(&bytes).map_err(enc)?;
        }
        wr.finish().map_err(enc)?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::tests::{build, discs};

    #[test]
    fn contact_sheet_shows_the_textured_relief_lit() {
        let (relief, set) = discs(40);
        let mesh = build(&relief, &set, 1);
        let opts = PreviewOptions {
            size: 80,
            ..Default::default()
        };
        let img = render_preview(&mesh, &opts).unwrap();
        assert_eq!(render_preview(&mesh, &opts).unwrap(), img);
        // The front view's longer side is 80 px; each side view, turned by 45°, is at least
        // cos 45° of the front's width (less its margins), and the gaps lie between them.
        let side = (80.0 * std::f32::consts::FRAC_1_SQRT_2 * 0.9) as usize;
        assert!(
            img.height() >= 80 && img.width() >= 80 + 2 * opts.gap as usize + 2 * side,
            "{}x{}",
            img.width(),
            img.height()
        );
        // The discs' reds are in the views (the painting's colours, not grey) and the domes are
        // lit unevenly.
        let px: Vec<&[f32]> = img.as_slice().chunks(3).collect();
        let reddish = px
            .iter()
            .filter(|p| p[0] > 2.0 * p[2] && p[0] > 0.2)
            .count();
        assert!(reddish > 300, "{reddish}");
        let lum: Vec<f32> = px.iter().map(|p| p[0] + p[1] + p[2]).collect();
        assert!(lum.iter().any(|&l| l > 0.9) && lum.iter().any(|&l| l < 0.5));
        assert!(
            render_preview(
                &mesh,
                &PreviewOptions {
                    size: 0,
                    ..opts.clone()
                }
            )
            .is_err()
        );
        assert!(
            render_preview(
                &mesh,
                &PreviewOptions {
                    angle_deg: 90.0,
                    ..opts.clone()
                }
            )
            .is_err()
        );
    }

    #[test]
    fn turntable_frames_share_a_size_and_encode_as_apng() {
        let (relief, set) = discs(24);
        let mesh = build(&relief, &set, 1);
        let opts = TurntableOptions {
            size: 48,
            frames: 6,
            ..Default::default()
        };
        let frames = render_turntable(&mesh, &opts).unwrap();
        assert_eq!(frames.len(), 6);
        assert!(frames.iter().all(|f| f.width() == frames[0].width()));
        assert_ne!(frames[1], frames[4], "the relief turns");
        let apng = encode_apng(&frames, 80).unwrap();
        let dec = png::Decoder::new(std::io::Cursor::new(&apng));
        let reader = dec.read_info().unwrap();
        let info = reader.info();
        assert_eq!(info.animation_control.map(|a| a.num_frames), Some(6));
        assert_eq!(
            (info.width as usize, info.height as usize),
            (frames[0].width(), frames[0].height())
        );
        assert!(encode_apng(&[], 80).is_err());
    }
}
