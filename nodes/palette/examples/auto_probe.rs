//! Prints the `Auto` palette of each PNG given and the candidates it chose among.
//! `cargo run --release -p relievo-nodes-palette --example auto_probe -- RMS FILE.png ...`
use relievo_nodes_image::io::{ChannelMode, DecodeOptions, load};
use relievo_nodes_palette::{ColorSet, HullParams, PaletteSize, flat_candidates, hull_palette};

fn main() {
    let mut args = std::env::args().skip(1);
    let rms: f64 = args.next().expect("RMS").parse().expect("RMS");
    for path in args {
        let opts = DecodeOptions {
            channels: ChannelMode::Rgb,
            ..DecodeOptions::default()
        };
        let img = load(path.as_ref(), &opts).expect("image");
        let colors = ColorSet::from_image(&img).expect("colours");
        let cands: Vec<String> = flat_candidates(&colors)
            .iter()
            .map(|h| {
                let err = h.clipped().map_or(f64::NAN, |c| colors.rms_outside(&c));
                format!("{}:{:.2}", h.vertices().len(), err * 255.0)
            })
            .collect();
        let p = hull_palette(
            &img,
            &HullParams {
                size: PaletteSize::Auto(rms),
                ..HullParams::default()
            },
        )
        .expect("palette");
        println!(
            "{path}: n = {} (rms out {:.2}/255) {:?}; flat candidates (n:rms/255) {}",
            p.len(),
            p.rms_outside * 255.0,
            p.to_u8(),
            cands.join(" ")
        );
    }
}
