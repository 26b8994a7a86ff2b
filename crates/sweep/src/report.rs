//! `DIR/report/index.html`: a static page over a sweep's results — the sortable table, SVG
//! plots of each metric against each swept parameter (one line per graph) and per input (bars
//! per graph), and an image grid per point, every row linked to its run record. No server and
//! no network: every path is relative, the SVGs are files beside the page, the few lines of
//! script (sorting) are inline.

use crate::run::{Row, metric_columns, read_manifest};
use crate::{Manifest, gather_rows};
use plotters::coord::ranged1d::SegmentValue;
use plotters::prelude::*;
use relievo_store::write_atomic;
use serde_json::Value as Json;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Series colours (colour-blind-safe, Okabe–Ito).
const COLOURS: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(230, 159, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(213, 94, 0),
    RGBColor(240, 228, 66),
    RGBColor(0, 0, 0),
];

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A path relative to the out folder, as a link from `report/` (each segment escaped).
fn href(rel: &str) -> String {
    let enc: Vec<String> = rel
        .split('/')
        .map(|seg| {
            seg.bytes()
                .map(|b| {
                    if b.is_ascii_alphanumeric() || b"-_.~".contains(&b) {
                        (b as char).to_string()
                    } else {
                        format!("%{b:02X}")
                    }
                })
                .collect()
        })
        .collect();
    format!("../{}", enc.join("/"))
}

fn num(v: Option<&Json>) -> Option<f64> {
    v.and_then(Json::as_f64).filter(|f| f.is_finite())
}

fn cell(v: Option<&Json>) -> (String, String) {
    match v {
        None | Some(Json::Null) => (String::new(), String::new()),
        Some(Json::Number(n)) => {
            let f = n.as_f64().unwrap_or(0.0);
            let shown = if n.is_i64() || n.is_u64() {
                n.to_string()
            } else {
                format!("{f:.4}")
            };
            (shown, format!("{f}"))
        }
        Some(Json::String(s)) => (s.clone(), s.clone()),
        Some(v) => (v.to_string(), v.to_string()),
    }
}

fn plot_err<E: std::fmt::Debug>(e: E) -> String {
    format!("plot: {e:?}")
}

/// Mean metric against a parameter, one line per graph.
fn line_plot(
    title: &str,
    param: &str,
    metric: &str,
    series: &BTreeMap<String, Vec<(f64, f64)>>,
) -> Result<String, String> {
    let pts: Vec<(f64, f64)> = series.values().flatten().copied().collect();
    let (mut x0, mut x1, mut y0, mut y1) = pts.iter().fold(
        (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ),
        |(a, b, c, d), &(x, y)| (a.min(x), b.max(x), c.min(y), d.max(y)),
    );
    if x1 <= x0 {
        x0 -= 1.0;
        x1 += 1.0;
    }
    let pad = ((y1 - y0) * 0.08).max(1e-9);
    y0 -= pad;
    y1 += pad;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (520, 340)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc(param)
            .y_desc(metric)
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(plot_err)?;
        for (i, (g, p)) in series.iter().enumerate() {
            let c = COLOURS[i % COLOURS.len()];
            let mut p = p.clone();
            p.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart
                .draw_series(LineSeries::new(p.clone(), c.stroke_width(2)))
                .map_err(plot_err)?
                .label(g.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                });
            chart
                .draw_series(p.iter().map(|&q| Circle::new(q, 3, c.filled())))
                .map_err(plot_err)?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .draw()
            .map_err(plot_err)?;
        root.present().map_err(plot_err)?;
    }
    Ok(svg)
}

/// Mean metric per input, one bar per graph.
fn bar_plot(
    title: &str,
    metric: &str,
    inputs: &[String],
    graphs: &[String],
    value: &BTreeMap<(String, String), f64>,
) -> Result<String, String> {
    let n = inputs.len() * graphs.len();
    let ymax = value.values().fold(0.0f64, |a, &b| a.max(b)).max(1e-9) * 1.08;
    let ymin = value.values().fold(0.0f64, |a, &b| a.min(b)) * 1.08;
    let width = (120 + 22 * n as u32).clamp(520, 1400);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, 360)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(60)
            .y_label_area_size(60)
            .build_cartesian_2d((0..inputs.len()).into_segmented(), ymin..ymax)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .y_desc(metric)
            .x_labels(inputs.len())
            .x_label_formatter(&|v| match v {
                SegmentValue::CenterOf(i) if *i < inputs.len() => {
                    let s = &inputs[*i];
                    if s.chars().count() > 18 {
                        format!(
                            "…{}",
                            s.chars().skip(s.chars().count() - 17).collect::<String>()
                        )
                    } else {
                        s.clone()
                    }
                }
                _ => String::new(),
            })
            .draw()
            .map_err(plot_err)?;
        let gw = 0.8 / graphs.len().max(1) as f64;
        for (gi, g) in graphs.iter().enumerate() {
            let c = COLOURS[gi % COLOURS.len()];
            // Segmented coordinates place whole segments: each graph's bar is its share of
            // the input's segment, mapped to pixels.
            let area = chart.plotting_area();
            for (ii, inp) in inputs.iter().enumerate() {
                let Some(&v) = value.get(&(inp.clone(), g.clone())) else {
                    continue;
                };
                let (xa, ya) = area.map_coordinate(&(SegmentValue::Exact(ii), 0.0));
                let (xb, yb) = area.map_coordinate(&(SegmentValue::Exact(ii + 1), v));
                let seg = f64::from(xb - xa);
                let l = xa + (seg * (0.1 + gw * gi as f64)) as i32;
                let r = xa + (seg * (0.1 + gw * (gi + 1) as f64)) as i32 - 1;
                root.draw(&Rectangle::new(
                    [(l, ya.min(yb)), (r.max(l + 1), ya.max(yb))],
                    c.filled(),
                ))
                .map_err(plot_err)?;
            }
        }
        // Legend: one swatch per graph.
        for (gi, g) in graphs.iter().enumerate() {
            let c = COLOURS[gi % COLOURS.len()];
            let x = 80 + 130 * gi as i32;
            root.draw(&Rectangle::new([(x, 34), (x + 14, 46)], c.filled()))
                .map_err(plot_err)?;
            root.draw(&Text::new(g.clone(), (x + 18, 34), ("sans-serif", 13)))
                .map_err(plot_err)?;
        }
        root.present().map_err(plot_err)?;
    }
    Ok(svg)
}

/// What [`write_report`] made.
#[derive(Clone, Debug)]
pub struct ReportFiles {
    /// The page.
    pub index: PathBuf,
    /// The plots beside it.
    pub plots: Vec<PathBuf>,
}

/// Columns of parameters that take two or more numeric values (plotted against).
fn numeric_params(manifest: &Manifest, rows: &[Row]) -> Vec<String> {
    manifest
        .columns
        .iter()
        .filter(|c| {
            let mut vals: Vec<f64> = rows.iter().filter_map(|r| num(r.params.get(*c))).collect();
            vals.sort_by(f64::total_cmp);
            vals.dedup();
            vals.len() >= 2
        })
        .cloned()
        .collect()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// Writes `out/report/index.html` (and its SVG plots) from the sweep in `out`.
///
/// # Errors
/// When the manifest or the results cannot be read, or a file cannot be written.
pub fn write_report(out: &Path) -> Result<ReportFiles, String> {
    let manifest = read_manifest(out)?;
    let (rows, missing) = gather_rows(out, &manifest);
    let dir = out.join("report");
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let metrics: Vec<String> = metric_columns(&rows)
        .into_iter()
        .filter(|m| !m.starts_with("ms."))
        .collect();
    let times: Vec<String> = metric_columns(&rows)
        .into_iter()
        .filter(|m| m.starts_with("ms."))
        .collect();
    let graphs: Vec<String> = {
        let mut g: Vec<String> = Vec::new();
        for r in &rows {
            if !g.contains(&r.graph) {
                g.push(r.graph.clone());
            }
        }
        g
    };
    let inputs: Vec<String> = {
        let mut g: Vec<String> = Vec::new();
        for r in &rows {
            if !g.contains(&r.input) {
                g.push(r.input.clone());
            }
        }
        g
    };
    let ok_rows: Vec<&Row> = rows.iter().filter(|r| r.status == "ok").collect();

    // Plots.
    let mut plots = Vec::new();
    let mut plot_html = String::new();
    let params = numeric_params(&manifest, &rows);
    for m in &metrics {
        for p in &params {
            let mut series: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
            // Mean over inputs (and any other parameter) at each value of `p`, per graph.
            let mut acc: BTreeMap<(String, u64), (f64, Vec<f64>)> = BTreeMap::new();
            for r in &ok_rows {
                if let (Some(x), Some(y)) = (num(r.params.get(p)), num(r.metrics.get(m))) {
                    acc.entry((r.graph.clone(), x.to_bits()))
                        .or_insert((x, Vec::new()))
                        .1
                        .push(y);
                }
            }
            for ((g, _), (x, ys)) in acc {
                series.entry(g).or_default().push((x, mean(&ys)));
            }
            if series.values().all(|s| s.len() < 2) {
                continue;
            }
            let name = format!(
                "plot_{}_vs_{}.svg",
                crate::spec::sanitize(m),
                crate::spec::sanitize(p)
            );
            let svg = line_plot(&format!("{m} against {p}"), p, m, &series)?;
            let path = dir.join(&name);
            write_atomic(&path, svg.as_bytes())
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
            let _ = writeln!(
                plot_html,
                "<figure><img src=\"{name}\" alt=\"{0}\" width=\"520\" height=\"340\"><figcaption>{0}</figcaption></figure>",
                esc(&format!(
                    "{m} against {p} (mean over inputs; one line per graph)"
                ))
            );
            plots.push(path);
        }
        let mut value: BTreeMap<(String, String), f64> = BTreeMap::new();
        let mut acc: BTreeMap<(String, String), Vec<f64>> = BTreeMap::new();
        for r in &ok_rows {
            if let Some(y) = num(r.metrics.get(m)) {
                acc.entry((r.input.clone(), r.graph.clone()))
                    .or_default()
                    .push(y);
            }
        }
        for (k, v) in acc {
            value.insert(k, mean(&v));
        }
        if value.is_empty() {
            continue;
        }
        let name = format!("bars_{}.svg", crate::spec::sanitize(m));
        let svg = bar_plot(&format!("{m} per input"), m, &inputs, &graphs, &value)?;
        let path = dir.join(&name);
        write_atomic(&path, svg.as_bytes())
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        let _ = writeln!(
            plot_html,
            "<figure><img src=\"{name}\" alt=\"{0}\"><figcaption>{0}</figcaption></figure>",
            esc(&format!(
                "{m} per input (mean over points; one bar per graph)"
            ))
        );
        plots.push(path);
    }

    // Summary: mean of each metric per graph.
    let mut summary =
        String::from("<table class=\"summary\"><thead><tr><th>graph</th><th>runs</th>");
    for m in &metrics {
        let _ = write!(summary, "<th>mean {}</th>", esc(m));
    }
    summary.push_str("</tr></thead><tbody>");
    for g in &graphs {
        let rs: Vec<&&Row> = ok_rows.iter().filter(|r| &r.graph == g).collect();
        let _ = write!(summary, "<tr><td>{}</td><td>{}</td>", esc(g), rs.len());
        for m in &metrics {
            let v: Vec<f64> = rs.iter().filter_map(|r| num(r.metrics.get(m))).collect();
            if v.is_empty() {
                summary.push_str("<td></td>");
            } else {
                let _ = write!(summary, "<td>{:.4}</td>", mean(&v));
            }
        }
        summary.push_str("</tr>");
    }
    summary.push_str("</tbody></table>");

    // The results table.
    let mut table = String::from("<table id=\"results\" class=\"sortable\"><thead><tr>");
    let mut head: Vec<String> = ["run", "graph", "input", "point"]
        .map(String::from)
        .to_vec();
    head.extend(manifest.columns.iter().cloned());
    head.extend(metrics.iter().cloned());
    head.extend(times.iter().cloned());
    head.extend(["wall ms", "computed", "cached", "status", "record"].map(String::from));
    for (i, h) in head.iter().enumerate() {
        let _ = write!(
            table,
            "<th data-col=\"{i}\" title=\"click to sort\">{}</th>",
            esc(h)
        );
    }
    table.push_str("</tr></thead><tbody>");
    for r in &rows {
        let _ = write!(
            table,
            "<tr id=\"{}\"><td><a href=\"#img-{}\">{}</a></td><td>{}</td><td>{}</td><td data-v=\"{}\">{}</td>",
            esc(&r.run),
            esc(&r.run),
            esc(&r.run),
            esc(&r.graph),
            esc(&r.input),
            r.point,
            r.point
        );
        for c in &manifest.columns {
            let (shown, key) = cell(r.params.get(c));
            let _ = write!(table, "<td data-v=\"{}\">{}</td>", esc(&key), esc(&shown));
        }
        for c in metrics.iter().chain(&times) {
            let (shown, key) = cell(r.metrics.get(c));
            let _ = write!(table, "<td data-v=\"{}\">{}</td>", esc(&key), esc(&shown));
        }
        let _ = write!(
            table,
            "<td data-v=\"{0}\">{0:.1}</td><td>{1}</td><td>{2}</td><td class=\"{3}\" title=\"{4}\">{3}</td>",
            r.wall_ms,
            r.computed,
            r.cached,
            esc(&r.status),
            esc(r.error.as_deref().unwrap_or(""))
        );
        match &r.record {
            Some(rec) if out.join(rec).is_file() => {
                let _ = write!(table, "<td><a href=\"{}\">record</a></td>", esc(&href(rec)));
            }
            _ => table.push_str("<td></td>"),
        }
        table.push_str("</tr>");
    }
    table.push_str("</tbody></table>");

    // Image grid: one row per (graph, point), one column per input.
    let mut grid = String::new();
    let mut points: Vec<(String, usize)> = Vec::new();
    for r in &rows {
        if !points.contains(&(r.graph.clone(), r.point)) {
            points.push((r.graph.clone(), r.point));
        }
    }
    let has_images = rows.iter().any(|r| !r.images.is_empty());
    if has_images {
        for (g, p) in &points {
            let first = rows.iter().find(|r| &r.graph == g && r.point == *p);
            let params: Vec<String> = first
                .map(|r| {
                    r.params
                        .iter()
                        .map(|(k, v)| format!("{k}={}", cell(Some(v)).0))
                        .collect()
                })
                .unwrap_or_default();
            let _ = write!(
                grid,
                "<h3>{} · point {} <small>{}</small></h3><div class=\"grid\">",
                esc(g),
                p,
                esc(&params.join(" "))
            );
            for r in rows.iter().filter(|r| &r.graph == g && r.point == *p) {
                let _ = write!(
                    grid,
                    "<div class=\"cell\" id=\"img-{}\"><div class=\"cap\"><a href=\"#{}\">{}</a></div>",
                    esc(&r.run),
                    esc(&r.run),
                    esc(&r.input)
                );
                for img in &r.images {
                    if out.join(img).is_file() {
                        let name = img.rsplit('/').next().unwrap_or(img);
                        let _ = write!(
                            grid,
                            "<a href=\"{0}\"><img loading=\"lazy\" src=\"{0}\" alt=\"{1}\" title=\"{1}\"></a>",
                            esc(&href(img)),
                            esc(name)
                        );
                    }
                }
                grid.push_str("</div>");
            }
            grid.push_str("</div>");
        }
    }

    let title = manifest
        .description
        .clone()
        .unwrap_or_else(|| manifest.sweep.clone());
    let missing_note = if missing.is_empty() {
        String::new()
    } else {
        format!(
            "<p class=\"warn\">{} of {} runs have no results yet.</p>",
            missing.len(),
            manifest.runs.len()
        )
    };
    let failed = rows.iter().filter(|r| r.status != "ok").count();
    let mut html = String::new();
    let _ = write!(
        html,
        r#"<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<meta name="viewport" content="width=device-width, initial-scale=1">
<link rel="icon" href="data:,">
<style>
body {{ font: 14px/1.4 system-ui, sans-serif; margin: 1.5em; color: #222; }}
h1 {{ font-size: 1.4em; margin-bottom: 0.2em; }}
.meta {{ color: #666; margin-top: 0; }}
table {{ border-collapse: collapse; margin: 0.5em 0 1.5em; }}
th, td {{ border: 1px solid #ddd; padding: 3px 7px; text-align: right; white-space: nowrap; }}
th {{ background: #f3f3f3; cursor: pointer; position: sticky; top: 0; }}
td:nth-child(-n+3) {{ text-align: left; }}
tr:target {{ background: #fff4c0; }}
.failed {{ color: #b00; font-weight: bold; }}
.warn {{ color: #b60; }}
.scroll {{ overflow-x: auto; max-height: 70vh; }}
figure {{ display: inline-block; margin: 0 1em 1em 0; }}
figcaption {{ color: #555; font-size: 0.9em; }}
.grid {{ display: flex; flex-wrap: wrap; gap: 10px; margin-bottom: 1em; }}
.cell {{ border: 1px solid #ddd; padding: 4px; }}
.cell img {{ width: 128px; height: auto; image-rendering: pixelated; margin-right: 3px; vertical-align: top; }}
.cap {{ font-size: 0.85em; margin-bottom: 3px; }}
small {{ color: #666; font-weight: normal; }}
</style></head><body>
<h1>{title}</h1>
<p class="meta">sweep <code>{sweep}</code> · {runs} runs · {nrows} with results · {failed} failed · {graphs} graphs · {inputs} inputs</p>
{missing_note}
<h2>Summary</h2>
{summary}
<h2>Plots</h2>
{plot_html}
<h2>Results</h2>
<p class="meta">Click a column to sort. Each run links to its images and its run record; <a href="../results.csv">results.csv</a>, <a href="../results.json">results.json</a>, <a href="../manifest.json">manifest.json</a>.</p>
<div class="scroll">{table}</div>
{grid_head}
{grid}
<script>
document.querySelectorAll("table.sortable th").forEach(function (th) {{
  th.addEventListener("click", function () {{
    var table = th.closest("table"), body = table.tBodies[0], col = +th.dataset.col;
    var asc = th.dataset.dir !== "asc";
    table.querySelectorAll("th").forEach(function (h) {{ delete h.dataset.dir; }});
    th.dataset.dir = asc ? "asc" : "desc";
    var key = function (tr) {{
      var td = tr.children[col]; var v = td.dataset.v !== undefined ? td.dataset.v : td.textContent;
      var n = parseFloat(v); return isNaN(n) ? v : n;
    }};
    Array.from(body.rows).sort(function (a, b) {{
      var x = key(a), y = key(b);
      var c = (typeof x === "number" && typeof y === "number") ? x - y : String(x).localeCompare(String(y));
      return asc ? c : -c;
    }}).forEach(function (tr) {{ body.appendChild(tr); }});
  }});
}});
</script>
</body></html>
"#,
        title = esc(&title),
        sweep = esc(&manifest.sweep),
        runs = manifest.runs.len(),
        nrows = rows.len(),
        graphs = graphs.len(),
        inputs = inputs.len(),
        grid_head = if has_images {
            "<h2>Images per point</h2>"
        } else {
            ""
        },
    );
    let index = dir.join("index.html");
    write_atomic(&index, html.as_bytes())
        .map_err(|e| format!("cannot write {}: {e}", index.display()))?;
    Ok(ReportFiles { index, plots })
}
