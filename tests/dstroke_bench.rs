//! DStroke on a small version of the stroke benchmark (`relievo bench-strokes`, samples 0 and
//! 1 of each set at 256 px, scored as the hidden benchmark scores: amodal regions, opacity
//! above 0.5), with `graphs/dstroke.ron` as shipped. Its figures must stay at or above floors a
//! few points under what was measured, so a regression in the edge net, the segmentation,
//! the merging or the background removal fails here. The merge models were fitted on other
//! paintings (`relievo train-merge`, `nodes/segment/README.md`), never on these.

mod common;
use common::bench;

const BIN: &str = env!("CARGO_BIN_EXE_relievo");

/// Floors (mIoU, F1@0.5) of `graphs/dstroke.ron` on samples 0 and 1 of each set at 256 px,
/// a few points under what was measured (see `MEASURED`).
const FLOORS: [(&str, f64, f64); 4] = [
    (
        "calligraphy_distinct",
        MEASURED[0].0 - 0.04,
        MEASURED[0].1 - 0.05,
    ),
    (
        "calligraphy_one_ink",
        MEASURED[1].0 - 0.04,
        MEASURED[1].1 - 0.05,
    ),
    (
        "painted_distinct",
        MEASURED[2].0 - 0.04,
        MEASURED[2].1 - 0.04,
    ),
    // F1: the floor before the fine-tuned edge net (0.228 measured - 0.04) is kept, never
    // lowered.
    ("painted_similar", MEASURED[3].0 - 0.04, 0.188),
];

/// What `relievo bench-strokes --count 2 --graph graphs/dstroke.ron` printed (mIoU, F1@0.5),
/// in the order of `FLOORS`, on the FORMAT 3 sets (strokes blended in sRGB values), with the
/// painting's colour steps in trapped ball and the merge gate along them (`color_step`) and
/// regions split by their paints (`segment.merge` `split: 2.0`; without it painted similar
/// measured 0.297/0.192, the other sets as now). Before the colour steps the same samples
/// measured 0.850/0.828, 0.819/0.854, 0.398/0.345,
/// 0.156/0.109; on the FORMAT 2 sets (linear-light blend) 0.848/0.829, 0.798/0.788,
/// 0.443/0.409, 0.241/0.183. With the colour features read against the painting's own
/// boundary spread (`segment.merge` `spread: 24`) and sizes relative to the painting
/// (`reference: 256`, the same at 256 px): painted distinct 0.423/0.355 → 0.426/0.360,
/// painted similar 0.329/0.207 → 0.367/0.228, calligraphy unchanged. With the edge net
/// fine-tuned on paintings like the benchmark's (`edges_realistic.bpk`; before it the numbers
/// above): 0.852/0.828 → 0.897/0.882, 0.821/0.841 → 0.843/0.900, 0.426/0.360 → 0.459/0.386,
/// 0.367/0.228 → 0.374/0.204.
const MEASURED: [(f64, f64); 4] = [
    (0.897, 0.882),
    (0.843, 0.900),
    (0.459, 0.386),
    (0.374, 0.204),
];

#[test]
fn dstroke_scores_at_or_above_its_floors_on_the_small_stroke_benchmark() {
    let tmp = tempfile::tempdir().unwrap();
    let (table, json) = bench::run_small(
        BIN,
        &["graphs/dstroke.ron"],
        &tmp.path().join("bench"),
        &tmp.path().join("cache"),
    );
    println!("{table}");
    bench::assert_floors(&json, "dstroke", &FLOORS, &table);
}
