//! The page and its scripts, compiled into the binary so the studio works offline.

/// `(path under /static/, bytes, content type)`.
const FILES: &[(&str, &[u8], &str)] = &[
    ("app.js", include_bytes!("../web/app.js"), "text/javascript"),
    ("style.css", include_bytes!("../web/style.css"), "text/css"),
    (
        "vendor/three/build/three.module.min.js",
        include_bytes!("../web/vendor/three/build/three.module.min.js"),
        "text/javascript",
    ),
    (
        "vendor/three/examples/jsm/loaders/GLTFLoader.js",
        include_bytes!("../web/vendor/three/examples/jsm/loaders/GLTFLoader.js"),
        "text/javascript",
    ),
    (
        "vendor/three/examples/jsm/controls/OrbitControls.js",
        include_bytes!("../web/vendor/three/examples/jsm/controls/OrbitControls.js"),
        "text/javascript",
    ),
    (
        "vendor/three/examples/jsm/utils/BufferGeometryUtils.js",
        include_bytes!("../web/vendor/three/examples/jsm/utils/BufferGeometryUtils.js"),
        "text/javascript",
    ),
    (
        "vendor/three/LICENSE",
        include_bytes!("../web/vendor/three/LICENSE"),
        "text/plain; charset=utf-8",
    ),
];

/// The page; `{{TOKEN}}` is replaced by the session's token.
pub const INDEX: &str = include_str!("../web/index.html");

/// A static file by its path under `/static/`.
pub fn get(path: &str) -> Option<(&'static [u8], &'static str)> {
    FILES
        .iter()
        .find(|(p, _, _)| *p == path)
        .map(|(_, b, t)| (*b, *t))
}
