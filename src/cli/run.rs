//! `nsbsim run [WORLD]` and `nsbsim run --replay LOG`.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;

use super::paths::{refuse_overwrite, Input};
use super::signals::{self, StopSignal};
use super::tables::{aggregate_table, checks_table, summary_table, worst_table};
use super::{load_world, CliError, CliResult, Outcome};
use nsbsim::log::live::{
    LiveLimits, LiveServer, DEFAULT_BACKLOG_MIB, DEFAULT_LIVE_ADDR, DEFAULT_MAX_CLIENTS,
};
use nsbsim::report::table::{FULL_TABLE_MAX, WORST_SHOWN};
use nsbsim::run::checks::{all_pass, evaluate, CheckResult};
use nsbsim::run::replay;
use nsbsim::run::{run as run_world, Ending, RunOptions, RunOutcome};
use nsbsim::world::{ControllerKind, Overrides, World};

#[derive(clap::Args, Debug, Default)]
pub(super) struct RunArgs {
    /// The world file (TOML).
    world: Option<PathBuf>,
    /// Output log; default logs/<world name>.mcap.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Override the world's [controller] kind.
    #[arg(long, value_parser = controller_kind())]
    controller: Option<ControllerKind>,
    /// Override the world's duration, s.
    #[arg(long)]
    duration: Option<f64>,
    /// Check the log after the run, with `nsbsim check`'s exit codes.
    #[arg(long)]
    check: bool,
    /// Rerun the world recorded in this log and report whether the new log matches (exit 1 if not).
    #[arg(long, value_name = "LOG", conflicts_with_all = ["world", "controller", "duration", "check"])]
    replay: Option<PathBuf>,
    /// Also close log chunks every SECONDS of wall time (bounds a killed run's loss; logs are then not byte-reproducible).
    #[arg(long, value_name = "SECONDS")]
    chunk_wall: Option<f64>,
    /// Serve the run live to Foxglove (WebSocket) at ADDR while logging; default 127.0.0.1:8765 (loopback only; any other address serves everyone who can reach it).
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = DEFAULT_LIVE_ADDR)]
    live: Option<SocketAddr>,
    /// Pace the run to FACTOR × wall-clock time (1 = real time, 0 = as fast as possible); default 1 with --live, else 0.
    #[arg(long, value_name = "FACTOR")]
    realtime: Option<f64>,
    /// With --live: hold the run at t = 0 until a client subscribes.
    #[arg(long, requires = "live")]
    wait_for_client: bool,
    /// With --live: at most N clients at once; the next is refused (HTTP 503).
    #[arg(long, value_name = "N", requires = "live", default_value_t = DEFAULT_MAX_CLIENTS as u64,
          value_parser = clap::value_parser!(u64).range(1..=1024))]
    live_max_clients: u64,
    /// With --live: disconnect a client once MIB mebibytes wait for it unread (or twice the largest message, if more).
    #[arg(long, value_name = "MIB", requires = "live", default_value_t = DEFAULT_BACKLOG_MIB as u64,
          value_parser = clap::value_parser!(u64).range(1..=65536))]
    live_backlog: u64,
    /// Threads for the per-agent work (default: every core, or RAYON_NUM_THREADS); the log is the same byte for byte whatever the count.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=1024))]
    threads: Option<u64>,
    /// Print the summary's full table, one row per agent, however many agents there are.
    #[arg(long)]
    all_agents: bool,
}

pub(super) fn run(args: RunArgs, command_line: String) -> CliResult {
    // First, so a signal during start-up (a huge world loads for a while) acts at once.
    let stop = signals::install();
    let world = world_to_run(&args)?;
    for w in world.warnings() {
        eprintln!("warning: {w}");
    }
    let chunk_wall = chunk_wall(args.chunk_wall)?;
    let output = args.output.clone().unwrap_or_else(|| match &args.replay {
        Some(log) => replay::default_output(log),
        None => PathBuf::from("logs").join(format!("{}.mcap", world.name())),
    });
    let mut inputs = Vec::new();
    if let Some(w) = &args.world {
        inputs.push(Input {
            what: "the world file",
            path: w,
        });
    }
    if let Some(log) = &args.replay {
        inputs.push(Input {
            what: "the replayed log",
            path: log,
        });
    }
    let flag = if args.output.is_some() { "-o " } else { "" };
    refuse_overwrite(flag, &output, &inputs)?;
    let realtime = realtime(args.realtime, args.live.is_some())?;
    let limits = LiveLimits {
        max_clients: args.live_max_clients as usize,
        backlog_bytes: (args.live_backlog as usize) << 20,
    };
    let live = args.live.map(|a| start_live(a, limits)).transpose()?;
    let opts = RunOptions {
        output,
        command_line,
        stop: Some(stop.flag.clone()),
        started: Some(stop.started.clone()),
        stop_reason: Some(stop.reason.clone()),
        progress: true,
        chunk_wall,
        timing: false,
        live: live.clone(),
        wait_for_client: args.wait_for_client,
        realtime,
        threads: args.threads.map(|n| n as usize),
    };
    if args.wait_for_client {
        eprintln!("waiting for a client to subscribe (Ctrl-C stops)");
    }
    let outcome = run_world(world, &opts);
    if let Some(live) = &live {
        live.stop();
    }
    let outcome = outcome.map_err(CliError::input)?;
    let results = evaluate(&outcome.world, &outcome.summary);
    print_outcome(&outcome, &results, args.check, args.all_agents)?;
    if let (Some(original), Ending::Completed | Ending::NonFinite(_)) =
        (&args.replay, &outcome.ending)
    {
        return replay_verdict(original, &outcome);
    }
    Ok(verdict(&outcome, &stop, args.check && !all_pass(&results)))
}

/// The world of the file (or of the replayed log), with the command-line overrides.
fn world_to_run(args: &RunArgs) -> Result<World, CliError> {
    let world = match &args.replay {
        Some(log) => {
            let (world, note) = replay::world_of_log(log).map_err(CliError::input)?;
            if let Some(note) = note {
                eprintln!("warning: replaying {note}");
            }
            world
        }
        None => load_world(args.world.as_deref())?,
    };
    let overrides = Overrides {
        controller: args.controller,
        duration: args.duration,
    };
    world.with_overrides(&overrides).map_err(CliError::input)
}

/// Starts the live view's server; its address (with the bound port, for
/// `--live 127.0.0.1:0`) goes to stderr as `live: ws://ADDR`.
fn start_live(addr: SocketAddr, limits: LiveLimits) -> Result<Arc<LiveServer>, CliError> {
    if !addr.ip().is_loopback() {
        eprintln!(
            "warning: --live {addr} is not a loopback address: anyone who can reach it can watch the run"
        );
    }
    let server = LiveServer::start(addr, limits).map_err(CliError::input)?;
    eprintln!(
        "live: {} (Foxglove → Open connection → Foxglove WebSocket)",
        server.url()
    );
    Ok(Arc::new(server))
}

/// `--controller`'s values, listed in `--help`, from the library's names.
pub(super) fn controller_kind() -> impl clap::builder::TypedValueParser<Value = ControllerKind> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(ControllerKind::ALL.map(ControllerKind::name))
        .map(|name| name.parse().expect("a possible value is a kind's name"))
}

fn realtime(factor: Option<f64>, live: bool) -> Result<f64, CliError> {
    match factor {
        Some(f) => nsbsim::run::realtime_factor(f).map_err(CliError::input),
        None if live => Ok(1.0),
        None => Ok(0.0),
    }
}

fn chunk_wall(seconds: Option<f64>) -> Result<Option<std::time::Duration>, CliError> {
    seconds
        .map(|s| nsbsim::run::chunk_wall(s).map_err(CliError::input))
        .transpose()
}

fn print_outcome(
    o: &RunOutcome,
    results: &[CheckResult],
    with_checks: bool,
    all_agents: bool,
) -> Result<(), CliError> {
    let s = &o.summary;
    outln!(
        "{} ({}): {} ticks, t = {:.3} s{}",
        s.world,
        s.controller,
        s.ticks,
        s.t_end,
        s.stop_reason
            .as_ref()
            .map_or(String::new(), |r| format!(" — {r}"))
    )?;
    if all_agents || s.agents.len() <= FULL_TABLE_MAX {
        outln!("{}", summary_table(s))?;
    } else {
        outln!("{}", aggregate_table(s))?;
        outln!(
            "the {WORST_SHOWN} agents with the largest final error (--all-agents: all {}):",
            s.agents.len()
        )?;
        outln!("{}", worst_table(s, WORST_SHOWN))?;
    }
    if with_checks {
        outln!("{}", checks_table(results))?;
    }
    let verdict = if all_pass(results) { "pass" } else { "FAIL" };
    outln!(
        "checks: {verdict} ({} of {} passed)",
        results.iter().filter(|r| r.pass).count(),
        results.len()
    )?;
    outln!("log: {}", o.output.display())
}

fn replay_verdict(original: &std::path::Path, outcome: &RunOutcome) -> CliResult {
    match replay::compare(original, &outcome.output).map_err(CliError::input)? {
        None => {
            outln!("replay matches {}", original.display())?;
            Ok(Outcome::Success)
        }
        Some(diff) => {
            outln!("replay differs from {}: {diff}", original.display())?;
            Ok(Outcome::Failed)
        }
    }
}

fn verdict(outcome: &RunOutcome, stop: &StopSignal, checks_failed: bool) -> Outcome {
    match &outcome.ending {
        Ending::Stopped(_) => Outcome::Signalled(*stop.code.lock().expect("not poisoned")),
        Ending::NonFinite(e) => {
            eprintln!("error: the run blew up: {e}");
            Outcome::Failed
        }
        Ending::Completed if checks_failed => Outcome::Failed,
        Ending::Completed => Outcome::Success,
    }
}
