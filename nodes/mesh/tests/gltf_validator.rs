//! The exported GLB against the Khronos glTF validator (npm `gltf-validator`), where `node` and
//! the validator module are installed; skipped with a message otherwise (never fetched here).
//!
//! The module is looked up at `$RELIEVO_GLTF_VALIDATOR` (the module folder), then
//! `$HOME/.relievo-npm/node_modules/gltf-validator` (where `.ci/run` installs it best-effort),
//! then wherever `node` itself resolves `gltf-validator` (a global install on `NODE_PATH`).
//! `node` is `$RELIEVO_NODE` or `node` on `PATH`.

use relievo_nodes_mesh::{BuildOptions, build_mesh, glb::write_glb};
use relievo_types::{Image, Relief, Stroke, StrokeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Two overlapping dome-shaped strokes on a `n × n` painting, the second drawn over the first.
fn two_strokes(n: u32) -> (Relief, StrokeSet) {
    let f = n as f32;
    let mut labels = vec![0u32; (n * n) as usize];
    let mut z = vec![0.0f32; (n * n) as usize];
    let mut strokes = Vec::new();
    // (centre x, centre y, radius) as fractions of n, and the dome height in mm.
    let discs = [(0.4, 0.45, 0.3, 3.0f32), (0.6, 0.55, 0.25, 4.0)];
    for (k, &(fx, fy, fr, top)) in discs.iter().enumerate() {
        let (cx, cy, r) = (fx * f, fy * f, fr * f);
        let id = k as u32 + 1;
        let (x0, y0) = (
            (cx - r).floor().max(0.0) as u32,
            (cy - r).floor().max(0.0) as u32,
        );
        let (x1, y1) = (
            ((cx + r).ceil() as u32 + 1).min(n),
            ((cy + r).ceil() as u32 + 1).min(n),
        );
        let mut alpha = Vec::new();
        for y in y0..y1 {
            for x in x0..x1 {
                let d = ((x as f32 + 0.5 - cx).powi(2) + (y as f32 + 0.5 - cy).powi(2)).sqrt();
                alpha.push(if d < r { 1.0 - 0.5 * d / r } else { 0.0 });
                if d < r {
                    let i = (y * n + x) as usize;
                    labels[i] = id;
                    z[i] = top * (1.0 - (d / r).powi(2)).sqrt() + k as f32;
                }
            }
        }
        strokes.push(Stroke {
            id,
            layer: id,
            color: [180, 60 + 90 * k as u8, 40],
            bbox: [x0, y0, x1, y1],
            alpha,
        });
    }
    let relief = Relief {
        width: n,
        height: n,
        mm_per_px: 0.5,
        z_mm: z,
        labels: labels.clone(),
    };
    let set = StrokeSet {
        width: n,
        height: n,
        strokes,
        labels,
        painting: Image::filled(n as usize, n as usize, 3, 0.8),
    };
    (relief, set)
}

fn node_binary() -> PathBuf {
    std::env::var_os("RELIEVO_NODE").map_or_else(|| PathBuf::from("node"), PathBuf::from)
}

/// The validator module folder, if one is installed.
fn validator_module(node: &Path) -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("RELIEVO_GLTF_VALIDATOR") {
        return Some(PathBuf::from(p));
    }
    if let Some(home) = std::env::var_os("HOME") {
        let p = Path::new(&home).join(".relievo-npm/node_modules/gltf-validator");
        if p.join("package.json").is_file() {
            return Some(p);
        }
    }
    let out = Command::new(node)
        .args(["-p", "require.resolve('gltf-validator')"])
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    let main = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
    main.parent().map(Path::to_path_buf)
}

#[test]
fn exported_glb_passes_the_khronos_validator() {
    let node = node_binary();
    if Command::new(&node).arg("--version").output().is_err() {
        eprintln!("SKIPPED: `node` not found; set RELIEVO_NODE to run the glTF validator");
        return;
    }
    let Some(module) = validator_module(&node) else {
        eprintln!(
            "SKIPPED: gltf-validator not installed (npm install --prefix \"$HOME/.relievo-npm\" \
             gltf-validator, or set RELIEVO_GLTF_VALIDATOR to its folder)"
        );
        return;
    };
    let (relief, set) = two_strokes(40);
    for step in [1, 3] {
        let mesh = build_mesh(&relief, &set, &BuildOptions { step }).unwrap();
        let glb = write_glb(&mesh).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("relief.glb");
        std::fs::write(&file, &glb).unwrap();
        let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/gltf_validate.js");
        let out = Command::new(&node)
            .arg(&script)
            .arg(&module)
            .arg(&file)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "validator did not run: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        eprintln!(
            "gltf-validator {} (step {step}, {} bytes): {} errors, {} warnings, {} infos, {} hints; {}",
            report["validatorVersion"],
            glb.len(),
            report["numErrors"],
            report["numWarnings"],
            report["numInfos"],
            report["numHints"],
            report["messages"]
        );
        assert_eq!(report["numErrors"], 0, "{report}");
        assert_eq!(report["numWarnings"], 0, "{report}");
    }
}
