//! Tests of the inflation with markup cues ([`crate::cues`]).

use crate::tests::rects;
use crate::*;
use relievo_types::{Image, Stroke, StrokeSet};

/// One disc stroke (id 1) of radius `r` about pixel `(c, c)` on a `size²` painting: the pixels
/// whose centre `(x, y)` is closer than `r`.
fn disc(size: u32, c: f64, r: f64) -> StrokeSet {
    let mut labels = vec![0u32; (size * size) as usize];
    for y in 0..size {
        for x in 0..size {
            if (f64::from(x) - c).hypot(f64::from(y) - c) < r {
                labels[(y * size + x) as usize] = 1;
            }
        }
    }
    StrokeSet {
        width: size,
        height: size,
        strokes: vec![Stroke {
            id: 1,
            layer: 0,
            color: [90, 60, 30],
            bbox: [0, 0, size, size],
            alpha: vec![1.0; (size * size) as usize],
        }],
        labels,
        painting: Image::filled(size as usize, size as usize, 3, 0.5),
    }
}

/// The 5-point Laplacian of `z` at `(x, y)` (`z` row-major, `w` wide).
fn lap(z: &[f32], w: usize, x: usize, y: usize) -> f64 {
    let v = |x: usize, y: usize| f64::from(z[y * w + x]);
    v(x - 1, y) + v(x + 1, y) + v(x, y - 1) + v(x, y + 1) - 4.0 * v(x, y)
}

fn curvature(x: f64, y: f64, h: f64) -> CurvatureCue {
    CurvatureCue {
        x,
        y,
        curvature: h,
        stroke: None,
    }
}

#[test]
fn one_curvature_cue_on_a_disc_gives_a_smooth_dome_with_the_target_laplacian() {
    let (size, r, hc) = (80usize, 30.0, 0.05);
    let set = disc(size as u32, 40.0, r);
    // Off centre: the curvature field is constant however the cue is placed.
    let cues = Cues::new(Vec::new(), vec![curvature(47.0, 33.0, hc)]);
    let p = InflateParams::default();
    let z = inflation_with_cues(&set, &p, &cues).unwrap();
    let z = z.as_slice();
    let z0 = inflation(&set, &p).unwrap();
    let peak = z.iter().copied().fold(0.0f32, f32::max);
    // Δz = −2H at the cue, and (one cue) everywhere on the stroke: a smooth dome.
    let at_cue = lap(z, size, 47, 33);
    eprintln!(
        "one curvature cue H = {hc}: Δz at the cue {at_cue:.6} (target {}), peak {peak}",
        -2.0 * hc
    );
    assert!((at_cue + 2.0 * hc).abs() < 1e-3 * 2.0 * hc, "Δz = {at_cue}");
    for y in 1..size - 1 {
        for x in 1..size - 1 {
            let i = y * size + x;
            if set.labels[i] == 0 {
                assert_eq!(z[i], 0.0, "background at ({x}, {y})");
                continue;
            }
            assert!(z[i] > 0.0);
            let l = lap(z, size, x, y);
            assert!((l + 2.0 * hc).abs() < 2e-3 * 2.0 * hc, "Δz({x}, {y}) = {l}");
            // It is H times the Poisson solution of −∇²f = 2 (the default's f = z₀²).
            let f0 = f64::from(z0.as_slice()[i]).powi(2);
            assert!((f64::from(z[i]) - hc * f0).abs() < 1e-3 * f64::from(peak));
            // Zero on the boundary (the ring of background pixels, checked above): a pixel next
            // to it is within about one pixel's slope of 0 (the dome's edge slope is H·R ≈ 1.5).
            if [i - 1, i + 1, i - size, i + size]
                .iter()
                .any(|&q| set.labels[q] == 0)
            {
                assert!(z[i] < 0.08 * peak, "boundary pixel ({x}, {y}): {}", z[i]);
            }
        }
    }
    // The disc's continuous solution H (R² − r²) / 2 with R ≈ r + ½ (the zero ring).
    let want = hc * (r + 0.5f64).powi(2) / 2.0;
    assert!(
        (f64::from(peak) - want).abs() < 0.03 * want,
        "{peak} vs {want}"
    );
    assert!(z[40 * size + 40] == peak || (z[40 * size + 40] - peak).abs() < 1e-3 * peak);
}

#[test]
fn two_curvature_cues_interpolate_the_curvature_smoothly() {
    let set = rects(120, 40, &[(1, [5, 5, 115, 35], 1.0)]);
    let cues = Cues::new(
        Vec::new(),
        vec![curvature(25.0, 20.0, 0.02), curvature(95.0, 20.0, 0.08)],
    );
    let z = inflation_with_cues(&set, &InflateParams::default(), &cues).unwrap();
    let z = z.as_slice();
    for (x, hc) in [(25, 0.02), (95, 0.08)] {
        let l = lap(z, 120, x, 20);
        assert!((l + 2.0 * hc).abs() < 0.02 * 2.0 * hc, "Δz at x={x}: {l}");
    }
    // Along the middle row the Laplacian runs monotonically from one target to the other.
    let row: Vec<f64> = (25..=95).map(|x| lap(z, 120, x, 20)).collect();
    assert!(row.windows(2).all(|p| p[1] <= p[0] + 1e-9), "{row:?}");
    // The more curved end is higher, and the surface is 0 off the stroke.
    assert!(z[20 * 120 + 95] > 1.5 * z[20 * 120 + 25]);
    assert_eq!(z[2 * 120 + 60], 0.0);
}

#[test]
fn slope_cues_from_a_paraboloid_reconstruct_it() {
    let (size, c0, r) = (80usize, 40.0, 30.0);
    let set = disc(size as u32, c0, r);
    // p = a (R² − ρ²), zero on the ring of outside pixel centres (R ≈ r + ½), peak 20.
    let big_r = r + 0.5;
    let a = 20.0 / (big_r * big_r);
    let p = |x: f64, y: f64| a * (big_r * big_r - (x - c0).powi(2) - (y - c0).powi(2));
    let mut slopes = Vec::new();
    for y in (0..size).step_by(3) {
        for x in (0..size).step_by(3) {
            if set.labels[y * size + x] == 1 {
                let (dx, dy) = (x as f64 - c0, y as f64 - c0);
                slopes.push(SlopeCue {
                    x: x as f64,
                    y: y as f64,
                    slope: [-2.0 * a * dx, -2.0 * a * dy],
                    stroke: Some(1),
                });
            }
        }
    }
    assert!(slopes.len() > 200);
    let check = |cues: &Cues| {
        let z = inflation_with_cues(&set, &InflateParams::default(), cues).unwrap();
        let mut err: f64 = 0.0;
        for (i, &l) in set.labels.iter().enumerate() {
            if l == 1 {
                let want = p((i % size) as f64, (i / size) as f64);
                err = err.max((f64::from(z.as_slice()[i]) - want).abs());
            }
        }
        err / 20.0
    };
    let e = check(&Cues::new(slopes.clone(), Vec::new()));
    eprintln!(
        "paraboloid from {} slope cues: L∞ error {:.3}% of the peak",
        slopes.len(),
        100.0 * e
    );
    assert!(e < 0.03, "L∞ error {:.2}% of the peak", 100.0 * e);
    // A consistent curvature cue (Δp = −4a = −2H) changes nothing much.
    let slopes_copy = slopes.clone();
    let e2 = check(&Cues::new(slopes, vec![curvature(40.0, 40.0, 2.0 * a)]));
    eprintln!("  with a consistent curvature cue: {:.3}%", 100.0 * e2);
    assert!(e2 < 0.03, "L∞ error {:.2}% of the peak", 100.0 * e2);
    // An inconsistent one (twice the paraboloid's curvature) bends the surface towards it.
    let z = inflation_with_cues(
        &set,
        &InflateParams::default(),
        &Cues::new(slopes_copy, vec![curvature(40.0, 40.0, 4.0 * a)]),
    )
    .unwrap();
    let l = lap(z.as_slice(), size, 40, 40);
    eprintln!(
        "  with H = 2× the paraboloid's: Δz at the cue {l} (paraboloid {}, target {})",
        -4.0 * a,
        -8.0 * a
    );
    assert!((l + 8.0 * a).abs() < 0.05 * 8.0 * a);
}

#[test]
fn a_few_slope_cues_give_a_smooth_surface_that_meets_them() {
    // Four cues of a dome's sides on a disc: the fit is smooth, zero around, peaked inside.
    let (size, r) = (64usize, 24.0);
    let set = disc(size as u32, 32.0, r);
    let cue = |x: f64, y: f64, s: [f64; 2]| SlopeCue {
        x,
        y,
        slope: s,
        stroke: None,
    };
    let cues = Cues::new(
        vec![
            cue(20.0, 32.0, [0.8, 0.0]),
            cue(44.0, 32.0, [-0.8, 0.0]),
            cue(32.0, 20.0, [0.0, 0.8]),
            cue(32.0, 44.0, [0.0, -0.8]),
        ],
        Vec::new(),
    );
    let z = inflation_with_cues(&set, &InflateParams::default(), &cues).unwrap();
    let z = z.as_slice();
    let v = |x: usize, y: usize| f64::from(z[y * size + x]);
    let peak = v(32, 32);
    assert!(peak > 5.0, "{peak}");
    let max = z.iter().copied().fold(0.0f32, f32::max);
    assert!((f64::from(max) - peak).abs() < 0.02 * peak);
    // Left cue: ∂z/∂x ≈ 0.8 (central difference).
    let sx = (v(21, 32) - v(19, 32)) / 2.0;
    assert!((sx - 0.8).abs() < 0.25, "∂z/∂x = {sx}");
    // Smooth: the Laplacian changes little between neighbours.
    let mut jump: f64 = 0.0;
    for y in 12..52 {
        for x in 12..52 {
            if set.labels[y * size + x] == 1 && set.labels[y * size + x + 1] == 1 {
                let (a, b) = (lap(z, size, x, y), lap(z, size, x + 1, y));
                jump = jump.max((a - b).abs());
            }
        }
    }
    assert!(jump < 0.05, "Laplacian jumps by {jump}");
}

#[test]
fn strokes_without_cues_keep_the_poisson_inflation() {
    let set = rects(
        60,
        30,
        &[(1, [2, 2, 28, 28], 1.0), (2, [32, 2, 58, 28], 1.0)],
    );
    let p = InflateParams::default();
    let cues = Cues::new(Vec::new(), vec![curvature(15.0, 15.0, 0.1)]);
    let z = inflation_with_cues(&set, &p, &cues).unwrap();
    let z0 = inflation(&set, &p).unwrap();
    for (i, &l) in set.labels.iter().enumerate() {
        if l == 2 {
            assert_eq!(z.as_slice()[i], z0.as_slice()[i]);
        }
    }
    assert_ne!(z.as_slice()[15 * 60 + 15], z0.as_slice()[15 * 60 + 15]);
    assert_eq!(inflation_with_cues(&set, &p, &Cues::default()).unwrap(), z0);
}

#[test]
fn bad_cues_are_errors_that_say_which_cue() {
    let set = rects(
        40,
        30,
        &[(1, [2, 2, 20, 28], 1.0), (2, [22, 2, 38, 28], 1.0)],
    );
    let p = InflateParams::default();
    let text = "// cues\nCues(\n  slopes: [\n    (x: 10, y: 10, slope: (0.1, 0)),\n    (x: 21, y: 10, slope: (0.1, 0)),\n  ],\n)\n";
    let cues = Cues::parse(text, "cues.ron").unwrap();
    assert_eq!(cues.slopes.len(), 2);
    let e = inflation_with_cues(&set, &p, &cues).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, ReliefError::Cues(_)));
    assert!(
        msg.contains("cues.ron:5:")
            && msg.contains("slope cue #2")
            && msg.contains("outside every stroke"),
        "{msg}"
    );
    let run = |text: &str| {
        Cues::parse(text, "c.ron").and_then(|c| inflation_with_cues(&set, &p, &c).map(|_| ()))
    };
    let expect = |text: &str, parts: &[&str]| {
        let msg = run(text).unwrap_err().to_string();
        for part in parts {
            assert!(msg.contains(part), "{msg:?} lacks {part:?}");
        }
    };
    expect(
        "(curvatures: [(x: 100, y: 5, curvature: 0.1)])",
        &["c.ron:1:", "curvature cue #1", "outside the 40x30 painting"],
    );
    expect(
        "(curvatures: [\n(x: 5, y: 5, curvature: 0.1, stroke: 2)])",
        &["c.ron:2:", "not on stroke 2", "belongs to stroke 1"],
    );
    expect(
        "(curvatures: [(x: 5, y: 5, curvature: 0.1, stroke: 9)])",
        &["stroke 9, which is not in the stroke set"],
    );
    expect("(slopes: [(x: 5, y: 5, slope: (1, 2)),", &["c.ron:1:"]);
    expect(
        "(slopes: [(x: 5, y: 5,\n  slop: (1, 2))])",
        &["c.ron:2:", "slop"],
    );
    expect(
        "(curvatures: [(x: 5, y: 5, curvature: NaN)])",
        &["c.ron:1:", "not a finite number"],
    );
    // Good cues on both strokes run.
    run("Cues(slopes: [(x: 10, y: 10, slope: (0.1, 0))], curvatures: [(x: 30, y: 10, curvature: 0.1, stroke: 2)])").unwrap();
    assert!(matches!(
        inflation_with_cues(
            &set,
            &InflateParams {
                slope_weight: 0.0,
                ..Default::default()
            },
            &Cues::default()
        ),
        Err(ReliefError::Param { .. })
    ));
}

#[test]
fn the_node_reads_its_cues_file() {
    use relievo_node::{AnyValue, Io, MemoryEnv, Node, Registry};
    use std::collections::BTreeMap;
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("cues.ron"),
        "(curvatures: [(x: 15, y: 15, curvature: 0.1)])",
    )
    .unwrap();
    let mut r = Registry::new();
    nodes::register(&mut r);
    let kind = r.get("relief.inflate").unwrap();
    let params = InflateParams {
        cues: "cues.ron".into(),
        ..Default::default()
    };
    assert_eq!(nodes::Inflate::reads(&params), ["cues.ron"]);
    let set = rects(30, 30, &[(1, [2, 2, 28, 28], 1.0)]);
    let mut inputs = BTreeMap::new();
    inputs.insert("strokes", AnyValue::new(set.clone()));
    let env = MemoryEnv::with_base(dir.path());
    let mut io = Io::new("i", &inputs, &kind.outputs, &env);
    nodes::Inflate::run(&params, &mut io).unwrap();
    let z = io.into_outputs()["inflation"].clone();
    let z = z.downcast_ref::<Image>().unwrap();
    let want = Cues::parse("(curvatures: [(x: 15, y: 15, curvature: 0.1)])", "x").unwrap();
    assert_eq!(
        *z,
        inflation_with_cues(&set, &InflateParams::default(), &want).unwrap()
    );
    // A missing file and a bad one are errors naming the file.
    let mut io = Io::new("i", &inputs, &kind.outputs, &env);
    let missing = InflateParams {
        cues: "nope.ron".into(),
        ..Default::default()
    };
    let e = nodes::Inflate::run(&missing, &mut io).unwrap_err();
    assert!(e.message().contains("nope.ron"), "{}", e.message());
    std::fs::write(
        dir.path().join("bad.ron"),
        "(curvatures: [(x: 1, y: 1, curvature: 0.1)])",
    )
    .unwrap();
    let mut io = Io::new("i", &inputs, &kind.outputs, &env);
    let bad = InflateParams {
        cues: "bad.ron".into(),
        ..Default::default()
    };
    let e = nodes::Inflate::run(&bad, &mut io).unwrap_err();
    assert!(
        e.message().contains("bad.ron:1: curvature cue #1")
            && e.message().contains("outside every stroke"),
        "{}",
        e.message()
    );
}
