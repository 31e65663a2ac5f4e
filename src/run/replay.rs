//! `nsbsim run --replay LOG`: rerun the world a log recorded and compare the logs.

use std::path::{Path, PathBuf};

use crate::log::raw::{first_difference, read_raw};
use crate::log::{read_log, world_of, LogReadError};
use crate::world::World;

/// Why a log's world cannot be run again.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    #[error(transparent)]
    Read(#[from] LogReadError),
    /// The log holds no world that validates.
    #[error("{0}")]
    NoWorld(String),
}

/// The world a log ran (see [`crate::log::world_of`]), to run again, and a
/// note when it had to fall back from `resolved.toml`.
pub fn world_of_log(log: &Path) -> Result<(World, Option<String>), ReplayError> {
    let data = read_log(log)?;
    world_of(&data, log).map_err(ReplayError::NoWorld)
}

/// Where a replay of `log` writes by default: `NAME.replay.mcap` beside it.
pub fn default_output(log: &Path) -> PathBuf {
    let stem = log
        .file_stem()
        .map_or("log".into(), |s| s.to_string_lossy());
    log.with_file_name(format!("{stem}.replay.mcap"))
}

/// `Ok(None)` when every message (channel topic, log time, payload bytes) is
/// the same in both logs, else the first difference.
pub fn compare(original: &Path, replay: &Path) -> Result<Option<String>, LogReadError> {
    let a = read_raw(original)?;
    let b = read_raw(replay)?;
    Ok(first_difference(&a, &b))
}
