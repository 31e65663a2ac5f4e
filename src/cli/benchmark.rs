//! `nsbsim benchmark [WORLD…] [--kinds …] [-o DIR]`: every world under every
//! controller kind (`report::benchmark`), printed as one table.

use std::path::{Path, PathBuf};

use clap::Args;
use nsbsim::report::benchmark::{benchmark, benchmark_table, BenchmarkPlan, DEFAULT_AGENT_SECONDS};
use nsbsim::world::ControllerKind;

use super::run::controller_kind;
use super::tables::render;
use super::{CliError, CliResult, Outcome};

#[derive(Args, Debug)]
pub(super) struct BenchmarkArgs {
    /// World files (TOML); default every `worlds/*.toml`, by name.
    worlds: Vec<PathBuf>,
    /// The controller kinds to run, e.g. `nftsm,apf`; default every kind.
    #[arg(long, value_delimiter = ',', value_parser = controller_kind())]
    kinds: Vec<ControllerKind>,
    /// Output directory: logs/, one comparison per world, benchmark.md and benchmark.json.
    #[arg(short, long, value_name = "DIR", default_value = "reports/benchmark")]
    output: PathBuf,
    /// Shorten a world of n agents to AGENT_SECONDS / n simulated seconds when it is longer.
    #[arg(long, value_name = "AGENT_SECONDS", default_value_t = DEFAULT_AGENT_SECONDS)]
    agent_seconds: f64,
    /// Threads per run (default every core); the numbers are the same whatever the count.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=1024))]
    threads: Option<u64>,
}

pub(super) fn benchmark_command(args: &BenchmarkArgs) -> CliResult {
    if !(args.agent_seconds.is_finite() && args.agent_seconds > 0.0) {
        return Err(CliError::Input(format!(
            "--agent-seconds {}: expected a positive number of agent-seconds",
            args.agent_seconds
        )));
    }
    let plan = BenchmarkPlan {
        worlds: if args.worlds.is_empty() {
            shipped_worlds(Path::new("worlds"))?
        } else {
            args.worlds.clone()
        },
        kinds: if args.kinds.is_empty() {
            ControllerKind::ALL.to_vec()
        } else {
            args.kinds.clone()
        },
        out: args.output.clone(),
        agent_seconds: args.agent_seconds,
        threads: args.threads.map(|n| n as usize),
    };
    let done = benchmark(&plan, |world, kind| {
        eprintln!("benchmark: {world} under {kind}")
    })
    .map_err(CliError::input)?;
    outln!("{}", render(&benchmark_table(&done.rows)))?;
    outln!("table: {}", done.table_files[0].display())?;
    for c in &done.comparisons {
        outln!("comparison: {}", c.index.display())?;
    }
    Ok(Outcome::Success)
}

/// Every `*.toml` in `dir`, sorted by name.
fn shipped_worlds(dir: &Path) -> Result<Vec<PathBuf>, CliError> {
    let read = std::fs::read_dir(dir).map_err(|e| {
        CliError::Input(format!(
            "cannot list {}: {e}; name the world files, or run from the repository's root",
            dir.display()
        ))
    })?;
    let mut worlds: Vec<PathBuf> = read
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    worlds.sort();
    if worlds.is_empty() {
        return Err(CliError::Input(format!(
            "no world files (*.toml) in {}",
            dir.display()
        )));
    }
    Ok(worlds)
}
