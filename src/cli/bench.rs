//! `nsbsim bench`: the per-tick cost table.

use super::{CliResult, Outcome};
use crate::run::bench::{measure, table, DEFAULT_CASES};

pub(super) fn bench(ticks: u64) -> CliResult {
    let rows: Vec<_> = DEFAULT_CASES
        .iter()
        .map(|&(agents, obstacles)| measure(agents, obstacles, ticks))
        .collect();
    outln!("{}", table(&rows))?;
    Ok(Outcome::Success)
}
