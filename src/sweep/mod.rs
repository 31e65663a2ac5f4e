//! Sweeps: parameter studies and Monte Carlo runs of one base world, planned
//! from a sweep file, run in shards (locally on all cores or as a Slurm job
//! array), resumed after a failure, and collected into one table and its
//! figures. One stage per file: `read` (the sweep file, located errors),
//! [`mod@file`] and `metric` (what it holds), [`plan`] (its runs),
//! `ids` (stable run ids), [`shard`], [`run`], [`collect`] (+ `figures`),
//! [`slurm`].

pub mod collect;
mod figures;
pub mod file;
pub(crate) mod ids;
pub(crate) mod metric;
pub mod plan;
mod read;
pub mod records;
pub mod run;
pub mod shard;
pub mod slurm;

use std::path::Path;

pub use file::SweepFile;
pub use plan::Plan;
pub use shard::Shard;

/// A sweep that cannot go on: an unreadable or foreign output folder, a file
/// that cannot be written, sbatch failing.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SweepError {
    /// What went wrong, with the path it is about.
    #[error("{0}")]
    Other(String),
}

impl From<crate::output::OutputError> for SweepError {
    fn from(e: crate::output::OutputError) -> SweepError {
        SweepError::Other(e.to_string())
    }
}

impl SweepError {
    pub(crate) fn io(path: &Path, e: std::io::Error) -> SweepError {
        SweepError::Other(format!("{}: {e}", path.display()))
    }
}
