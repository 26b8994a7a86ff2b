//! The exported GLB against the Khronos glTF validator (npm `gltf-validator`), where `node` and
//! the validator module are installed; skipped with a message otherwise (never fetched here).
//!
//! The module is looked up at `$RELIEVO_GLTF_VALIDATOR` (the module folder), then
//! `$HOME/.relievo-npm/node_modules/gltf-validator` (where `.ci/run` installs it best-effort),
//! then wherever `node` itself resolves `gltf-validator` (a global install on `NODE_PATH`).
//! `node` is `$RELIEVO_NODE` or `node` on `PATH`.

use crate::glb::write_glb;
use crate::mesh::tests::{build, discs};
use std::path::{Path, PathBuf};
use std::process::Command;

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
    let (relief, set) = discs(40);
    for step in [1, 3] {
        let mesh = build(&relief, &set, step);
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
