//! The command line: parses, prints, and maps outcomes to exit codes. Each
//! subcommand is one file returning `Result<Outcome, CliError>`; [`main`] is
//! the one place that turns them into exit codes. The library does the work.

/// `print!` that returns a [`CliError`] instead of panicking when stdout
/// cannot be written (`> /dev/full`, a closed terminal); a broken pipe still
/// ends the process quietly (SIGPIPE keeps its default action).
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::cli::write_stdout(format_args!($($arg)*))
    };
}

/// `println!` as [`out!`] does it.
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::cli::write_stdout(format_args!("{}\n", format_args!($($arg)*)))
    };
}

mod bench;
mod benchmark;
mod check;
mod dt_study;
mod layout;
mod paths;
mod recover;
mod report;
mod run;
mod signals;
mod sweep;
mod tables;
mod validate;

use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand};

use nsbsim::world::{World, WorldErrors};

/// Exit codes: 0 success, 1 a check failed or the run blew up, 2 bad input,
/// 128 + signal when stopped by SIGINT (130) or SIGTERM (143).
const EXIT_FAIL: i32 = 1;
const EXIT_USAGE: i32 = 2;

/// How a command ended, when its input was good.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Outcome {
    /// Exit 0.
    Success,
    /// A check failed, a replay differs, or the run blew up: exit 1.
    Failed,
    /// Stopped by a signal: exit 128 + its number.
    Signalled(i32),
}

/// Bad input: a world file, an argument, an unreadable log or an unwritable
/// output. Exit 2, with the message on stderr.
#[derive(Debug, thiserror::Error)]
pub(crate) enum CliError {
    /// One `FILE:LINE:COL: …` line per problem; each is printed as `error: …`.
    #[error("{}", prefixed(&.0.to_string()))]
    World(#[from] WorldErrors),
    /// One problem per line; each is printed as `error: …`.
    #[error("{}", prefixed(.0))]
    Input(String),
}

fn prefixed(lines: &str) -> String {
    lines
        .lines()
        .map(|l| format!("error: {l}"))
        .collect::<Vec<_>>()
        .join("\n")
}

impl CliError {
    fn input(e: impl std::fmt::Display) -> CliError {
        CliError::Input(e.to_string())
    }
}

type CliResult = Result<Outcome, CliError>;

/// Writes to a locked stdout and flushes, so a failed write is an error here.
pub(crate) fn write_stdout(args: std::fmt::Arguments<'_>) -> Result<(), CliError> {
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    stdout
        .write_fmt(args)
        .and_then(|()| stdout.flush())
        .map_err(|e| CliError::Input(format!("cannot write to stdout: {e}")))
}

#[derive(Parser, Debug)]
#[command(
    name = "nsbsim",
    version,
    about = "Formation control of Euler-Lagrange agents among obstacles (NSB + adaptive NFTSM)."
)]
#[command(
    after_help = "With no command, runs the shipped default world (the paper's obstacle example) into logs/paper-obstacles.mcap."
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a world and write its MCAP log.
    Run(run::RunArgs),
    /// Parse and validate a world, and print it fully resolved.
    Validate {
        world: PathBuf,
        /// Print generated agents, obstacles and formation points as plain
        /// `[[agents]]`, `[[obstacles]]` and `points`.
        #[arg(long)]
        expand: bool,
    },
    /// Evaluate a log's [checks]: exit 0 all pass, 1 any fails, 2 unreadable.
    Check(check::CheckArgs),
    /// Measure the tick and its parts (controller, queries, physics, logging)
    /// against a bare rapier step, on generated worlds.
    Bench(bench::BenchArgs),
    /// Run every world under every controller kind: one table, one overlay per world.
    Benchmark(benchmark::BenchmarkArgs),
    /// Run a world at several steps beside a fine reference run: its checks,
    /// its deviation from the reference and the discrete law's step bound.
    DtStudy(dt_study::DtStudyArgs),
    /// Write a run's figures (PNG + SVG) and index.html; default dir reports/<log stem>/.
    Report {
        log: PathBuf,
        /// Output directory.
        #[arg(short, long, value_name = "DIR")]
        output: Option<PathBuf>,
        /// Show exactly these agents in the per-agent figures, e.g. `3,24`
        /// (default: a spread of them plus each figure's worst).
        #[arg(long, value_name = "IDS", value_delimiter = ',')]
        agents: Option<Vec<usize>>,
    },
    /// Overlay runs of one world (errors on log scales, settling table); default dir reports/compare-<world>/.
    Compare {
        #[arg(required = true, num_args = 1..)]
        logs: Vec<PathBuf>,
        /// Output directory.
        #[arg(short, long, value_name = "DIR")]
        output: Option<PathBuf>,
    },
    /// Write a Foxglove layout that fits a world (its agents by index) or a log (the worst agents first).
    Layout(layout::LayoutArgs),
    /// Rewrite a cut-off log (killed run) as a valid, finished MCAP file.
    Recover { input: PathBuf, output: PathBuf },
    /// Parameter studies and Monte Carlo runs: plan, run (in shards), slurm, collect.
    #[command(subcommand)]
    Sweep(sweep::SweepCommand),
}

/// The `nsbsim` binary: returns the process's exit code.
pub fn main() -> i32 {
    // Piped into `head`, stop quietly like other Unix tools instead of panicking.
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if e.use_stderr() => {
            let _ = e.print();
            return EXIT_USAGE;
        }
        // `--help`, `--version`: their output is the command's, so a stdout
        // that cannot take it is an error like any command's.
        Err(e) => return print_help(&e),
    };
    if let Err(message) = nsbsim::check_cpu() {
        eprintln!("error: {message}");
        return EXIT_FAIL;
    }
    let command_line = std::env::args().collect::<Vec<_>>().join(" ");
    let result = match cli.command.unwrap_or(Command::Run(run::RunArgs::default())) {
        Command::Run(args) => run::run(args, command_line),
        Command::Validate { world, expand } => validate::validate(&world, expand),
        Command::Check(args) => check::check(&args),
        Command::Bench(args) => bench::bench(&args),
        Command::Benchmark(args) => benchmark::benchmark_command(&args),
        Command::DtStudy(args) => dt_study::dt_study_command(&args),
        Command::Report {
            log,
            output,
            agents,
        } => report::report(&log, output.as_deref(), agents),
        Command::Compare { logs, output } => report::compare(&logs, output.as_deref()),
        Command::Layout(args) => layout::layout_command(&args),
        Command::Recover { input, output } => recover::recover(&input, &output),
        Command::Sweep(command) => sweep::sweep(command),
    };
    match result {
        Ok(Outcome::Success) => 0,
        Ok(Outcome::Failed) => EXIT_FAIL,
        Ok(Outcome::Signalled(code)) => code,
        Err(e) => {
            eprintln!("{e}");
            EXIT_USAGE
        }
    }
}

/// Prints clap's `--help` or `--version` text; exit 0, or 2 when stdout
/// cannot be written.
fn print_help(e: &clap::Error) -> i32 {
    use std::io::Write;
    match e.print().and_then(|()| std::io::stdout().flush()) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: cannot write to stdout: {e}");
            EXIT_USAGE
        }
    }
}

/// The world at `path`, or the shipped default world without one.
fn load_world(path: Option<&Path>) -> Result<World, CliError> {
    Ok(match path {
        Some(p) => World::load(p)?,
        None => World::default_world(),
    })
}
