//! The tables a run is summarised in: one model (a header and rows of cells,
//! their text already formatted) that the terminal renders with comfy_table
//! (`cli/tables.rs`) and `index.html` renders as HTML (`report/html.rs`), so
//! both show the same numbers with the same digits.

use crate::log::{RunSummary, INNER_TOLERANCE};
use crate::run::checks::CheckResult;
use crate::world::World;

use super::RMS_WINDOW;

/// Where a cell's text sits: numbers right, words left.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Align {
    /// Words.
    Left,
    /// Numbers.
    Right,
}

/// What a cell says about a result, for colouring.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tone {
    /// Neither.
    Plain,
    /// A check that passed.
    Pass,
    /// A check that failed.
    Fail,
}

/// One cell: its text, alignment, tone and an optional tooltip.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// What the cell shows.
    pub text: String,
    /// Where the text sits.
    pub align: Align,
    /// What it says about a result.
    pub tone: Tone,
    /// Extra detail (an HTML `title`); the terminal leaves it out.
    pub hint: Option<String>,
}

impl Cell {
    /// A right-aligned cell (a number).
    pub(crate) fn num(text: impl Into<String>) -> Cell {
        Cell {
            text: text.into(),
            align: Align::Right,
            tone: Tone::Plain,
            hint: None,
        }
    }

    /// A left-aligned cell (words).
    pub(crate) fn text(text: impl Into<String>) -> Cell {
        Cell {
            align: Align::Left,
            ..Cell::num(text)
        }
    }

    fn tone(mut self, tone: Tone) -> Cell {
        self.tone = tone;
        self
    }

    fn hint(mut self, hint: String) -> Cell {
        self.hint = Some(hint);
        self
    }
}

/// A header and rows of cells.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    /// The column heads.
    pub header: Vec<Cell>,
    /// Each row's cells, as many as the header's.
    pub rows: Vec<Vec<Cell>>,
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "—".to_string(), |v| format!("{v:.digits$}"))
}

/// The NSB law's estimate `Θ̂` by its logged names (`orca`'s too).
const THETA: [&str; 4] = [
    "theta.mass",
    "theta.damping",
    "theta.bias_x",
    "theta.bias_y",
];

/// Whether the law logs a tracking error `q_tilde.x`/`.y` (has an inner loop).
fn inner_loop(summary: &RunSummary) -> bool {
    crate::run::Q_TILDE
        .iter()
        .all(|n| summary.controller_values.iter().any(|v| v == n))
}

/// An agent's final `Θ̂`, when the law logs one.
fn final_theta(summary: &RunSummary, a: &crate::log::AgentSummary) -> Option<[f64; 4]> {
    let [m, d, x, y] = THETA.map(|n| a.final_value(&summary.controller_values, n));
    Some([m?, d?, x?, y?])
}

fn theta(th: [f64; 4]) -> String {
    // `+ 0.0` turns −0 into 0.
    let th = th.map(|v| v + 0.0);
    format!("[{:.3}, {:.3}, {:.3}, {:.3}]", th[0], th[1], th[2], th[3])
}

/// The per-agent columns both summaries share, after `first`.
fn agent_columns(summary: &RunSummary, first: Cell) -> Vec<Cell> {
    vec![
        first,
        Cell::num("final error [m]"),
        Cell::num(format!(
            "settled (< {} m) from [s]",
            summary.formation_tolerance
        )),
        Cell::num(format!("‖q̃‖ < {INNER_TOLERANCE} m from [s]")),
        Cell::num("min clearance [m]"),
        Cell::num("peak |τ|∞ [N]"),
        Cell::num("at force bound [%]"),
        Cell::num("avoidance switches [1/s]"),
        Cell::num("peak ‖v‖ [m/s]"),
    ]
}

/// An agent's state beyond its numbers: failed (`fail_at`: no longer
/// controlled or checked), stalled (see `RunSummary::stalled`), with
/// infeasible barrier QPs (`cbf`), or `—`.
pub fn status(summary: &RunSummary, a: &crate::log::AgentSummary) -> String {
    let mut parts = Vec::new();
    if let Some(t) = a.failed_at {
        parts.push(format!("failed at t = {t:.3} s"));
    }
    if let Some(e) = summary.stalled(a) {
        parts.push(format!(
            "stalled from t = {:.3} s ({:.3} s without progress)",
            e.t, e.value
        ));
    }
    if a.ticks_infeasible > 0 {
        parts.push(format!(
            "barrier QP infeasible on {} ticks",
            a.ticks_infeasible
        ));
    }
    if parts.is_empty() {
        "—".into()
    } else {
        parts.join("; ")
    }
}

/// The three rate columns of one agent: share at the bound, switches per s, peak speed.
fn rate_cells(summary: &RunSummary, a: &crate::log::AgentSummary) -> [Cell; 3] {
    [
        Cell::num(format!("{:.1}", 100.0 * a.saturated_share())),
        Cell::num(format!("{:.3}", summary.switch_rate(a))),
        Cell::num(opt(a.peak_speed.map(|e| e.value), 3)),
    ]
}

/// One row per agent: the numbers a user looks at first; with the world, its
/// true parameters beside the estimates.
pub fn summary_table(summary: &RunSummary, world: Option<&World>) -> Table {
    let mut header = agent_columns(summary, Cell::num("agent"));
    header.push(Cell::text("status"));
    // The estimate's columns for a law that logs one (the NSB law, `orca`).
    let estimates = THETA
        .iter()
        .all(|n| summary.controller_values.iter().any(|v| v == n));
    if estimates {
        header.push(Cell::text("Θ̂ = [m, d, gx, gy]"));
        if world.is_some() {
            header.push(Cell::text("true Θ"));
        }
    }
    let rows = summary
        .agents
        .iter()
        .map(|a| {
            let clearance = a.min_clearance.map_or_else(
                || "—".to_string(),
                |e| match e.other {
                    Some(o) => format!("{:.4} (obstacle {o}, t = {:.2} s)", e.value, e.t),
                    None => format!("{:.4}", e.value),
                },
            );
            let mut row = vec![
                Cell::num(a.id.to_string()),
                Cell::num(format!("{:.3e}", a.final_position_error)),
                Cell::num(opt(a.settled_since, 3)),
                Cell::num(opt(a.inner_settled_since, 3)),
                Cell::num(clearance),
                Cell::num(opt(a.peak_force.map(|e| e.value), 3)),
            ];
            row.extend(rate_cells(summary, a));
            let tone = if status(summary, a) == "—" {
                Tone::Plain
            } else {
                Tone::Fail
            };
            row.push(Cell::text(status(summary, a)).tone(tone));
            if !estimates {
                return row;
            }
            row.push(Cell::text(
                final_theta(summary, a).map_or_else(|| "—".to_string(), theta),
            ));
            if let Some(w) = world {
                row.push(Cell::text(w.agents.get(a.index()).map_or_else(
                    || "—".to_string(),
                    |w| theta(crate::control::agent_true_theta(w)),
                )));
            }
            row
        })
        .collect();
    Table { header, rows }
}

/// Above this many agents the terminal shows [`aggregate_table`] and the
/// [`WORST_SHOWN`] worst agents instead of one row per agent.
pub const FULL_TABLE_MAX: usize = 20;

/// How many of the worst agents the terminal lists under the aggregate.
pub const WORST_SHOWN: usize = 5;

/// The indices (into `summary.agents`) of the `n` agents with the largest
/// final position error, worst first; ties go to the lower id.
pub fn worst_agents(summary: &RunSummary, n: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..summary.agents.len()).collect();
    let a = &summary.agents;
    order.sort_by(|&i, &j| {
        a[j].final_position_error
            .total_cmp(&a[i].final_position_error)
            .then(a[i].id.cmp(&a[j].id))
    });
    order.truncate(n);
    order
}

/// `summary` with only the agents at `rows` (indices into its agents), in that order.
pub fn summary_subset(summary: &RunSummary, rows: &[usize]) -> RunSummary {
    RunSummary {
        agents: rows.iter().map(|&i| summary.agents[i].clone()).collect(),
        ..summary.clone()
    }
}

/// One column's values over the agents, ranked from best to worst: `(key,
/// text, agent id)`, the key ordering best first (`None`: not applicable).
struct Column {
    ranked: Vec<(f64, String, usize)>,
}

impl Column {
    fn new(
        summary: &RunSummary,
        value: impl Fn(&crate::log::AgentSummary) -> Option<(f64, String)>,
    ) -> Column {
        let mut ranked: Vec<(f64, String, usize)> = summary
            .agents
            .iter()
            .filter_map(|a| value(a).map(|(k, text)| (k, text, a.index())))
            .collect();
        ranked.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.2.cmp(&y.2)));
        Column { ranked }
    }

    /// The worst, median and best cells (`—` when no agent has a value).
    fn cells(&self) -> [Cell; 3] {
        let n = self.ranked.len();
        let at = |k: usize, with_agent: bool| match self.ranked.get(k) {
            Some((_, text, id)) if with_agent => Cell::num(format!("{text} (agent {id})")),
            Some((_, text, _)) => Cell::num(text.clone()),
            None => Cell::num("—"),
        };
        [at(n.saturating_sub(1), true), at(n / 2, false), at(0, true)]
    }
}

/// The worst, median and best over all agents of each column of
/// [`summary_table`] (Θ̂ excepted), and the agent that has the worst and the best.
/// Worst is the largest final error, the latest settling (never settled is
/// worst of all), the smallest clearance, and the largest peak force, share at
/// the bound, switch rate and peak speed; the first cell counts failed and stalled agents.
pub fn aggregate_table(summary: &RunSummary) -> Table {
    let never = |v: Option<f64>| match v {
        Some(t) => (t, format!("{t:.3}")),
        None => (f64::INFINITY, "never".to_string()),
    };
    let columns = [
        Column::new(summary, |a| {
            Some((
                a.final_position_error,
                format!("{:.3e}", a.final_position_error),
            ))
        }),
        Column::new(summary, |a| Some(never(a.settled_since))),
        // "never" only for a law with an inner loop (one that logs `q_tilde`).
        Column::new(summary, |a| {
            inner_loop(summary).then(|| never(a.inner_settled_since))
        }),
        // Smaller clearance is worse: rank by its negative.
        Column::new(summary, |a| {
            a.min_clearance
                .map(|e| (-e.value, format!("{:.4}", e.value)))
        }),
        Column::new(summary, |a| {
            a.peak_force.map(|e| (e.value, format!("{:.3}", e.value)))
        }),
        Column::new(summary, |a| {
            let share = a.saturated_share();
            (a.ticks_live > 0).then(|| (share, format!("{:.1}", 100.0 * share)))
        }),
        Column::new(summary, |a| {
            let rate = summary.switch_rate(a);
            (a.ticks_live > 0).then(|| (rate, format!("{rate:.3}")))
        }),
        Column::new(summary, |a| {
            a.peak_speed.map(|e| (e.value, format!("{:.3}", e.value)))
        }),
    ];
    let failed = summary
        .agents
        .iter()
        .filter(|a| a.failed_at.is_some())
        .count();
    let stalled = summary
        .agents
        .iter()
        .filter(|a| summary.stalled(a).is_some())
        .count();
    let mut marks = Vec::new();
    if failed > 0 {
        marks.push(format!("{failed} failed"));
    }
    if stalled > 0 {
        marks.push(format!("{stalled} stalled"));
    }
    let marks = if marks.is_empty() {
        String::new()
    } else {
        format!(" ({})", marks.join(", "))
    };
    let over = Cell::text(format!("over {} agents{marks}", summary.agents.len()));
    let header = agent_columns(summary, over);
    let cells: Vec<[Cell; 3]> = columns.iter().map(Column::cells).collect();
    let rows = ["worst", "median", "best"]
        .iter()
        .enumerate()
        .map(|(r, label)| {
            std::iter::once(Cell::text(*label))
                .chain(cells.iter().map(|c| c[r].clone()))
                .collect()
        })
        .collect();
    Table { header, rows }
}

/// One row per check: limit, worst value, agent, time, verdict.
pub fn checks_table(results: &[CheckResult]) -> Table {
    let header = vec![
        Cell::text("check"),
        Cell::text("limit"),
        Cell::text("measured (worst)"),
        Cell::num("agent"),
        Cell::num("t [s]"),
        Cell::text("result"),
    ];
    let rows = results
        .iter()
        .map(|r| {
            let result = if r.pass {
                Cell::text("pass").tone(Tone::Pass)
            } else {
                Cell::text(format!("FAIL: {}", r.detail.as_deref().unwrap_or_default()))
                    .tone(Tone::Fail)
            };
            vec![
                Cell::text(r.name),
                Cell::text(r.limit.clone()),
                Cell::text(r.measured.clone()),
                Cell::num(r.agent.map_or_else(|| "—".to_string(), |a| a.to_string())),
                Cell::num(opt(r.t, 3)),
                result,
            ]
        })
        .collect();
    Table { header, rows }
}

/// One run's row of the comparison table.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct CompareRow {
    pub(crate) label: String,
    pub(crate) controller: String,
    pub(crate) file: String,
    pub(crate) world: String,
    /// Max over agents of `settled_since`; `None` when an agent never settled.
    pub(crate) settled: Option<f64>,
    /// Max over agents of `inner_settled_since`.
    pub(crate) inner_settled: Option<f64>,
    pub(crate) final_max_error: f64,
    /// RMS of the position error over agents and the last [`RMS_WINDOW`] s.
    pub(crate) rms_error: f64,
    /// The window the RMS covers, s.
    pub(crate) rms_window: (f64, f64),
    pub(crate) formation_tolerance: f64,
}

/// One row per compared run: settling times and steady-state errors.
pub(crate) fn compare_table(rows: &[CompareRow]) -> Table {
    let tol = rows.first().map_or(0.0, |r| r.formation_tolerance);
    let header = vec![
        Cell::text("run"),
        Cell::text("world"),
        Cell::num(format!("settled (every agent < {tol} m) at [s]")),
        Cell::num(format!("‖q̃‖ < {INNER_TOLERANCE} m (every agent) at [s]")),
        Cell::num("final max error [m]"),
        Cell::num(format!("RMS error, last {RMS_WINDOW} s [m]")),
    ];
    let settled = |t: Option<f64>| t.map_or_else(|| "not settled".into(), |t| format!("{t:.3}"));
    let rows = rows
        .iter()
        .map(|r| {
            vec![
                Cell::text(r.label.clone()),
                Cell::text(r.world.clone()),
                Cell::num(settled(r.settled)),
                Cell::num(settled(r.inner_settled)),
                Cell::num(format!("{:.3e}", r.final_max_error)),
                Cell::num(format!("{:.3e}", r.rms_error))
                    .hint(format!("t = {:.2}–{:.2} s", r.rms_window.0, r.rms_window.1)),
            ]
        })
        .collect();
    Table { header, rows }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::log::{AgentSummary, Extreme};

    fn summary(errors: &[f64]) -> RunSummary {
        RunSummary {
            formation_tolerance: 0.05,
            agents: errors
                .iter()
                .enumerate()
                .map(|(id, &e)| AgentSummary {
                    id: id as u32,
                    final_position_error: e,
                    settled_since: (e < 0.05).then_some(id as f64),
                    min_clearance: Some(Extreme {
                        value: 10.0 - id as f64,
                        t: 1.0,
                        other: Some(0),
                    }),
                    ..AgentSummary::default()
                })
                .collect(),
            ..RunSummary::default()
        }
    }

    #[test]
    fn the_worst_agents_are_the_largest_final_errors_ties_to_the_lower_id() {
        let s = summary(&[0.01, 0.3, 0.02, 0.3, 0.5, 0.001]);
        assert_eq!(worst_agents(&s, 3), vec![4, 1, 3]);
        assert_eq!(worst_agents(&s, 10).len(), 6);
        let sub = summary_subset(&s, &[4, 1]);
        assert_eq!(sub.agents.iter().map(|a| a.id).collect::<Vec<_>>(), [4, 1]);
    }

    #[test]
    fn the_aggregate_gives_worst_median_and_best_of_each_column() {
        let s = summary(&[0.01, 0.3, 0.02, 0.5, 0.001]);
        let t = aggregate_table(&s);
        let col = |c: usize| t.rows.iter().map(|r| r[c].text.clone()).collect::<Vec<_>>();
        assert_eq!(t.rows.len(), 3);
        assert_eq!(col(0), ["worst", "median", "best"]);
        assert_eq!(
            col(1),
            ["5.000e-1 (agent 3)", "2.000e-2", "1.000e-3 (agent 4)"]
        );
        // Never settled is the worst; agent 4 settled latest of those that did.
        assert_eq!(col(2), ["never (agent 3)", "4.000", "0.000 (agent 0)"]);
        // The smallest clearance is the worst.
        assert_eq!(col(4), ["6.0000 (agent 4)", "8.0000", "10.0000 (agent 0)"]);
        assert_eq!(col(5), ["—", "—", "—"]);
    }
}
