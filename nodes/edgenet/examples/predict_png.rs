//! `cargo run --release -p relievo-nodes-edgenet --example predict_png -- WEIGHTS.bpk IN.png OUT.png`
//! Edge probability of one painting as a grey PNG, with its statistics printed.
use relievo_nodes_image::io::{ChannelMode, DecodeOptions, load};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 4 {
        eprintln!("usage: predict_png WEIGHTS.bpk IN.png OUT.png");
        std::process::exit(2);
    }
    let net = relievo_nodes_edgenet::nodes::load_weights(args[1].as_ref()).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(1)
    });
    let opts = DecodeOptions {
        linearize: false,
        channels: ChannelMode::Rgb,
        ..DecodeOptions::default()
    };
    let img = load(args[2].as_ref(), &opts).expect("painting");
    let t = std::time::Instant::now();
    let p = net
        .predict(img.as_slice(), img.width(), img.height())
        .expect("predict");
    let ms = t.elapsed().as_secs_f64() * 1e3;
    let mean = p.iter().sum::<f32>() / p.len() as f32;
    let above = p.iter().filter(|&&v| v > 0.5).count() as f32 / p.len() as f32;
    let max = p.iter().copied().fold(0.0f32, f32::max);
    println!(
        "{}x{}: {ms:.1} ms, mean {mean:.3}, max {max:.3}, share > 0.5 {above:.3}",
        img.width(),
        img.height()
    );
    let bytes: Vec<u8> = p.iter().map(|&v| (v * 255.0).round() as u8).collect();
    image::save_buffer(
        &args[3],
        &bytes,
        img.width() as u32,
        img.height() as u32,
        image::ExtendedColorType::L8,
    )
    .expect("write");
}
