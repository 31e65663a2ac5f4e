//! The command line: a thin layer over the library.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};

use clap::{Parser, Subcommand};
use comfy_table::{presets::UTF8_FULL_CONDENSED, Table};

use crate::checks::{self, CheckResult};
use crate::log::read_log;
use crate::run::{run, Ending, RunOptions, RunOutcome};
use crate::summary::RunSummary;
use crate::world::{ControllerKind, World};

/// Exit codes: 0 success, 1 a check failed or the run blew up, 2 bad input,
/// 128 + signal when stopped by SIGINT (130) or SIGTERM (143).
pub const EXIT_FAIL: i32 = 1;
pub const EXIT_USAGE: i32 = 2;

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
    Run(RunArgs),
    /// Parse and validate a world, and print it fully resolved.
    Validate { world: PathBuf },
    /// Evaluate a log's [checks]: exit 0 all pass, 1 any fails, 2 unreadable.
    Check(CheckArgs),
    /// Measure the per-tick cost against agent and obstacle counts.
    Bench {
        /// Ticks per configuration (1 to 1,000,000).
        #[arg(long, default_value_t = 400, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
        ticks: u64,
    },
    /// Write a run's figures (PNG + SVG) and index.html; default dir reports/<log stem>/.
    Report {
        log: PathBuf,
        /// Output directory.
        #[arg(short, long, value_name = "DIR")]
        output: Option<PathBuf>,
    },
    /// Overlay runs of one world (errors on log scales, settling table); default dir reports/compare-<world>/.
    Compare {
        #[arg(required = true, num_args = 1..)]
        logs: Vec<PathBuf>,
        /// Output directory.
        #[arg(short, long, value_name = "DIR")]
        output: Option<PathBuf>,
    },
    /// Rewrite a cut-off log (killed run) as a valid, finished MCAP file.
    Recover { input: PathBuf, output: PathBuf },
}

#[derive(clap::Args, Debug, Default)]
struct RunArgs {
    /// The world file (TOML).
    world: Option<PathBuf>,
    /// Output log; default logs/<world name>.mcap.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Override the world's [controller] kind.
    #[arg(long, value_enum)]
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
}

#[derive(clap::Args, Debug)]
struct CheckArgs {
    log: PathBuf,
    /// Use this world's [checks] instead of the one embedded in the log.
    #[arg(long)]
    world: Option<PathBuf>,
    /// Print the results as JSON.
    #[arg(long)]
    json: bool,
    /// Also write JUnit XML, one test case per check.
    #[arg(long, value_name = "FILE")]
    junit: Option<PathBuf>,
}

pub fn main() -> i32 {
    // Piped into `head`, stop quietly like other Unix tools instead of panicking.
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { EXIT_USAGE } else { 0 };
        }
    };
    let command_line = std::env::args().collect::<Vec<_>>().join(" ");
    match cli.command.unwrap_or(Command::Run(RunArgs::default())) {
        Command::Run(args) => run_command(args, command_line),
        Command::Validate { world } => validate_command(&world),
        Command::Check(args) => check_command(&args),
        Command::Bench { ticks } => bench_command(ticks),
        Command::Report { log, output } => crate::report::report_command(&log, output.as_deref()),
        Command::Compare { logs, output } => {
            crate::report::compare_command(&logs, output.as_deref())
        }
        Command::Recover { input, output } => recover_command(&input, &output),
    }
}

fn load_world(path: Option<&Path>) -> Result<World, i32> {
    let world = match path {
        Some(p) => World::load(p),
        None => Ok(World::default_world()),
    };
    world.map_err(|e| {
        eprintln!("{e}");
        EXIT_USAGE
    })
}

fn validate_command(path: &Path) -> i32 {
    match load_world(Some(path)) {
        Ok(w) => {
            print!("{}", w.to_toml());
            0
        }
        Err(code) => code,
    }
}

/// SIGINT and SIGTERM set a flag the run polls between ticks.
fn install_stop_handler() -> (Arc<AtomicBool>, Arc<Mutex<String>>, Arc<Mutex<i32>>) {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let flag = Arc::new(AtomicBool::new(false));
    let reason = Arc::new(Mutex::new(String::new()));
    let code = Arc::new(Mutex::new(0));
    if let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) {
        let (flag, reason, code) = (flag.clone(), reason.clone(), code.clone());
        std::thread::spawn(move || {
            if let Some(sig) = signals.forever().next() {
                let name = if sig == SIGINT { "SIGINT" } else { "SIGTERM" };
                *reason.lock().expect("not poisoned") = format!("{name} received");
                *code.lock().expect("not poisoned") = 128 + sig;
                flag.store(true, std::sync::atomic::Ordering::SeqCst);
            }
        });
    }
    (flag, reason, code)
}

fn recover_command(input: &Path, output: &Path) -> i32 {
    match crate::log::raw::recover(input, output) {
        Ok(r) => {
            match &r.truncated {
                Some(why) => println!(
                    "recovered {} messages up to t = {:.3} s into {} ({}: {why})",
                    r.messages,
                    r.t,
                    output.display(),
                    input.display()
                ),
                None => println!(
                    "{} was already complete; copied {} messages into {}",
                    input.display(),
                    r.messages,
                    output.display()
                ),
            }
            0
        }
        Err(e) => {
            eprintln!("error: {e}");
            EXIT_USAGE
        }
    }
}

fn run_command(args: RunArgs, command_line: String) -> i32 {
    let world = match &args.replay {
        Some(log) => crate::replay::world_of_log(log).map_err(|e| {
            eprintln!("{e}");
            EXIT_USAGE
        }),
        None => load_world(args.world.as_deref()),
    };
    let world = match world {
        Ok(w) => w,
        Err(code) => return code,
    };
    if let Some(s) = args.chunk_wall {
        if !(s.is_finite() && s > 0.0) {
            eprintln!("error: --chunk-wall {s}: expected a number of seconds > 0");
            return EXIT_USAGE;
        }
    }
    let world = match world.with_overrides(args.controller, args.duration) {
        Ok(w) => w,
        Err(message) => {
            eprintln!("{message}");
            return EXIT_USAGE;
        }
    };
    let output = args.output.clone().unwrap_or_else(|| match &args.replay {
        Some(log) => crate::replay::default_output(log),
        None => PathBuf::from("logs").join(format!("{}.mcap", world.name)),
    });
    let (stop, stop_reason, signal_code) = install_stop_handler();
    let opts = RunOptions {
        // Applied and validated above.
        controller: None,
        duration: None,
        output,
        command_line,
        stop: Some(stop),
        stop_reason: Some(stop_reason),
        progress: true,
        chunk_wall: args.chunk_wall.map(std::time::Duration::from_secs_f64),
    };
    let outcome = match run(world, &opts) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_USAGE;
        }
    };
    let results = checks::evaluate(&outcome.world, &outcome.summary);
    print_summary(&outcome);
    if args.check {
        print_checks(&results);
    }
    let verdict = if checks::all_pass(&results) {
        "pass"
    } else {
        "FAIL"
    };
    println!(
        "checks: {verdict} ({} of {} passed)",
        results.iter().filter(|r| r.pass).count(),
        results.len()
    );
    println!("log: {}", outcome.output.display());
    if let (Some(original), Ending::Completed | Ending::NonFinite(_)) =
        (&args.replay, &outcome.ending)
    {
        return match crate::replay::compare(original, &outcome.output) {
            Ok(None) => {
                println!("replay matches {}", original.display());
                0
            }
            Ok(Some(diff)) => {
                println!("replay differs from {}: {diff}", original.display());
                EXIT_FAIL
            }
            Err(e) => {
                eprintln!("error: {e}");
                EXIT_USAGE
            }
        };
    }
    match &outcome.ending {
        Ending::Stopped(_) => *signal_code.lock().expect("not poisoned"),
        Ending::NonFinite(e) => {
            eprintln!("error: the run blew up: {e}");
            EXIT_FAIL
        }
        Ending::Completed if args.check && !checks::all_pass(&results) => EXIT_FAIL,
        Ending::Completed => 0,
    }
}

fn opt(v: Option<f64>, unit: &str) -> String {
    v.map_or("—".into(), |v| format!("{v:.4}{unit}"))
}

/// One row per agent: the numbers a user looks at first.
pub fn summary_table(summary: &RunSummary) -> Table {
    let mut t = Table::new();
    t.load_preset(UTF8_FULL_CONDENSED);
    t.set_header(vec![
        "agent",
        "final error [m]",
        &format!("settled (< {} m) from [s]", summary.formation_tolerance),
        "min clearance [m]",
        "peak |τ|∞ [N]",
        "Θ̂ = [m, d, gx, gy]",
    ]);
    for a in &summary.agents {
        let th = a.final_theta;
        t.add_row(vec![
            a.id.to_string(),
            format!("{:.3e}", a.final_position_error),
            opt(a.settled_since, ""),
            opt(a.min_clearance.map(|e| e.value), ""),
            opt(a.peak_force.map(|e| e.value), ""),
            format!("[{:.3}, {:.3}, {:.3}, {:.3}]", th[0], th[1], th[2], th[3]),
        ]);
    }
    t
}

fn print_summary(o: &RunOutcome) {
    let s = &o.summary;
    println!(
        "{} ({}): {} ticks, t = {:.3} s{}",
        s.world,
        s.controller,
        s.ticks,
        s.t_end,
        s.stop_reason
            .as_ref()
            .map_or(String::new(), |r| format!(" — {r}"))
    );
    println!("{}", summary_table(s));
}

pub fn checks_table(results: &[CheckResult]) -> Table {
    let mut t = Table::new();
    t.load_preset(UTF8_FULL_CONDENSED);
    t.set_header(vec![
        "check",
        "limit",
        "measured (worst)",
        "agent",
        "t [s]",
        "result",
    ]);
    for r in results {
        t.add_row(vec![
            r.name.to_string(),
            r.limit.clone(),
            r.measured.clone(),
            r.agent.map_or("—".into(), |a| a.to_string()),
            opt(r.t, ""),
            if r.pass {
                "pass".into()
            } else {
                format!("FAIL: {}", r.detail.clone().unwrap_or_default())
            },
        ]);
    }
    t
}

fn print_checks(results: &[CheckResult]) {
    println!("{}", checks_table(results));
}

fn check_command(args: &CheckArgs) -> i32 {
    let data = match read_log(&args.log) {
        Ok(d) => d,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_USAGE;
        }
    };
    let world = match &args.world {
        Some(p) => load_world(Some(p)),
        None => crate::log::world_of(&data, &args.log)
            .map(|(world, note)| {
                if let Some(note) = note {
                    eprintln!("warning: checking against {note}");
                }
                world
            })
            .map_err(|e| {
                eprintln!("error: {e}; pass --world FILE");
                EXIT_USAGE
            }),
    };
    let world = match world {
        Ok(w) => w,
        Err(code) => return code,
    };
    let logged_agents = data
        .agents
        .first()
        .map_or(world.agents.len(), |m| m.agents.len());
    if logged_agents != world.agents.len() {
        eprintln!(
            "error: {} logged {logged_agents} agents but the world has {}; pass the world the log was run with",
            args.log.display(),
            world.agents.len()
        );
        return EXIT_USAGE;
    }
    let summary = crate::log::summary_of(&data, &world);
    let results = checks::evaluate(&world, &summary);
    if let Some(why) = &data.truncated {
        eprintln!(
            "warning: {} is truncated: {why}; it reaches t = {:.3} s of {} s ({} logged ticks readable); `nsbsim recover` rewrites it as a finished file",
            args.log.display(),
            data.last_time(),
            world.simulation.duration,
            data.agents.len()
        );
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&results).expect("results serialise")
        );
    } else {
        print_checks(&results);
    }
    if let Some(path) = &args.junit {
        if let Err(e) = std::fs::write(path, checks::junit_xml(&world.name, &results)) {
            eprintln!("error: cannot write {}: {e}", path.display());
            return EXIT_USAGE;
        }
    }
    if checks::all_pass(&results) {
        0
    } else {
        EXIT_FAIL
    }
}

fn bench_command(ticks: u64) -> i32 {
    let rows: Vec<_> = crate::bench::DEFAULT_CASES
        .iter()
        .map(|&(agents, obstacles)| crate::bench::measure(agents, obstacles, ticks))
        .collect();
    println!("{}", crate::bench::table(&rows));
    0
}
