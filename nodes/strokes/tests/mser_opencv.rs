//! `mser` against OpenCV 5.1's `cv2.MSER_create()` (defaults) on the grey of the bench
//! paintings: the region sets must be identical. The reference regions are in
//! `tests/fixtures/mser_<name>.json`, written by `tests/fixtures/make_mser_fixture.py` (see its
//! header for the format and how to regenerate it).

use relievo_nodes_strokes::mser::{MserParams, mser};
use std::collections::BTreeMap;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn fnv1a64(bytes: impl IntoIterator<Item = u8>) -> String {
    let bytes: Vec<u8> = bytes.into_iter().collect();
    let h = relievo_nodes_image::raster::rng::Fnv1a64::new()
        .bytes(&bytes)
        .finish();
    format!("{h:016x}")
}

/// OpenCV 5.1's `COLOR_BGR2GRAY` on 8-bit data: `(9798 R + 19235 G + 3735 B + 2^14) >> 15` on
/// the stored (sRGB-encoded) codes. (OpenCV 4's documented 14-bit `4899/9617/1868` differs from
/// 5.1 on ~0.1 % of pixels; this 15-bit form equals 5.1's output on all 2^24 colours, checked
/// with a full colour cube through `cv2.cvtColor`.)
fn opencv_gray(path: &std::path::Path) -> (Vec<u8>, usize, usize) {
    let img = image::open(path).expect("bench PNG").to_rgb8();
    let (w, h) = (img.width() as usize, img.height() as usize);
    let g = img
        .pixels()
        .map(|p| {
            let [r, g, b] = p.0.map(u32::from);
            ((r * 9798 + g * 19235 + b * 3735 + (1 << 14)) >> 15) as u8
        })
        .collect();
    (g, w, h)
}

type Row = (u64, u64, u64, u64, u64, String);

fn check(name: &str) {
    let fixture = root().join(format!("nodes/strokes/tests/fixtures/mser_{name}.json"));
    let doc: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&fixture).expect("fixture")).expect("JSON");
    let (gray, w, h) = opencv_gray(&root().join(doc["image"].as_str().unwrap()));
    assert_eq!(
        (w as u64, h as u64),
        (
            doc["width"].as_u64().unwrap(),
            doc["height"].as_u64().unwrap()
        )
    );
    assert_eq!(
        fnv1a64(gray.iter().copied()),
        doc["gray_fnv"].as_str().unwrap(),
        "{name}: our grey differs from OpenCV's BGR2GRAY"
    );
    let expected: Vec<Row> = doc["regions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            let n = |i: usize| r[i].as_u64().unwrap();
            (
                n(0),
                n(1),
                n(2),
                n(3),
                n(4),
                r[5].as_str().unwrap().to_owned(),
            )
        })
        .collect();
    let regions = mser(&gray, w, h, &MserParams::default()).unwrap();
    let mut got: Vec<Row> = regions
        .iter()
        .map(|r| {
            let xs = r.pixels.iter().map(|&i| u64::from(i) % w as u64);
            let ys = r.pixels.iter().map(|&i| u64::from(i) / w as u64);
            (
                r.pixels.len() as u64,
                xs.clone().min().unwrap(),
                ys.clone().min().unwrap(),
                xs.max().unwrap(),
                ys.max().unwrap(),
                fnv1a64(r.pixels.iter().flat_map(|i| i.to_le_bytes())),
            )
        })
        .collect();
    got.sort();
    // Multisets: count each row.
    let count = |rows: &[Row]| {
        let mut m = BTreeMap::new();
        for r in rows {
            *m.entry(r.clone()).or_insert(0usize) += 1;
        }
        m
    };
    let (e, g) = (count(&expected), count(&got));
    let missing: Vec<_> = e.keys().filter(|k| !g.contains_key(*k)).collect();
    let extra: Vec<_> = g.keys().filter(|k| !e.contains_key(*k)).collect();
    assert!(
        missing.is_empty() && extra.is_empty() && e == g,
        "{name}: {} OpenCV regions, {} ours; missing {missing:?}; extra {extra:?}",
        expected.len(),
        got.len()
    );
    eprintln!("{name}: {} regions, identical to OpenCV", got.len());
}

#[test]
fn sunflowers_256_matches_opencv() {
    check("sunflowers_256");
}

#[test]
fn starry_night_256_matches_opencv() {
    check("starry_night_256");
}

#[test]
fn sakai_flowers_256_matches_opencv() {
    check("sakai_flowers_256");
}

#[test]
fn paintings_512_match_opencv() {
    for name in ["sunflowers_512", "starry_night_512", "sakai_flowers_512"] {
        check(name);
    }
}
