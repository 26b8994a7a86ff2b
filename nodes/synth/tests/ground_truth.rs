//! The ground truth of written samples is self-consistent (thesis section 5.1, Algorithm 2):
//! the stroke-set folder, read back with `strokes.load`'s reader, reproduces the canvas, the
//! label map, the edge map and the height map that were written beside it.

use std::path::{Path, PathBuf};

use relievo_nodes_image::io::{ChannelMode, DecodeOptions, load};
use relievo_nodes_image::srgb;
use relievo_nodes_strokeset::folder::load_folder;
use relievo_nodes_synth::{
    CANVAS_FILE, Dataset, EDGES_FILE, HARD_ALPHA, HEIGHT_FILE, PaintParams, SAMPLE_FILE, Scenes,
    StrokeLibrary, paint, sample_dir_name, srgb_to_linear,
};
use relievo_types::{Image, StrokeSet};

const SIZE: usize = 128;
const COUNT: u64 = 3;

/// Writes `COUNT` samples of `SIZE` pixels (bundled scenes, standard library, augmentation
/// on) and returns the folder (kept alive by the guard) and the sample folders.
fn samples(seed: u64) -> (tempfile::TempDir, Vec<PathBuf>) {
    let scenes = Scenes::bundled();
    let d = Dataset::new(
        seed,
        SIZE,
        PaintParams::default(),
        StrokeLibrary::standard(),
        &scenes,
    )
    .unwrap();
    let out = tempfile::tempdir().unwrap();
    let s = d.write_range(out.path(), 0..COUNT, &|_, _| {}).unwrap();
    assert_eq!(s.written, COUNT as usize);
    let dirs = (0..COUNT)
        .map(|i| out.path().join(sample_dir_name(i)))
        .collect();
    (out, dirs)
}

fn data_map(path: &Path) -> Image {
    load(
        path,
        &DecodeOptions {
            linearize: false,
            channels: ChannelMode::Keep,
            ..DecodeOptions::default()
        },
    )
    .unwrap()
}

/// Label a pixel must have by the alpha maps: the last stroke with alpha > 0.5 there.
fn labels_from_alphas(set: &StrokeSet) -> Vec<u32> {
    let w = set.width as usize;
    let mut l = vec![0u32; w * set.height as usize];
    for s in &set.strokes {
        let [x0, y0, x1, y1] = s.bbox;
        for y in y0..y1 {
            for x in x0..x1 {
                if s.alpha_at(x, y) > HARD_ALPHA {
                    l[y as usize * w + x as usize] = s.id;
                }
            }
        }
    }
    l
}

#[test]
fn compositing_the_true_strokes_reproduces_the_canvas() {
    let (_g, dirs) = samples(11);
    for dir in dirs {
        let set = load_folder(&dir).unwrap();
        assert!(set.strokes.len() > 20, "{}", dir.display());
        let (w, h) = (set.width as usize, set.height as usize);
        let mut c = vec![1.0f32; w * h * 3];
        for s in &set.strokes {
            let col = s.color.map(srgb_to_linear);
            let [x0, y0, x1, y1] = s.bbox;
            for y in y0..y1 {
                for x in x0..x1 {
                    let a = s.alpha_at(x, y);
                    let i = (y as usize * w + x as usize) * 3;
                    for k in 0..3 {
                        c[i + k] = a * col[k] + (1.0 - a) * c[i + k];
                    }
                }
            }
        }
        let canvas = data_map(&dir.join(CANVAS_FILE)); // sRGB codes / 255
        assert_eq!((canvas.width(), canvas.height()), (w, h));
        let worst = c
            .iter()
            .zip(canvas.as_slice())
            .map(|(&lin, &code)| (srgb::oetf(lin) - code).abs())
            .fold(0.0f32, f32::max);
        assert!(worst <= 1.0 / 255.0, "{}: off by {worst}", dir.display());
        assert!(
            canvas.as_slice().iter().any(|&v| v < 0.9),
            "canvas is blank"
        );
    }
}

#[test]
fn labels_agree_with_the_alpha_maps() {
    let (_g, dirs) = samples(12);
    for dir in dirs {
        let set = load_folder(&dir).unwrap();
        assert_eq!(set.labels, labels_from_alphas(&set), "{}", dir.display());
        assert!(set.labels.iter().any(|&l| l != 0));
    }
}

#[test]
fn the_edge_map_lies_on_label_boundaries() {
    let (_g, dirs) = samples(13);
    for dir in dirs {
        let set = load_folder(&dir).unwrap();
        let (w, h) = (set.width as usize, set.height as usize);
        let e = data_map(&dir.join(EDGES_FILE));
        let l = &set.labels;
        let mut edges = 0;
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                let boundary = l[i] != 0
                    && ((x > 0 && l[i - 1] != l[i])
                        || (x + 1 < w && l[i + 1] != l[i])
                        || (y > 0 && l[i - w] != l[i])
                        || (y + 1 < h && l[i + w] != l[i]));
                let on = e.as_slice()[i] > 0.5;
                assert_eq!(on, boundary, "{} at ({x}, {y})", dir.display());
                edges += usize::from(on);
            }
        }
        assert!(edges > 0);
    }
}

#[test]
fn the_height_map_follows_algorithm_2() {
    let (_g, dirs) = samples(14);
    for dir in dirs {
        let set = load_folder(&dir).unwrap();
        let (w, h) = (set.width as usize, set.height as usize);
        // H[S] = Avg(H[S]); H = H + ST, with ST = SA and S the hard mask.
        let mut hm = vec![0.0f64; w * h];
        for s in &set.strokes {
            let [x0, y0, x1, y1] = s.bbox;
            let px = || (y0..y1).flat_map(move |y| (x0..x1).map(move |x| (x, y)));
            let mask: Vec<usize> = px()
                .filter(|&(x, y)| s.alpha_at(x, y) > HARD_ALPHA)
                .map(|(x, y)| y as usize * w + x as usize)
                .collect();
            if !mask.is_empty() {
                let mean = mask.iter().map(|&i| hm[i]).sum::<f64>() / mask.len() as f64;
                for &i in &mask {
                    hm[i] = mean;
                }
            }
            for (x, y) in px() {
                hm[y as usize * w + x as usize] += f64::from(s.alpha_at(x, y));
            }
        }
        let info: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join(SAMPLE_FILE)).unwrap()).unwrap();
        let scale = info["height_scale"].as_f64().unwrap();
        let png = data_map(&dir.join(HEIGHT_FILE));
        for (i, (&want, &got)) in hm.iter().zip(png.as_slice()).enumerate() {
            let got = f64::from(got) * scale;
            assert!(
                (want - got).abs() <= scale / 65535.0 + 1e-4 * scale,
                "{} pixel {i}: {want} vs {got}",
                dir.display()
            );
        }
        assert!(scale > 1.0, "strokes overlap somewhere");
    }
}

fn files(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push((
                    p.strip_prefix(dir).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                ));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn same_seed_gives_the_same_bytes_on_1_and_2_threads() {
    let scenes = Scenes::bundled();
    let d = Dataset::new(
        21,
        64,
        PaintParams::default(),
        StrokeLibrary::standard(),
        &scenes,
    )
    .unwrap();
    let run = |threads: usize| {
        let out = tempfile::tempdir().unwrap();
        d.write_range_on(threads, out.path(), 0..4, &|_, _| {})
            .unwrap();
        files(out.path())
    };
    let one = run(1);
    assert!(one.len() > 4 * 8, "{} files", one.len());
    assert!(one == run(2), "1 and 2 threads differ");
}

#[test]
fn odd_scenes_paint_without_panicking() {
    let lib = StrokeLibrary::procedural(5, 8, (8, 24));
    let scenes = [
        Image::filled(1, 1, 3, 0.3),
        Image::filled(17, 1, 1, 0.0),
        Image::from_vec(3, 2, 4, vec![f32::NAN; 24]).unwrap(),
        Image::filled(9, 5, 2, 2.0),
    ];
    for (k, scene) in scenes.iter().enumerate() {
        let s = paint(scene, &lib, &PaintParams::default(), k as u64).unwrap();
        s.truth.validate().unwrap();
        assert_eq!(s.painting.channels(), 3);
    }
}
