//! One run as the report reads it: the log, its world and summary, and the
//! per-agent series the figures plot.

use std::path::{Path, PathBuf};

use crate::log::{read_log, visit_log, LogData, RunSummary, Visited};
use crate::world::World;

use super::ticks::{Quantity, Ticks};
use super::{ReportError, MAX_AGENTS_SHOWN};

/// A log with its world and summary; its ticks folded into [`Ticks`] as
/// they are read (the log's `/agents` messages are not kept).
pub(crate) struct Run {
    pub(crate) path: PathBuf,
    /// Everything but the ticks (`agents` is empty).
    pub(crate) data: LogData,
    pub(crate) ticks: Ticks,
    pub(crate) world: World,
    pub(crate) summary: RunSummary,
    pub(crate) controller: String,
    /// How the world was recovered, when not from `resolved.toml`.
    pub(crate) world_note: Option<String>,
}

impl Run {
    pub(crate) fn load(path: &Path) -> Result<Run, ReportError> {
        let (data, ticks) = read_streamed(path)?;
        let (world, world_note) =
            crate::log::world_of(&data, path).map_err(|message| match data.world_text {
                None if data.resolved_text.is_none() => ReportError::NoWorld { path: path.into() },
                _ => ReportError::World {
                    path: path.into(),
                    message,
                },
            })?;
        if ticks.count == 0 {
            return Err(ReportError::NoTicks { path: path.into() });
        }
        let summary = match &data.summary {
            Some(s) => s.clone(),
            // A cut-off log has no summary: fold every tick again, the way `check` does.
            None => crate::run::summary_of(&read_log(path)?, &world),
        };
        let controller = data
            .metadata
            .get("controller")
            .cloned()
            .filter(|c| !c.is_empty())
            .unwrap_or_else(|| summary.controller.clone());
        Ok(Run {
            path: path.into(),
            data,
            ticks,
            world,
            summary,
            controller,
            world_note,
        })
    }

    pub(crate) fn file_name(&self) -> String {
        self.path.file_name().map_or_else(
            || self.path.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        )
    }

    pub(crate) fn warnings(&self) -> Vec<String> {
        self.data
            .truncated
            .iter()
            .map(|why| {
                format!(
                    "{}: {why}; figures stop at t = {:.3} s of {} s",
                    self.path.display(),
                    self.ticks.t_last,
                    self.world.simulation.duration
                )
            })
            .collect()
    }

    /// Number of agents in the log (and the world).
    pub(crate) fn agent_count(&self) -> usize {
        self.ticks.agents
    }

    /// When agent `i` failed: the world's `fail_at`, else the first tick logged as failed.
    pub(crate) fn failed_at(&self, i: usize) -> Option<f64> {
        let logged = self.ticks.failed.get(i).copied().flatten().map(|f| f.0);
        let planned = self.world.agents.get(i).and_then(|a| a.fail_at);
        // A `fail_at` after the log's end did not happen in this log.
        planned.filter(|_| logged.is_some()).or(logged)
    }

    /// The agent's legend label: `agent 3`, or `agent 3 (failed at 2 s)`.
    pub(crate) fn agent_label(&self, i: usize) -> String {
        match self.failed_at(i) {
            Some(t) => {
                let t = format!("{t:.3}");
                let t = t.trim_end_matches('0').trim_end_matches('.');
                format!("agent {i} (failed at {t} s)")
            }
            None => format!("agent {i}"),
        }
    }

    /// Whether the run's law logs the value `name` (`/controller`).
    pub(crate) fn logs(&self, name: &str) -> bool {
        self.data
            .controller
            .as_ref()
            .is_some_and(|c| c.index(name).is_some())
    }

    /// `(t, q)` of one agent, decimated.
    pub(crate) fn series_of(&self, agent: usize, q: Quantity) -> Vec<(f64, f64)> {
        self.ticks.series(agent, q)
    }
}

/// Reads a log, folding each `/agents` and `/controller` message into
/// [`Ticks`] as it is decoded (none is kept); the rest as [`read_log`] reads it.
fn read_streamed(path: &Path) -> Result<(LogData, Ticks), ReportError> {
    let bytes = crate::log::read_log_bytes(path)?;
    let mut ticks = Ticks::default();
    let data = visit_log(&bytes, path, |visited| match visited {
        Visited::Agents(msg) => ticks.add(&msg),
        Visited::Controller(tick, names) => ticks.add_controller(&tick, names),
    })?;
    Ok((data, ticks))
}

/// The agents a per-agent figure shows, and the note saying so when not all.
pub(crate) fn shown_agents(n: usize) -> (Vec<usize>, Option<String>) {
    if n <= MAX_AGENTS_SHOWN {
        return ((0..n).collect(), None);
    }
    let k = MAX_AGENTS_SHOWN;
    let ids: Vec<usize> = (0..k).map(|j| j * (n - 1) / (k - 1)).collect();
    let list = ids
        .iter()
        .map(usize::to_string)
        .collect::<Vec<_>>()
        .join(", ");
    let note = format!("showing {k} of {n} agents (agents {list}) for readability");
    (ids, Some(note))
}

/// Per-agent figures always include this many of their worst agents.
pub(crate) const WORST_SHOWN: usize = 3;

/// The agents a per-agent figure shows and the note saying which: the
/// user's `chosen` ones; else all of them when few; else the `worst` by the
/// figure's quantity (`what`) and an evenly spaced sample, at most
/// [`MAX_AGENTS_SHOWN`] in all.
pub(crate) fn pick_agents(
    n: usize,
    chosen: Option<&[usize]>,
    worst: &[usize],
    what: &str,
) -> (Vec<usize>, Option<String>) {
    if let Some(ids) = chosen {
        let note = (ids.len() < n).then(|| format!("showing the chosen agents {}", list_ids(ids)));
        return (ids.to_vec(), note);
    }
    if n <= MAX_AGENTS_SHOWN {
        return ((0..n).collect(), None);
    }
    let mut worst: Vec<usize> = worst.iter().copied().filter(|&i| i < n).collect();
    let mut seen = std::collections::HashSet::new();
    worst.retain(|i| seen.insert(*i));
    worst.truncate(MAX_AGENTS_SHOWN);
    let k = MAX_AGENTS_SHOWN - worst.len();
    let mut ids = worst.clone();
    let sample = (0..n).filter(|i| !worst.contains(i)).collect::<Vec<_>>();
    for j in 0..k.min(sample.len()) {
        let at = if k > 1 {
            j * (sample.len() - 1) / (k - 1)
        } else {
            0
        };
        ids.push(sample[at]);
    }
    ids.sort_unstable();
    ids.dedup();
    let note = format!(
        "showing {} of {n} agents (agents {}), including the worst by {what}: {}",
        ids.len(),
        list_ids(&ids),
        worst
            .iter()
            .map(usize::to_string)
            .collect::<Vec<_>>()
            .join(", ")
    );
    (ids, Some(note))
}

/// Agent ids ordered by `key`, largest first (NaN and missing last).
pub(crate) fn ranked(keys: impl Iterator<Item = Option<f64>>) -> Vec<usize> {
    let mut v: Vec<(usize, f64)> = keys
        .enumerate()
        .filter_map(|(i, k)| k.filter(|k| !k.is_nan()).map(|k| (i, k)))
        .collect();
    v.sort_by(|a, b| b.1.total_cmp(&a.1));
    v.into_iter().map(|(i, _)| i).collect()
}

/// Seconds, printed short: `30 s`, `12.5 s`.
pub(crate) fn secs(t: f64) -> String {
    let s = format!("{t:.1}");
    s.strip_suffix(".0").map_or(s.clone(), str::to_string)
}

/// `0–4` for a contiguous range, else a comma list.
pub(crate) fn list_ids(ids: &[usize]) -> String {
    match (ids.first(), ids.last()) {
        (Some(&a), Some(&b)) if b - a + 1 == ids.len() && ids.len() > 2 => format!("{a}–{b}"),
        _ => ids
            .iter()
            .map(usize::to_string)
            .collect::<Vec<_>>()
            .join(", "),
    }
}
