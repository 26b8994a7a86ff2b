//! `graphs/lstroke.ron` as shipped on the small stroke benchmark (`relievo bench-strokes`, 2
//! samples per set at 256 px): its mIoU and F1@0.5 must stay at or above floors a few points
//! under what was measured (README, "Stroke benchmark"), so a regression of LStroke's palette,
//! layers, seeds, growth or crossing split fails here. Beside `tests/bench_strokes.rs`, which
//! holds the baseline's floors and the benchmark's own behaviour.

mod common;
use common::bench;

const BIN: &str = env!("CARGO_BIN_EXE_relievo");

/// Floors (mIoU, F1@0.5) of `graphs/lstroke.ron` on samples 0 and 1 of each set at 256 px,
/// about 4 points under what was measured with the edge net's lines (0.917 / 0.906,
/// 0.860 / 0.900, 0.439 / 0.297, 0.356 / 0.211; the distinct-colour calligraphy keeps its
/// earlier floors). With the coherent lines the graph gave 0.917 / 0.919, 0.722 / 0.781,
/// 0.389 / 0.233, 0.355 / 0.197 (with `layers` `fine_evals: 10`; with 40 evaluations at full
/// resolution the similar palette gave 0.278 / 0.133; before the palette's colour modes and
/// the nearest-colour start of the opacities, the painted sets gave 0.283 / 0.154 and
/// 0.009 / 0.004).
const LSTROKE_FLOORS: [(&str, f64, f64); 4] = [
    ("calligraphy_distinct", 0.88, 0.88),
    ("calligraphy_one_ink", 0.82, 0.86),
    ("painted_distinct", 0.40, 0.26),
    ("painted_similar", 0.31, 0.17),
];

#[test]
fn lstroke_stays_above_its_floors_on_the_small_benchmark() {
    let tmp = tempfile::tempdir().unwrap();
    let (table, json) = bench::run_small(
        BIN,
        &["graphs/lstroke.ron"],
        &tmp.path().join("bench"),
        &tmp.path().join("cache"),
    );
    bench::assert_floors(&json, "lstroke", &LSTROKE_FLOORS, &table);
}
