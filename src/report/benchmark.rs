//! `nsbsim benchmark`: every world under every controller kind, with the
//! same checks, one table of what each law achieved and one overlay of the
//! trajectories per world (`compare`).
//!
//! A world a kind cannot run (its validation refuses the combination) is a
//! row that says why, not a silent skip. Worlds too large to run whole are
//! shortened to a budget of agent-seconds, and the row says to how long.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;

use super::compare::safe_stem;
use super::table::{Cell, Table};
use super::{ReportError, ReportFiles};
use crate::log::RunSummary;
use crate::run::checks::evaluate;
use crate::run::{run, Ending, RunOptions};
use crate::world::{ControllerKind, Overrides, World};

/// Agent-seconds a world may simulate before the benchmark shortens it
/// (swarm-10k: 10,000 agents × 10 s becomes 2 s; every other shipped world runs whole).
pub const DEFAULT_AGENT_SECONDS: f64 = 20_000.0;

/// What to run and where to write it.
#[derive(Debug, Clone)]
pub struct BenchmarkPlan {
    /// The world files, each run under every kind.
    pub worlds: Vec<PathBuf>,
    /// The controller kinds.
    pub kinds: Vec<ControllerKind>,
    /// Logs go to `out/logs/`, each world's comparison to `out/<world>/`,
    /// the table to `out/benchmark.md` and `out/benchmark.json`.
    pub out: PathBuf,
    /// A world of `n` agents runs at most `agent_seconds / n` simulated s.
    pub agent_seconds: f64,
    /// Threads per run (`None`: rayon's pool); the numbers do not depend on it, the wall time does.
    pub threads: Option<usize>,
}

/// What one law did in one world.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Measured {
    /// s: when every live agent was within the formation tolerance for good; `None`: not settled.
    pub settled_from: Option<f64>,
    /// s: the same for the inner-loop error ‖q − q_r‖ (the paper's NFTSM
    /// claim), from the law's logged `q_tilde`; `None` also for laws with no
    /// reference to track.
    pub inner_settled_from: Option<f64>,
    /// The law logs a tracking error `q_tilde.x`/`.y` (an inner loop whose
    /// settling `inner_settled_from` measures): the table shows "—" otherwise.
    pub inner_loop: bool,
    /// m: the largest final position error of a live agent.
    pub final_error: f64,
    /// m: the smallest clearance to an obstacle (`None`: no obstacles).
    pub min_clearance: Option<f64>,
    /// Contacts that started during the run (agent–agent and agent–obstacle).
    pub contacts: usize,
    /// N: the largest `‖τ‖∞`.
    pub peak_force: f64,
    /// N²·s: `∫‖τ‖² dt`, averaged over the agents.
    pub effort_per_agent: f64,
    /// Avoidance switches (on or off), summed over the agents.
    pub switches: u64,
    /// Share (0–1) of live agent-ticks at the force bound.
    pub saturated_share: f64,
    /// Agents that went `max_stall` s without getting closer.
    pub stalled: usize,
    /// Checks passed, of how many.
    pub checks: (usize, usize),
    /// How the run ended, when it did not complete.
    pub stopped: Option<String>,
    /// s of wall time for the run, log included.
    pub wall: f64,
}

/// One row of the benchmark.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchmarkRow {
    /// The world's name.
    pub world: String,
    /// The controller kind's name.
    pub kind: String,
    /// How many agents the world has.
    pub agents: usize,
    /// s simulated, when shortened from the world's own duration.
    pub shortened_to: Option<f64>,
    /// What the run measured, or why this kind cannot run this world.
    pub result: Result<Measured, String>,
}

/// What the benchmark wrote.
#[derive(Debug)]
pub struct Benchmark {
    /// One per world and kind, in the plan's order.
    pub rows: Vec<BenchmarkRow>,
    /// `benchmark.md` and `benchmark.json`.
    pub table_files: [PathBuf; 2],
    /// One comparison per world with at least one run.
    pub comparisons: Vec<ReportFiles>,
}

/// Why the benchmark could not go on (a run that fails is a row, not this).
#[derive(Debug, thiserror::Error)]
pub enum BenchmarkError {
    /// A world that does not load, or an override it refuses.
    #[error("{0}")]
    World(String),
    /// A run whose log could not be written.
    #[error("cannot write the log {path}: {message}")]
    Log {
        /// The log's path.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// A comparison that could not be written.
    #[error(transparent)]
    Report(#[from] ReportError),
    /// The table could not be written.
    #[error("cannot write {path}: {source}")]
    Write {
        /// The file's path.
        path: PathBuf,
        /// The system's error.
        source: std::io::Error,
    },
}

/// The duration a world runs for under `budget` agent-seconds, when shorter than its own.
fn shortened(world: &World, budget: f64) -> Option<f64> {
    let n = world.agents.len().max(1) as f64;
    let cap = budget / n;
    (world.simulation.duration > cap).then(|| {
        // Whole ticks, and at least one.
        let dt = world.simulation.dt;
        ((cap / dt).floor().max(1.0)) * dt
    })
}

/// Runs every world under every kind, then writes the table and one comparison per world.
/// `progress` hears of each run as it starts (`world`, `kind`).
pub fn benchmark(
    plan: &BenchmarkPlan,
    mut progress: impl FnMut(&str, ControllerKind),
) -> Result<Benchmark, BenchmarkError> {
    let logs_dir = plan.out.join("logs");
    create(&logs_dir)?;
    let mut rows = Vec::new();
    let mut comparisons = Vec::new();
    for path in &plan.worlds {
        let world = World::load(path).map_err(|e| BenchmarkError::World(e.to_string()))?;
        let mut logs = Vec::new();
        for &kind in &plan.kinds {
            progress(&world.name, kind);
            let (row, log) = run_one(&world, kind, plan, &logs_dir)?;
            rows.push(row);
            logs.extend(log);
        }
        if !logs.is_empty() {
            let dir = plan.out.join(safe_stem(&world.name, "world"));
            comparisons.push(super::write_compare(&logs, &dir)?);
        }
    }
    let table_files = write_tables(&rows, &plan.out)?;
    Ok(Benchmark {
        rows,
        table_files,
        comparisons,
    })
}

/// One world under one kind: its row, and its log when it ran.
fn run_one(
    world: &World,
    kind: ControllerKind,
    plan: &BenchmarkPlan,
    logs_dir: &Path,
) -> Result<(BenchmarkRow, Option<PathBuf>), BenchmarkError> {
    let shortened_to = shortened(world, plan.agent_seconds);
    let mut row = BenchmarkRow {
        world: world.name.clone(),
        kind: kind.name().to_string(),
        agents: world.agents.len(),
        shortened_to,
        result: Err(String::new()),
    };
    let overrides = Overrides {
        controller: Some(kind),
        duration: shortened_to,
    };
    let world = match world.clone().with_overrides(&overrides) {
        Ok(w) => w,
        Err(e) => {
            row.result = Err(e.to_string());
            return Ok((row, None));
        }
    };
    let output = logs_dir.join(format!(
        "{}--{}.mcap",
        safe_stem(&world.name, "world"),
        kind.name()
    ));
    let opts = RunOptions {
        output: output.clone(),
        command_line: format!("nsbsim benchmark ({} under {})", world.name, kind.name()),
        threads: plan.threads,
        ..RunOptions::default()
    };
    let started = Instant::now();
    let outcome = run(world, &opts).map_err(|e| BenchmarkError::Log {
        path: output.clone(),
        message: e.to_string(),
    })?;
    let wall = started.elapsed().as_secs_f64();
    let checks = evaluate(&outcome.world, &outcome.summary);
    let stopped = match &outcome.ending {
        Ending::Completed => None,
        other => outcome
            .summary
            .stop_reason
            .clone()
            .or(Some(format!("{other:?}"))),
    };
    let passed = checks.iter().filter(|c| c.pass).count();
    let measured = measure(&outcome.summary);
    row.result = Ok(Measured {
        checks: (passed, checks.len()),
        stopped,
        wall,
        ..measured
    });
    Ok((row, Some(output)))
}

/// The table's numbers of one run's summary (every agent, failed ones for what they did while live).
pub fn measure(s: &RunSummary) -> Measured {
    let live: Vec<_> = s.agents.iter().filter(|a| a.ticks_live > 0).collect();
    let all_settled = |f: fn(&crate::log::AgentSummary) -> Option<f64>| -> Option<f64> {
        live.iter()
            .filter(|a| a.failed_at.is_none())
            .map(|a| f(a))
            .try_fold(0.0_f64, |acc, t| t.map(|t| acc.max(t)))
    };
    let (ticks_live, ticks_saturated) = live.iter().fold((0, 0), |(l, sat), a| {
        (l + a.ticks_live, sat + a.ticks_saturated)
    });
    Measured {
        settled_from: all_settled(|a| a.settled_since),
        inner_settled_from: all_settled(|a| a.inner_settled_since),
        inner_loop: crate::run::Q_TILDE
            .iter()
            .all(|n| s.controller_values.iter().any(|v| v == n)),
        final_error: live
            .iter()
            .filter(|a| a.failed_at.is_none())
            .map(|a| a.final_position_error)
            .fold(0.0, f64::max),
        min_clearance: s
            .agents
            .iter()
            .filter_map(|a| a.min_clearance.map(|e| e.value))
            .reduce(f64::min),
        contacts: s.collisions.len(),
        peak_force: s
            .agents
            .iter()
            .filter_map(|a| a.peak_force.map(|e| e.value))
            .fold(0.0, f64::max),
        effort_per_agent: s.agents.iter().map(|a| a.effort).sum::<f64>()
            / s.agents.len().max(1) as f64,
        switches: s.agents.iter().map(|a| a.switches).sum(),
        saturated_share: if ticks_live == 0 {
            0.0
        } else {
            ticks_saturated as f64 / ticks_live as f64
        },
        stalled: s.agents.iter().filter(|a| s.stalled(a).is_some()).count(),
        checks: (0, 0),
        stopped: None,
        wall: 0.0,
    }
}

fn create(dir: &Path) -> Result<(), BenchmarkError> {
    std::fs::create_dir_all(dir).map_err(|source| BenchmarkError::Write {
        path: dir.into(),
        source,
    })
}

fn write_tables(rows: &[BenchmarkRow], out: &Path) -> Result<[PathBuf; 2], BenchmarkError> {
    let md = out.join("benchmark.md");
    let json = out.join("benchmark.json");
    let text = markdown(&benchmark_table(rows));
    let data = serde_json::to_vec_pretty(rows).expect("rows serialise");
    for (path, bytes) in [(&md, text.as_bytes()), (&json, &data[..])] {
        crate::output::write_bytes(path, &[], bytes).map_err(|e| BenchmarkError::Write {
            path: path.clone(),
            source: std::io::Error::other(e.to_string()),
        })?;
    }
    Ok([md, json])
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "—".into(), |v| format!("{v:.digits$}"))
}

/// The benchmark's table: one row per world and kind.
pub fn benchmark_table(rows: &[BenchmarkRow]) -> Table {
    let header = [
        "world",
        "kind",
        "settled from [s]",
        "‖q̃‖ < 1e-3 m from [s]",
        "final error [m]",
        "min clearance [m]",
        "contacts",
        "peak |τ|∞ [N]",
        "effort ∫‖τ‖² dt per agent [N²s]",
        "switches",
        "at bound [%]",
        "stalled",
        "checks",
        "wall [s]",
    ];
    let header = header
        .iter()
        .enumerate()
        .map(|(i, h)| if i < 2 { Cell::text(*h) } else { Cell::num(*h) })
        .collect();
    let rows = rows.iter().map(row_cells).collect();
    Table { header, rows }
}

fn row_cells(r: &BenchmarkRow) -> Vec<Cell> {
    let world = match r.shortened_to {
        Some(d) => format!("{} (first {d} s)", r.world),
        None => r.world.clone(),
    };
    let mut cells = vec![Cell::text(world), Cell::text(r.kind.clone())];
    match &r.result {
        Err(why) => {
            cells.push(Cell::text(format!(
                "cannot run: {}",
                why.replace('\n', "; ")
            )));
            cells.extend((3..14).map(|_| Cell::num("")));
        }
        Ok(m) => {
            let settled = |t: Option<f64>| t.map_or("not settled".into(), |t| format!("{t:.2}"));
            let checks = match &m.stopped {
                Some(why) => format!("{}/{} (stopped: {why})", m.checks.0, m.checks.1),
                None => format!("{}/{}", m.checks.0, m.checks.1),
            };
            cells.extend([
                Cell::num(settled(m.settled_from)),
                Cell::num(match m.inner_loop {
                    true => settled(m.inner_settled_from),
                    false => "—".into(),
                }),
                Cell::num(format!("{:.2e}", m.final_error)),
                Cell::num(opt(m.min_clearance, 3)),
                Cell::num(m.contacts.to_string()),
                Cell::num(format!("{:.2}", m.peak_force)),
                Cell::num(format!("{:.4}", m.effort_per_agent)),
                Cell::num(m.switches.to_string()),
                Cell::num(format!("{:.1}", 100.0 * m.saturated_share)),
                Cell::num(m.stalled.to_string()),
                Cell::num(checks),
                Cell::num(format!("{:.2}", m.wall)),
            ]);
        }
    }
    cells
}

/// A table as GitHub markdown (pipes in cells escaped).
pub(crate) fn markdown(t: &Table) -> String {
    let line = |cells: &[Cell]| {
        let texts: Vec<String> = cells.iter().map(|c| c.text.replace('|', "\\|")).collect();
        format!("| {} |\n", texts.join(" | "))
    };
    let mut out = line(&t.header);
    let rule: Vec<&str> = t
        .header
        .iter()
        .map(|c| match c.align {
            super::table::Align::Right => "---:",
            super::table::Align::Left => "---",
        })
        .collect();
    out.push_str(&format!("| {} |\n", rule.join(" | ")));
    for r in &t.rows {
        out.push_str(&line(r));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::log::{AgentSummary, Extreme};

    fn extreme(value: f64) -> Option<Extreme> {
        Some(Extreme {
            value,
            t: 1.0,
            other: Some(0),
        })
    }

    #[test]
    fn measure_takes_the_worst_agent_and_the_mean_effort() {
        let agent = |id, settled, error, clearance, force, effort| AgentSummary {
            id,
            settled_since: settled,
            inner_settled_since: Some(1.0),
            final_position_error: error,
            min_clearance: extreme(clearance),
            peak_force: extreme(force),
            effort,
            ticks_live: 100,
            ticks_saturated: 10 * id as u64,
            switches: 3,
            ..AgentSummary::default()
        };
        let mut s = RunSummary {
            agents: vec![
                agent(0, Some(4.0), 0.01, 2.0, 5.0, 1.0),
                agent(1, Some(9.0), 0.03, 1.5, 7.0, 3.0),
            ],
            ..RunSummary::default()
        };
        let m = measure(&s);
        assert_eq!(m.settled_from, Some(9.0));
        assert_eq!(m.final_error, 0.03);
        assert_eq!(m.min_clearance, Some(1.5));
        assert_eq!((m.peak_force, m.effort_per_agent), (7.0, 2.0));
        assert_eq!((m.switches, m.saturated_share), (6, 0.05));
        // One agent not settled: the formation is not.
        s.agents[0].settled_since = None;
        assert_eq!(measure(&s).settled_from, None);
        // A failed agent does not hold the formation's settling back.
        s.agents[0].failed_at = Some(2.0);
        assert_eq!(measure(&s).settled_from, Some(9.0));
    }

    #[test]
    fn only_worlds_over_the_budget_are_shortened_to_whole_ticks() {
        let mut w = World::default_world();
        w.simulation.duration = 90.0;
        w.simulation.dt = 0.005;
        let n = w.agents.len() as f64;
        assert_eq!(shortened(&w, 90.0 * n), None);
        let d = shortened(&w, 10.0 * n + 0.001).unwrap();
        assert!((d - 10.0).abs() < 1e-9, "{d}");
    }

    #[test]
    fn markdown_escapes_pipes_and_aligns_numbers_right() {
        let t = Table {
            header: vec![Cell::text("a"), Cell::num("b")],
            rows: vec![vec![Cell::text("x|y"), Cell::num("1")]],
        };
        assert_eq!(markdown(&t), "| a | b |\n| --- | ---: |\n| x\\|y | 1 |\n");
    }
}
