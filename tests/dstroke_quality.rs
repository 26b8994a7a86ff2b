//! DStroke's quality on held-out synthetic paintings (seeds never used to train the shipped
//! edge net, which saw `relievo synth --seed 1`), scored against their ground truth with the
//! thesis's metrics. The bounds are the figures measured with the shipped weights less a
//! margin (see `nodes/edgenet/weights/README.md`); the targets (mIoU ≥ 0.8, F1 ≥ 0.7)
//! are not reached — on these paintings even the *true* edge maps give a mIoU of about 0.48
//! through trapped-ball segmentation, because half the true strokes show less than 65 pixels.

use relievo_nodes_metrics::{StrokeMetrics, evaluate};
use relievo_nodes_segment::{
    SoftParams, TrappedBallParams, edge_mask, hard_strokes, soft_segment, trapped_ball,
};
use relievo_nodes_synth::{Dataset, PaintParams, Sample, Scenes, StrokeLibrary};
use relievo_types::Image;

fn samples(seed: u64, count: u64) -> Vec<Sample> {
    let scenes = Scenes::bundled();
    let ds = Dataset::new(
        seed,
        256,
        PaintParams::default(),
        StrokeLibrary::standard(),
        &scenes,
    )
    .unwrap();
    (0..count).map(|i| ds.sample(i).unwrap()).collect()
}

fn srgb(painting: &Image) -> Vec<f32> {
    let c = painting.channels();
    painting
        .as_slice()
        .chunks_exact(c)
        .flat_map(|p| {
            p[..3]
                .iter()
                .map(|&v| relievo_nodes_image::srgb::oetf(v.clamp(0.0, 1.0)))
        })
        .collect()
}

/// DStroke from an edge map: trapped ball → guided-filter soft strokes, default parameters.
fn dstroke_from_edges(s: &Sample, edges: &Image, soft: bool) -> StrokeMetrics {
    let (w, h) = (s.painting.width(), s.painting.height());
    let labels = trapped_ball(&edge_mask(edges, 0.5), w, h, &TrappedBallParams::default()).unwrap();
    let pred = if soft {
        soft_segment(&s.painting, &labels, &SoftParams::default()).unwrap()
    } else {
        hard_strokes(&s.painting, &labels).unwrap()
    };
    evaluate(&pred, &s.truth).unwrap()
}

fn predicted_edges(s: &Sample) -> Image {
    let net = relievo_nodes_edgenet::nodes::bundled().unwrap();
    let (w, h) = (s.painting.width(), s.painting.height());
    Image::from_vec(w, h, 1, net.predict(&srgb(&s.painting), w, h).unwrap()).unwrap()
}

fn mean(ms: &[StrokeMetrics], f: impl Fn(&StrokeMetrics) -> f64) -> f64 {
    ms.iter().map(f).sum::<f64>() / ms.len() as f64
}

#[test]
fn dstroke_with_the_shipped_edge_net_on_held_out_paintings() {
    let set = samples(100, 4);
    let net: Vec<_> = set
        .iter()
        .map(|s| dstroke_from_edges(s, &predicted_edges(s), true))
        .collect();
    let truth: Vec<_> = set
        .iter()
        .map(|s| dstroke_from_edges(s, &s.edges, true))
        .collect();
    let (miou, f1) = (mean(&net, |m| m.mean_iou), mean(&net, |m| m.f1_at_05));
    let (ceiling, ceiling_f1) = (mean(&truth, |m| m.mean_iou), mean(&truth, |m| m.f1_at_05));
    println!(
        "DStroke (shipped net): mIoU {miou:.3}, F1@0.5 {f1:.3}; with the true edges: {ceiling:.3}, {ceiling_f1:.3}"
    );
    assert!(miou > MIN_MIOU, "mIoU {miou}");
    assert!(f1 > MIN_F1, "F1 {f1}");
    // The net's edges keep more than half of what the true edges give.
    assert!(miou > 0.5 * ceiling, "{miou} vs {ceiling}");
}

#[test]
fn guided_filter_alpha_beats_hard_masks_on_predicted_regions() {
    // Eq. 5.7: the soft alphas of the guided filter are closer to the true opacities than the
    // hard regions used as alpha, on the net's own regions.
    for s in samples(101, 2) {
        let edges = predicted_edges(&s);
        let soft = dstroke_from_edges(&s, &edges, true);
        let hard = dstroke_from_edges(&s, &edges, false);
        println!(
            "alpha MSE soft {:.4} vs hard {:.4}",
            soft.alpha_mse, hard.alpha_mse
        );
        assert!(soft.alpha_mse < hard.alpha_mse);
    }
}

/// Measured with the shipped weights on these 4 paintings: mIoU 0.287, F1@0.5 0.220 (the true
/// edges: 0.448, 0.530); the bounds leave a margin for floating-point differences between
/// machines.
const MIN_MIOU: f64 = 0.25;
const MIN_F1: f64 = 0.18;

/// Runs a shipped graph on one painting with the `relievo` binary, returning the stroke set
/// it saved.
fn run_graph(
    graph: &str,
    painting: &std::path::Path,
    out: &std::path::Path,
) -> relievo_types::StrokeSet {
    let repo = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let cache = out.with_extension("cache");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_relievo"))
        .arg("run")
        .arg(repo.join("graphs").join(graph))
        .args([
            "--quiet",
            "--no-record",
            "--target",
            "save_strokes",
            "--cache",
        ])
        .arg(&cache)
        .arg("--set")
        .arg(format!(
            "painting.path={:?}",
            painting.display().to_string()
        ))
        .arg("--set")
        .arg(format!("save_strokes.dir={:?}", out.display().to_string()))
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{graph}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    relievo_nodes_strokes::load_folder(out).unwrap()
}

#[test]
fn dstroke_beats_lstroke_where_strokes_share_similar_colours() {
    // Thesis Table 5.2: on paintings whose neighbouring strokes have similar colours, the
    // layer decomposition cannot tell the strokes apart and DStroke's learned edges can.
    let repo = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let scenes = Scenes::load_dir(&repo.join("data/scenes_similar"))
        .unwrap()
        .with_procedural_share(0.0);
    let ds = Dataset::new(
        200,
        256,
        PaintParams::default(),
        StrokeLibrary::standard(),
        &scenes,
    )
    .unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let (mut d, mut l) = (Vec::new(), Vec::new());
    for i in 0..2 {
        ds.write(tmp.path(), i).unwrap();
        let dir = tmp.path().join(relievo_nodes_synth::sample_dir_name(i));
        let truth = relievo_nodes_strokes::load_folder(&dir).unwrap();
        let painting = dir.join("painting.png");
        let ds_set = run_graph("dstroke.ron", &painting, &tmp.path().join(format!("d{i}")));
        let ls_set = run_graph("lstroke.ron", &painting, &tmp.path().join(format!("l{i}")));
        d.push(evaluate(&ds_set, &truth).unwrap());
        l.push(evaluate(&ls_set, &truth).unwrap());
    }
    let (dm, lm) = (mean(&d, |m| m.mean_iou), mean(&l, |m| m.mean_iou));
    let (df, lf) = (mean(&d, |m| m.f1_at_05), mean(&l, |m| m.f1_at_05));
    println!("similar colours: DStroke mIoU {dm:.3} F1 {df:.3}; LStroke mIoU {lm:.3} F1 {lf:.3}");
    assert!(dm > lm && df > lf);
}
