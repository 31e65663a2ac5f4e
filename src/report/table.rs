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
    Left,
    Right,
}

/// What a cell says about a result, for colouring.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tone {
    Plain,
    Pass,
    Fail,
}

/// One cell: its text, alignment, tone and an optional tooltip.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    pub text: String,
    pub align: Align,
    pub tone: Tone,
    /// Extra detail (an HTML `title`); the terminal leaves it out.
    pub hint: Option<String>,
}

impl Cell {
    /// A right-aligned cell (a number).
    pub fn num(text: impl Into<String>) -> Cell {
        Cell {
            text: text.into(),
            align: Align::Right,
            tone: Tone::Plain,
            hint: None,
        }
    }

    /// A left-aligned cell (words).
    pub fn text(text: impl Into<String>) -> Cell {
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
    pub header: Vec<Cell>,
    pub rows: Vec<Vec<Cell>>,
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "—".to_string(), |v| format!("{v:.digits$}"))
}

fn theta(th: [f64; 4]) -> String {
    // `+ 0.0` turns −0 into 0.
    let th = th.map(|v| v + 0.0);
    format!("[{:.3}, {:.3}, {:.3}, {:.3}]", th[0], th[1], th[2], th[3])
}

/// One row per agent: the numbers a user looks at first; with the world, its
/// true parameters beside the estimates.
pub fn summary_table(summary: &RunSummary, world: Option<&World>) -> Table {
    let mut header = vec![
        Cell::num("agent"),
        Cell::num("final error [m]"),
        Cell::num(format!(
            "settled (< {} m) from [s]",
            summary.formation_tolerance
        )),
        Cell::num(format!("‖q̃‖ < {INNER_TOLERANCE} m from [s]")),
        Cell::num("min clearance [m]"),
        Cell::num("peak |τ|∞ [N]"),
        Cell::text("Θ̂ = [m, d, gx, gy]"),
    ];
    if world.is_some() {
        header.push(Cell::text("true Θ"));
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
                Cell::text(theta(a.final_theta)),
            ];
            if let Some(w) = world {
                row.push(Cell::text(w.agents.get(a.id).map_or_else(
                    || "—".to_string(),
                    |w| theta(crate::control::agent_true_theta(w)),
                )));
            }
            row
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
