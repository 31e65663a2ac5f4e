//! The sweep's figures, in `DIR/figures/`:
//! - `<metric>-vs-<key>.png/.svg` for each figure of merit against each
//!   numeric grid key, one line per value of the first other grid key that
//!   takes more than one value; where further keys vary, each point is the
//!   mean over them (the figure says so);
//! - `<metric>-vs-<key>.png` scatters for each numeric random key, one point per sample.
//!
//! Lines use the report layer's `LineChart`; scatters are drawn here with plotters.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::metric::Metric;
use super::run::{PlanRecord, RunRecord};
use super::SweepError;
use crate::report::figures::{draw_line_chart, LineChart, Series};

const SIZE: (u32, u32) = (800, 500);

fn file_key(key: &str) -> String {
    key.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn numeric(values: &[&str]) -> Option<Vec<f64>> {
    values
        .iter()
        .map(|v| v.parse::<f64>().ok().filter(|x| x.is_finite()))
        .collect()
}

/// Draws every figure; returns the image files (PNG) for the page, in order.
pub(crate) fn draw(
    plan: &PlanRecord,
    records: &[(usize, RunRecord)],
    dir: &Path,
) -> Result<Vec<PathBuf>, SweepError> {
    let out = dir.join("figures");
    std::fs::create_dir_all(&out).map_err(|e| SweepError::io(&out, e))?;
    let metrics: Vec<Metric> = plan
        .metrics
        .iter()
        .copied()
        .filter(|m| *m != Metric::WallTime)
        .collect();
    let column = |k: usize| -> Vec<&str> {
        records
            .iter()
            .map(|(i, _)| plan.runs[*i].params[k].as_str())
            .collect()
    };
    let distinct = |k: usize| -> Vec<String> {
        let mut seen: Vec<String> = Vec::new();
        for r in &plan.runs {
            if !seen.contains(&r.params[k]) {
                seen.push(r.params[k].clone());
            }
        }
        seen
    };
    let mut files = Vec::new();
    let grid = plan.grid_keys.len();
    for (p, key) in plan.grid_keys.iter().enumerate() {
        let xs_text = column(p);
        let Some(xs) = numeric(&xs_text) else {
            continue;
        };
        if distinct(p).len() < 2 {
            continue;
        }
        let series_key = (0..grid).find(|&q| q != p && distinct(q).len() > 1);
        let others = (0..grid)
            .filter(|&q| q != p && Some(q) != series_key && distinct(q).len() > 1)
            .count()
            + usize::from(!plan.random_keys.is_empty());
        for m in &metrics {
            // (series value) -> x -> (sum, n)
            let mut lines: BTreeMap<usize, BTreeMap<u64, (f64, f64, usize)>> = BTreeMap::new();
            let order = series_key.map(distinct).unwrap_or_default();
            for (row, (i, r)) in records.iter().enumerate() {
                let Some(y) = r.metrics.get(m.name()).copied().flatten() else {
                    continue;
                };
                let s = series_key.map_or(0, |q| {
                    order
                        .iter()
                        .position(|v| *v == plan.runs[*i].params[q])
                        .unwrap_or(0)
                });
                let x = xs[row];
                let e = lines
                    .entry(s)
                    .or_default()
                    .entry(x.to_bits())
                    .or_insert((x, 0.0, 0));
                e.1 += y;
                e.2 += 1;
            }
            if lines.is_empty() {
                continue;
            }
            let series = lines
                .iter()
                .map(|(s, pts)| {
                    let mut points: Vec<(f64, f64)> = pts
                        .values()
                        .map(|(x, sum, n)| (*x, sum / *n as f64))
                        .collect();
                    points.sort_by(|a, b| a.0.total_cmp(&b.0));
                    let label = series_key.map_or(String::new(), |q| {
                        format!("{} = {}", plan.keys[q], order[*s])
                    });
                    Series::new(label, points).with_color(*s)
                })
                .collect();
            let chart = LineChart {
                title: format!("{} against {key}", m.name()),
                x_label: key.clone(),
                y_label: m.label().to_string(),
                series,
                note: (others > 0)
                    .then(|| "each point: the mean over the other swept keys".to_string()),
                ..LineChart::default()
            };
            let stem = format!("{}-vs-{}", m.name(), file_key(key));
            let png = out.join(format!("{stem}.png"));
            draw_line_chart(&chart, &png, &out.join(format!("{stem}.svg")), SIZE)
                .map_err(|e| SweepError::Other(e.to_string()))?;
            files.push(png);
        }
    }
    for (j, key) in plan.random_keys.iter().enumerate() {
        let k = grid + j;
        let Some(xs) = numeric(&column(k)) else {
            continue;
        };
        for m in &metrics {
            let points: Vec<(f64, f64)> = records
                .iter()
                .zip(&xs)
                .filter_map(|((_, r), x)| {
                    r.metrics.get(m.name()).copied().flatten().map(|y| (*x, y))
                })
                .collect();
            if points.is_empty() {
                continue;
            }
            let png = out.join(format!("{}-vs-{}.png", m.name(), file_key(key)));
            scatter(
                &png,
                &format!("{} against {key} (random samples)", m.name()),
                key,
                m.label(),
                &points,
            )?;
            files.push(png);
        }
    }
    Ok(files)
}

fn span(values: impl Iterator<Item = f64> + Clone) -> std::ops::Range<f64> {
    let lo = values.clone().fold(f64::INFINITY, f64::min);
    let hi = values.fold(f64::NEG_INFINITY, f64::max);
    let pad = if hi > lo {
        (hi - lo) * 0.05
    } else {
        lo.abs().max(1.0) * 0.05
    };
    (lo - pad)..(hi + pad)
}

/// One point per sample, written whole through a temporary file
/// ([`crate::output::write_output`]: never through a symlink or into a FIFO);
/// errors name the figure's own `path`.
fn scatter(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    points: &[(f64, f64)],
) -> Result<(), SweepError> {
    crate::output::write_output(path, &[], |tmp| {
        let fail = |e: String| SweepError::Other(format!("figure {}: {e}", path.display()));
        if !crate::report::figures::fonts_ready() {
            return Err(fail(
                "the bundled DejaVu Sans font could not be loaded".into(),
            ));
        }
        crate::report::figures::draw_png(tmp, SIZE, |root| {
            scatter_on(root, title, x_label, y_label, points).map_err(|e| e.to_string())
        })
        .map_err(fail)
    })
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn scatter_on<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    points: &[(f64, f64)],
) -> DrawResult<DB> {
    let xr = span(points.iter().map(|p| p.0));
    let yr = span(points.iter().map(|p| p.1));
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(xr, yr)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .draw()?;
    chart.draw_series(
        points
            .iter()
            .map(|&p| Circle::new(p, 3, RGBColor(31, 119, 180).filled())),
    )?;
    Ok(())
}
