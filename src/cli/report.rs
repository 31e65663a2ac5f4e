//! `nsbsim report LOG` and `nsbsim compare LOG…`: figures and an offline page.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::{CliError, CliResult, Outcome};
use nsbsim::report::{ReportFiles, ReportOptions};

pub(super) fn report(log: &Path, out: Option<&Path>, agents: Option<Vec<usize>>) -> CliResult {
    let start = Instant::now();
    let opts = ReportOptions { agents };
    let files = nsbsim::report::report(log, out, &opts).map_err(CliError::input)?;
    finish(&files, start)
}

pub(super) fn compare(logs: &[PathBuf], out: Option<&Path>) -> CliResult {
    let start = Instant::now();
    let files = nsbsim::report::compare(logs, out).map_err(CliError::input)?;
    finish(&files, start)
}

fn finish(files: &ReportFiles, start: Instant) -> CliResult {
    if let Some(t) = &files.table {
        outln!("{}", super::tables::render(t))?;
    }
    for w in &files.warnings {
        eprintln!("warning: {w}");
    }
    outln!(
        "wrote {} figures (PNG + SVG) in {:.2} s",
        files.figures.len(),
        start.elapsed().as_secs_f64()
    )?;
    outln!("report: {}", files.index.display())?;
    Ok(Outcome::Success)
}
