//! Writes the LStroke test fixtures (`relievo_nodes_strokes::fixtures`) as true stroke-set
//! folders, one per fixture and size, so that a graph can be run on their `painting.png` and
//! scored with `relievo eval`.
//!
//! `cargo run --release --example lstroke_fixtures -- OUT_DIR [SIDE ...]` (default sides 256 512)
use relievo_nodes_strokes::fixtures::Fixture;
use relievo_nodes_strokes::save_folder_fs;
use std::path::PathBuf;

fn main() {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(
        args.next()
            .expect("usage: lstroke_fixtures OUT_DIR [SIDE ...]"),
    );
    let mut sides: Vec<usize> = args.map(|s| s.parse().expect("SIDE")).collect();
    if sides.is_empty() {
        sides = vec![256, 512];
    }
    let fixtures = [
        ("three_colours", Fixture::three_colours()),
        ("one_ink", Fixture::one_ink()),
        ("two_colours_touching", Fixture::two_colours_touching()),
    ];
    for side in sides {
        for (name, f) in &fixtures {
            let dir = out.join(format!("{side}")).join(name);
            save_folder_fs(&f.render(side), &dir).expect("write the fixture");
            println!("{}", dir.display());
        }
    }
}
