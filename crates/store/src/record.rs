//! Key records: what the cache remembers about one node computation.

use std::collections::BTreeMap;

use relievo_value::ContentHash;
use serde::{Deserialize, Serialize};

/// The cached result of one node computation, stored under the node's key hash.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KeyRecord {
    /// Node kind, e.g. `"image.load"`.
    pub kind: String,
    /// Version of the node's implementation that produced the outputs.
    pub node_version: u32,
    /// Output port name → stored value.
    pub outputs: BTreeMap<String, OutputRef>,
    /// Files the node wrote (output files), with their content hashes. Paths are as the node
    /// wrote them relative to the graph file's directory (absolute only when written so), so
    /// the same graph in another folder finds and restores its own copies.
    pub files: Vec<FileRef>,
    /// Folders the node wrote as a whole (each replaced on every write), with their files.
    #[serde(default)]
    pub folders: Vec<FolderRef>,
    /// How long the computation took, in milliseconds. A non-finite value is written as JSON
    /// `null` and read back as NaN.
    #[serde(deserialize_with = "f64_or_null")]
    pub wall_ms: f64,
}

/// A value stream in the object store.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OutputRef {
    /// The value's type name (`relievo_value::Value::TYPE_NAME`).
    pub type_name: String,
    /// The value's encoding version.
    pub type_version: u32,
    /// Hash of the value stream, which is also its object name.
    #[serde(with = "hex_hash")]
    pub hash: ContentHash,
}

/// A file a node wrote, with the blake3 hash of its content.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FileRef {
    /// Where the file was written.
    pub path: String,
    /// blake3 of the file's bytes; if the store holds an object with this hash, it is a copy.
    #[serde(with = "hex_hash")]
    pub hash: ContentHash,
}

/// A folder a node wrote as a whole: exactly these files, nothing else.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FolderRef {
    /// The folder, like [`FileRef::path`].
    pub path: String,
    /// Its files; each `path` is relative to the folder, `/`-separated.
    pub files: Vec<FileRef>,
}

impl KeyRecord {
    /// Every file the record lists, plain files first, then those in folders.
    pub fn written_files(&self) -> impl Iterator<Item = &FileRef> {
        self.files
            .iter()
            .chain(self.folders.iter().flat_map(|d| d.files.iter()))
    }

    /// Every hash this record mentions: outputs first, then files.
    pub fn referenced_hashes(&self) -> impl Iterator<Item = &ContentHash> {
        self.outputs
            .values()
            .map(|o| &o.hash)
            .chain(self.written_files().map(|f| &f.hash))
    }
}

fn f64_or_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// `ContentHash` as a 64-digit lower-case hex string.
mod hex_hash {
    use relievo_value::ContentHash;
    use serde::{Deserialize, Deserializer, Serializer, de::Error as _};

    pub fn serialize<S: Serializer>(h: &ContentHash, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&h.to_hex())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<ContentHash, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(D::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use relievo_value::hash_bytes;

    #[test]
    fn json_round_trip_uses_hex_hashes() {
        let h = hash_bytes(b"x");
        let rec = KeyRecord {
            kind: "image.load".into(),
            node_version: 3,
            outputs: BTreeMap::from([(
                "image".to_string(),
                OutputRef {
                    type_name: "Image".into(),
                    type_version: 1,
                    hash: h,
                },
            )]),
            files: vec![FileRef {
                path: "out/a.png".into(),
                hash: h,
            }],
            folders: vec![FolderRef {
                path: "out/set".into(),
                files: vec![FileRef {
                    path: "a.png".into(),
                    hash: h,
                }],
            }],
            wall_ms: 12.5,
        };
        let json = serde_json::to_string_pretty(&rec).unwrap();
        assert!(json.contains(&format!("\"{}\"", h.to_hex())), "{json}");
        let back: KeyRecord = serde_json::from_str(&json).unwrap();
        assert_eq!(back, rec);
    }

    #[test]
    fn non_finite_wall_time_reads_back_as_nan() {
        let rec = KeyRecord {
            kind: "k".into(),
            node_version: 0,
            outputs: BTreeMap::new(),
            files: vec![],
            folders: vec![],
            wall_ms: f64::INFINITY,
        };
        let json = serde_json::to_string(&rec).unwrap();
        let back: KeyRecord = serde_json::from_str(&json).unwrap();
        assert!(back.wall_ms.is_nan());
    }

    #[test]
    fn bad_hex_is_rejected() {
        let json = r#"{"path":"a","hash":"nothex"}"#;
        assert!(serde_json::from_str::<FileRef>(json).is_err());
    }
}
