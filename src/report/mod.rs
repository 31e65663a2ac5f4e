//! `nsbsim report` and `nsbsim compare`: figures and an offline HTML page,
//! built from run logs alone (the world is the one embedded in the log).
//!
//! [`write_report`] draws, for one log, the paper's figures: trajectories in
//! the plane with obstacles and their rings (Figures 2, 5), control forces
//! (Figure 3), position and inner-loop errors (Figures 4, 7), clearances
//! (Figure 6) and the parameter estimates against the true values.
//! [`write_compare`] overlays several runs of one world on log-scale error
//! plots with a table of settling times and steady-state errors.
//! Every figure is written as PNG and SVG; `index.html` shows them all.

pub mod figures;
mod html;

use std::path::{Path, PathBuf};

use figures::{
    Circle, CircleStyle, FigureError, LineChart, Marker, MarkerKind, PlaneFigure, Polygon, Series,
};

use crate::geometry::{offset_ring, segment_rings, PlacedShape};
use crate::log::{read_log, AgentMsg, LogData, LogReadError};
use crate::log::{RunSummary, INNER_TOLERANCE};
use crate::math::Vec2;
use crate::run::checks;
use crate::world::{Obstacle, World};

/// Pixel size of the time charts.
pub const CHART_SIZE: (u32, u32) = (1000, 700);
/// Width of the trajectory figure; its height follows the scene's aspect ratio.
pub const PLANE_WIDTH: u32 = 1200;
/// Per-agent figures show at most this many agents.
pub const MAX_AGENTS_SHOWN: usize = 10;
/// Window of the steady-state RMS error in `compare`, s.
pub const RMS_WINDOW: f64 = 10.0;
/// Palette indices of the safety and activation rings.
const SAFE_COLOR: usize = 10;
const ACTIVATION_COLOR: usize = 11;
/// Palette index of the desired formation and the true parameters (dark grey).
const FORMATION_COLOR: usize = 12;

#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error(transparent)]
    Read(#[from] LogReadError),
    #[error("{path} holds no world (no world.toml or resolved.toml attachment)")]
    NoWorld { path: PathBuf },
    #[error("{path}: the embedded world does not parse: {message}")]
    World { path: PathBuf, message: String },
    #[error("{path} holds no /agents messages: nothing to plot")]
    NoTicks { path: PathBuf },
    #[error("compare needs at least one log")]
    NoLogs,
    #[error(transparent)]
    Figure(#[from] FigureError),
    #[error("cannot write {path}: {source}")]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// One figure as written: both files and what it shows.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureFile {
    /// File stem, e.g. `trajectories`.
    pub name: String,
    pub title: String,
    pub png: PathBuf,
    pub svg: PathBuf,
    /// Pixel size of both files.
    pub size: (u32, u32),
}

/// What a report or a comparison wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportFiles {
    pub dir: PathBuf,
    pub index: PathBuf,
    pub figures: Vec<FigureFile>,
    /// Things the reader should know (a cut-off log, different worlds…).
    pub warnings: Vec<String>,
}

impl ReportFiles {
    /// Every file written, `index.html` last.
    pub fn files(&self) -> Vec<PathBuf> {
        let mut out: Vec<PathBuf> = self
            .figures
            .iter()
            .flat_map(|f| [f.png.clone(), f.svg.clone()])
            .collect();
        out.push(self.index.clone());
        out
    }
}

/// A log with its world and summary.
pub(crate) struct Run {
    pub path: PathBuf,
    pub data: LogData,
    pub world: World,
    pub summary: RunSummary,
    pub controller: String,
    /// How the world was recovered, when not from `resolved.toml`.
    pub world_note: Option<String>,
}

impl Run {
    fn load(path: &Path) -> Result<Run, ReportError> {
        let data = read_log(path)?;
        let (world, world_note) =
            crate::log::world_of(&data, path).map_err(|message| match data.world_text {
                None if data.resolved_text.is_none() => ReportError::NoWorld { path: path.into() },
                _ => ReportError::World {
                    path: path.into(),
                    message,
                },
            })?;
        if data.agents.is_empty() {
            return Err(ReportError::NoTicks { path: path.into() });
        }
        let summary = crate::run::summary_of(&data, &world);
        let controller = data
            .metadata
            .get("controller")
            .cloned()
            .filter(|c| !c.is_empty())
            .unwrap_or_else(|| summary.controller.clone());
        Ok(Run {
            path: path.into(),
            data,
            world,
            summary,
            controller,
            world_note,
        })
    }

    fn file_name(&self) -> String {
        self.path.file_name().map_or_else(
            || self.path.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        )
    }

    fn warnings(&self) -> Vec<String> {
        self.data
            .truncated
            .iter()
            .map(|why| {
                format!(
                    "{}: {why}; figures stop at t = {:.3} s of {} s",
                    self.path.display(),
                    self.data.last_time(),
                    self.world.simulation.duration
                )
            })
            .collect()
    }

    /// Number of agents in the log (and the world).
    fn agent_count(&self) -> usize {
        self.data
            .agents
            .iter()
            .map(|m| m.agents.len())
            .max()
            .unwrap_or(0)
    }

    /// `(t, f(agent))` for every logged tick that has the agent.
    fn series_of(&self, agent: usize, f: impl Fn(&AgentMsg) -> f64) -> Vec<(f64, f64)> {
        self.data
            .agents
            .iter()
            .filter_map(|m| m.agents.get(agent).map(|a| (m.t, f(a))))
            .collect()
    }

    /// `(t, max over agents of f)` per logged tick.
    fn max_series(&self, f: impl Fn(&AgentMsg) -> f64) -> Vec<(f64, f64)> {
        self.data
            .agents
            .iter()
            .filter(|m| !m.agents.is_empty())
            .map(|m| {
                (
                    m.t,
                    m.agents.iter().map(&f).fold(f64::NEG_INFINITY, f64::max),
                )
            })
            .collect()
    }
}

/// The agents a per-agent figure shows, and the note saying so when not all.
fn shown_agents(n: usize) -> (Vec<usize>, Option<String>) {
    if n <= MAX_AGENTS_SHOWN {
        return ((0..n).collect(), None);
    }
    let k = MAX_AGENTS_SHOWN;
    let ids: Vec<usize> = (0..k).map(|j| j * (n - 1) / (k - 1)).collect();
    let list = ids
        .iter()
        .map(usize::to_string)
        .collect::<Vec<_>>()
        .join(", ");
    let note = format!("showing {k} of {n} agents (agents {list}) for readability");
    (ids, Some(note))
}

fn norm(v: [f64; 2]) -> f64 {
    v[0].hypot(v[1])
}

/// Seconds, printed short: `30 s`, `12.5 s`.
fn secs(t: f64) -> String {
    let s = format!("{t:.1}");
    s.strip_suffix(".0").map_or(s.clone(), str::to_string)
}

/// A figure to draw, with its file stem.
enum Job {
    Line(String, LineChart),
    Plane(String, PlaneFigure, (u32, u32)),
}

impl Job {
    fn name(&self) -> &str {
        match self {
            Job::Line(n, _) | Job::Plane(n, _, _) => n,
        }
    }

    fn title(&self) -> &str {
        match self {
            Job::Line(_, c) => &c.title,
            Job::Plane(_, p, _) => &p.title,
        }
    }

    fn size(&self) -> (u32, u32) {
        match self {
            Job::Line(..) => CHART_SIZE,
            Job::Plane(_, _, size) => *size,
        }
    }

    fn draw(&self, dir: &Path) -> Result<FigureFile, FigureError> {
        let png = dir.join(format!("{}.png", self.name()));
        let svg = dir.join(format!("{}.svg", self.name()));
        match self {
            Job::Line(_, c) => figures::draw_line_chart(c, &png, &svg, self.size())?,
            Job::Plane(_, p, size) => figures::draw_plane(p, &png, &svg, *size)?,
        }
        Ok(FigureFile {
            name: self.name().to_string(),
            title: self.title().to_string(),
            png,
            svg,
            size: self.size(),
        })
    }
}

/// Draws every job, on as many threads as there are cores (at most 4), keeping the order.
fn draw_all(jobs: &[Job], dir: &Path) -> Result<Vec<FigureFile>, ReportError> {
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, 4)
        .min(jobs.len().max(1));
    let mut slots: Vec<Option<Result<FigureFile, FigureError>>> =
        (0..jobs.len()).map(|_| None).collect();
    if threads <= 1 {
        for (slot, job) in slots.iter_mut().zip(jobs) {
            *slot = Some(job.draw(dir));
        }
    } else {
        let next = std::sync::atomic::AtomicUsize::new(0);
        let results = std::sync::Mutex::new(&mut slots);
        std::thread::scope(|s| {
            for _ in 0..threads {
                s.spawn(|| loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(job) = jobs.get(i) else { break };
                    let r = job.draw(dir);
                    results.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(r);
                });
            }
        });
    }
    slots
        .into_iter()
        .map(|r| r.expect("every job ran").map_err(ReportError::from))
        .collect()
}

fn create_dir(dir: &Path) -> Result<(), ReportError> {
    std::fs::create_dir_all(dir).map_err(|source| ReportError::Write {
        path: dir.into(),
        source,
    })
}

fn write_index(dir: &Path, page: String) -> Result<PathBuf, ReportError> {
    let index = dir.join("index.html");
    std::fs::write(&index, page).map_err(|source| ReportError::Write {
        path: index.clone(),
        source,
    })?;
    Ok(index)
}

/// The default output directory of `nsbsim report LOG`: `reports/<log file stem>/`.
pub fn default_report_dir(log: &Path) -> PathBuf {
    let stem = log
        .file_stem()
        .map_or_else(|| "report".into(), |s| s.to_string_lossy().into_owned());
    PathBuf::from("reports").join(stem)
}

/// Writes every figure of one run and `index.html` into `out_dir`.
pub fn write_report(log: &Path, out_dir: &Path) -> Result<ReportFiles, ReportError> {
    let run = Run::load(log)?;
    create_dir(out_dir)?;
    let jobs = report_jobs(&run);
    let figures = draw_all(&jobs, out_dir)?;
    let results = checks::evaluate(&run.world, &run.summary);
    let warnings = run.warnings();
    let page = html::report_page(&run, &figures, &results, &warnings);
    let index = write_index(out_dir, page)?;
    Ok(ReportFiles {
        dir: out_dir.into(),
        index,
        figures,
        warnings,
    })
}

fn report_jobs(run: &Run) -> Vec<Job> {
    let n = run.agent_count();
    let (shown, note) = shown_agents(n);
    let label = |i: usize| format!("agent {i}");
    let per_agent = |f: &dyn Fn(&AgentMsg) -> f64| -> Vec<Series> {
        shown
            .iter()
            .enumerate()
            .map(|(k, &i)| Series::new(label(i), run.series_of(i, f)).with_color(k))
            .collect()
    };
    let chart = |title: &str, y_label: &str, series: Vec<Series>| LineChart {
        title: title.to_string(),
        x_label: "t [s]".into(),
        y_label: y_label.to_string(),
        series,
        note: note.clone(),
        ..LineChart::default()
    };
    let plane = plane_figure(run, &shown, note.as_deref());
    let mut jobs = Vec::new();
    if let Some(zoom) = zoom_figure(run, &plane) {
        let size = plane_size(&zoom);
        jobs.push(Job::Plane(
            "trajectories".into(),
            plane.clone(),
            plane_size(&plane),
        ));
        jobs.push(Job::Plane("trajectories_obstacles".into(), zoom, size));
    } else {
        let size = plane_size(&plane);
        jobs.push(Job::Plane("trajectories".into(), plane, size));
    }

    // Control forces per axis with the ±max_force bounds (Figure 3).
    let mut bounds: Vec<f64> = shown
        .iter()
        .filter_map(|&i| run.world.agents.get(i).map(|a| a.max_force))
        .collect();
    bounds.sort_by(f64::total_cmp);
    bounds.dedup();
    for (axis, name) in [(0, "x"), (1, "y")] {
        let mut c = chart(
            &format!("Control force τ{name} per agent"),
            &format!("τ{name} [N]"),
            per_agent(&|a: &AgentMsg| a.force[axis]),
        );
        for &b in &bounds {
            c.hlines.push((b, format!("+max_force {} N", secs(b))));
            c.hlines.push((-b, format!("−max_force {} N", secs(b))));
        }
        jobs.push(Job::Line(format!("force_{name}"), c));
    }

    // Position errors and inner-loop errors, linear and log (Figures 4, 7).
    let tol = run.world.checks.formation_tolerance;
    for log_y in [false, true] {
        let suffix = if log_y { "_log" } else { "" };
        let scale = if log_y { " (log scale)" } else { "" };
        let mut c = chart(
            &format!("Position error ‖q − P(t)‖{scale}"),
            "‖q − P(t)‖ [m]",
            per_agent(&|a: &AgentMsg| a.position_error),
        );
        c.log_y = log_y;
        c.hlines.push((tol, format!("formation tolerance {tol} m")));
        jobs.push(Job::Line(format!("position_error{suffix}"), c));
        let mut c = chart(
            &format!("Inner-loop error ‖q − q_r‖{scale}"),
            "‖q − q_r‖ [m]",
            per_agent(&|a: &AgentMsg| norm(a.q_tilde)),
        );
        c.log_y = log_y;
        c.hlines.push((
            INNER_TOLERANCE,
            format!("inner tolerance {INNER_TOLERANCE} m"),
        ));
        jobs.push(Job::Line(format!("q_tilde{suffix}"), c));
    }

    // Clearance to the nearest obstacle (Figure 6).
    if !run.world.obstacles.is_empty() {
        let av = &run.world.missions.avoidance;
        let mut c = chart(
            "Clearance to the nearest obstacle",
            "clearance [m]",
            per_agent(&|a: &AgentMsg| a.clearance.unwrap_or(f64::NAN)),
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
        jobs.push(Job::Line("clearance".into(), c));
    }

    // Parameter estimates against the true values (dashed).
    let components = [
        ("mass", "Θ₁, mass m [kg]", "mass"),
        ("damping", "Θ₂, damping d [N·s/m]", "damping"),
        ("gx", "Θ₃, bias term gx [N]", "bias term gx"),
        ("gy", "Θ₄, bias term gy [N]", "bias term gy"),
    ];
    for (c_idx, (file, y_label, what)) in components.into_iter().enumerate() {
        let mut series = per_agent(&|a: &AgentMsg| a.theta[c_idx]);
        let t0 = run.data.agents.first().map_or(0.0, |m| m.t);
        let t1 = run.data.last_time();
        let truths: Vec<(usize, f64)> = shown
            .iter()
            .enumerate()
            .filter_map(|(k, &i)| {
                run.world
                    .agents
                    .get(i)
                    .map(|a| (k, crate::control::agent_true_theta(a)[c_idx]))
            })
            .collect();
        let all_same = truths.windows(2).all(|w| w[0].1 == w[1].1);
        if all_same {
            if let Some(&(_, v)) = truths.first() {
                series.push(
                    Series::new(format!("true {what} (all agents)"), vec![(t0, v), (t1, v)])
                        .with_color(FORMATION_COLOR)
                        .dashed(),
                );
            }
        } else {
            for &(k, v) in &truths {
                series.push(
                    Series::new(format!("true, agent {}", shown[k]), vec![(t0, v), (t1, v)])
                        .with_color(k)
                        .dashed(),
                );
            }
        }
        jobs.push(Job::Line(
            format!("theta_{file}"),
            chart(
                &format!("Estimate of the {what} (dashed: true value)"),
                y_label,
                series,
            ),
        ));
    }
    jobs
}

/// Outline and rings of one obstacle, in metres.
fn obstacle_outline(o: &Obstacle) -> Option<Polygon> {
    let points = match o {
        Obstacle::Point { .. } | Obstacle::Circle { .. } => return None,
        Obstacle::Rectangle { .. } | Obstacle::Polygon { .. } => {
            let s = PlacedShape::from_obstacle(o);
            offset_ring(&s, 0.0)
                .into_iter()
                .map(|p| (p.x, p.y))
                .collect()
        }
        Obstacle::Polyline { points } => points.iter().map(|p| (p[0], p[1])).collect(),
    };
    Some(Polygon {
        points,
        closed: !matches!(o, Obstacle::Polyline { .. }),
        color: None,
    })
}

fn obstacle_rings(o: &Obstacle, distance: f64) -> Vec<Vec<Vec2>> {
    match o {
        Obstacle::Polyline { points } => segment_rings(points, distance),
        _ => {
            let mut ring = offset_ring(&PlacedShape::from_obstacle(o), distance);
            if let Some(&first) = ring.first() {
                ring.push(first);
            }
            vec![ring]
        }
    }
}

/// Rings joined into one series, separated by a NaN point (which splits the line).
fn rings_series(rings: Vec<Vec<Vec2>>) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for ring in rings {
        if !out.is_empty() {
            out.push((f64::NAN, f64::NAN));
        }
        out.extend(ring.into_iter().map(|p| (p.x, p.y)));
    }
    out
}

/// Trajectories, obstacles, rings, start/end and the desired formation at a few instants.
fn plane_figure(run: &Run, shown: &[usize], note: Option<&str>) -> PlaneFigure {
    let world = &run.world;
    let av = &world.missions.avoidance;
    let mut fig = PlaneFigure {
        title: format!("Trajectories — {} ({})", world.name, run.controller),
        ..PlaneFigure::default()
    };
    for (k, &i) in shown.iter().enumerate() {
        let pts: Vec<(f64, f64)> = run
            .data
            .agents
            .iter()
            .filter_map(|m| m.agents.get(i).map(|a| (a.q[0], a.q[1])))
            .collect();
        if let (Some(&a), Some(&b)) = (pts.first(), pts.last()) {
            fig.markers.push(Marker {
                at: a,
                kind: MarkerKind::Start,
                color: Some(k),
            });
            fig.markers.push(Marker {
                at: b,
                kind: MarkerKind::End,
                color: Some(k),
            });
        }
        fig.series
            .push(Series::new(format!("agent {i}"), pts).with_color(k));
    }

    // The desired formation at four instants, from the logged desired points.
    let t_last = run.data.last_time();
    let t_first = run.data.agents.first().map_or(0.0, |m| m.t);
    let instants: Vec<f64> = (0..4)
        .map(|j| t_first + (t_last - t_first) * j as f64 / 3.0)
        .collect();
    let mut outline = Vec::new();
    let mut at_times = Vec::new();
    for &t in &instants {
        let Some(msg) = run
            .data
            .agents
            .iter()
            .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
        else {
            continue;
        };
        at_times.push(secs(msg.t));
        for (k, &i) in shown.iter().enumerate() {
            if let Some(a) = msg.agents.get(i) {
                fig.markers.push(Marker {
                    at: (a.desired[0], a.desired[1]),
                    kind: MarkerKind::Ghost,
                    color: Some(k),
                });
            }
        }
        if shown.len() >= 2 && shown.len() == msg.agents.len() {
            if !outline.is_empty() {
                outline.push((f64::NAN, f64::NAN));
            }
            outline.extend(msg.agents.iter().map(|a| (a.desired[0], a.desired[1])));
            if shown.len() >= 3 {
                outline.push((msg.agents[0].desired[0], msg.agents[0].desired[1]));
            }
        }
    }
    at_times.dedup();
    if !outline.is_empty() {
        fig.series.push(
            Series::new(
                format!("desired formation, t = {} s", at_times.join(", ")),
                outline,
            )
            .with_color(FORMATION_COLOR)
            .dashed(),
        );
    }

    // Obstacles in their true shape, with the safety and activation rings.
    let mut span = 1.0_f64;
    for m in &fig.markers {
        span = span.max(m.at.0.abs()).max(m.at.1.abs());
    }
    let dot = (span * 0.004).clamp(0.05, 1.0);
    let label_obstacles = world.obstacles.len() <= 8;
    let mut safe = Vec::new();
    let mut activation = Vec::new();
    for (j, o) in world.obstacles.iter().enumerate() {
        let label = label_obstacles.then(|| format!("obstacle {j}"));
        match o {
            Obstacle::Point { at } => fig.circles.push(Circle {
                center: (at[0], at[1]),
                radius: dot,
                style: CircleStyle::Filled,
                color: Some(FORMATION_COLOR),
                label: None,
            }),
            Obstacle::Circle { at, radius } => fig.circles.push(Circle {
                center: (at[0], at[1]),
                radius: *radius,
                style: CircleStyle::Filled,
                color: None,
                label: None,
            }),
            _ => fig.polygons.extend(obstacle_outline(o)),
        }
        safe.extend(obstacle_rings(o, av.safe_distance));
        let rings = obstacle_rings(o, av.activation_distance);
        if let (Some(label), Some(top)) = (
            label,
            rings.iter().flatten().max_by(|a, b| a.y.total_cmp(&b.y)),
        ) {
            // An invisible circle carries the label just above the activation ring.
            fig.circles.push(Circle {
                center: (top.x, top.y - 1e-9),
                radius: 1e-9,
                style: CircleStyle::Outline,
                color: Some(ACTIVATION_COLOR),
                label: Some(label),
            });
        }
        activation.extend(rings);
    }
    if !world.obstacles.is_empty() {
        fig.series.push(
            Series::new(
                format!("safe_distance {} m", av.safe_distance),
                rings_series(safe),
            )
            .with_color(SAFE_COLOR)
            .dashed(),
        );
        fig.series.push(
            Series::new(
                format!("activation_distance {} m", av.activation_distance),
                rings_series(activation),
            )
            .with_color(ACTIVATION_COLOR)
            .dashed(),
        );
    }
    let mut notes: Vec<String> = note.map(str::to_string).into_iter().collect();
    if !world.obstacles.is_empty() {
        notes.push("rings are measured from the obstacle's surface to the agent's surface; lines show agent centres".into());
    }
    fig.note = (!notes.is_empty()).then(|| notes.join(" · "));
    fig
}

/// The trajectory figure cut to the obstacles' activation rings and a margin
/// around them; `None` without obstacles.
fn zoom_figure(run: &Run, full: &PlaneFigure) -> Option<PlaneFigure> {
    let av = &run.world.missions.avoidance;
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for o in &run.world.obstacles {
        for p in obstacle_rings(o, av.activation_distance).iter().flatten() {
            x0 = x0.min(p.x);
            x1 = x1.max(p.x);
            y0 = y0.min(p.y);
            y1 = y1.max(p.y);
        }
    }
    if !(x0 <= x1 && y0 <= y1) {
        return None;
    }
    let pad = (0.15 * (x1 - x0).max(y1 - y0)).max(av.activation_distance);
    let (x0, x1, y0, y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad);
    let inside = |p: &(f64, f64)| p.0 >= x0 && p.0 <= x1 && p.1 >= y0 && p.1 <= y1;
    let mut zoom = full.clone();
    zoom.title = format!(
        "Trajectories near the obstacles — {} ({})",
        run.world.name, run.controller
    );
    zoom.series
        .retain(|s| !s.label.starts_with("desired formation"));
    for s in &mut zoom.series {
        for p in &mut s.points {
            if !inside(p) {
                *p = (f64::NAN, f64::NAN);
            }
        }
    }
    zoom.series
        .retain(|s| s.points.iter().any(|p| p.0.is_finite() && p.1.is_finite()));
    zoom.markers.retain(|m| inside(&m.at));
    Some(zoom)
}

/// A width of [`PLANE_WIDTH`] and a height that suits the scene's aspect ratio.
fn plane_size(fig: &PlaneFigure) -> (u32, u32) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    let pts = fig
        .series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .chain(fig.markers.iter().map(|m| m.at));
    for (x, y) in pts.filter(|p| p.0.is_finite() && p.1.is_finite()) {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        return (PLANE_WIDTH, 700);
    }
    let aspect = ((y1 - y0) / (x1 - x0).max(1e-9)).clamp(0.05, 5.0);
    // Roughly: the legend and axes take 380 px of the width, title, axes and note 190 px of the height.
    let plot_w = f64::from(PLANE_WIDTH - 380);
    let h = (plot_w * aspect + 190.0).clamp(480.0, 900.0);
    (PLANE_WIDTH, h.round() as u32)
}

/// One run's row of the comparison table.
#[derive(Debug, Clone, PartialEq)]
pub struct CompareRow {
    pub label: String,
    pub controller: String,
    pub file: String,
    pub world: String,
    /// Max over agents of `settled_since`; `None` when an agent never settled.
    pub settled: Option<f64>,
    /// Max over agents of `inner_settled_since`.
    pub inner_settled: Option<f64>,
    pub final_max_error: f64,
    /// RMS of the position error over agents and the last [`RMS_WINDOW`] s.
    pub rms_error: f64,
    /// The window the RMS covers, s.
    pub rms_window: (f64, f64),
    pub formation_tolerance: f64,
}

fn max_all(values: impl Iterator<Item = Option<f64>>) -> Option<f64> {
    let mut best: Option<f64> = None;
    for v in values {
        let v = v?;
        best = Some(best.map_or(v, |b: f64| b.max(v)));
    }
    best
}

fn compare_row(run: &Run, label: String) -> CompareRow {
    let s = &run.summary;
    let t_end = run.data.last_time();
    let from = t_end - RMS_WINDOW;
    let (mut sum, mut count) = (0.0, 0usize);
    let mut start = t_end;
    for m in run.data.agents.iter().filter(|m| m.t >= from - 1e-9) {
        start = start.min(m.t);
        for a in &m.agents {
            sum += a.position_error * a.position_error;
            count += 1;
        }
    }
    let final_max_error = run.data.agents.last().map_or(f64::NAN, |m| {
        m.agents
            .iter()
            .map(|a| a.position_error)
            .fold(f64::NEG_INFINITY, f64::max)
    });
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
        rms_error: if count > 0 {
            (sum / count as f64).sqrt()
        } else {
            f64::NAN
        },
        rms_window: (start, t_end),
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

/// The default output directory of `nsbsim compare`: `reports/compare-<world name>/`,
/// the world being the first log's.
pub fn default_compare_dir(world_name: &str) -> PathBuf {
    let safe: String = world_name
        .chars()
        .map(|c| {
            if c == '/' || c == '\\' || c.is_control() {
                '_'
            } else {
                c
            }
        })
        .collect();
    let name = if safe.is_empty() || safe.chars().all(|c| c == '.') {
        "compare".to_string()
    } else {
        format!("compare-{safe}")
    };
    PathBuf::from("reports").join(name)
}

fn load_runs(logs: &[PathBuf]) -> Result<Vec<Run>, ReportError> {
    if logs.is_empty() {
        return Err(ReportError::NoLogs);
    }
    logs.iter().map(|p| Run::load(p)).collect()
}

/// Overlays the runs' errors on log scales and writes the comparison table.
pub fn write_compare(logs: &[PathBuf], out_dir: &Path) -> Result<ReportFiles, ReportError> {
    compare_runs(&load_runs(logs)?, out_dir)
}

fn compare_runs(runs: &[Run], out_dir: &Path) -> Result<ReportFiles, ReportError> {
    create_dir(out_dir)?;
    let labels = run_labels(runs);
    let rows: Vec<CompareRow> = runs
        .iter()
        .zip(&labels)
        .map(|(r, l)| compare_row(r, l.clone()))
        .collect();
    let mut warnings: Vec<String> = runs.iter().flat_map(Run::warnings).collect();
    let mut worlds: Vec<&str> = runs.iter().map(|r| r.world.name.as_str()).collect();
    worlds.dedup();
    if worlds.len() > 1 {
        warnings.push(format!(
            "these runs are of different worlds ({}); the comparison may mean little",
            worlds.join(", ")
        ));
    }
    let tol = runs[0].world.checks.formation_tolerance;
    let chart = |title: &str, y: &str, series: Vec<Series>, hline: (f64, String)| LineChart {
        title: title.into(),
        x_label: "t [s]".into(),
        y_label: y.into(),
        series,
        log_y: true,
        hlines: vec![hline],
        note: None,
    };
    let max_err = runs
        .iter()
        .zip(&labels)
        .enumerate()
        .map(|(k, (r, l))| Series::new(l.clone(), r.max_series(|a| a.position_error)).with_color(k))
        .collect();
    let max_qt = runs
        .iter()
        .zip(&labels)
        .enumerate()
        .map(|(k, (r, l))| Series::new(l.clone(), r.max_series(|a| norm(a.q_tilde))).with_color(k))
        .collect();
    // Every agent of every run, coloured by run (the paper's Figures 4(a)/(b) in one plot).
    let mut all = Vec::new();
    let mut notes = Vec::new();
    for (k, (r, l)) in runs.iter().zip(&labels).enumerate() {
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
            let mut s = Series::new(name, r.series_of(i, |a| a.position_error)).with_color(k);
            s.dashed = k % 2 == 1;
            all.push(s);
        }
    }
    let mut per_agent = chart(
        "Position error of every agent, by run (log scale)",
        "‖q − P(t)‖ [m]",
        all,
        (tol, format!("formation tolerance {tol} m")),
    );
    per_agent.note = (!notes.is_empty()).then(|| notes.join(" · "));
    let jobs = vec![
        Job::Line(
            "compare_position_error".into(),
            chart(
                "Largest position error over the agents (log scale)",
                "max ‖q − P(t)‖ [m]",
                max_err,
                (tol, format!("formation tolerance {tol} m")),
            ),
        ),
        Job::Line(
            "compare_q_tilde".into(),
            chart(
                "Largest inner-loop error ‖q − q_r‖ over the agents (log scale)",
                "max ‖q − q_r‖ [m]",
                max_qt,
                (
                    INNER_TOLERANCE,
                    format!("inner tolerance {INNER_TOLERANCE} m"),
                ),
            ),
        ),
        Job::Line("compare_position_error_agents".into(), per_agent),
    ];
    let figures = draw_all(&jobs, out_dir)?;
    let page = html::compare_page(runs, &rows, &figures, &warnings);
    let index = write_index(out_dir, page)?;
    Ok(ReportFiles {
        dir: out_dir.into(),
        index,
        figures,
        warnings,
    })
}

/// `0–4` for a contiguous range, else a comma list.
fn list_ids(ids: &[usize]) -> String {
    match (ids.first(), ids.last()) {
        (Some(&a), Some(&b)) if b - a + 1 == ids.len() && ids.len() > 2 => format!("{a}–{b}"),
        _ => ids
            .iter()
            .map(usize::to_string)
            .collect::<Vec<_>>()
            .join(", "),
    }
}

/// Writes the figures and `index.html` of `log` into `out`, or into
/// [`default_report_dir`] when `out` is `None`.
pub fn report(log: &Path, out: Option<&Path>) -> Result<ReportFiles, ReportError> {
    let dir = out.map_or_else(|| default_report_dir(log), Path::to_path_buf);
    write_report(log, &dir)
}

/// Overlays the runs of `logs` into `out`, or into [`default_compare_dir`] of
/// the first run's world when `out` is `None`.
pub fn compare(logs: &[PathBuf], out: Option<&Path>) -> Result<ReportFiles, ReportError> {
    let runs = load_runs(logs)?;
    let dir = out.map_or_else(
        || default_compare_dir(&runs[0].world.name),
        Path::to_path_buf,
    );
    compare_runs(&runs, &dir)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subset_of_many_agents_is_spread_and_said() {
        let (ids, note) = shown_agents(5);
        assert_eq!(ids, vec![0, 1, 2, 3, 4]);
        assert!(note.is_none());
        let (ids, note) = shown_agents(100);
        assert_eq!(ids.len(), MAX_AGENTS_SHOWN);
        assert_eq!((ids[0], ids[MAX_AGENTS_SHOWN - 1]), (0, 99));
        assert!(note.unwrap().contains("10 of 100"));
    }

    #[test]
    fn max_all_needs_every_value() {
        assert_eq!(max_all([Some(1.0), Some(3.0)].into_iter()), Some(3.0));
        assert_eq!(max_all([Some(1.0), None].into_iter()), None);
    }

    #[test]
    fn list_ids_is_short() {
        assert_eq!(list_ids(&[0, 1, 2, 3, 4]), "0–4");
        assert_eq!(list_ids(&[0, 11, 22]), "0, 11, 22");
        assert_eq!(list_ids(&[0, 1]), "0, 1");
    }
}
