//! `nsbsim run --replay LOG`: rerun the world a log recorded and compare the logs.

use std::path::{Path, PathBuf};

use crate::log::raw::{first_difference, read_raw};
use crate::log::read_log;
use crate::world::World;

/// The world a log ran (see [`crate::log::world_of`]), to run again; a note
/// goes to stderr when it had to fall back from `resolved.toml`.
pub fn world_of_log(log: &Path) -> Result<World, String> {
    let data = read_log(log).map_err(|e| format!("error: {e}"))?;
    let (world, note) = crate::log::world_of(&data, log).map_err(|e| format!("error: {e}"))?;
    if let Some(note) = note {
        eprintln!("warning: replaying {}", note);
    }
    Ok(world)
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
pub fn compare(original: &Path, replay: &Path) -> Result<Option<String>, String> {
    let a = read_raw(original).map_err(|e| e.to_string())?;
    let b = read_raw(replay).map_err(|e| e.to_string())?;
    Ok(first_difference(&a, &b))
}
