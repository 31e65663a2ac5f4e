//! `sweep run`: a shard's runs in parallel, each finished run written as
//! `DIR/runs/<id>.json` atomically (a uniquely named temporary file renamed
//! into place), and runs with a valid record skipped, so a killed sweep
//! resumes where it stopped and a killed task leaves no half-written result.
//! A record is trusted only if it is a regular file of at most
//! `MAX_RECORD_BYTES` (`records.rs`) that parses, names its own id, index and parameters,
//! and is consistent (exit code of its status, the plan's metrics); any other
//! is run again, as is a run whose log could not be written (`error`).
//!
//! Every run is independent and deterministic, and the records hold nothing
//! that depends on the order they finish in (except `wall_time`), so the
//! results do not depend on `--jobs` or on the sharding.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::file::show_value;
use super::metric::{KeepLogs, Metric};
use super::plan::{Plan, PlannedRun};
use super::records::{read_record, RecordState};
pub use super::records::{record_path, RunRecord};
pub(crate) use super::records::{runs_dir, PlannedRecord, Status};
use super::shard::Shard;
use super::SweepError;
use crate::log::{read_log, RunSummary};
use crate::output::OutputError;
use crate::run::checks::{all_pass, evaluate};
use crate::run::{run, Ending, RunOptions};
use crate::world::World;

/// What `DIR/plan.json` holds: everything `collect` needs without the sweep file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanRecord {
    pub(crate) name: String,
    pub(crate) sweep_file: String,
    /// Every swept key: grid keys, then random keys.
    pub(crate) keys: Vec<String>,
    pub(crate) grid_keys: Vec<String>,
    pub(crate) random_keys: Vec<String>,
    pub(crate) metrics: Vec<Metric>,
    pub(crate) keep_logs: KeepLogs,
    /// SHA-256 of the keys, the metrics and every run's index, id and
    /// parameters (`plan_digest`): two plans are one sweep exactly when
    /// their digests are equal, and an edited plan no longer matches its own.
    pub(crate) digest: String,
    /// Every planned run, in index order.
    pub runs: Vec<PlannedRecord>,
}

/// `plan.json` as written: [`PlanRecord`]'s fields, the runs produced one at
/// a time from the plan (a plan of 10⁶ runs is never held twice, nor as text).
#[derive(Serialize)]
struct PlanOut<'a> {
    name: &'a str,
    sweep_file: &'a str,
    keys: Vec<String>,
    grid_keys: Vec<String>,
    random_keys: Vec<String>,
    metrics: &'a [Metric],
    keep_logs: KeepLogs,
    digest: String,
    runs: RunsOut<'a>,
}

struct RunsOut<'a>(&'a Plan);

impl Serialize for RunsOut<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.0.runs.iter().map(PlannedRecord::of))
    }
}

/// `plan.json`'s fields but the runs, which are counted, not held.
#[derive(Deserialize)]
struct PlanHead {
    name: String,
    digest: String,
    runs: Count,
}

/// The length of a JSON array, its elements skipped.
struct Count(usize);

impl<'de> Deserialize<'de> for Count {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Count, D::Error> {
        struct Counter;
        impl<'de> serde::de::Visitor<'de> for Counter {
            type Value = usize;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("an array of runs")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<usize, A::Error> {
                let mut n = 0;
                while seq.next_element::<serde::de::IgnoredAny>()?.is_some() {
                    n += 1;
                }
                Ok(n)
            }
        }
        d.deserialize_seq(Counter).map(Count)
    }
}

/// The digest of a plan's keys, metrics and runs (see [`PlanRecord::digest`]).
pub(crate) fn plan_digest<'a>(
    keys: &[String],
    metrics: &[Metric],
    runs: impl Iterator<Item = (usize, &'a str, Vec<String>)>,
) -> String {
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    h.update(json(keys).as_bytes());
    h.update(b"\n");
    h.update(json(metrics).as_bytes());
    h.update(b"\n");
    // One line a run (10⁶ for the largest sweeps), written into one buffer.
    let mut line = Vec::new();
    for (index, id, params) in runs {
        line.clear();
        let _ = write!(line, "{index} {id} ");
        serde_json::to_writer(&mut line, &params).expect("plain data serialises");
        line.push(b'\n');
        h.update(&line);
    }
    super::ids::hex(&h.finalize())
}

/// A value as one line of JSON, for [`plan_digest`] (unambiguous for any string).
fn json<T: Serialize + ?Sized>(v: &T) -> String {
    serde_json::to_string(v).expect("plain data serialises")
}

impl PlanRecord {
    /// Whether its digest is that of its keys, metrics and runs.
    pub(crate) fn digest_matches(&self) -> bool {
        let runs = self
            .runs
            .iter()
            .map(|r| (r.index, r.id.as_str(), r.params.clone()));
        plan_digest(&self.keys, &self.metrics, runs) == self.digest
    }
}

fn digest_of(plan: &Plan) -> String {
    let runs = plan.runs.iter().map(|r| {
        let p = PlannedRecord::of(r);
        (r.index, r.id.as_str(), p.params)
    });
    plan_digest(&plan.sweep.keys(), &plan.sweep.metrics, runs)
}

/// What a shard did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ShardReport {
    /// Runs of the shard.
    pub runs: usize,
    /// Already finished before this call (a valid record).
    pub skipped: usize,
    /// Of the runs to do, how many had a record that was not valid
    /// (unreadable, another run's, edited) and were run again.
    pub invalid_rerun: usize,
    /// Of the runs to do, how many had an `error` record (their log could
    /// not be written or read back) and were tried again.
    pub error_retried: usize,
    /// Finished by this call.
    pub done: usize,
    /// Of those, how many did not end `ok`.
    pub not_ok: usize,
    /// Stopped by a signal before finishing them all.
    pub stopped: bool,
}

/// How `sweep run` runs: jobs, shard, and the stop flag a signal sets.
#[derive(Debug, Clone)]
pub struct RunConfig {
    /// Runs at once.
    pub jobs: usize,
    /// Which of the plan's runs this process does.
    pub shard: Shard,
    /// Set by a signal: no new run starts, the running ones stop at a tick.
    pub stop: Option<Arc<AtomicBool>>,
    /// Why `stop` was set (the signal), for the runs' summaries.
    pub stop_reason: Option<Arc<Mutex<String>>>,
    /// Print one line per finished run.
    pub verbose: bool,
}

/// A FIFO or device where a record belongs was reported invalid and is being
/// rerun; the safe write refuses to replace such a file, so it goes first (it
/// is in the sweep's own `runs/` folder, never a user's output).
fn remove_special_record(path: &Path) -> std::io::Result<()> {
    match std::fs::symlink_metadata(path) {
        Ok(m) if !m.is_file() && !m.file_type().is_symlink() && !m.is_dir() => {
            std::fs::remove_file(path)
        }
        _ => Ok(()),
    }
}

/// Writes `bytes` to `path` whole or not at all (`crate::output::write_output`:
/// a uniquely named temporary file in the same folder, then a rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// [`write_atomic`] of what `write` writes (buffered), never held whole.
pub(crate) fn write_atomic_with(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let io = |source| OutputError::Io {
        path: path.into(),
        source,
    };
    crate::output::write_output(path, &[], |tmp| {
        let mut file = std::io::BufWriter::new(std::fs::File::create(tmp).map_err(io)?);
        write(&mut file).map_err(io)?;
        file.flush().map_err(io)
    })
    .map_err(std::io::Error::other)
}

/// The most bytes read of `DIR/plan.json` (a plan of [`MAX_RUNS`](super::plan::MAX_RUNS) runs is far less).
pub(crate) const MAX_PLAN_BYTES: u64 = 1 << 30;

/// Opens `DIR/plan.json` for a bounded, streamed read, refusing anything but
/// a regular file as world files are (`world::not_regular`: a FIFO would
/// block in open, `/dev/zero` never end); `Ok(None)`: there is none.
pub(crate) fn open_plan(path: &Path) -> Result<Option<impl std::io::Read>, SweepError> {
    use std::io::Read;
    let meta = match std::fs::metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(SweepError::io(path, e)),
    };
    if let Some(kind) = crate::world::not_regular(&meta) {
        return Err(SweepError::Other(format!(
            "{}: it is {kind}, not a regular file",
            path.display()
        )));
    }
    if meta.len() > MAX_PLAN_BYTES {
        return Err(SweepError::Other(format!(
            "{}: it is larger than the limit of {MAX_PLAN_BYTES} bytes",
            path.display()
        )));
    }
    let file = std::fs::File::open(path).map_err(|e| SweepError::io(path, e))?;
    // Bounded even if the file grows while it is read.
    Ok(Some(std::io::BufReader::new(file.take(MAX_PLAN_BYTES))))
}

/// Reads a whole `DIR/plan.json` (streamed, bounded) and checks its digest.
pub(crate) fn read_plan_file(path: &Path) -> Result<Option<PlanRecord>, SweepError> {
    let Some(reader) = open_plan(path)? else {
        return Ok(None);
    };
    let plan: PlanRecord = serde_json::from_reader(reader)
        .map_err(|e| SweepError::Other(format!("{}: not a sweep plan: {e}", path.display())))?;
    if !plan.digest_matches() {
        return Err(SweepError::Other(format!(
            "{}: its runs do not match its digest (edited?); run the sweep again into a new folder",
            path.display()
        )));
    }
    for (position, run) in plan.runs.iter().enumerate() {
        if run.index != position || run.params.len() != plan.keys.len() {
            return Err(SweepError::Other(format!(
                "{}: not a sweep plan: run {position} is listed as run {} with {} parameters",
                path.display(),
                run.index,
                run.params.len()
            )));
        }
    }
    Ok(Some(plan))
}

/// Writes `DIR/plan.json` (streamed from the plan), or checks that the one
/// there is this plan's (by digest, its runs skipped, not held).
pub fn write_plan(dir: &Path, plan: &Plan) -> Result<(), SweepError> {
    let digest = digest_of(plan);
    let path = dir.join("plan.json");
    std::fs::create_dir_all(runs_dir(dir)).map_err(|e| SweepError::io(&runs_dir(dir), e))?;
    if let Some(reader) = open_plan(&path)? {
        let theirs: PlanHead = serde_json::from_reader(reader)
            .map_err(|e| SweepError::Other(format!("{}: not a sweep plan: {e}", path.display())))?;
        if theirs.digest == digest {
            return Ok(());
        }
        return Err(SweepError::Other(format!(
            "{} holds another sweep ({}, {} runs); use another -o DIR",
            dir.display(),
            theirs.name,
            theirs.runs.0
        )));
    }
    let s = &plan.sweep;
    let out = PlanOut {
        name: &s.name,
        sweep_file: &s.file,
        keys: s.keys(),
        grid_keys: s.grid.iter().map(|a| a.key.clone()).collect(),
        random_keys: s.random_keys(),
        metrics: &s.metrics,
        keep_logs: s.keep_logs,
        digest,
        runs: RunsOut(plan),
    };
    write_atomic_with(&path, |w| {
        serde_json::to_writer_pretty(&mut *w, &out).map_err(std::io::Error::other)?;
        w.write_all(b"\n")
    })
    .map_err(|e| SweepError::io(&path, e))
}

/// Runs the shard's runs that have no record yet, `jobs` at a time.
pub fn run_sweep(plan: &Plan, dir: &Path, config: &RunConfig) -> Result<ShardReport, SweepError> {
    write_plan(dir, plan)?;
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).map_err(|e| SweepError::io(&logs, e))?;
    let mine: Vec<&PlannedRun> = plan
        .runs
        .iter()
        .filter(|r| config.shard.contains(r.index))
        .collect();
    let mut report = ShardReport {
        runs: mine.len(),
        ..ShardReport::default()
    };
    let mut pending: Vec<&PlannedRun> = Vec::new();
    for r in mine {
        match read_record(dir, &plan.sweep.metrics, &PlannedRecord::of(r)) {
            RecordState::Valid(done) if done.status != Status::Error => {
                report.skipped += 1;
                continue;
            }
            RecordState::Valid(_) => report.error_retried += 1,
            RecordState::Invalid(_) => report.invalid_rerun += 1,
            RecordState::Missing => {}
        }
        pending.push(r);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(config.jobs.max(1))
        .build()
        .map_err(|e| SweepError::Other(format!("cannot start {} threads: {e}", config.jobs)))?;
    let finished = AtomicUsize::new(0);
    let total = pending.len();
    let results: Vec<Result<Option<RunRecord>, SweepError>> = pool.install(|| {
        pending
            .par_iter()
            .map(|r| {
                if config
                    .stop
                    .as_ref()
                    .is_some_and(|s| s.load(Ordering::SeqCst))
                {
                    return Ok(None);
                }
                let Some(record) = run_one(plan, r, dir, config) else {
                    return Ok(None);
                };
                let path = record_path(dir, &r.id);
                let text =
                    serde_json::to_string_pretty(&record).expect("a record serialises") + "\n";
                remove_special_record(&path).map_err(|e| SweepError::io(&path, e))?;
                write_atomic(&path, text.as_bytes()).map_err(|e| SweepError::io(&path, e))?;
                let n = finished.fetch_add(1, Ordering::SeqCst) + 1;
                if config.verbose {
                    // A progress line; a failing stdout is reported by the
                    // command's last line, not by a panic in a worker.
                    use std::io::Write;
                    let _ = writeln!(
                        std::io::stdout().lock(),
                        "[{n}/{total}] run {} {}: {} ({:.2} s)",
                        r.index,
                        r.id,
                        record.status.name(),
                        record.wall_time
                    );
                }
                Ok(Some(record))
            })
            .collect()
    });
    for r in results {
        match r? {
            Some(record) => {
                report.done += 1;
                report.not_ok += usize::from(record.status != Status::Ok);
            }
            None => report.stopped = true,
        }
    }
    Ok(report)
}

/// One run to its record; `None` when stopped by a signal (no record, so it reruns).
fn run_one(plan: &Plan, r: &PlannedRun, dir: &Path, config: &RunConfig) -> Option<RunRecord> {
    let metrics = &plan.sweep.metrics;
    let started = Instant::now();
    // Built now, one per running job: the plan holds no worlds.
    let world = match plan.world(r) {
        Ok(w) => w,
        Err(bad) => {
            return Some(record(
                r,
                Status::Invalid,
                Some(bad.message),
                empty(metrics),
                0.0,
            ));
        }
    };
    let log = dir.join("logs").join(format!("{}.mcap", r.id));
    let opts = RunOptions {
        output: log.clone(),
        command_line: format!(
            "nsbsim sweep run {} (run {} {})",
            plan.sweep.file, r.index, r.id
        ),
        stop: config.stop.clone(),
        stop_reason: config.stop_reason.clone(),
        chunk_wall: None,
        timing: false,
        ..RunOptions::default()
    };
    let outcome = match run(world, &opts) {
        Ok(o) => o,
        Err(e) => {
            let wall = started.elapsed().as_secs_f64();
            return Some(record(
                r,
                Status::Error,
                Some(format!("cannot write the log: {e}")),
                empty(metrics),
                wall,
            ));
        }
    };
    let (status, error) = match &outcome.ending {
        Ending::Stopped(_) => {
            let _ = std::fs::remove_file(&log);
            return None;
        }
        Ending::NonFinite(e) => (Status::BlewUp, Some(format!("the run blew up: {e}"))),
        Ending::Completed => {
            if all_pass(&evaluate(&outcome.world, &outcome.summary)) {
                (Status::Ok, None)
            } else {
                (Status::ChecksFailed, None)
            }
        }
    };
    let rms = if metrics.contains(&Metric::RmsError) {
        match rms_error(&log) {
            Ok(x) => x,
            Err(e) => {
                let wall = started.elapsed().as_secs_f64();
                return Some(record(r, Status::Error, Some(e), empty(metrics), wall));
            }
        }
    } else {
        None
    };
    let values = measure(&outcome.world, &outcome.summary, metrics, rms);
    let keep = match plan.sweep.keep_logs {
        KeepLogs::All => true,
        KeepLogs::Failed => status != Status::Ok,
        KeepLogs::None => false,
    };
    if !keep {
        let _ = std::fs::remove_file(&log);
    }
    let wall = started.elapsed().as_secs_f64();
    Some(record(r, status, error, values, wall))
}

fn record(
    r: &PlannedRun,
    status: Status,
    error: Option<String>,
    metrics: BTreeMap<String, Option<f64>>,
    wall_time: f64,
) -> RunRecord {
    RunRecord {
        id: r.id.clone(),
        index: r.index,
        params: r.values.iter().map(show_value).collect(),
        status,
        exit_code: status.exit_code(),
        error,
        metrics,
        wall_time,
    }
}

fn empty(metrics: &[Metric]) -> BTreeMap<String, Option<f64>> {
    metrics
        .iter()
        .filter(|m| **m != Metric::WallTime)
        .map(|m| (m.name().to_string(), None))
        .collect()
}

/// RMS of every agent's position error over the logged ticks in the second half of the run.
fn rms_error(log: &Path) -> Result<Option<f64>, String> {
    let data = read_log(log).map_err(|e| format!("cannot read the log back: {e}"))?;
    let half = data.last_time() / 2.0;
    let (mut sum, mut n) = (0.0, 0usize);
    for msg in data.agents.iter().filter(|m| m.t >= half) {
        for a in &msg.agents {
            let e = a.position_error();
            sum += e * e;
            n += 1;
        }
    }
    Ok((n > 0).then(|| (sum / n as f64).sqrt()))
}

/// The figures of merit of a finished run (everything but the wall time).
pub(crate) fn measure(
    world: &World,
    s: &RunSummary,
    metrics: &[Metric],
    rms: Option<f64>,
) -> BTreeMap<String, Option<f64>> {
    let agents = &s.agents;
    let max = |xs: Vec<Option<f64>>| -> Option<f64> {
        xs.into_iter()
            .flatten()
            .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))))
    };
    let min = |xs: Vec<Option<f64>>| -> Option<f64> {
        xs.into_iter()
            .flatten()
            .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.min(x))))
    };
    let dt = world.simulation.dt;
    metrics
        .iter()
        .filter(|m| **m != Metric::WallTime)
        .map(|m| {
            let v = match m {
                Metric::SettleTime => {
                    if agents.iter().all(|a| a.settled_since.is_some()) {
                        max(agents.iter().map(|a| a.settled_since).collect())
                    } else {
                        None
                    }
                }
                Metric::FinalError => max(agents
                    .iter()
                    .map(|a| Some(a.final_position_error))
                    .collect()),
                Metric::RmsError => rms,
                Metric::MinClearance => min(agents
                    .iter()
                    .map(|a| a.min_clearance.map(|e| e.value))
                    .collect()),
                Metric::MinSeparation => min(agents
                    .iter()
                    .map(|a| a.min_separation.map(|e| e.value))
                    .collect()),
                Metric::PeakForce => max(agents
                    .iter()
                    .map(|a| a.peak_force.map(|e| e.value))
                    .collect()),
                Metric::SaturationTime => max(agents
                    .iter()
                    .map(|a| Some(a.ticks_saturated as f64 * dt))
                    .collect()),
                Metric::Collisions => Some(s.collisions.len() as f64),
                Metric::ChecksPassed => Some(if all_pass(&evaluate(world, s)) {
                    1.0
                } else {
                    0.0
                }),
                Metric::WallTime => None,
            };
            (m.name().to_string(), v)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_plan_digest_is_the_sha256_of_its_keys_metrics_and_one_line_per_run() {
        // Python: hashlib.sha256(b'["k"]\n[]\n0 abc ["1","x"]\n').hexdigest()
        let runs = [(0, "abc", vec!["1".to_string(), "x".to_string()])];
        assert_eq!(
            super::plan_digest(&["k".to_string()], &[], runs.into_iter()),
            "7da93d323f66cc3529d500297873772ace465f2691a513450d6992746aa5b4d7"
        );
    }
}
