//! `nsbsim report`: every figure of one run (the paper's Figures 2–7 and the
//! parameter estimates) and its `index.html`.

use std::path::{Path, PathBuf};

use crate::log::INNER_TOLERANCE;
use crate::run::checks;

use super::figures::{LineChart, Series};
use super::html;
use super::jobs::{write_pages, Job};
use super::run_data::{pick_agents, ranked, secs, Run, WORST_SHOWN};
use super::ticks::Quantity;
use super::trajectories::{plane_figure, plane_size, zoom_figure};
use super::{ReportError, ReportFiles, FORMATION_COLOR};
use crate::output::Input;

/// The palette's mid grey: the envelope of all agents.
const ENVELOPE_COLOR: usize = 11;

/// The default output directory of `nsbsim report LOG`: `reports/<log file stem>/`.
pub(crate) fn default_report_dir(log: &Path) -> PathBuf {
    let stem = log
        .file_stem()
        .map_or_else(|| "report".into(), |s| s.to_string_lossy().into_owned());
    PathBuf::from("reports").join(stem)
}

/// What the user asks of a report beyond the log.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReportOptions {
    /// Show exactly these agents in the per-agent figures (ids in the log).
    pub agents: Option<Vec<usize>>,
}

/// Writes every figure of one run and `index.html` into `out_dir`.
pub fn write_report(log: &Path, out_dir: &Path) -> Result<ReportFiles, ReportError> {
    write_report_with(log, out_dir, &ReportOptions::default())
}

/// [`write_report`] with options: an unknown agent id is an error naming it.
pub(crate) fn write_report_with(
    log: &Path,
    out_dir: &Path,
    opts: &ReportOptions,
) -> Result<ReportFiles, ReportError> {
    let run = Run::load(log)?;
    let n = run.agent_count();
    if let Some(ids) = &opts.agents {
        let unknown: Vec<usize> = ids.iter().copied().filter(|&i| i >= n).collect();
        if !unknown.is_empty() || ids.is_empty() {
            return Err(ReportError::UnknownAgents {
                path: log.into(),
                unknown,
                count: n,
            });
        }
    }
    let inputs = [Input {
        what: "the log",
        path: log,
    }];
    let jobs = report_jobs(&run, opts.agents.as_deref());
    let results = checks::evaluate(&run.world, &run.summary);
    write_pages(
        out_dir,
        &jobs,
        &inputs,
        run.warnings(),
        None,
        |figures, warnings| html::report_page(&run, figures, &results, warnings),
    )
}

/// Every figure of the report, in page order. Each per-agent figure shows
/// its own worst agents (and the worst by final error) unless the user chose.
fn report_jobs(run: &Run, chosen: Option<&[usize]>) -> Vec<Job> {
    let s = &run.summary.agents;
    let by_error = ranked(s.iter().map(|a| Some(a.final_position_error)));
    let with_error = |mut v: Vec<usize>| {
        v.truncate(WORST_SHOWN);
        v.extend(by_error.first());
        v
    };
    let errors = with_error(by_error.clone());
    let forces = with_error(ranked(s.iter().map(|a| a.peak_force.map(|e| e.value))));
    let clearances = with_error(ranked(s.iter().map(|a| a.min_clearance.map(|e| -e.value))));
    let per = |worst: &[usize], what: &str| PerAgent::new(run, chosen, worst, what);
    let traj = per(&errors, "final position error");
    let mut jobs = trajectory_jobs(run, &traj.shown, traj.note.as_deref());
    jobs.extend(force_jobs(&per(&forces, "peak force")));
    jobs.extend(error_jobs(&traj));
    jobs.extend(clearance_job(&per(&clearances, "smallest clearance")));
    jobs.extend(theta_jobs(&traj));
    jobs
}

/// The agents a per-agent chart shows, and how to chart them.
struct PerAgent<'a> {
    run: &'a Run,
    shown: Vec<usize>,
    note: Option<String>,
}

impl<'a> PerAgent<'a> {
    fn new(run: &'a Run, chosen: Option<&[usize]>, worst: &[usize], what: &str) -> Self {
        let (shown, note) = pick_agents(run.agent_count(), chosen, worst, what);
        PerAgent { run, shown, note }
    }
}

impl PerAgent<'_> {
    /// One series of `f` per shown agent, coloured by its place in the list;
    /// when not every agent is shown, then the envelope of all of them (max
    /// and min dashed, the median solid, in grey).
    fn series(&self, q: Quantity) -> Vec<Series> {
        let mut out: Vec<Series> = self
            .shown
            .iter()
            .enumerate()
            .map(|(k, &i)| {
                Series::new(self.run.agent_label(i), self.run.series_of(i, q)).with_color(k)
            })
            .collect();
        let n = self.run.agent_count();
        if self.shown.len() < n {
            if let Some([lo, median, hi]) = self.run.ticks.envelope(q) {
                out.push(
                    Series::new(format!("max of all {n} agents"), hi)
                        .with_color(ENVELOPE_COLOR)
                        .dashed(),
                );
                out.push(
                    Series::new(format!("median of all {n} agents"), median)
                        .with_color(ENVELOPE_COLOR),
                );
                out.push(
                    Series::new(format!("min of all {n} agents"), lo)
                        .with_color(ENVELOPE_COLOR)
                        .dashed(),
                );
            }
        }
        out
    }

    fn chart(&self, title: &str, y_label: &str, series: Vec<Series>) -> LineChart {
        LineChart {
            title: title.to_string(),
            x_label: "t [s]".into(),
            y_label: y_label.to_string(),
            series,
            note: self.note.clone(),
            ..LineChart::default()
        }
    }
}

/// The trajectories, and the same cut to the obstacles when there are any (Figures 2, 5).
fn trajectory_jobs(run: &Run, shown: &[usize], note: Option<&str>) -> Vec<Job> {
    let plane = plane_figure(run, shown, note);
    let size = plane_size(&plane);
    match zoom_figure(run, &plane) {
        Some(zoom) => {
            let zoom_size = plane_size(&zoom);
            vec![
                Job::Plane("trajectories".into(), plane, size),
                Job::Plane("trajectories_obstacles".into(), zoom, zoom_size),
            ]
        }
        None => vec![Job::Plane("trajectories".into(), plane, size)],
    }
}

/// Control forces per axis with the ±max_force bounds (Figure 3).
fn force_jobs(per: &PerAgent) -> Vec<Job> {
    let mut bounds: Vec<f64> = per
        .shown
        .iter()
        .filter_map(|&i| per.run.world.agents.get(i).map(|a| a.max_force))
        .collect();
    bounds.sort_by(f64::total_cmp);
    bounds.dedup();
    [(0, "x"), (1, "y")]
        .into_iter()
        .map(|(axis, name)| {
            let mut c = per.chart(
                &format!("Control force τ{name} per agent"),
                &format!("τ{name} [N]"),
                per.series(Quantity::Force(axis)),
            );
            for &b in &bounds {
                c.hlines.push((b, format!("+max_force {} N", secs(b))));
                c.hlines.push((-b, format!("−max_force {} N", secs(b))));
            }
            Job::Line(format!("force_{name}"), c)
        })
        .collect()
}

/// Position errors and inner-loop errors, linear and log (Figures 4, 7).
fn error_jobs(per: &PerAgent) -> Vec<Job> {
    let tol = per.run.world.checks.formation_tolerance;
    let mut jobs = Vec::new();
    for log_y in [false, true] {
        let suffix = if log_y { "_log" } else { "" };
        let scale = if log_y { " (log scale)" } else { "" };
        let mut c = per.chart(
            &format!("Position error ‖q − P(t)‖{scale}"),
            "‖q − P(t)‖ [m]",
            per.series(Quantity::PositionError),
        );
        c.log_y = log_y;
        c.hlines.push((tol, format!("formation tolerance {tol} m")));
        jobs.push(Job::Line(format!("position_error{suffix}"), c));
        if !per.run.logs("q_tilde.x") {
            // The law tracks no reference (apf, cbf, a user's law): no inner loop to show.
            continue;
        }
        let mut c = per.chart(
            &format!("Inner-loop error ‖q − q_r‖{scale}"),
            "‖q − q_r‖ [m]",
            per.series(Quantity::QTilde),
        );
        c.log_y = log_y;
        c.hlines.push((
            INNER_TOLERANCE,
            format!("inner tolerance {INNER_TOLERANCE} m"),
        ));
        jobs.push(Job::Line(format!("q_tilde{suffix}"), c));
    }
    jobs
}

/// Clearance to the nearest obstacle (Figure 6); none without obstacles.
fn clearance_job(per: &PerAgent) -> Option<Job> {
    if per.run.world.obstacles.is_empty() {
        return None;
    }
    let av = &per.run.world.missions.avoidance;
    let mut c = per.chart(
        "Clearance to the nearest obstacle",
        "clearance [m]",
        per.series(Quantity::Clearance),
    );
    c.hlines = vec![
        (
            av.safe_distance,
            format!("safe_distance {} m", av.safe_distance),
        ),
        (
            av.activation_distance,
            format!("activation_distance {} m", av.activation_distance),
        ),
    ];
    Some(Job::Line("clearance".into(), c))
}

/// Parameter estimates against the true values (dashed), for a law that
/// logs them (`theta.mass`, …: the NSB law, `orca`).
fn theta_jobs(per: &PerAgent) -> Vec<Job> {
    let components = [
        ("mass", "Θ₁, mass m [kg]", "mass", "theta.mass"),
        (
            "damping",
            "Θ₂, damping d [N·s/m]",
            "damping",
            "theta.damping",
        ),
        ("gx", "Θ₃, bias term gx [N]", "bias term gx", "theta.bias_x"),
        ("gy", "Θ₄, bias term gy [N]", "bias term gy", "theta.bias_y"),
    ];
    components
        .into_iter()
        .enumerate()
        .filter(|(_, c)| per.run.logs(c.3))
        .map(|(c_idx, (file, y_label, what, _))| {
            let mut series = per.series(Quantity::Theta(c_idx));
            series.extend(true_theta_lines(per, c_idx, what));
            Job::Line(
                format!("theta_{file}"),
                per.chart(
                    &format!("Estimate of the {what} (dashed: true value)"),
                    y_label,
                    series,
                ),
            )
        })
        .collect()
}

/// Dashed lines at the true value of component `c_idx` of Θ: one for all
/// agents when they share it, else one per shown agent.
fn true_theta_lines(per: &PerAgent, c_idx: usize, what: &str) -> Vec<Series> {
    let run = per.run;
    let t0 = run.ticks.t_first.unwrap_or(0.0);
    let t1 = run.ticks.t_last;
    let truths: Vec<(usize, f64)> = per
        .shown
        .iter()
        .enumerate()
        .filter_map(|(k, &i)| {
            run.world
                .agents
                .get(i)
                .map(|a| (k, crate::control::agent_true_theta(a)[c_idx]))
        })
        .collect();
    if truths.windows(2).all(|w| w[0].1 == w[1].1) {
        return truths
            .first()
            .map(|&(_, v)| {
                Series::new(format!("true {what} (all agents)"), vec![(t0, v), (t1, v)])
                    .with_color(FORMATION_COLOR)
                    .dashed()
            })
            .into_iter()
            .collect();
    }
    truths
        .iter()
        .map(|&(k, v)| {
            Series::new(
                format!("true, agent {}", per.shown[k]),
                vec![(t0, v), (t1, v)],
            )
            .with_color(k)
            .dashed()
        })
        .collect()
}
