//! Stroke metrics over one sample or many (`relievo eval PRED_DIR TRUTH_DIR`): the sample
//! pairs of two folders, one row of [`StrokeMetrics`] per sample, their mean, a readable table
//! and a contact sheet (painting | truth | prediction per sample).

use crate::{Regions, StrokeMetrics, evaluate_with};
use relievo_nodes_image::io::{EncodeOptions, encode_png};
use relievo_nodes_image::resize::{Filter, resize};
use relievo_nodes_strokeset::folder::{MANIFEST_FILE, load_folder};
use relievo_nodes_strokeset::overlay::overlay;
use relievo_types::{Image, StrokeSet};
use std::path::{Path, PathBuf};

/// One evaluated sample.
#[derive(serde::Serialize)]
pub struct Row {
    /// Sample name (sub-folder name, or `.` for a single sample).
    pub sample: String,
    /// Its metrics.
    #[serde(flatten)]
    pub metrics: StrokeMetrics,
}

/// The pairs (name, predicted folder, true folder) to evaluate: the two folders themselves when
/// they are stroke-set folders, else their sub-folders with the same names.
///
/// # Errors
/// When neither form fits, or a sample has no counterpart.
pub fn pairs(pred: &Path, truth: &Path) -> Result<Vec<(String, PathBuf, PathBuf)>, String> {
    if pred.join(MANIFEST_FILE).exists() && truth.join(MANIFEST_FILE).exists() {
        return Ok(vec![(".".into(), pred.to_path_buf(), truth.to_path_buf())]);
    }
    let mut out = Vec::new();
    let rd =
        std::fs::read_dir(truth).map_err(|e| format!("cannot read {}: {e}", truth.display()))?;
    let mut names: Vec<String> = rd
        .flatten()
        .filter(|e| e.path().join(MANIFEST_FILE).exists())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    for n in names {
        let p = pred.join(&n);
        if !p.join(MANIFEST_FILE).exists() {
            return Err(format!(
                "no prediction for sample `{n}` (expected {})",
                p.join(MANIFEST_FILE).display()
            ));
        }
        out.push((n.clone(), p, truth.join(&n)));
    }
    if out.is_empty() {
        return Err(format!(
            "{} holds no stroke-set folder ({MANIFEST_FILE}) nor sub-folders with one",
            truth.display()
        ));
    }
    Ok(out)
}

/// Evaluates every pair (regions as `regions` says); returns the rows and the loaded sets (for the contact sheet).
///
/// # Errors
/// The first folder that cannot be read or compared, named.
#[allow(clippy::type_complexity)]
pub fn run(
    pairs: &[(String, PathBuf, PathBuf)],
    regions: Regions,
) -> Result<(Vec<Row>, Vec<(StrokeSet, StrokeSet)>), String> {
    let mut rows = Vec::new();
    let mut sets = Vec::new();
    for (name, p, t) in pairs {
        let pred = load_folder(p).map_err(|e| format!("{}: {e}", p.display()))?;
        let truth = load_folder(t).map_err(|e| format!("{}: {e}", t.display()))?;
        let metrics =
            evaluate_with(&pred, &truth, regions).map_err(|e| format!("sample `{name}`: {e}"))?;
        rows.push(Row {
            sample: name.clone(),
            metrics,
        });
        sets.push((pred, truth));
    }
    Ok((rows, sets))
}

/// The mean of each metric over the rows.
#[must_use]
pub fn mean(rows: &[Row]) -> StrokeMetrics {
    let n = rows.len().max(1) as f64;
    let m = |f: fn(&StrokeMetrics) -> f64| rows.iter().map(|r| f(&r.metrics)).sum::<f64>() / n;
    StrokeMetrics {
        valid_rate: m(|x| x.valid_rate),
        detection_rate: m(|x| x.detection_rate),
        mean_iou: m(|x| x.mean_iou),
        pixel_accuracy: m(|x| x.pixel_accuracy),
        alpha_mse: m(|x| x.alpha_mse),
        f1_at_05: m(|x| x.f1_at_05),
        precision_at_05: m(|x| x.precision_at_05),
        recall_at_05: m(|x| x.recall_at_05),
        n_pred: rows.iter().map(|r| r.metrics.n_pred).sum(),
        n_true: rows.iter().map(|r| r.metrics.n_true).sum(),
    }
}

/// A readable table: one row per sample, then the mean.
#[must_use]
pub fn table(rows: &[Row]) -> String {
    let mut s = format!(
        "{:<20} {:>6} {:>6} {:>8} {:>8} {:>8} {:>8} {:>10} {:>8}\n",
        "sample", "n", "m", "valid", "detect", "mIoU", "pix.acc", "alpha MSE", "F1@0.5"
    );
    let line = |name: &str, x: &StrokeMetrics| {
        format!(
            "{:<20} {:>6} {:>6} {:>8.4} {:>8.4} {:>8.4} {:>8.4} {:>10.6} {:>8.4}\n",
            name,
            x.n_pred,
            x.n_true,
            x.valid_rate,
            x.detection_rate,
            x.mean_iou,
            x.pixel_accuracy,
            x.alpha_mse,
            x.f1_at_05
        )
    };
    for r in rows {
        s.push_str(&line(&r.sample, &r.metrics));
    }
    if rows.len() > 1 {
        s.push_str(&line("mean", &mean(rows)));
    }
    s
}

/// A contact sheet PNG: one row per sample (at most `max_rows`): painting | truth | prediction,
/// each scaled to `cell` pixels high, strokes drawn in random colours over the painting.
///
/// # Errors
/// When an image cannot be resampled or encoded.
pub fn contact_sheet(
    sets: &[(StrokeSet, StrokeSet)],
    cell: usize,
    max_rows: usize,
) -> Result<Vec<u8>, String> {
    let rows: Vec<[Image; 3]> = sets
        .iter()
        .take(max_rows)
        .map(|(pred, truth)| {
            let scale = |img: &Image| -> Result<Image, String> {
                let w = ((img.width() * cell) as f64 / img.height() as f64)
                    .round()
                    .max(1.0) as usize;
                let rgb = to_rgb(img);
                resize(&rgb, w, cell, Filter::Triangle).map_err(|e| e.to_string())
            };
            Ok([
                scale(&truth.painting)?,
                scale(&overlay(truth))?,
                scale(&overlay(pred))?,
            ])
        })
        .collect::<Result<_, String>>()?;
    let gap = 4;
    let width = rows
        .iter()
        .map(|r| r.iter().map(Image::width).sum::<usize>() + 4 * gap)
        .max()
        .unwrap_or(1);
    let height = rows.len() * (cell + gap) + gap;
    let mut data = vec![1.0f32; width * height.max(1) * 3];
    for (ri, row) in rows.iter().enumerate() {
        let mut x0 = gap;
        let y0 = gap + ri * (cell + gap);
        for img in row {
            let src = img.as_slice();
            for y in 0..img.height() {
                for x in 0..img.width() {
                    let d = ((y0 + y) * width + x0 + x) * 3;
                    let s = (y * img.width() + x) * 3;
                    data[d..d + 3].copy_from_slice(&src[s..s + 3]);
                }
            }
            x0 += img.width() + gap;
        }
    }
    let sheet = Image::from_vec(width, height.max(1), 3, data).map_err(|e| e.to_string())?;
    encode_png(&sheet, &EncodeOptions::default()).map_err(|e| e.to_string())
}

fn to_rgb(img: &Image) -> Image {
    let c = img.channels();
    if c == 3 {
        return img.clone();
    }
    let src = img.as_slice();
    let n = img.width() * img.height();
    let mut out = Vec::with_capacity(n * 3);
    for i in 0..n {
        let px = &src[i * c..(i + 1) * c];
        match c {
            1 | 2 => out.extend_from_slice(&[px[0]; 3]),
            _ => out.extend_from_slice(&px[..3]),
        }
    }
    Image::from_vec(img.width(), img.height(), 3, out).expect("same size")
}
