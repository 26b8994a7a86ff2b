//! A shaded preview of a relief: a contact sheet of three orthographic views, rotated about the
//! vertical axis by `−angle`, 0 and `+angle` (thesis Fig. 6.2d shows a 30° view).
//!
//! Colours are the strokes' RGBA composited in paint order over a neutral grey (the extracted
//! strokes are the texture, thesis 6.2), shaded by Lambert's law with a little ambient light:
//! `shade = ambient + (1 − ambient) · max(0, n · l)`, with the normal `n` from central
//! differences of the heights and the light `l` fixed in view space (from the upper left,
//! in front), so every view is lit the same way.
//!
//! A rotation about the vertical axis keeps every painting row in one image row, so each row
//! is rendered as a 1-D polyline (the row's height profile, rotated) with a depth buffer:
//! exact orthographic hidden-surface removal at `O(pixels)` per view, CPU only, deterministic.
//! The relief is first resampled bilinearly so that its longer side is `size` pixels.

use crate::MeshError;
use crate::mesh::check_inputs;
use relievo_nodes_image::srgb::eotf;
use relievo_types::{Image, Relief, StrokeSet};

/// Options of [`render_preview`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PreviewOptions {
    /// Longer side of each view in pixels.
    pub size: u32,
    /// Rotation of the side views about the vertical axis, degrees (0–80).
    pub angle_deg: f32,
    /// Ambient light fraction in `[0, 1]`.
    pub ambient: f32,
    /// Gap between the views, pixels.
    pub gap: u32,
}

impl Default for PreviewOptions {
    fn default() -> Self {
        PreviewOptions {
            size: 512,
            angle_deg: 35.0,
            ambient: 0.15,
            gap: 4,
        }
    }
}

/// Linear grey the strokes are composited over.
const PLATE_GREY: f32 = 0.6;
/// Linear grey behind the relief.
const CANVAS_GREY: f32 = 0.08;

/// Renders the three views side by side (left view, front, right view) as a linear RGB image.
///
/// # Errors
/// [`MeshError::Invalid`] for malformed or mismatched inputs or options out of range.
pub fn render_preview(
    relief: &Relief,
    strokes: &StrokeSet,
    opts: &PreviewOptions,
) -> Result<Image, MeshError> {
    check_inputs(relief, strokes)?;
    if !(1..=8192).contains(&opts.size) {
        return Err(MeshError::Invalid(format!(
            "size must be 1–8192, got {}",
            opts.size
        )));
    }
    if !(0.0..=80.0).contains(&opts.angle_deg) || !(0.0..=1.0).contains(&opts.ambient) {
        return Err(MeshError::Invalid(
            "angle_deg must be in [0, 80] and ambient in [0, 1]".into(),
        ));
    }
    if opts.gap > 1024 {
        return Err(MeshError::Invalid("gap must be at most 1024".into()));
    }
    let (w, h) = (relief.width as usize, relief.height as usize);
    // Stroke colours composited in paint order over the plate.
    let mut col = vec![[PLATE_GREY; 3]; w * h];
    for s in &strokes.strokes {
        let rgb = s.color.map(|c| eotf(f32::from(c) / 255.0));
        let [x0, y0, x1, y1] = s.bbox.map(|v| v as usize);
        for y in y0..y1 {
            for x in x0..x1 {
                let a = s.alpha[(y - y0) * (x1 - x0) + (x - x0)];
                let c = &mut col[y * w + x];
                for k in 0..3 {
                    c[k] += (rgb[k] - c[k]) * a;
                }
            }
        }
    }
    // Resample to the view resolution.
    let scale = opts.size as f32 / w.max(h) as f32;
    let wo = ((w as f32 * scale).round() as usize).max(1);
    let ho = ((h as f32 * scale).round() as usize).max(1);
    let (sx, sy) = (w as f32 / wo as f32, h as f32 / ho as f32);
    let zpx = scale / relief.mm_per_px; // output pixels per millimetre
    let mut z = vec![0.0f32; wo * ho];
    let mut c = vec![[0.0f32; 3]; wo * ho];
    let lerp_idx = |t: f32, n: usize| {
        let t = t.clamp(0.0, (n - 1) as f32);
        let i = (t.floor() as usize).min(n.saturating_sub(2));
        (i, (i + 1).min(n - 1), t - i as f32)
    };
    for j in 0..ho {
        let (y0, y1, fy) = lerp_idx((j as f32 + 0.5) * sy - 0.5, h);
        for i in 0..wo {
            let (x0, x1, fx) = lerp_idx((i as f32 + 0.5) * sx - 0.5, w);
            let wts = [
                (y0 * w + x0, (1.0 - fx) * (1.0 - fy)),
                (y0 * w + x1, fx * (1.0 - fy)),
                (y1 * w + x0, (1.0 - fx) * fy),
                (y1 * w + x1, fx * fy),
            ];
            let (mut zz, mut cc) = (0.0f32, [0.0f32; 3]);
            for (k, wt) in wts {
                zz += relief.z_mm[k] * wt;
                for (ch, v) in cc.iter_mut().zip(col[k]) {
                    *ch += v * wt;
                }
            }
            z[j * wo + i] = zz * zpx;
            c[j * wo + i] = cc;
        }
    }
    // Object-space normals (x right, y up, z out).
    let mut nrm = vec![[0.0f32, 0.0, 1.0]; wo * ho];
    for j in 0..ho {
        for i in 0..wo {
            let (il, ir) = (i.saturating_sub(1), (i + 1).min(wo - 1));
            let (ju, jd) = (j.saturating_sub(1), (j + 1).min(ho - 1));
            let dzdx = if ir > il {
                (z[j * wo + ir] - z[j * wo + il]) / (ir - il) as f32
            } else {
                0.0
            };
            let dzdrow = if jd > ju {
                (z[jd * wo + i] - z[ju * wo + i]) / (jd - ju) as f32
            } else {
                0.0
            };
            let n = [-dzdx, dzdrow, 1.0];
            let l = (n[0] * n[0] + n[1] * n[1] + 1.0).sqrt();
            nrm[j * wo + i] = n.map(|v| v / l);
        }
    }
    let zmax = z.iter().copied().fold(0.0f32, f32::max);
    let a = opts.angle_deg.to_radians();
    let wc = ((wo as f32 + zmax * a.sin()).ceil() as usize).saturating_add(2);
    if wc > 16 * 8192 {
        return Err(MeshError::Invalid(format!(
            "relief too high to preview ({zmax} px of height at {} px)",
            opts.size
        )));
    }
    let gap = opts.gap as usize;
    let sheet_w = 3 * wc + 2 * gap;
    let mut out = vec![CANVAS_GREY; sheet_w * ho * 3];
    let light = {
        let l = [-0.45f32, 0.55, 1.0];
        let n = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt();
        l.map(|v| v / n)
    };
    let mut zbuf = vec![f32::NEG_INFINITY; wc];
    let mut row_col = vec![[0.0f32; 3]; wc];
    let mut pts: Vec<(f32, f32, [f32; 3])> = Vec::with_capacity(wo + 2);
    for (v, theta) in [-a, 0.0, a].into_iter().enumerate() {
        let (sn, cs) = theta.sin_cos();
        let off = v * (wc + gap);
        for j in 0..ho {
            pts.clear();
            let point = |x: f32, i: usize| {
                let k = j * wo + i;
                let (zz, n) = (z[k], nrm[k]);
                let nx = n[0] * cs + n[2] * sn;
                let nz = -n[0] * sn + n[2] * cs;
                let lam = (nx * light[0] + n[1] * light[1] + nz * light[2]).max(0.0);
                let shade = opts.ambient + (1.0 - opts.ambient) * lam;
                (
                    x * cs + zz * sn,
                    -x * sn + zz * cs,
                    c[k].map(|ch| ch * shade),
                )
            };
            let half = wo as f32 / 2.0;
            pts.push(point(-half, 0));
            for i in 0..wo {
                pts.push(point(i as f32 + 0.5 - half, i));
            }
            pts.push(point(half, wo - 1));
            zbuf.fill(f32::NEG_INFINITY);
            for seg in pts.windows(2) {
                let (mut p, mut q) = (seg[0], seg[1]);
                if p.0 > q.0 {
                    std::mem::swap(&mut p, &mut q);
                }
                let dx = q.0 - p.0;
                if dx <= 0.0 {
                    continue;
                }
                // Columns whose centre X = col + 0.5 − wc/2 lies in [p.x, q.x).
                let first = (p.0 + wc as f32 / 2.0 - 0.5).ceil().max(0.0) as usize;
                let last = ((q.0 + wc as f32 / 2.0 - 0.5).ceil().max(0.0) as usize).min(wc);
                for cidx in first..last {
                    let x = cidx as f32 + 0.5 - wc as f32 / 2.0;
                    let t = (x - p.0) / dx;
                    let d = p.1 + (q.1 - p.1) * t;
                    if d > zbuf[cidx] {
                        zbuf[cidx] = d;
                        row_col[cidx] = std::array::from_fn(|k| p.2[k] + (q.2[k] - p.2[k]) * t);
                    }
                }
            }
            let row = &mut out[(j * sheet_w + off) * 3..(j * sheet_w + off + wc) * 3];
            for (cidx, px) in row.chunks_exact_mut(3).enumerate() {
                if zbuf[cidx] > f32::NEG_INFINITY {
                    px.copy_from_slice(&row_col[cidx]);
                }
            }
        }
    }
    Image::from_vec(sheet_w, ho, 3, out).map_err(|e| MeshError::Invalid(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::tests::discs;

    #[test]
    fn sizes_flat_uniform_and_deterministic() {
        let (relief, set) = discs(40);
        let opts = PreviewOptions {
            size: 80,
            ..Default::default()
        };
        let img = render_preview(&relief, &set, &opts).unwrap();
        assert_eq!(img.height(), 80);
        let zmax = relief.max_z() / relief.mm_per_px * 2.0;
        let wc = (80.0 + zmax * 35f32.to_radians().sin()).ceil() as usize + 2;
        assert_eq!(img.width(), 3 * wc + 8);
        assert_eq!(render_preview(&relief, &set, &opts).unwrap(), img);
        // The domes are lit unevenly.
        let s = img.as_slice();
        assert!(s.iter().any(|&v| v > 0.3) && s.iter().any(|&v| v < 0.2));

        // A flat relief without strokes: every view uniform over its middle.
        let flat = Relief {
            z_mm: vec![0.0; relief.z_mm.len()],
            labels: vec![0; relief.labels.len()],
            ..relief.clone()
        };
        let empty = StrokeSet {
            strokes: vec![],
            labels: vec![0; set.labels.len()],
            ..set.clone()
        };
        let img = render_preview(&flat, &empty, &opts).unwrap();
        let wc = 82;
        assert_eq!(img.width(), 3 * wc + 8);
        for v in 0..3 {
            let mut vals = Vec::new();
            for j in 0..80 {
                for i in wc / 4..3 * wc / 4 {
                    let k = (j * img.width() + v * (wc + 4) + i) * 3;
                    vals.push([s_at(&img, k), s_at(&img, k + 1), s_at(&img, k + 2)]);
                }
            }
            assert!(vals.iter().all(|p| p == &vals[0]), "view {v} not uniform");
            assert!(vals[0][0] > CANVAS_GREY);
        }
        assert!(render_preview(&flat, &empty, &PreviewOptions { size: 0, ..opts }).is_err());
        let tall = Relief {
            z_mm: vec![1e30; flat.z_mm.len()],
            ..flat.clone()
        };
        assert!(render_preview(&tall, &empty, &opts).is_err());
    }

    fn s_at(img: &Image, k: usize) -> f32 {
        img.as_slice()[k]
    }

    #[test]
    fn timing_512() {
        let (relief, set) = discs(512);
        let t = std::time::Instant::now();
        let img = render_preview(&relief, &set, &PreviewOptions::default()).unwrap();
        eprintln!(
            "render.preview 512 px: {:?} ({}x{})",
            t.elapsed(),
            img.width(),
            img.height()
        );
        let t = std::time::Instant::now();
        let m = crate::build_mesh(&relief, &set, &crate::BuildOptions::default()).unwrap();
        let t_mesh = t.elapsed();
        let t = std::time::Instant::now();
        let obj = crate::obj::write_obj(&m, "r").unwrap();
        let t_obj = t.elapsed();
        let t = std::time::Instant::now();
        let glb = crate::glb::write_glb(&m).unwrap();
        let t_glb = t.elapsed();
        let t = std::time::Instant::now();
        let stl = crate::stl::write_stl(&relief, 2.0).unwrap();
        let t_stl = t.elapsed();
        eprintln!(
            "512 px: mesh.build {t_mesh:?} ({} tris), obj {t_obj:?} ({} B), glb {t_glb:?} ({} B), stl {t_stl:?} ({} B)",
            m.triangles.len(),
            obj.obj.len(),
            glb.len(),
            stl.len()
        );
    }
}
