//! The benchmark's renderers: deterministic, truth consistent with the painting, visibility,
//! stroke counts and palettes as the issue specifies.

use relievo_nodes_image::io::{ChannelMode, DecodeOptions, load};
use relievo_nodes_image::srgb;
use relievo_nodes_strokebench::compose::composite;
use relievo_nodes_strokebench::rng::Rng;
use relievo_nodes_strokebench::scenes::{MIN_DISTINCT_DISTANCE, PaletteKind, dist, palette};
use relievo_nodes_strokebench::sets::{
    BACKGROUND_FILE, PAINTING_FILE, SetKind, TRUTH_DIR, build_sample, sample, sample_dir_name,
    set_dir,
};
use relievo_nodes_strokeset::folder::load_folder;

const SEED: u64 = 2019;

fn f(c: [u8; 3]) -> [f32; 3] {
    c.map(f32::from)
}

#[test]
fn samples_are_deterministic_at_any_thread_count() {
    for set in SetKind::ALL {
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let two = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let a = one.install(|| sample(set, 1, 128, SEED));
        let b = two.install(|| sample(set, 1, 128, SEED));
        assert_eq!(a, b, "{set:?}");
    }
    // Samples differ from each other.
    let set = SetKind::CalligraphyOneInk;
    assert_ne!(sample(set, 1, 128, SEED).0, sample(set, 2, 128, SEED).0);
}

#[test]
fn the_truth_on_disk_composites_back_to_the_painting() {
    let tmp = tempfile::tempdir().unwrap();
    for set in [SetKind::CalligraphyDistinct, SetKind::PaintedSimilar] {
        assert!(build_sample(tmp.path(), set, 0, 128, SEED).unwrap());
        // Cached: a second build writes nothing.
        assert!(!build_sample(tmp.path(), set, 0, 128, SEED).unwrap());
        let dir = set_dir(tmp.path(), set, 128).join(sample_dir_name(0));
        let truth = load_folder(&dir.join(TRUTH_DIR)).unwrap();
        let opts = DecodeOptions {
            channels: ChannelMode::Rgb,
            ..DecodeOptions::default()
        };
        let bg = load(&dir.join(BACKGROUND_FILE), &opts).unwrap();
        let painting = load(&dir.join(PAINTING_FILE), &opts).unwrap();
        let again = composite(&bg, &truth.strokes);
        let code = |v: f32| srgb::oetf(v.clamp(0.0, 1.0)) * 255.0;
        let worst = again
            .as_slice()
            .iter()
            .zip(painting.as_slice())
            .map(|(&a, &b)| (code(a) - code(b)).abs())
            .fold(0.0f32, f32::max);
        assert!(worst <= 1.0, "{set:?}: composite differs by {worst} levels");
        // The label map is the topmost stroke with opacity above 0.5.
        for (i, &l) in truth.labels.iter().enumerate() {
            let (x, y) = ((i % 128) as u32, (i / 128) as u32);
            let top = truth
                .strokes
                .iter()
                .rev()
                .find(|s| s.alpha_at(x, y) > 0.5)
                .map_or(0, |s| s.id);
            assert_eq!(l, top);
        }
    }
}

#[test]
fn painted_strokes_are_visible_counted_and_coloured_from_the_palette() {
    for set in [SetKind::PaintedDistinct, SetKind::PaintedSimilar] {
        for i in 0..1 {
            let (layered, info) = sample(set, i, 256, SEED);
            let n = layered.strokes.len();
            assert!((58..=341).contains(&n), "{set:?} {i}: {n} strokes");
            let vis = layered.visibility();
            assert!(vis.iter().all(|&v| v >= 0.3), "{set:?} {i}: {vis:?}");
            assert!((1..=7).contains(&info.colours.len()), "{info:?}");
            let cols: Vec<[f32; 3]> = info.colours.iter().map(|&c| f(c)).collect();
            for (a, ca) in cols.iter().enumerate() {
                for cb in &cols[a + 1..] {
                    let d = dist(ca, cb);
                    match set {
                        SetKind::PaintedDistinct => assert!(d >= MIN_DISTINCT_DISTANCE, "{d}"),
                        _ => assert!(d <= 11.0 * 6.0 + 1e-3, "{d}"),
                    }
                }
            }
        }
    }
}

#[test]
fn palettes_are_as_specified() {
    let mut rng = Rng::new(5);
    for _ in 0..200 {
        let p = palette(PaletteKind::Distinct, &mut rng);
        assert!((4..=7).contains(&p.len()));
        for (i, a) in p.iter().enumerate() {
            for b in &p[i + 1..] {
                assert!(dist(&f(*a), &f(*b)) >= MIN_DISTINCT_DISTANCE);
            }
        }
        let r = palette(PaletteKind::Ramp, &mut rng);
        assert!((4..=7).contains(&r.len()));
        for w in r.windows(2) {
            let d = dist(&f(w[0]), &f(w[1]));
            assert!((7.0..=11.0).contains(&d), "neighbours {d} apart: {r:?}");
        }
    }
}

#[test]
fn calligraphy_has_4_to_16_strokes_and_its_inks() {
    for i in 0..6 {
        let (one, info1) = sample(SetKind::CalligraphyOneInk, i, 128, SEED);
        let (dis, info2) = sample(SetKind::CalligraphyDistinct, i, 128, SEED);
        assert!((4..=16).contains(&one.strokes.len()), "{info1:?}");
        // The same geometry in both sets.
        assert_eq!(info1.source, info2.source);
        assert_eq!(one.strokes.len(), dis.strokes.len());
        for (a, b) in one.strokes.iter().zip(&dis.strokes) {
            assert_eq!((a.bbox, &a.alpha), (b.bbox, &b.alpha));
        }
        // One ink: dark, within ±5 levels.
        for c in 0..3 {
            let v: Vec<u8> = info1.colours.iter().map(|k| k[c]).collect();
            let (lo, hi) = (*v.iter().min().unwrap(), *v.iter().max().unwrap());
            assert!(hi - lo <= 10 && hi < 60, "{:?}", info1.colours);
        }
        // Distinct: 3–5 colours (fewer only when the character has fewer strokes), far apart.
        assert!(info2.colours.len() <= 5 && info2.colours.len() >= 2.min(dis.strokes.len()));
        for (k, a) in info2.colours.iter().enumerate() {
            for b in &info2.colours[k + 1..] {
                assert!(dist(&f(*a), &f(*b)) > 60.0, "{:?}", info2.colours);
            }
        }
    }
}

#[test]
fn a_larger_size_is_the_same_scene_re_rendered() {
    let (small, _) = sample(SetKind::CalligraphyDistinct, 0, 128, SEED);
    let (big, _) = sample(SetKind::CalligraphyDistinct, 0, 256, SEED);
    assert_eq!(small.strokes.len(), big.strokes.len());
    for (a, b) in small.strokes.iter().zip(&big.strokes) {
        assert_eq!(a.color, b.color);
        // Boxes scale by about 2.
        let wa = f64::from(a.bbox[2] - a.bbox[0]);
        let wb = f64::from(b.bbox[2] - b.bbox[0]);
        assert!((wb / wa - 2.0).abs() < 0.35, "{wa} vs {wb}");
    }
}
