//! Animating strokes (thesis §7.3): keyframed rigid motions of the selected strokes' relief
//! pieces, exported as glTF 2.0 with one node per stroke and TRS animation channels, and
//! rendered as frames by relievo's renderer.
//!
//! Each animated stroke `i` has, at time `t`, a turn `θᵢ(t)` about the axis through its pivot
//! `cᵢ` (on the plate, `z = 0`) perpendicular to the painting, a translation `dᵢ(t)` (mm) and a
//! height scale `sᵢ(t)`; a vertex `p` of its piece goes to `cᵢ + dᵢ + R(θᵢ) · diag(1, 1, sᵢ) ·
//! (p − cᵢ)`. In the glTF file that is a parent node `stroke_<id>_motion` (translation
//! `cᵢ + dᵢ`, rotation `R(θᵢ)`, scale `(1, 1, sᵢ)`, animated) over the mesh's own node
//! `stroke_<id>`, translated by `−cᵢ`. Motions of one stroke add (turns and translations) or
//! multiply (scales).

use crate::EditError;
use relievo_nodes_mesh::Mesh;
use relievo_nodes_mesh::glb::write_glb_extended;
use relievo_nodes_mesh::render::{RenderOptions, Shading, View, fit_window, render};
use relievo_types::{Image, StrokeSet};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use serde_json::json;
use std::f32::consts::TAU;

/// One motion of the selected strokes over the animation's period `T`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub enum Motion {
    /// Turn about the pivot by up to `degrees` (counter-clockwise seen from the front) and back:
    /// `θ(t) = degrees · (1 − cos 2πt/T) / 2` (the rooster's head and tail of Fig. 7.3).
    Rotate {
        /// The largest turn, degrees (−180–180).
        degrees: f32,
    },
    /// Move by up to `mm` and back: `d(t) = mm · (1 − cos 2πt/T) / 2`.
    Translate {
        /// The largest displacement `(x right, y up, z out)`, millimetres.
        mm: [f32; 3],
    },
    /// Sway about the pivot, the k-th selected stroke (paint order) `k · phase_deg` out of
    /// phase: `θ(t) = degrees · (sin(2πt/T + φₖ) − sin φₖ)`, so every stroke starts at rest.
    Sway {
        /// Amplitude, degrees (−90–90).
        degrees: f32,
        /// Phase step between consecutive selected strokes, degrees.
        phase_deg: f32,
    },
    /// "Paint it": the selected strokes rise from the plate in paint order, the k-th of `n`
    /// during `[0.75 k/n, 0.75 k/n + 0.25]·T` (height scale from 0.001 to 1, smoothstep), and
    /// stay. Frame 0 is the flat plate, the last the relief.
    PaintIt,
}

/// Where a stroke turns about.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
pub enum Pivot {
    /// Its attachment point: of the two ends of the stroke's principal axis (the medial axis
    /// of an elongated stroke), the one nearer to where the strokes beneath it overlap it
    /// (alpha-weighted); the lower end in the picture when nothing lies beneath.
    #[default]
    Attachment,
    /// The centroid of its hard mask.
    Centroid,
    /// This painting pixel `(x, y)` for every selected stroke.
    Pixel([f32; 2]),
}

/// One motion and the strokes (indices into the set) it moves.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionSpec {
    /// Indices into `StrokeSet::strokes`.
    pub strokes: Vec<usize>,
    /// What they do.
    pub motion: Motion,
    /// Where they turn about.
    pub pivot: Pivot,
}

/// Timing of an animation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timing {
    /// Period `T`, seconds (> 0).
    pub seconds: f32,
    /// Keyframes per second in the glTF file (1–120).
    pub fps: f32,
}

/// The pose of one stroke at one time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Turn about the pivot, radians.
    pub theta: f32,
    /// Translation, mm.
    pub d: [f32; 3],
    /// Height scale.
    pub s: f32,
}

impl Pose {
    const REST: Pose = Pose {
        theta: 0.0,
        d: [0.0; 3],
        s: 1.0,
    };
    fn is_rest(&self) -> bool {
        *self == Pose::REST
    }
}

/// One animated stroke: its id, pivot (mm, `z = 0`) and its motions.
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    /// The stroke id (its mesh group is `stroke_<id>`).
    pub id: u32,
    /// The pivot, mesh millimetres.
    pub pivot: [f32; 3],
    /// `(motion, rank among its motion's strokes, count of them)`.
    motions: Vec<(Motion, usize, usize)>,
}

impl Track {
    /// The stroke's pose at time `t` of period `period`.
    #[must_use]
    pub fn pose(&self, t: f32, period: f32) -> Pose {
        let mut p = Pose::REST;
        let u = t / period;
        for (m, k, n) in &self.motions {
            match m {
                Motion::Rotate { degrees } => {
                    p.theta += degrees.to_radians() * (1.0 - (TAU * u).cos()) / 2.0;
                }
                Motion::Translate { mm } => {
                    let f = (1.0 - (TAU * u).cos()) / 2.0;
                    for (d, m) in p.d.iter_mut().zip(mm) {
                        *d += m * f;
                    }
                }
                Motion::Sway { degrees, phase_deg } => {
                    let phi = (*k as f32 * phase_deg).to_radians();
                    p.theta += degrees.to_radians() * ((TAU * u + phi).sin() - phi.sin());
                }
                Motion::PaintIt => {
                    let start = 0.75 * *k as f32 / *n as f32;
                    let x = ((u - start) / 0.25).clamp(0.0, 1.0);
                    p.s *= (x * x * (3.0 - 2.0 * x)).max(1e-3);
                }
            }
        }
        p
    }
}

/// An animation ready to export and render.
#[derive(Clone, Debug, PartialEq)]
pub struct Animation {
    /// The animated strokes, in paint order.
    pub tracks: Vec<Track>,
    /// Its timing.
    pub timing: Timing,
}

/// The hard mask of stroke `i` (its labelled pixels; else alpha > 0.5; else alpha > 0).
fn mask_pixels(set: &StrokeSet, i: usize) -> Vec<[f32; 2]> {
    let s = &set.strokes[i];
    let [x0, y0, x1, y1] = s.bbox;
    let w = set.width as usize;
    let pick = |f: &dyn Fn(u32, u32) -> bool| -> Vec<[f32; 2]> {
        let mut v = Vec::new();
        for y in y0..y1 {
            for x in x0..x1 {
                if f(x, y) {
                    v.push([x as f32 + 0.5, y as f32 + 0.5]);
                }
            }
        }
        v
    };
    let labelled = pick(&|x, y| set.labels[y as usize * w + x as usize] == s.id);
    if !labelled.is_empty() {
        return labelled;
    }
    let solid = pick(&|x, y| s.alpha_at(x, y) > 0.5);
    if !solid.is_empty() {
        return solid;
    }
    pick(&|x, y| s.alpha_at(x, y) > 0.0)
}

/// The attachment point of stroke `i`, painting pixels (see [`Pivot::Attachment`]).
#[must_use]
pub fn attachment_point(set: &StrokeSet, i: usize) -> [f32; 2] {
    let px = mask_pixels(set, i);
    let n = px.len().max(1) as f32;
    let m = px
        .iter()
        .fold([0.0f32; 2], |a, p| [a[0] + p[0] / n, a[1] + p[1] / n]);
    let (mut sxx, mut sxy, mut syy) = (0.0f32, 0.0f32, 0.0f32);
    for p in &px {
        let (dx, dy) = (p[0] - m[0], p[1] - m[1]);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    // Principal direction of the 2×2 covariance.
    let ang = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let e = [ang.cos(), ang.sin()];
    let t: Vec<f32> = px
        .iter()
        .map(|p| (p[0] - m[0]) * e[0] + (p[1] - m[1]) * e[1])
        .collect();
    let (lo, hi) = t
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() || hi - lo < 1e-6 {
        return m;
    }
    let band = 0.1 * (hi - lo);
    let end = |near: &dyn Fn(f32) -> bool| -> [f32; 2] {
        let sel: Vec<&[f32; 2]> = px
            .iter()
            .zip(&t)
            .filter(|(_, v)| near(**v))
            .map(|(p, _)| p)
            .collect();
        let k = sel.len().max(1) as f32;
        sel.iter()
            .fold([0.0; 2], |a, p| [a[0] + p[0] / k, a[1] + p[1] / k])
    };
    let ends = [end(&|v| v <= lo + band), end(&|v| v >= hi - band)];
    // Where the strokes beneath (earlier in paint order) overlap this one.
    let (mut b, mut bw) = ([0.0f32; 2], 0.0f32);
    for p in &px {
        let (x, y) = (p[0] as u32, p[1] as u32);
        let a: f32 = set.strokes[..i].iter().map(|s| s.alpha_at(x, y)).sum();
        b[0] += a * p[0];
        b[1] += a * p[1];
        bw += a;
    }
    let d2 = |e: &[f32; 2], q: [f32; 2]| (e[0] - q[0]).powi(2) + (e[1] - q[1]).powi(2);
    if bw > 0.0 {
        let c = [b[0] / bw, b[1] / bw];
        if d2(&ends[0], c) <= d2(&ends[1], c) {
            ends[0]
        } else {
            ends[1]
        }
    } else if ends[0][1] >= ends[1][1] {
        ends[0]
    } else {
        ends[1]
    }
}

/// Painting pixel → mesh millimetres (the mesh's frame spans the painting).
fn to_mm(mesh: &Mesh, set: &StrokeSet, p: [f32; 2]) -> [f32; 3] {
    let f = mesh.frame();
    [
        f[0] + p[0] / set.width as f32 * (f[2] - f[0]),
        f[3] - p[1] / set.height as f32 * (f[3] - f[1]),
        0.0,
    ]
}

/// Plans the animation: one track per stroke that any motion moves and that has a piece in
/// the mesh (strokes without one, such as a stroke wholly hidden under others, are skipped).
///
/// # Errors
/// [`EditError::Invalid`] for no motions, a timing out of range, an index past the strokes, a
/// mesh that was not built from `set` (a group names a stroke not in the set), or when no
/// selected stroke has a piece in the mesh.
pub fn plan(
    mesh: &Mesh,
    set: &StrokeSet,
    motions: &[MotionSpec],
    timing: Timing,
) -> Result<Animation, EditError> {
    if motions.is_empty() {
        return Err(EditError::Invalid("no motions".into()));
    }
    let seconds_ok = timing.seconds.is_finite() && timing.seconds > 0.0 && timing.seconds <= 600.0;
    if !seconds_ok || !(1.0..=120.0).contains(&timing.fps) {
        return Err(EditError::Invalid(format!(
            "seconds must be in (0, 600] and fps in [1, 120], got {} and {}",
            timing.seconds, timing.fps
        )));
    }
    if let Some(g) = mesh
        .groups
        .iter()
        .find(|g| g.stroke_id != 0 && !set.strokes.iter().any(|s| s.id == g.stroke_id))
    {
        return Err(EditError::Invalid(format!(
            "the mesh has a piece for stroke {}, which is not in the stroke set: build the mesh \
             from these strokes",
            g.stroke_id
        )));
    }
    let has_piece = |id: u32| {
        mesh.groups
            .iter()
            .any(|g| g.stroke_id == id && g.triangle_count > 0)
    };
    let mut tracks: Vec<(usize, Track)> = Vec::new();
    for m in motions {
        let n = m.strokes.len();
        for (k, &i) in m.strokes.iter().enumerate() {
            let Some(s) = set.strokes.get(i) else {
                return Err(EditError::Invalid(format!(
                    "stroke index {i} is past the set's {} strokes",
                    set.strokes.len()
                )));
            };
            if !has_piece(s.id) {
                continue;
            }
            let pos = match tracks.iter().position(|(j, _)| *j == i) {
                Some(p) => p,
                None => {
                    let px = match m.pivot {
                        Pivot::Attachment => attachment_point(set, i),
                        Pivot::Centroid => {
                            let v = mask_pixels(set, i);
                            let c = v.len().max(1) as f32;
                            v.iter()
                                .fold([0.0; 2], |a, p| [a[0] + p[0] / c, a[1] + p[1] / c])
                        }
                        Pivot::Pixel(p) => p,
                    };
                    tracks.push((
                        i,
                        Track {
                            id: s.id,
                            pivot: to_mm(mesh, set, px),
                            motions: Vec::new(),
                        },
                    ));
                    tracks.len() - 1
                }
            };
            tracks[pos].1.motions.push((m.motion.clone(), k, n));
        }
    }
    if tracks.is_empty() {
        return Err(EditError::Invalid(
            "none of the selected strokes has a piece in the mesh".into(),
        ));
    }
    tracks.sort_by_key(|(i, _)| *i);
    Ok(Animation {
        tracks: tracks.into_iter().map(|(_, t)| t).collect(),
        timing,
    })
}

/// Unit quaternion `[x, y, z, w]` of a turn by `theta` about `+z`.
fn quat_z(theta: f32) -> [f32; 4] {
    let (s, c) = (theta / 2.0).sin_cos();
    [0.0, 0.0, s, c]
}

/// Applies the poses at time `t` to `mesh`: each animated piece moved rigidly (normals turned
/// and, under a height scale, transformed by its inverse transpose). Pieces at rest are left
/// bit for bit as they are.
#[must_use]
pub fn pose_mesh(mesh: &Mesh, anim: &Animation, t: f32) -> Mesh {
    let mut out = mesh.clone();
    for tr in &anim.tracks {
        let pose = tr.pose(t, anim.timing.seconds);
        if pose.is_rest() {
            continue;
        }
        let (sn, cs) = pose.theta.sin_cos();
        let c = tr.pivot;
        for g in mesh.groups.iter().filter(|g| g.stroke_id == tr.id) {
            let r = g.vertex_start as usize..(g.vertex_start + g.vertex_count) as usize;
            for v in r {
                let p = mesh.positions[v];
                let q = [p[0] - c[0], p[1] - c[1], (p[2] - c[2]) * pose.s];
                out.positions[v] = [
                    c[0] + pose.d[0] + cs * q[0] - sn * q[1],
                    c[1] + pose.d[1] + sn * q[0] + cs * q[1],
                    c[2] + pose.d[2] + q[2],
                ];
                let n = mesh.normals[v];
                let m = [n[0], n[1], n[2] / pose.s];
                let m = [cs * m[0] - sn * m[1], sn * m[0] + cs * m[1], m[2]];
                let len = (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt().max(1e-20);
                out.normals[v] = m.map(|x| x / len);
            }
        }
    }
    out
}

/// The keyframe times: `0, 1/fps, …` up to and including the period.
#[must_use]
pub fn key_times(timing: Timing) -> Vec<f32> {
    let n = (timing.seconds * timing.fps).round().max(1.0) as usize;
    (0..=n)
        .map(|k| timing.seconds * k as f32 / n as f32)
        .collect()
}

/// Writes the relief as GLB ([`relievo_nodes_mesh::glb::write_glb`]'s file) with the
/// animation: each animated stroke's node under a `stroke_<id>_motion` parent (see the module
/// docs), and one animation `strokes` with a rotation, a translation and a scale channel per
/// animated stroke, sampled at [`key_times`], linear interpolation (spherical for rotations).
///
/// # Errors
/// What the exporter returns; [`EditError::Invalid`] when a track has no node in the file.
pub fn write_animated_glb(mesh: &Mesh, anim: &Animation) -> Result<Vec<u8>, EditError> {
    let times = key_times(anim.timing);
    let glb = write_glb_extended(mesh, |doc, bin| {
        let f32s = |v: &[f32]| -> Vec<u8> { v.iter().flat_map(|x| x.to_le_bytes()).collect() };
        let missing = |id: u32| {
            relievo_nodes_mesh::MeshError::Invalid(format!("stroke {id} has no node in the GLB"))
        };
        let mut accessors = doc["accessors"].as_array().cloned().unwrap_or_default();
        let mut nodes = doc["nodes"].as_array().cloned().unwrap_or_default();
        let mut scene: Vec<serde_json::Value> = doc["scenes"][0]["nodes"]
            .as_array()
            .cloned()
            .unwrap_or_default();
        let tv = bin.view(&f32s(&times), None);
        let ta = accessors.len();
        accessors.push(
            json!({"bufferView": tv, "componentType": 5126, "count": times.len(),
            "type": "SCALAR", "min": [times[0]], "max": [times[times.len() - 1]]}),
        );
        let (mut samplers, mut channels) = (Vec::new(), Vec::new());
        for tr in &anim.tracks {
            let name = format!("stroke_{}", tr.id);
            let child = nodes
                .iter()
                .position(|n| n["name"] == name.as_str())
                .ok_or_else(|| missing(tr.id))?;
            let c = tr.pivot.map(|v| v * 0.001);
            nodes[child]["translation"] = json!([-c[0], -c[1], -c[2]]);
            let parent = nodes.len();
            nodes.push(json!({"name": format!("{name}_motion"), "translation": c,
                "children": [child]}));
            for s in scene.iter_mut() {
                if s.as_u64() == Some(child as u64) {
                    *s = json!(parent);
                }
            }
            let poses: Vec<Pose> = times
                .iter()
                .map(|&t| tr.pose(t, anim.timing.seconds))
                .collect();
            let rot: Vec<f32> = poses.iter().flat_map(|p| quat_z(p.theta)).collect();
            let tra: Vec<f32> = poses
                .iter()
                .flat_map(|p| std::array::from_fn::<f32, 3, _>(|k| c[k] + p.d[k] * 0.001))
                .collect();
            let sca: Vec<f32> = poses.iter().flat_map(|p| [1.0, 1.0, p.s]).collect();
            for (path, data, ty) in [
                ("rotation", rot, "VEC4"),
                ("translation", tra, "VEC3"),
                ("scale", sca, "VEC3"),
            ] {
                let v = bin.view(&f32s(&data), None);
                accessors.push(json!({"bufferView": v, "componentType": 5126,
                    "count": times.len(), "type": ty}));
                samplers.push(json!({"input": ta, "output": accessors.len() - 1,
                    "interpolation": "LINEAR"}));
                channels.push(json!({"sampler": samplers.len() - 1,
                    "target": {"node": parent, "path": path}}));
            }
        }
        doc["accessors"] = json!(accessors);
        doc["nodes"] = json!(nodes);
        doc["scenes"][0]["nodes"] = json!(scene);
        doc["animations"] =
            json!([{"name": "strokes", "samplers": samplers, "channels": channels}]);
        doc["asset"]["generator"] = json!("relievo edit.animate");
        Ok(())
    })?;
    Ok(glb)
}

/// How frames are rendered.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameOptions {
    /// Number of frames over one period (2–600).
    pub frames: u32,
    /// Longer side of a frame, pixels (16–2048).
    pub size: u32,
    /// The view.
    pub view: View,
    /// Ambient light fraction in `[0, 1]`.
    pub ambient: f32,
}

/// Renders frame `k` at `t = k·T/frames`, lit, from `opts.view`, all frames in one window (the
/// union of every frame's fit) on the previews' canvas grey; `on_frame` is called after each.
///
/// # Errors
/// [`EditError::Invalid`] for options out of range; the renderer's errors.
pub fn render_frames(
    mesh: &Mesh,
    anim: &Animation,
    opts: &FrameOptions,
    on_frame: &dyn Fn(),
) -> Result<Vec<Image>, EditError> {
    if !(2..=600).contains(&opts.frames)
        || !(16..=2048).contains(&opts.size)
        || !(0.0..=1.0).contains(&opts.ambient)
    {
        return Err(EditError::Invalid(format!(
            "frames must be 2–600, size 16–2048 and ambient 0–1, got {}, {} and {}",
            opts.frames, opts.size, opts.ambient
        )));
    }
    let t = |k: u32| anim.timing.seconds * k as f32 / opts.frames as f32;
    let mut win = [
        f32::INFINITY,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::NEG_INFINITY,
    ];
    for k in 0..opts.frames {
        let f = fit_window(&pose_mesh(mesh, anim, t(k)), &opts.view, 0.03);
        win = [
            win[0].min(f[0]),
            win[1].min(f[1]),
            win[2].max(f[2]),
            win[3].max(f[3]),
        ];
    }
    let px_per_mm = opts.size as f32 / (win[2] - win[0]).max(win[3] - win[1]).max(1e-6);
    let (w, h) = (
        (((win[2] - win[0]) * px_per_mm).round() as u32).clamp(1, 2048),
        (((win[3] - win[1]) * px_per_mm).round() as u32).clamp(1, 2048),
    );
    let ro = RenderOptions {
        width: w,
        height: h,
        window: win,
        shading: Shading::Lit {
            ambient: opts.ambient,
        },
        background: [relievo_nodes_mesh::preview::CANVAS_GREY; 3],
        supersample: 2,
    };
    (0..opts.frames)
        .map(|k| {
            let img = render(&pose_mesh(mesh, anim, t(k)), &opts.view, &ro)?;
            on_frame();
            Ok(img)
        })
        .collect()
}

/// The frames at `0, ¼, ½, ¾` of the period side by side (one row, 4-pixel gaps, canvas
/// grey): the before/after picture of an animation.
///
/// # Panics
/// When `frames` is empty or the frames differ in size.
#[must_use]
pub fn contact_sheet(frames: &[Image]) -> Image {
    let n = frames.len();
    let picks = [0, n / 4, n / 2, 3 * n / 4];
    let (fw, fh) = (frames[0].width(), frames[0].height());
    let gap = 4;
    let w = 4 * fw + 3 * gap;
    let mut data = vec![relievo_nodes_mesh::preview::CANVAS_GREY; w * fh * 3];
    for (j, &k) in picks.iter().enumerate() {
        let v = frames[k].view();
        assert_eq!((frames[k].width(), frames[k].height()), (fw, fh));
        for y in 0..fh {
            for x in 0..fw {
                for c in 0..3 {
                    data[(y * w + j * (fw + gap) + x) * 3 + c] = v[[y, x, c]];
                }
            }
        }
    }
    Image::from_vec(w, fh, 3, data).expect("sizes agree")
}

#[cfg(test)]
mod tests {
    use super::*;
    use relievo_nodes_mesh::{BuildOptions, build_mesh};
    use relievo_types::{Relief, Stroke};

    /// A disc (stroke 1) and a bar (stroke 2) whose left end lies over the disc; heights 1 and
    /// 2 mm, 1 mm per pixel.
    pub(crate) fn fixture() -> (StrokeSet, Mesh) {
        let (w, h) = (32u32, 24u32);
        let disc = |x: u32, y: u32| (x as f32 + 0.5 - 8.0).hypot(y as f32 + 0.5 - 12.0) < 7.0;
        let bar = |x: u32, y: u32| (12..30).contains(&x) && (10..14).contains(&y);
        let mut labels = vec![0u32; (w * h) as usize];
        let mut z = vec![0.0f32; (w * h) as usize];
        let (mut a1, mut a2) = (Vec::new(), Vec::new());
        for y in 0..h {
            for x in 0..w {
                let i = (y * w + x) as usize;
                if disc(x, y) {
                    labels[i] = 1;
                    z[i] = 1.0;
                }
                if bar(x, y) {
                    labels[i] = 2;
                    z[i] = 2.0;
                }
            }
        }
        for y in 0..24 {
            for x in 0..16 {
                a1.push(if disc(x, y) { 1.0 } else { 0.0 });
            }
        }
        for y in 10..14 {
            for x in 12..30 {
                a2.push(if bar(x, y) { 1.0 } else { 0.0 });
            }
        }
        let set = StrokeSet {
            width: w,
            height: h,
            strokes: vec![
                Stroke {
                    id: 1,
                    layer: 1,
                    color: [200, 40, 40],
                    bbox: [0, 0, 16, 24],
                    alpha: a1,
                },
                Stroke {
                    id: 2,
                    layer: 2,
                    color: [40, 40, 200],
                    bbox: [12, 10, 30, 14],
                    alpha: a2,
                },
            ],
            labels: labels.clone(),
            painting: Image::filled(w as usize, h as usize, 3, 0.5),
        };
        set.validate().unwrap();
        let relief = Relief {
            width: w,
            height: h,
            mm_per_px: 1.0,
            z_mm: z,
            labels,
        };
        let mesh = build_mesh(&relief, &set, None, &BuildOptions::default()).unwrap();
        (set, mesh)
    }

    fn spec(strokes: Vec<usize>, motion: Motion) -> MotionSpec {
        MotionSpec {
            strokes,
            motion,
            pivot: Pivot::Attachment,
        }
    }

    const TIMING: Timing = Timing {
        seconds: 2.0,
        fps: 12.0,
    };

    #[test]
    fn the_attachment_point_is_the_end_over_the_stroke_beneath() {
        let (set, mesh) = fixture();
        let p = attachment_point(&set, 1);
        // The bar spans x 12–30; its left end (over the disc) is the attachment.
        assert!(p[0] < 14.5 && (10.0..14.0).contains(&p[1]), "{p:?}");
        let a = plan(&mesh, &set, &[spec(vec![1], Motion::PaintIt)], TIMING).unwrap();
        let f = mesh.frame();
        assert!((a.tracks[0].pivot[0] - (f[0] + p[0])).abs() < 1e-4);
    }

    #[test]
    fn frame_zero_is_the_static_relief() {
        let (set, mesh) = fixture();
        for m in [
            Motion::Rotate { degrees: 30.0 },
            Motion::Translate {
                mm: [1.0, 2.0, 3.0],
            },
            Motion::Sway {
                degrees: 10.0,
                phase_deg: 90.0,
            },
        ] {
            let a = plan(&mesh, &set, &[spec(vec![0, 1], m)], TIMING).unwrap();
            assert_eq!(pose_mesh(&mesh, &a, 0.0), mesh);
            // And the loop closes: the last keyframe is at rest (up to rounding).
            let end = pose_mesh(&mesh, &a, TIMING.seconds);
            for (p, q) in end.positions.iter().zip(&mesh.positions) {
                assert!((0..3).all(|k| (p[k] - q[k]).abs() < 1e-3));
            }
        }
    }

    #[test]
    fn a_rotated_stroke_moves_by_the_rigid_turn_about_its_pivot() {
        let (set, mesh) = fixture();
        let a = plan(
            &mesh,
            &set,
            &[spec(vec![1], Motion::Rotate { degrees: 30.0 })],
            TIMING,
        )
        .unwrap();
        let c = a.tracks[0].pivot;
        // Half the period: the full turn.
        let posed = pose_mesh(&mesh, &a, 1.0);
        let (s, co) = 30f32.to_radians().sin_cos();
        for g in &mesh.groups {
            let r = g.vertex_start as usize..(g.vertex_start + g.vertex_count) as usize;
            for v in r {
                let (p, q) = (mesh.positions[v], posed.positions[v]);
                if g.stroke_id == 2 {
                    let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
                    let want = [c[0] + co * dx - s * dy, c[1] + s * dx + co * dy, p[2]];
                    assert!(
                        (0..3).all(|k| (q[k] - want[k]).abs() < 1e-4),
                        "{q:?} vs {want:?}"
                    );
                    let (n, m) = (mesh.normals[v], posed.normals[v]);
                    assert!((n[2] - m[2]).abs() < 1e-5);
                } else {
                    assert_eq!(p, q, "group {} moved", g.name);
                }
            }
        }
    }

    #[test]
    fn paint_it_raises_the_strokes_in_paint_order() {
        let (set, mesh) = fixture();
        let a = plan(&mesh, &set, &[spec(vec![0, 1], Motion::PaintIt)], TIMING).unwrap();
        let (p1, p2) = (a.tracks[0].pose(0.2, 2.0), a.tracks[1].pose(0.2, 2.0));
        assert!(p1.s > 0.1 && p1.s < 1.0 && p2.s == 1e-3, "{p1:?} {p2:?}");
        assert!(a.tracks[1].pose(1.0, 2.0).s > 0.0);
        assert_eq!(pose_mesh(&mesh, &a, 2.0), mesh);
    }

    fn glb_json(glb: &[u8]) -> serde_json::Value {
        let jl = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
        serde_json::from_slice(&glb[20..20 + jl]).unwrap()
    }

    #[test]
    fn the_glb_holds_one_animation_with_channels_for_every_moved_stroke() {
        let (set, mesh) = fixture();
        let a = plan(
            &mesh,
            &set,
            &[
                spec(vec![1], Motion::Rotate { degrees: 30.0 }),
                spec(
                    vec![0, 1],
                    Motion::Sway {
                        degrees: 5.0,
                        phase_deg: 45.0,
                    },
                ),
            ],
            TIMING,
        )
        .unwrap();
        assert_eq!(a.tracks.len(), 2);
        let glb = write_animated_glb(&mesh, &a).unwrap();
        assert_eq!(write_animated_glb(&mesh, &a).unwrap(), glb);
        let js = glb_json(&glb);
        let anims = js["animations"].as_array().unwrap();
        assert_eq!(anims.len(), 1);
        let ch = anims[0]["channels"].as_array().unwrap();
        assert_eq!(ch.len(), 6);
        let nodes = js["nodes"].as_array().unwrap();
        let scene: Vec<u64> = js["scenes"][0]["nodes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap())
            .collect();
        for id in [1, 2] {
            let parent = nodes
                .iter()
                .position(|n| n["name"] == format!("stroke_{id}_motion").as_str())
                .unwrap();
            assert!(scene.contains(&(parent as u64)));
            let child = nodes[parent]["children"][0].as_u64().unwrap() as usize;
            assert_eq!(nodes[child]["name"], format!("stroke_{id}").as_str());
            assert!(!scene.contains(&(child as u64)));
            let targeted = ch
                .iter()
                .filter(|c| c["target"]["node"].as_u64() == Some(parent as u64))
                .count();
            assert_eq!(targeted, 3);
        }
        // The background plate stays a root node.
        assert!(
            scene
                .iter()
                .any(|&i| nodes[i as usize]["name"] == "background")
        );
        // Times: 0 … 2 s at 12 fps.
        let t = &js["accessors"][anims[0]["samplers"][0]["input"].as_u64().unwrap() as usize];
        assert_eq!(t["count"], 25);
        assert_eq!(t["max"][0].as_f64().unwrap(), 2.0);
    }

    #[test]
    fn frames_render_and_move() {
        let (set, mesh) = fixture();
        let a = plan(
            &mesh,
            &set,
            &[spec(vec![1], Motion::Rotate { degrees: 40.0 })],
            TIMING,
        )
        .unwrap();
        let opts = FrameOptions {
            frames: 4,
            size: 64,
            view: View::default(),
            ambient: 0.3,
        };
        let n = std::cell::Cell::new(0);
        let frames = render_frames(&mesh, &a, &opts, &|| n.set(n.get() + 1)).unwrap();
        assert_eq!((frames.len(), n.get()), (4, 4));
        assert_ne!(frames[0], frames[2]);
        let sheet = contact_sheet(&frames);
        assert_eq!(sheet.width(), 4 * frames[0].width() + 12);
        let bad = FrameOptions { frames: 1, ..opts };
        assert!(render_frames(&mesh, &a, &bad, &|| ()).is_err());
    }

    #[test]
    fn bad_plans_are_errors() {
        let (set, mesh) = fixture();
        assert!(plan(&mesh, &set, &[], TIMING).is_err());
        let m = [spec(vec![5], Motion::PaintIt)];
        assert!(plan(&mesh, &set, &m, TIMING).is_err());
        let m = [spec(vec![0], Motion::PaintIt)];
        let t = Timing {
            seconds: 0.0,
            fps: 12.0,
        };
        assert!(plan(&mesh, &set, &m, t).is_err());
    }
}
