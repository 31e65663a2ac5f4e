//! `nsbsim report` and `nsbsim compare`: figures and an offline HTML page,
//! built from run logs alone (the world is the one embedded in the log).
//!
//! [`write_report`] draws, for one log, the paper's figures: trajectories in
//! the plane with obstacles and their rings (Figures 2, 5), control forces
//! (Figure 3), position and inner-loop errors (Figures 4, 7), clearances
//! (Figure 6) and the parameter estimates against the true values.
//! [`write_compare`] overlays several runs of one world on log-scale error
//! plots with a table of settling times and steady-state errors.
//! Every figure is written as PNG and SVG; `index.html` shows them all.

//!
//! Layout: `figures` draws (it knows plotters, not runs); `run_data` reads a
//! log into a `Run` (`run_data.rs`); `trajectories` and `run_report` build
//! the figures of one run, `compare` those of several; `jobs` draws them in
//! parallel; `table` holds the tables that `html` (and the terminal) render.

pub mod benchmark;
mod compare;
pub(crate) mod figures;
pub(crate) mod html;
mod jobs;
mod run_data;
mod run_report;
pub mod table;
mod ticks;
mod trajectories;

use std::path::{Path, PathBuf};

pub(crate) use compare::default_compare_dir;
pub use compare::write_compare;
pub(crate) use run_report::{default_report_dir, write_report_with};
pub use run_report::{write_report, ReportOptions};

use crate::log::LogReadError;
use figures::FigureError;

/// Pixel size of the time charts.
pub(crate) const CHART_SIZE: (u32, u32) = (1000, 700);
/// Width of the trajectory figure; its height follows the scene's aspect ratio.
pub(crate) const PLANE_WIDTH: u32 = 1200;
/// Per-agent figures show at most this many agents.
pub(crate) const MAX_AGENTS_SHOWN: usize = 10;
/// Window of the steady-state RMS error in `compare`, s.
pub(crate) const RMS_WINDOW: f64 = 10.0;
/// Palette indices of the safety and activation rings.
pub(crate) const SAFE_COLOR: usize = 10;
pub(crate) const ACTIVATION_COLOR: usize = 11;
/// Palette index of the desired formation and the true parameters (dark grey).
pub(crate) const FORMATION_COLOR: usize = 12;

/// Why a report or a comparison was not written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A log that does not read.
    #[error(transparent)]
    Read(#[from] LogReadError),
    /// A log without its world.
    #[error("{path} holds no world (no world.toml or resolved.toml attachment)")]
    NoWorld {
        /// The log.
        path: PathBuf,
    },
    /// A log whose world does not load.
    #[error("{path}: the embedded world does not parse: {message}")]
    World {
        /// The log.
        path: PathBuf,
        /// The world's errors.
        message: String,
    },
    /// A log without a tick.
    #[error("{path} holds no /agents messages: nothing to plot")]
    NoTicks {
        /// The log.
        path: PathBuf,
    },
    /// `--agents` named agents the log does not have (or none).
    #[error("{}", unknown_agents(path, unknown, *count))]
    UnknownAgents {
        /// The log.
        path: PathBuf,
        /// The ids asked for that it does not have.
        unknown: Vec<usize>,
        /// How many agents it has.
        count: usize,
    },
    /// A comparison of no log.
    #[error("compare needs at least one log")]
    NoLogs,
    /// A figure that could not be drawn or written.
    #[error(transparent)]
    Figure(#[from] FigureError),
    /// An output refused (an input, a FIFO) or not written.
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
    /// A file or folder that could not be written.
    #[error("cannot write {path}: {source}")]
    Write {
        /// The file or folder.
        path: PathBuf,
        /// The system's error.
        source: std::io::Error,
    },
}

fn unknown_agents(path: &Path, unknown: &[usize], count: usize) -> String {
    let range = match count {
        0 => "none".to_string(),
        1 => "agent 0".to_string(),
        n => format!("agents 0–{}", n - 1),
    };
    if unknown.is_empty() {
        return format!("no agent chosen; {} has {range}", path.display());
    }
    let ids: Vec<String> = unknown.iter().map(usize::to_string).collect();
    format!(
        "no agent {} in {} (it has {range})",
        ids.join(", "),
        path.display()
    )
}

/// One figure as written: both files and what it shows.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureFile {
    /// File stem, e.g. `trajectories`.
    pub name: String,
    /// The title drawn above it.
    pub title: String,
    /// The bitmap.
    pub png: PathBuf,
    /// The same figure as a vector drawing.
    pub svg: PathBuf,
    /// Pixel size of both files.
    pub size: (u32, u32),
}

/// What a report or a comparison wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportFiles {
    /// The folder everything is in.
    pub dir: PathBuf,
    /// The page, `index.html`.
    pub index: PathBuf,
    /// Every figure, in page order.
    pub figures: Vec<FigureFile>,
    /// Things the reader should know (a cut-off log, different worlds…).
    pub warnings: Vec<String>,
    /// The table the page leads with, for the terminal too (the comparison's).
    pub table: Option<table::Table>,
}

impl ReportFiles {
    /// Every file written, `index.html` last.
    pub fn files(&self) -> Vec<PathBuf> {
        let mut out: Vec<PathBuf> = self
            .figures
            .iter()
            .flat_map(|f| [f.png.clone(), f.svg.clone()])
            .collect();
        out.push(self.index.clone());
        out
    }
}

/// Writes the figures and `index.html` of `log` into `out`, or into
/// `default_report_dir` when `out` is `None`.
pub fn report(
    log: &Path,
    out: Option<&Path>,
    opts: &ReportOptions,
) -> Result<ReportFiles, ReportError> {
    let dir = out.map_or_else(|| default_report_dir(log), Path::to_path_buf);
    write_report_with(log, &dir, opts)
}

/// Overlays the runs of `logs` into `out`, or into `default_compare_dir` of
/// the first run's world when `out` is `None`.
pub fn compare(logs: &[PathBuf], out: Option<&Path>) -> Result<ReportFiles, ReportError> {
    let runs = compare::load_runs(logs)?;
    let dir = out.map_or_else(
        || default_compare_dir(&runs[0].world.name),
        Path::to_path_buf,
    );
    compare::compare_runs(&runs, &dir)
}

#[cfg(test)]
mod tests {
    use super::compare::max_all;
    use super::run_data::{list_ids, shown_agents};
    use super::MAX_AGENTS_SHOWN;

    #[test]
    fn subset_of_many_agents_is_spread_and_said() {
        let (ids, note) = shown_agents(5);
        assert_eq!(ids, vec![0, 1, 2, 3, 4]);
        assert!(note.is_none());
        let (ids, note) = shown_agents(100);
        assert_eq!(ids.len(), MAX_AGENTS_SHOWN);
        assert_eq!((ids[0], ids[MAX_AGENTS_SHOWN - 1]), (0, 99));
        assert!(note.unwrap().contains("10 of 100"));
    }

    #[test]
    fn max_all_needs_every_value() {
        assert_eq!(max_all([Some(1.0), Some(3.0)].into_iter()), Some(3.0));
        assert_eq!(max_all([Some(1.0), None].into_iter()), None);
    }

    #[test]
    fn list_ids_is_short() {
        assert_eq!(list_ids(&[0, 1, 2, 3, 4]), "0–4");
        assert_eq!(list_ids(&[0, 11, 22]), "0, 11, 22");
        assert_eq!(list_ids(&[0, 1]), "0, 1");
    }
}
