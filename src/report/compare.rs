//! `nsbsim compare`: several runs of one world overlaid on log-scale error
//! plots, with a table of settling times and steady-state errors.

use std::path::{Path, PathBuf};

use crate::log::INNER_TOLERANCE;

use super::figures::{LineChart, Series};
use super::html;
use super::jobs::{write_pages, Job};
use super::run_data::{list_ids, shown_agents, Run};
use super::table::CompareRow;
use super::ticks::Quantity;
use super::trajectories::{overlay_figure, plane_size};
use super::{ReportError, ReportFiles};
use crate::output::Input;

pub(crate) fn max_all(values: impl Iterator<Item = Option<f64>>) -> Option<f64> {
    let mut best: Option<f64> = None;
    for v in values {
        let v = v?;
        best = Some(best.map_or(v, |b: f64| b.max(v)));
    }
    best
}

fn compare_row(run: &Run, label: String) -> CompareRow {
    let s = &run.summary;
    let (rms_error, rms_window) = run.ticks.tail_rms();
    let final_max_error = run
        .ticks
        .final_errors
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    CompareRow {
        label,
        controller: run.controller.clone(),
        file: run.file_name(),
        world: run.world.name.clone(),
        settled: if s.agents.is_empty() {
            None
        } else {
            max_all(s.agents.iter().map(|a| a.settled_since))
        },
        inner_settled: if s.agents.is_empty() {
            None
        } else {
            max_all(s.agents.iter().map(|a| a.inner_settled_since))
        },
        final_max_error,
        rms_error,
        rms_window,
        formation_tolerance: s.formation_tolerance,
    }
}

/// Distinct labels `controller (file)`, numbered where two would be the same.
fn run_labels(runs: &[Run]) -> Vec<String> {
    let base: Vec<String> = runs
        .iter()
        .map(|r| format!("{} ({})", r.controller, r.file_name()))
        .collect();
    let mut out = Vec::with_capacity(base.len());
    for (i, b) in base.iter().enumerate() {
        let same = base.iter().filter(|o| *o == b).count();
        if same > 1 {
            let nth = base[..=i].iter().filter(|o| *o == b).count();
            out.push(format!("{b} #{nth}"));
        } else {
            out.push(b.clone());
        }
    }
    out
}

/// `name` as one path component: separators and control characters become
/// `_`; `fallback` when nothing (or only dots) would be left.
pub(crate) fn safe_stem(name: &str, fallback: &str) -> String {
    let safe: String = name
        .chars()
        .map(|c| {
            if c == '/' || c == '\\' || c.is_control() {
                '_'
            } else {
                c
            }
        })
        .collect();
    if safe.is_empty() || safe.chars().all(|c| c == '.') {
        fallback.to_string()
    } else {
        safe
    }
}

/// The default output directory of `nsbsim compare`: `reports/compare-<world name>/`,
/// the world being the first log's.
pub(crate) fn default_compare_dir(world_name: &str) -> PathBuf {
    let stem = safe_stem(world_name, "");
    let name = if stem.is_empty() {
        "compare".to_string()
    } else {
        format!("compare-{stem}")
    };
    PathBuf::from("reports").join(name)
}

pub(crate) fn load_runs(logs: &[PathBuf]) -> Result<Vec<Run>, ReportError> {
    if logs.is_empty() {
        return Err(ReportError::NoLogs);
    }
    logs.iter().map(|p| Run::load(p)).collect()
}

/// Overlays the runs' errors on log scales and writes the comparison table.
pub fn write_compare(logs: &[PathBuf], out_dir: &Path) -> Result<ReportFiles, ReportError> {
    compare_runs(&load_runs(logs)?, out_dir)
}

pub(crate) fn compare_runs(runs: &[Run], out_dir: &Path) -> Result<ReportFiles, ReportError> {
    let inputs: Vec<Input> = runs
        .iter()
        .map(|r| Input {
            what: "a compared log",
            path: &r.path,
        })
        .collect();
    let labels = run_labels(runs);
    let jobs = compare_jobs(runs, &labels);
    let rows: Vec<CompareRow> = runs
        .iter()
        .zip(&labels)
        .map(|(r, l)| compare_row(r, l.clone()))
        .collect();
    let table = Some(super::table::compare_table(&rows));
    write_pages(
        out_dir,
        &jobs,
        &inputs,
        compare_warnings(runs),
        table,
        |figures, warnings| html::compare_page(runs, &rows, figures, warnings),
    )
}

/// Each run's warnings, and one when the runs are of different worlds.
fn compare_warnings(runs: &[Run]) -> Vec<String> {
    let mut warnings: Vec<String> = runs.iter().flat_map(Run::warnings).collect();
    let mut worlds: Vec<&str> = runs.iter().map(|r| r.world.name.as_str()).collect();
    worlds.dedup();
    if worlds.len() > 1 {
        warnings.push(format!(
            "these runs are of different worlds ({}); the comparison may mean little",
            worlds.join(", ")
        ));
    }
    warnings
}

/// A log-scale chart over time with one bound line.
fn log_chart(title: &str, y: &str, series: Vec<Series>, hline: (f64, String)) -> LineChart {
    LineChart {
        title: title.into(),
        x_label: "t [s]".into(),
        y_label: y.into(),
        series,
        log_y: true,
        hlines: vec![hline],
        note: None,
    }
}

/// The comparison's three charts: the largest position and inner-loop
/// errors per run, and every agent's position error coloured by run. The
/// inner-loop chart shows the runs whose law logs `q_tilde` (none: no chart).
fn compare_jobs(runs: &[Run], labels: &[String]) -> Vec<Job> {
    let tol = runs[0].world.checks.formation_tolerance;
    let max_of = |q_tilde: bool| -> Vec<Series> {
        runs.iter()
            .zip(labels)
            .enumerate()
            .filter(|(_, (r, _))| !q_tilde || r.logs("q_tilde.x"))
            .map(|(k, (r, l))| Series::new(l.clone(), r.ticks.max_series(q_tilde)).with_color(k))
            .collect()
    };
    let without: Vec<&str> = runs
        .iter()
        .zip(labels)
        .filter(|(r, _)| !r.logs("q_tilde.x"))
        .map(|(_, l)| l.as_str())
        .collect();
    let mut q_tilde = log_chart(
        "Largest inner-loop error ‖q − q_r‖ over the agents (log scale)",
        "max ‖q − q_r‖ [m]",
        max_of(true),
        (
            INNER_TOLERANCE,
            format!("inner tolerance {INNER_TOLERANCE} m"),
        ),
    );
    q_tilde.note = (!without.is_empty())
        .then(|| format!("{}: the law logs no q̃ (no inner loop)", without.join(", ")));
    let q_tilde =
        (without.len() < runs.len()).then(|| Job::Line("compare_q_tilde".into(), q_tilde));
    let mut jobs = vec![Job::Line(
        "compare_position_error".into(),
        log_chart(
            "Largest position error over the agents (log scale)",
            "max ‖q − P(t)‖ [m]",
            max_of(false),
            (tol, format!("formation tolerance {tol} m")),
        ),
    )];
    jobs.extend(q_tilde);
    jobs.extend([
        Job::Line(
            "compare_position_error_agents".into(),
            every_agent_chart(runs, labels, tol),
        ),
        trajectories_job(runs, labels),
    ]);
    jobs
}

/// Every run's paths in one plane.
fn trajectories_job(runs: &[Run], labels: &[String]) -> Job {
    let plane = overlay_figure(runs, labels);
    let size = plane_size(&plane);
    Job::Plane("compare_trajectories".into(), plane, size)
}

/// Every agent of every run, coloured by run (the paper's Figures 4(a)/(b) in one plot).
fn every_agent_chart(runs: &[Run], labels: &[String], tol: f64) -> LineChart {
    let mut all = Vec::new();
    let mut notes = Vec::new();
    for (k, (r, l)) in runs.iter().zip(labels).enumerate() {
        let (shown, note) = shown_agents(r.agent_count());
        if let Some(n) = note {
            notes.push(format!("{l}: {n}"));
        }
        for (j, &i) in shown.iter().enumerate() {
            let name = if j == 0 {
                format!("{l}, agents {}", list_ids(&shown))
            } else {
                String::new()
            };
            let mut s = Series::new(name, r.series_of(i, Quantity::PositionError)).with_color(k);
            s.dashed = k % 2 == 1;
            all.push(s);
        }
    }
    let mut per_agent = log_chart(
        "Position error of every agent, by run (log scale)",
        "‖q − P(t)‖ [m]",
        all,
        (tol, format!("formation tolerance {tol} m")),
    );
    per_agent.note = (!notes.is_empty()).then(|| notes.join(" · "));
    per_agent
}
