//! The terminal's tables: the run summary, the check results and the
//! comparison, rendered from the report's table model (the same cells that
//! `index.html` shows).

use comfy_table::{presets::UTF8_FULL_CONDENSED, CellAlignment, Table};

use nsbsim::log::RunSummary;
use nsbsim::report::table::{self, Align};
use nsbsim::run::checks::CheckResult;

/// A [`table::Table`] for the terminal.
pub(super) fn render(model: &table::Table) -> Table {
    let cell = |c: &table::Cell| {
        comfy_table::Cell::new(&c.text).set_alignment(match c.align {
            Align::Left => CellAlignment::Left,
            Align::Right => CellAlignment::Right,
        })
    };
    let mut t = Table::new();
    t.load_preset(UTF8_FULL_CONDENSED);
    t.set_header(model.header.iter().map(cell));
    for row in &model.rows {
        t.add_row(row.iter().map(cell));
    }
    t
}

/// One row per agent: the numbers a user looks at first.
pub(super) fn summary_table(summary: &RunSummary) -> Table {
    render(&table::summary_table(summary, None))
}

/// Worst, median and best of each column over all agents.
pub(super) fn aggregate_table(summary: &RunSummary) -> Table {
    render(&table::aggregate_table(summary))
}

/// The rows of the `n` agents with the largest final error, worst first.
pub(super) fn worst_table(summary: &RunSummary, n: usize) -> Table {
    let worst = table::worst_agents(summary, n);
    render(&table::summary_table(
        &table::summary_subset(summary, &worst),
        None,
    ))
}

/// One row per check: limit, worst value, agent, time, verdict.
pub(super) fn checks_table(results: &[CheckResult]) -> Table {
    render(&table::checks_table(results))
}
