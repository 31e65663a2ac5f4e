//! Reading a run's record, `DIR/runs/<id>.json`, without trusting it: a
//! record is valid only if it is a regular file (no symlink, FIFO or device)
//! of at most `MAX_RECORD_BYTES`, parses, names the planned run's id, index
//! and parameters, and is consistent with itself and the plan (its exit code
//! is its status's, its metrics are the plan's). `resume` reruns a run whose
//! record is not valid; `collect` reports it with what is wrong.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::file::show_value;
use super::metric::Metric;
use super::plan::PlannedRun;

/// One planned run as `plan.json` records it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannedRecord {
    /// Position in the plan (0-based).
    pub index: usize,
    /// Its stable id.
    pub id: String,
    /// Each swept key's value as the table shows it.
    pub params: Vec<String>,
}

impl PlannedRecord {
    pub(crate) fn of(r: &PlannedRun) -> PlannedRecord {
        PlannedRecord {
            index: r.index,
            id: r.id.clone(),
            params: r.values.iter().map(show_value).collect(),
        }
    }
}

/// How a run ended, as the table says it.
/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Completed, every check passed (exit code 0).
    Ok,
    /// Completed, a check failed (exit code 1).
    ChecksFailed,
    /// A non-finite state stopped it (exit code 1).
    BlewUp,
    /// Its world is invalid (a random sample out of range; exit code 2).
    Invalid,
    /// Its log could not be written or read back (exit code 2).
    Error,
}

impl Status {
    /// The name records and the table use.
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::ChecksFailed => "checks_failed",
            Status::BlewUp => "blew_up",
            Status::Invalid => "invalid",
            Status::Error => "error",
        }
    }

    /// The exit code `sweep run` gives a run of this status.
    pub fn exit_code(self) -> i32 {
        match self {
            Status::Ok => 0,
            Status::ChecksFailed | Status::BlewUp => 1,
            Status::Invalid | Status::Error => 2,
        }
    }
}

/// `DIR/runs/<id>.json`: one finished run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// The run's id.
    pub id: String,
    /// Its position in the plan.
    pub index: usize,
    /// Each swept key's value as the table shows it (checked against the plan).
    pub params: Vec<String>,
    /// How it ended.
    pub status: Status,
    /// The status's exit code.
    pub exit_code: i32,
    /// Why it did not run or finish (`invalid`, `error`).
    pub error: Option<String>,
    /// Figures of merit by name (`None`: not measured, e.g. never settled).
    pub metrics: BTreeMap<String, Option<f64>>,
    /// s of wall time.
    pub wall_time: f64,
}

pub(crate) fn runs_dir(dir: &Path) -> PathBuf {
    dir.join("runs")
}

/// Where the record of run `id` of the sweep folder `dir` is.
pub fn record_path(dir: &Path, id: &str) -> PathBuf {
    runs_dir(dir).join(format!("{id}.json"))
}

/// The most bytes read of one record (one is a few hundred bytes; its error
/// text may hold many located lines).
pub(crate) const MAX_RECORD_BYTES: u64 = 1 << 20;

/// What is at a planned run's record path.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum RecordState {
    Missing,
    /// There is a file, but it is not this run's valid record: why.
    Invalid(String),
    Valid(RunRecord),
}

/// The record of `run` in `dir`, checked (see the module doc).
/// `metrics`: the plan's figures of merit.
pub(crate) fn read_record(dir: &Path, metrics: &[Metric], run: &PlannedRecord) -> RecordState {
    let path = record_path(dir, &run.id);
    match std::fs::symlink_metadata(&path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return RecordState::Missing,
        Err(e) => return RecordState::Invalid(format!("cannot read it: {e}")),
        Ok(m) if m.file_type().is_symlink() => {
            return RecordState::Invalid(
                "it is a symlink, not a record written by the sweep".into(),
            )
        }
        Ok(_) => {}
    }
    let bytes = match crate::world::read_regular_file(&path, Some(MAX_RECORD_BYTES)) {
        Ok(b) => b,
        Err(e) => return RecordState::Invalid(format!("cannot read it: {e}")),
    };
    let record: RunRecord = match serde_json::from_slice(&bytes) {
        Ok(r) => r,
        Err(e) => return RecordState::Invalid(format!("not a run record: {e}")),
    };
    match mismatch(metrics, run, &record) {
        Some(why) => RecordState::Invalid(why),
        None => RecordState::Valid(record),
    }
}

/// What makes `record` not the valid record of `run`, if anything.
fn mismatch(metrics: &[Metric], run: &PlannedRecord, record: &RunRecord) -> Option<String> {
    if record.id != run.id {
        return Some(format!(
            "it names run id {:?}, but the file is run {}'s ({})",
            record.id, run.index, run.id
        ));
    }
    if record.index != run.index {
        return Some(format!(
            "it names run {}, but id {} is run {}",
            record.index, run.id, run.index
        ));
    }
    if record.params != run.params {
        return Some(format!(
            "its parameters [{}] are not the plan's [{}]",
            record.params.join(", "),
            run.params.join(", ")
        ));
    }
    if record.exit_code != record.status.exit_code() {
        return Some(format!(
            "its exit code {} is not that of its status `{}` ({})",
            record.exit_code,
            record.status.name(),
            record.status.exit_code()
        ));
    }
    let planned: BTreeSet<&str> = metrics
        .iter()
        .filter(|m| **m != Metric::WallTime)
        .map(|m| m.name())
        .collect();
    let recorded: BTreeSet<&str> = record.metrics.keys().map(String::as_str).collect();
    if planned != recorded {
        return Some(format!(
            "its figures of merit ({}) are not the plan's ({})",
            recorded.into_iter().collect::<Vec<_>>().join(", "),
            planned.into_iter().collect::<Vec<_>>().join(", ")
        ));
    }
    if !(record.wall_time.is_finite() && record.wall_time >= 0.0) {
        return Some(format!(
            "its wall time {} is not a duration",
            record.wall_time
        ));
    }
    None
}
