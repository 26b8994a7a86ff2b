//! The graph nodes of this crate: thin adapters over [`crate::folder`].

use relievo_node::{Io, Node, NodeError, Ports, Registry};
use relievo_types::StrokeSet;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::folder;

/// Registers `strokes.save` and `strokes.load`.
pub fn register(r: &mut Registry) {
    r.add::<Save>().add::<Load>();
}

/// Parameters of `strokes.load`.
#[derive(Clone, Debug, Default, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct FolderParams {
    /// Stroke-set folder, relative to the graph file.
    #[schemars(length(min = 1))]
    pub dir: String,
}

/// Parameters of `strokes.save`.
#[derive(Clone, Debug, Default, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct SaveFolderParams {
    /// Stroke-set folder, relative to the graph file; replaced as a whole on every save.
    #[schemars(length(min = 1), extend("x-relievo-output" = "folder"))]
    pub dir: String,
}

relievo_node::inputs! {
    /// The inputs of `strokes.save`.
    pub struct SaveIn {
        /// the stroke set to save
        strokes: StrokeSet,
    }
}
relievo_node::outputs! {
    /// The outputs of `strokes.load`.
    pub struct LoadOut {
        /// the stroke set
        strokes: StrokeSet,
    }
}

/// `strokes.save`.
pub struct Save;
impl Node for Save {
    const KIND: &'static str = "strokes.save";
    // 2: the folder is written (and recorded in the cache) as a whole.
    const VERSION: u32 = 2;
    const DOC: &'static str = "Saves a stroke set as a folder.\n\
        manifest.json (size, and per stroke: id, layer, sRGB colour, bbox [x0, y0, x1, y1) and \
        hard area), stroke_NNNNN.png (16-bit RGBA crop of each stroke: colour, soft opacity), \
        labels.png (16-bit grey label map, 0 = no stroke), painting.png (16-bit sRGB) and \
        overlay.png (strokes in distinct colours over the painting). The folder is replaced \
        as a whole (written beside it, then renamed into place), so no stroke file of an \
        earlier, larger set stays behind; the node owns the folder.";
    type Params = SaveFolderParams;
    fn ports(p: &mut Ports) {
        SaveIn::declare(p);
    }
    fn run(params: &SaveFolderParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let files = folder::encode_folder(SaveIn::read(io)?.strokes)?;
        io.write_folder(&io.resolve(&params.dir), &files)
    }
}

/// `strokes.load`.
pub struct Load;
impl Node for Load {
    const KIND: &'static str = "strokes.load";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Loads a stroke-set folder written by strokes.save.\n\
        Reads manifest.json, labels.png (8- or 16-bit grey), painting.png (decoded from sRGB \
        to linear light) and the alpha of each listed stroke_NNNNN.png (8- or 16-bit); files \
        not listed are ignored. Inconsistent folders (sizes, ids, areas) are errors naming the \
        file. The cache key covers the manifest, labels and painting, and, when `dir` is an \
        absolute path, every listed stroke file.";
    type Params = FolderParams;
    fn ports(p: &mut Ports) {
        LoadOut::declare(p);
    }
    /// `dir/manifest.json`, `dir/labels.png`, `dir/painting.png`, and — when `dir` is absolute
    /// and its manifest is readable now — `dir/stroke_NNNNN.png` for each listed stroke.
    ///
    /// A relative `dir` is resolved by the engine against the graph file's directory, which
    /// this function does not know, so the stroke files are listed only for absolute paths.
    /// The whole folder: the engine hashes every file in it into the key.
    fn reads(params: &FolderParams) -> Vec<String> {
        if params.dir.is_empty() {
            Vec::new()
        } else {
            vec![params.dir.clone()]
        }
    }
    fn run(params: &FolderParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        LoadOut {
            strokes: folder::load_folder(&io.resolve(&params.dir))?,
        }
        .write(io);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use relievo_node::{AnyValue, NodeEnv, Progress};
    use relievo_types::{Image, Stroke};
    use std::collections::BTreeMap;
    use std::path::{Path, PathBuf};
    use std::sync::Mutex;

    struct Env {
        base: PathBuf,
        written: Mutex<Vec<PathBuf>>,
    }
    impl NodeEnv for Env {
        fn resolve(&self, path: &str) -> PathBuf {
            self.base.join(path)
        }
        fn write_file(&self, path: &Path, bytes: &[u8]) -> std::io::Result<()> {
            std::fs::create_dir_all(path.parent().unwrap())?;
            std::fs::write(path, bytes)?;
            self.written.lock().unwrap().push(path.to_owned());
            Ok(())
        }
        fn progress(&self, _: &str, _: u64) -> Progress {
            Progress::hidden()
        }
    }

    fn tiny() -> StrokeSet {
        StrokeSet {
            width: 4,
            height: 3,
            strokes: vec![Stroke {
                id: 1,
                layer: 0,
                color: [200, 10, 30],
                bbox: [1, 0, 3, 2],
                alpha: [32768, 65535, 16384, 0]
                    .map(|k| (f64::from(k) / 65535.0) as f32)
                    .to_vec(),
            }],
            labels: vec![0, 1, 1, 0, 0, 1, 0, 0, 0, 0, 0, 0],
            painting: Image::filled(4, 3, 3, 0.0),
        }
    }

    #[test]
    fn save_then_load_through_the_nodes() {
        let mut r = Registry::new();
        register(&mut r);
        assert_eq!(r.names(), ["strokes.load", "strokes.save"]);
        let tmp = tempfile::tempdir().unwrap();
        let env = Env {
            base: tmp.path().to_owned(),
            written: Mutex::new(Vec::new()),
        };
        let params = FolderParams {
            dir: "out/set".to_owned(),
        };

        let mut inputs = BTreeMap::new();
        inputs.insert("strokes", AnyValue::new(tiny()));
        let save = r.get("strokes.save").unwrap();
        let mut io = Io::new("save", &inputs, &save.outputs, &env);
        let save_params = SaveFolderParams {
            dir: params.dir.clone(),
        };
        Save::run(&save_params, &mut io).unwrap();
        let written = env.written.lock().unwrap().clone();
        assert_eq!(written.len(), 5);
        assert_eq!(written[4], tmp.path().join("out/set/manifest.json"));

        let none = BTreeMap::new();
        let load = r.get("strokes.load").unwrap();
        let mut io = Io::new("load", &none, &load.outputs, &env);
        Load::run(&params, &mut io).unwrap();
        let out = io.into_outputs();
        assert_eq!(out["strokes"].downcast_ref::<StrokeSet>(), Some(&tiny()));

        // The whole folder is declared; the engine hashes every file in it.
        assert_eq!(Load::reads(&params), ["out/set"]);
    }
}
