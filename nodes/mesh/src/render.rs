//! relievo's own renderer for textured relief meshes: a CPU rasteriser with orthographic views,
//! a depth buffer, bilinear lookup into the mesh's atlas and either the texture's colour as it
//! is (unlit) or Lambert shading with ambient light from the mesh's vertex normals.
//!
//! A view turns the relief about the vertical axis (`yaw`) and then tilts it about the
//! horizontal axis (`pitch`), both about the centre of the painting's rectangle at `z = 0`, and
//! looks along `−z`. Pixel `(i, j)` samples the point at the centre of its cell, `(i + ½, j +
//! ½)`, of the view window mapped onto the image (`y` up in the window, down in the image), so
//! the front view of a relief with the painting's rectangle as window and the painting's size as
//! image samples exactly the painting's pixel centres. With `supersample = s`, `s × s` samples
//! per pixel are averaged. The light is fixed in view space (from the upper left, in front), so
//! every view is lit the same way; surfaces are two-sided. Lit views shade each vertex (its
//! normal turned into the view) and interpolate the shade across the triangle (Gouraud).
//!
//! Rows are rendered in bands in parallel; every band draws the triangles in mesh order with a
//! strict depth test, so the image is the same at any thread count.

use crate::{Mesh, MeshError};
use rayon::prelude::*;
use relievo_types::Image;

/// A viewing direction.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct View {
    /// Turn about the vertical axis, degrees (positive brings the relief's left side forward).
    pub yaw_deg: f32,
    /// Tilt about the horizontal axis after the turn, degrees (positive shows the relief from
    /// above).
    pub pitch_deg: f32,
}

/// How surfaces are coloured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shading {
    /// The texture's colour as it is (what the bars of the front check use).
    Unlit,
    /// Texture colour × (`ambient` + (1 − `ambient`) · max(0, n · l)).
    Lit {
        /// Ambient light fraction in `[0, 1]`.
        ambient: f32,
    },
}

/// Options of [`render`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// The part of the view plane shown, `[x0, y0, x1, y1]` millimetres (`y` up), in view
    /// coordinates (after the turn and tilt, centred on the painting's centre).
    pub window: [f32; 4],
    /// Surface colouring.
    pub shading: Shading,
    /// Linear RGB where nothing is hit.
    pub background: [f32; 3],
    /// Samples per pixel along each axis (1–4).
    pub supersample: u32,
}

/// Rotation of a view, row-major: `v' = R (v − c)`.
fn rotation(v: &View) -> [[f32; 3]; 3] {
    let (sy, cy) = v.yaw_deg.to_radians().sin_cos();
    let (sp, cp) = v.pitch_deg.to_radians().sin_cos();
    // R = Rx(pitch) · Ry(yaw): Ry turns x towards −z for positive yaw; Rx tilts +y towards +z
    // for positive pitch (the top comes forward: seen from above).
    let ry = [[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]];
    let rx = [[1.0, 0.0, 0.0], [0.0, cp, sp], [0.0, -sp, cp]];
    let mut r = [[0.0f32; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = (0..3).map(|k| rx[i][k] * ry[k][j]).sum();
        }
    }
    r
}

fn apply(r: &[[f32; 3]; 3], v: [f32; 3]) -> [f32; 3] {
    std::array::from_fn(|i| r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2])
}

/// The centre the views turn about: the middle of the mesh's painting rectangle, at `z = 0`.
fn pivot(mesh: &Mesh) -> [f32; 3] {
    let f = mesh.frame();
    [(f[0] + f[2]) / 2.0, (f[1] + f[3]) / 2.0, 0.0]
}

/// The view-plane bounds `[x0, y0, x1, y1]` (mm) of the mesh seen from `view`, grown by
/// `margin` (a fraction of the larger side) on every side.
#[must_use]
pub fn fit_window(mesh: &Mesh, view: &View, margin: f32) -> [f32; 4] {
    let r = rotation(view);
    let c = pivot(mesh);
    let mut b = [
        f32::INFINITY,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::NEG_INFINITY,
    ];
    for p in &mesh.positions {
        let q = apply(&r, [p[0] - c[0], p[1] - c[1], p[2] - c[2]]);
        b[0] = b[0].min(q[0]);
        b[1] = b[1].min(q[1]);
        b[2] = b[2].max(q[0]);
        b[3] = b[3].max(q[1]);
    }
    if !b[0].is_finite() {
        return [-1.0, -1.0, 1.0, 1.0];
    }
    let m = margin * (b[2] - b[0]).max(b[3] - b[1]).max(1e-6);
    [b[0] - m, b[1] - m, b[2] + m, b[3] + m]
}

/// The front window that shows exactly the mesh's painting rectangle (view coordinates).
#[must_use]
pub fn front_window(mesh: &Mesh) -> [f32; 4] {
    let f = mesh.frame();
    let c = pivot(mesh);
    [f[0] - c[0], f[1] - c[1], f[2] - c[0], f[3] - c[1]]
}

const BAND: usize = 16;

/// Renders `mesh` from `view` (see the module docs); a linear RGB image.
///
/// # Errors
/// [`MeshError::Invalid`] for an invalid mesh, an empty or over-large image (more than 16384
/// a side), a degenerate window, `supersample` outside 1–4 or `ambient` outside `[0, 1]`.
pub fn render(mesh: &Mesh, view: &View, opts: &RenderOptions) -> Result<Image, MeshError> {
    mesh.validate()?;
    let bad = |m: String| Err(MeshError::Invalid(m));
    if !(1..=16384).contains(&opts.width) || !(1..=16384).contains(&opts.height) {
        return bad(format!(
            "image size must be 1–16384 a side, got {}x{}",
            opts.width, opts.height
        ));
    }
    if !(1..=4).contains(&opts.supersample) {
        return bad(format!("supersample must be 1–4, got {}", opts.supersample));
    }
    let [wx0, wy0, wx1, wy1] = opts.window;
    if !(wx1 > wx0 && wy1 > wy0 && opts.window.iter().all(|v| v.is_finite())) {
        return bad(format!("degenerate window {:?}", opts.window));
    }
    if let Shading::Lit { ambient } = opts.shading
        && !(0.0..=1.0).contains(&ambient)
    {
        return bad(format!("ambient must be in [0, 1], got {ambient}"));
    }
    let s = opts.supersample as usize;
    let (sw, sh) = (opts.width as usize * s, opts.height as usize * s);
    let r = rotation(view);
    let c = pivot(mesh);
    let (kx, ky) = (sw as f32 / (wx1 - wx0), sh as f32 / (wy1 - wy0));
    let light = {
        let l = [-0.45f32, 0.55, 1.0];
        let n = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt();
        l.map(|v| v / n)
    };
    // Per vertex: screen position (pixels, y down), depth (towards the viewer) and, lit, its
    // shade (two-sided Lambert with the normal turned into view space).
    let ambient = match opts.shading {
        Shading::Unlit => None,
        Shading::Lit { ambient } => Some(ambient),
    };
    let verts: Vec<([f32; 3], f32)> = mesh
        .positions
        .par_iter()
        .zip(mesh.normals.par_iter())
        .map(|(p, n)| {
            let q = apply(&r, [p[0] - c[0], p[1] - c[1], p[2] - c[2]]);
            let shade = ambient.map_or(1.0, |amb| {
                let n = apply(&r, *n);
                let dot = n[0] * light[0] + n[1] * light[1] + n[2] * light[2];
                // Two-sided: a normal facing away from the viewer is turned round.
                let dot = if n[2] < 0.0 { -dot } else { dot };
                amb + (1.0 - amb) * dot.max(0.0)
            });
            ([(q[0] - wx0) * kx, (wy1 - q[1]) * ky, q[2]], shade)
        })
        .collect();
    // Per triangle: the edge functions w_k(x, y) = a_k x + b_k y + c_k (barycentrics,
    // normalised by the area) and the sample rows it covers; culled when off screen or
    // edge-on.
    struct Setup {
        e: [[f32; 3]; 2],
        origin: [f32; 2],
        x: [usize; 2],
        y: [usize; 2],
    }
    let setups: Vec<Option<Setup>> = mesh
        .triangles
        .par_iter()
        .map(|tri| {
            let [a, b, cc] = tri.map(|i| verts[i as usize].0);
            let area = (b[0] - a[0]) * (cc[1] - a[1]) - (b[1] - a[1]) * (cc[0] - a[0]);
            if area == 0.0 || !area.is_finite() {
                return None;
            }
            let inv = 1.0 / area;
            // w0 = ((b - p) × (c - p)) / area, w1 = ((c - p) × (a - p)) / area, in coordinates
            // relative to `a` (absolute ones would cancel catastrophically in f32).
            let edge = |p: [f32; 3], q: [f32; 3]| {
                let (p, q) = ([p[0] - a[0], p[1] - a[1]], [q[0] - a[0], q[1] - a[1]]);
                [
                    (p[1] - q[1]) * inv,
                    (q[0] - p[0]) * inv,
                    (p[0] * q[1] - p[1] * q[0]) * inv,
                ]
            };
            let (lo_x, hi_x) = (a[0].min(b[0]).min(cc[0]), a[0].max(b[0]).max(cc[0]));
            let (lo_y, hi_y) = (a[1].min(b[1]).min(cc[1]), a[1].max(b[1]).max(cc[1]));
            let (x0, x1) = ((lo_x - 0.5).ceil(), (hi_x - 0.5).floor());
            let (y0, y1) = ((lo_y - 0.5).ceil(), (hi_y - 0.5).floor());
            if x1 < 0.0 || y1 < 0.0 || x0 >= sw as f32 || y0 >= sh as f32 || x0 > x1 || y0 > y1 {
                return None;
            }
            Some(Setup {
                e: [edge(b, cc), edge(cc, a)],
                origin: [a[0], a[1]],
                x: [x0.max(0.0) as usize, (x1 as usize).min(sw - 1)],
                y: [y0.max(0.0) as usize, (y1 as usize).min(sh - 1)],
            })
        })
        .collect();
    let nbands = sh.div_ceil(BAND);
    let mut bins: Vec<Vec<u32>> = vec![Vec::new(); nbands];
    for (t, s) in setups.iter().enumerate() {
        if let Some(s) = s {
            for bin in &mut bins[s.y[0] / BAND..=s.y[1] / BAND] {
                bin.push(t as u32);
            }
        }
    }
    let (aw, ah, ach) = (
        mesh.atlas.width(),
        mesh.atlas.height(),
        mesh.atlas.channels(),
    );
    let atlas = mesh.atlas.as_slice();
    let texel = |x: usize, y: usize| {
        let o = (y * aw + x) * ach;
        [atlas[o], atlas[o + 1], atlas[o + 2]]
    };
    let mut samples = vec![[0f32; 3]; sw * sh];
    samples
        .par_chunks_mut(BAND * sw)
        .zip(bins.par_iter())
        .enumerate()
        .for_each(|(band, (rows, tris))| {
            let y0 = band * BAND;
            let y_end = y0 + rows.len() / sw - 1;
            let mut depth = vec![f32::NEG_INFINITY; rows.len()];
            // Per sample: triangle and barycentrics of the front-most hit.
            let mut hit = vec![(u32::MAX, [0f32; 2]); rows.len()];
            for &t in tris {
                let s = setups[t as usize].as_ref().expect("binned");
                let tri = mesh.triangles[t as usize];
                let z = tri.map(|i| verts[i as usize].0[2]);
                let [e0, e1] = s.e;
                let tol = -1e-6;
                for y in s.y[0].max(y0)..=s.y[1].min(y_end) {
                    let py = y as f32 + 0.5 - s.origin[1];
                    let row = (y - y0) * sw;
                    for x in s.x[0]..=s.x[1] {
                        let px = x as f32 + 0.5 - s.origin[0];
                        let w0 = e0[0] * px + e0[1] * py + e0[2];
                        let w1 = e1[0] * px + e1[1] * py + e1[2];
                        let w2 = 1.0 - w0 - w1;
                        if w0 < tol || w1 < tol || w2 < tol {
                            continue;
                        }
                        let d = w0 * z[0] + w1 * z[1] + w2 * z[2];
                        let k = row + x;
                        if d > depth[k] {
                            depth[k] = d;
                            hit[k] = (t, [w0, w1]);
                        }
                    }
                }
            }
            for (k, px) in rows.iter_mut().enumerate() {
                let (t, [w0, w1]) = hit[k];
                if t == u32::MAX {
                    *px = opts.background;
                    continue;
                }
                let w2 = 1.0 - w0 - w1;
                let tri = mesh.triangles[t as usize];
                let [ua, ub, uc] = tri.map(|i| mesh.uvs[i as usize]);
                let u = w0 * ua[0] + w1 * ub[0] + w2 * uc[0];
                let v = w0 * ua[1] + w1 * ub[1] + w2 * uc[1];
                // Bilinear lookup, clamped to the atlas.
                let x = (u * aw as f32 - 0.5).clamp(0.0, (aw - 1) as f32);
                let y = (v * ah as f32 - 0.5).clamp(0.0, (ah - 1) as f32);
                let (ix, iy) = (x as usize, y as usize);
                let (jx, jy) = ((ix + 1).min(aw - 1), (iy + 1).min(ah - 1));
                let (fx, fy) = (x - ix as f32, y - iy as f32);
                let (p00, p10, p01, p11) =
                    (texel(ix, iy), texel(jx, iy), texel(ix, jy), texel(jx, jy));
                let shade = if ambient.is_some() {
                    let [sa, sb, sc] = tri.map(|i| verts[i as usize].1);
                    w0 * sa + w1 * sb + w2 * sc
                } else {
                    1.0
                };
                *px = std::array::from_fn(|k| {
                    ((p00[k] * (1.0 - fx) + p10[k] * fx) * (1.0 - fy)
                        + (p01[k] * (1.0 - fx) + p11[k] * fx) * fy)
                        * shade
                });
            }
        });
    let (w, h) = (opts.width as usize, opts.height as usize);
    let mut out = vec![0f32; w * h * 3];
    let norm = 1.0 / (s * s) as f32;
    out.par_chunks_mut(w * 3).enumerate().for_each(|(y, row)| {
        for x in 0..w {
            let mut acc = [0f32; 3];
            for dy in 0..s {
                for dx in 0..s {
                    let p = samples[(y * s + dy) * sw + x * s + dx];
                    for k in 0..3 {
                        acc[k] += p[k];
                    }
                }
            }
            for k in 0..3 {
                row[3 * x + k] = acc[k] * norm;
            }
        }
    });
    Image::from_vec(w, h, 3, out).map_err(|e| MeshError::Invalid(e.to_string()))
}

/// The front view, unlit, of exactly the painting's rectangle at `width × height` pixels:
/// what a viewer shows of the textured relief seen straight on (item 5 of the texturing issue:
/// it should be the painting).
///
/// # Errors
/// As [`render`].
pub fn render_front(mesh: &Mesh, width: u32, height: u32) -> Result<Image, MeshError> {
    render(
        mesh,
        &View::default(),
        &RenderOptions {
            width,
            height,
            window: front_window(mesh),
            shading: Shading::Unlit,
            background: [1.0, 0.0, 0.0],
            supersample: 1,
        },
    )
}

/// PSNR in dB between two RGB images of one size, on their sRGB-encoded values in `[0, 1]`
/// (as the PNGs a user compares hold them); `f64::INFINITY` when equal.
///
/// # Panics
/// When the images differ in size or are not RGB.
#[must_use]
pub fn psnr_srgb(a: &Image, b: &Image) -> f64 {
    use relievo_nodes_image::srgb::oetf;
    assert_eq!(
        (a.width(), a.height(), a.channels()),
        (b.width(), b.height(), b.channels()),
        "images differ in size"
    );
    assert_eq!(a.channels(), 3, "RGB images");
    let enc = |v: f32| f64::from(oetf(v.clamp(0.0, 1.0)));
    let mse = a
        .as_slice()
        .iter()
        .zip(b.as_slice())
        .map(|(&x, &y)| (enc(x) - enc(y)).powi(2))
        .sum::<f64>()
        / a.as_slice().len().max(1) as f64;
    if mse == 0.0 {
        f64::INFINITY
    } else {
        -10.0 * mse.log10()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::tests::{build, discs};

    #[test]
    fn front_view_is_the_painting_and_views_are_deterministic() {
        let (relief, set) = discs(40);
        let mesh = build(&relief, &set, 1);
        let front = render_front(&mesh, 40, 40).unwrap();
        // Pixel centres are texel centres: the painting itself, up to float rounding.
        let p = psnr_srgb(&front, &set.painting);
        assert!(p > 60.0, "{p} dB");
        // An angled, lit view hits the relief and shows the background around it.
        let view = View {
            yaw_deg: 30.0,
            pitch_deg: 20.0,
        };
        let opts = RenderOptions {
            width: 64,
            height: 64,
            window: fit_window(&mesh, &view, 0.1),
            shading: Shading::Lit { ambient: 0.2 },
            background: [0.0, 0.0, 1.0],
            supersample: 2,
        };
        let a = render(&mesh, &view, &opts).unwrap();
        let px: Vec<&[f32]> = a.as_slice().chunks(3).collect();
        assert!(px.iter().any(|p| p == &[0.0, 0.0, 1.0]));
        assert!(px.iter().filter(|p| p[2] != 1.0).count() > 64 * 64 / 3);
        assert_eq!(render(&mesh, &view, &opts).unwrap(), a);
        let bad = RenderOptions {
            supersample: 0,
            ..opts
        };
        assert!(render(&mesh, &view, &bad).is_err());
    }
}
