//! Times the colour-guide guided filter on one image, for `bench/guided_opencv.py`.
//!
//! ```text
//! cargo run --release -p relievo-nodes-segment --example guided_bench -- \
//!     GUIDE.png INPUT.png OUT.f32 [RADIUS=8] [EPS=1e-3] [REPS=10]
//! ```
//!
//! The guide is read as RGB and the input as grey, both as stored (8-bit codes / 255, no
//! sRGB decoding, as OpenCV reads them). Each repetition runs the whole filter (guide
//! statistics and filtering, like `cv2.ximgproc.guidedFilter`). Prints the median time, the
//! time per megapixel and the thread count; writes the output as raw little-endian `f32`,
//! row-major.

use relievo_nodes_image::io::{ChannelMode, DecodeOptions, load};
use relievo_nodes_segment::guided_filter_color;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        return Err("usage: guided_bench GUIDE.png INPUT.png OUT.f32 [RADIUS] [EPS] [REPS]".into());
    }
    let radius: usize = args.get(3).map_or(Ok(8), |s| s.parse())?;
    let eps: f32 = args.get(4).map_or(Ok(1e-3), |s| s.parse())?;
    let reps: usize = args.get(5).map_or(Ok(10), |s| s.parse())?;
    let raw = |channels| DecodeOptions {
        linearize: false,
        channels,
        ..DecodeOptions::default()
    };
    let guide = load(args[0].as_ref(), &raw(ChannelMode::Rgb))?;
    let input = load(args[1].as_ref(), &raw(ChannelMode::Keep))?;
    let (w, h) = (guide.width(), guide.height());
    if (input.width(), input.height()) != (w, h) {
        return Err("guide and input differ in size".into());
    }
    let c = input.channels();
    let p: Vec<f32> = input.as_slice().iter().step_by(c).copied().collect();
    let mut q = guided_filter_color(guide.as_slice(), &p, w, h, radius, eps);
    let mut times = Vec::with_capacity(reps);
    for _ in 0..reps {
        let t = Instant::now();
        q = guided_filter_color(guide.as_slice(), &p, w, h, radius, eps);
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    let med = times[times.len() / 2];
    let mpx = (w * h) as f64 / 1e6;
    println!(
        "ours: {w}x{h} radius {radius} eps {eps} threads {}: median {med:.2} ms, {:.2} ms/Mpx",
        rayon::current_num_threads(),
        med / mpx
    );
    let bytes: Vec<u8> = q.iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(&args[2], bytes)?;
    Ok(())
}
