//! What the headless-browser tests need: Node, Debian's Chromium and puppeteer-core (installed
//! by `.ci/run` into `~/.relievo-npm`, or `RELIEVO_NPM`).

use std::path::PathBuf;

/// The first `name` on `PATH`.
#[must_use]
pub fn on_path(name: &str) -> Option<PathBuf> {
    std::env::var_os("PATH").and_then(|p| {
        std::env::split_paths(&p)
            .map(|d| d.join(name))
            .find(|f| f.is_file())
    })
}

/// The Chromium binary (Debian's `chromium`, or `chromium-browser` / `google-chrome`).
#[must_use]
pub fn chromium() -> Option<PathBuf> {
    on_path("chromium")
        .or_else(|| on_path("chromium-browser"))
        .or_else(|| on_path("google-chrome"))
}

/// The puppeteer-core package folder under `RELIEVO_NPM` (default `~/.relievo-npm`).
#[must_use]
pub fn puppeteer() -> Option<PathBuf> {
    let prefix = std::env::var_os("RELIEVO_NPM")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".relievo-npm")))?;
    let p = prefix.join("node_modules").join("puppeteer-core");
    p.join("package.json").is_file().then_some(p)
}
