//! `nsbsim sweep plan|run|slurm|collect`.

use std::path::{Path, PathBuf};

use super::paths::{refuse_inside, refuse_overwrite, Input};
use super::signals;
use super::{CliError, CliResult, Outcome};
use nsbsim::sweep::collect::collect as collect_dir;
use nsbsim::sweep::file::show_value;
use nsbsim::sweep::run::{run_sweep, write_plan, RunConfig};
use nsbsim::sweep::slurm::{script_for, submit, write_script, SlurmJob};
use nsbsim::sweep::{Plan, Shard, SweepFile};

#[derive(clap::Subcommand, Debug)]
pub(super) enum SweepCommand {
    /// List the runs of a sweep file and their parameters (exit 2 on a bad sweep file).
    Plan {
        sweep: PathBuf,
        /// One JSON object per run instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Run the sweep's runs (or one shard of them) in parallel; finished runs are skipped.
    Run {
        sweep: PathBuf,
        /// Output folder: plan.json, runs/<id>.json, logs/<id>.mcap.
        #[arg(short, long, value_name = "DIR")]
        output: PathBuf,
        /// Runs at a time (default: every core).
        #[arg(long, value_parser = clap::value_parser!(u64).range(1..=4096))]
        jobs: Option<u64>,
        /// Only the runs k with k mod N = I (0 ≤ I < N).
        #[arg(long, value_name = "I/N")]
        shard: Option<Shard>,
    },
    /// Write DIR/sweep.sbatch, a Slurm job array of shards; --submit hands it to sbatch.
    Slurm {
        sweep: PathBuf,
        #[arg(short, long, value_name = "DIR")]
        output: PathBuf,
        /// Array tasks (shards).
        #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u64).range(1..=100_000))]
        tasks: u64,
        /// Cores per task (`--cpus-per-task`, and `sweep run --jobs`).
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=4096))]
        cpus: u64,
        #[arg(long)]
        partition: Option<String>,
        /// Time limit per task, as sbatch takes it (e.g. 00:30:00).
        #[arg(long)]
        time: Option<String>,
        /// Submit with sbatch and print the job id.
        #[arg(long)]
        submit: bool,
        /// With --submit: wait for every task to end (sbatch --wait).
        #[arg(long, requires = "submit")]
        wait: bool,
    },
    /// Write DIR/results.csv and DIR/index.html from the finished runs; exit 1 if any is missing.
    Collect { dir: PathBuf },
}

fn planned(sweep: &Path) -> Result<Plan, CliError> {
    Ok(SweepFile::load(sweep)?.plan()?)
}

/// The sweep file and its base world are never among the files written into
/// `dir` (`plan.json`, `sweep.sbatch`, `runs/`, `logs/`).
fn refuse_overwriting_inputs(sweep: &Path, plan: &Plan, dir: &Path) -> Result<(), CliError> {
    let inputs = [
        Input {
            what: "the sweep file",
            path: sweep,
        },
        Input {
            what: "the base world",
            path: &plan.sweep.base,
        },
    ];
    for name in ["plan.json", "sweep.sbatch"] {
        refuse_overwrite("-o ", &dir.join(name), &inputs)?;
    }
    for sub in ["runs", "logs"] {
        refuse_inside("-o ", &dir.join(sub), &inputs)?;
    }
    Ok(())
}

pub(super) fn sweep(command: SweepCommand) -> CliResult {
    match command {
        SweepCommand::Plan { sweep, json } => plan(&sweep, json),
        SweepCommand::Run {
            sweep,
            output,
            jobs,
            shard,
        } => run(&sweep, &output, jobs, shard.unwrap_or(Shard::ALL)),
        SweepCommand::Slurm {
            sweep,
            output,
            tasks,
            cpus,
            partition,
            time,
            submit: go,
            wait,
        } => {
            let job = SlurmJob {
                tasks: tasks as usize,
                partition,
                time,
                cpus: cpus as usize,
            };
            job.check().map_err(CliError::input)?;
            let plan = planned(&sweep)?;
            refuse_overwriting_inputs(&sweep, &plan, &output)?;
            // Every value the script holds is checked before anything is written.
            let text =
                script_for(&sweep, &output, &plan.sweep.name, &job).map_err(CliError::input)?;
            write_plan(&output, &plan).map_err(CliError::input)?;
            let script = write_script(&output, &text).map_err(CliError::input)?;
            outln!(
                "wrote {} ({} runs in {} array tasks)",
                script.display(),
                plan.runs.len(),
                tasks
            )?;
            if go {
                let id = submit(&script, wait).map_err(CliError::input)?;
                outln!("submitted job {id}")?;
            }
            Ok(Outcome::Success)
        }
        SweepCommand::Collect { dir } => {
            let c = collect_dir(&dir).map_err(CliError::input)?;
            let not_ok = c.records.iter().filter(|(_, r)| r.exit_code != 0).count();
            outln!(
                "collected {} of {} runs ({} not ok) into {} and {}",
                c.records.len(),
                c.plan.runs.len(),
                not_ok,
                c.csv.display(),
                c.html.display()
            )?;
            if !c.missing.is_empty() {
                let list: Vec<String> = c
                    .missing
                    .iter()
                    .map(|(i, id)| format!("{i} ({id})"))
                    .collect();
                outln!("missing {} runs: {}", c.missing.len(), list.join(", "))?;
            }
            for (i, id, why) in &c.invalid {
                outln!("invalid record of run {i} (runs/{id}.json, not in the table; `sweep run` runs it again): {why}")?;
            }
            if c.missing.is_empty() && c.invalid.is_empty() {
                Ok(Outcome::Success)
            } else {
                Ok(Outcome::Failed)
            }
        }
    }
}

fn plan(sweep: &Path, json: bool) -> CliResult {
    let plan = SweepFile::load(sweep)?.plan_overrides()?;
    // Every run's world is built once here, one at a time.
    let invalid: std::collections::HashMap<usize, String> =
        plan.check(Shard::ALL)?.into_iter().collect();
    let keys = plan.sweep.keys();
    if json {
        for r in &plan.runs {
            let params: serde_json::Map<String, serde_json::Value> = keys
                .iter()
                .zip(&r.values)
                .map(|(k, v)| {
                    (
                        k.clone(),
                        serde_json::to_value(v).unwrap_or(serde_json::Value::Null),
                    )
                })
                .collect();
            let line = serde_json::json!({
                "index": r.index,
                "id": r.id,
                "params": params,
                "invalid": invalid.get(&r.index),
            });
            outln!("{line}")?;
        }
        return Ok(Outcome::Success);
    }
    let mut table = comfy_table::Table::new();
    table.load_preset(comfy_table::presets::UTF8_FULL_CONDENSED);
    let mut header = vec!["#".to_string(), "id".to_string()];
    header.extend(keys.iter().cloned());
    header.push("world".into());
    table.set_header(header);
    for r in &plan.runs {
        let mut row = vec![r.index.to_string(), r.id.clone()];
        row.extend(r.values.iter().map(show_value));
        row.push(if invalid.contains_key(&r.index) {
            "invalid".into()
        } else {
            "ok".into()
        });
        table.add_row(row);
    }
    outln!(
        "sweep {} of {}: {} runs",
        plan.sweep.name,
        plan.sweep.base.display(),
        plan.runs.len()
    )?;
    outln!("{table}")?;
    for r in plan.runs.iter().filter_map(|r| invalid.get(&r.index)) {
        for line in r.lines() {
            eprintln!("warning: {line}");
        }
    }
    Ok(Outcome::Success)
}

fn run(sweep: &Path, output: &Path, jobs: Option<u64>, shard: Shard) -> CliResult {
    // Only this shard's worlds are built (and checked).
    let plan = SweepFile::load(sweep)?.plan_shard(shard)?;
    refuse_overwriting_inputs(sweep, &plan, output)?;
    let jobs = jobs.map_or_else(
        || std::thread::available_parallelism().map_or(1, |n| n.get()),
        |j| j as usize,
    );
    let stop = signals::install();
    // The plan is loaded: a first signal stops the sweep between runs.
    stop.started
        .store(true, std::sync::atomic::Ordering::SeqCst);
    let config = RunConfig {
        jobs,
        shard,
        stop: Some(stop.flag.clone()),
        stop_reason: Some(stop.reason.clone()),
        verbose: true,
    };
    let report = run_sweep(&plan, output, &config).map_err(CliError::input)?;
    if report.invalid_rerun > 0 {
        outln!(
            "{} runs had a record that is not valid (unreadable, another run's or edited): run again",
            report.invalid_rerun
        )?;
    }
    if report.error_retried > 0 {
        outln!(
            "{} runs had an `error` record (their log could not be written or read back): tried again",
            report.error_retried
        )?;
    }
    outln!(
        "shard {shard}: {} runs, {} already done, {} run now ({} not ok); results in {}",
        report.runs,
        report.skipped,
        report.done,
        report.not_ok,
        output.join("runs").display()
    )?;
    if report.stopped {
        outln!("stopped before the end: run the same command again to resume")?;
        return Ok(Outcome::Signalled(*stop.code.lock().expect("not poisoned")));
    }
    Ok(Outcome::Success)
}
