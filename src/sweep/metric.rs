//! The figures of merit a sweep records (the columns of `results.csv`) and
//! which runs keep their logs.

use serde::{Deserialize, Serialize};

/// A figure of merit of one run: a column of `results.csv`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(crate) enum Metric {
    /// s: the latest settle time over the agents (empty: an agent never settled).
    SettleTime,
    /// m: the largest final position error.
    FinalError,
    /// m: RMS of every agent's position error over the logged ticks of the second half of the run.
    RmsError,
    /// m: the smallest clearance of any agent to any obstacle.
    MinClearance,
    /// m: the smallest surface distance between agents (when `[checks] min_separation` is set).
    MinSeparation,
    /// N: the peak `|τ|∞`.
    PeakForce,
    /// s: the longest time any one agent spent saturated (ticks × dt).
    SaturationTime,
    /// Contacts reported by rapier.
    Collisions,
    /// Whether every `[checks]` entry passed.
    ChecksPassed,
    /// s of wall time for the run (the last column; it is the only one that
    /// differs between machines).
    WallTime,
}

pub(crate) const ALL_METRICS: &[Metric] = &[
    Metric::SettleTime,
    Metric::FinalError,
    Metric::RmsError,
    Metric::MinClearance,
    Metric::MinSeparation,
    Metric::PeakForce,
    Metric::SaturationTime,
    Metric::Collisions,
    Metric::ChecksPassed,
    Metric::WallTime,
];

impl Metric {
    pub(crate) fn name(self) -> &'static str {
        match self {
            Metric::SettleTime => "settle_time",
            Metric::FinalError => "final_error",
            Metric::RmsError => "rms_error",
            Metric::MinClearance => "min_clearance",
            Metric::MinSeparation => "min_separation",
            Metric::PeakForce => "peak_force",
            Metric::SaturationTime => "saturation_time",
            Metric::Collisions => "collisions",
            Metric::ChecksPassed => "checks_passed",
            Metric::WallTime => "wall_time",
        }
    }

    /// Axis label with the unit.
    pub(crate) fn label(self) -> &'static str {
        match self {
            Metric::SettleTime => "settle time [s]",
            Metric::FinalError => "final error [m]",
            Metric::RmsError => "RMS error, second half [m]",
            Metric::MinClearance => "min clearance [m]",
            Metric::MinSeparation => "min separation [m]",
            Metric::PeakForce => "peak |τ|∞ [N]",
            Metric::SaturationTime => "saturation time [s]",
            Metric::Collisions => "collisions",
            Metric::ChecksPassed => "checks passed (1 = yes)",
            Metric::WallTime => "wall time [s]",
        }
    }

    pub(super) fn parse(name: &str) -> Option<Metric> {
        ALL_METRICS.iter().copied().find(|m| m.name() == name)
    }
}

/// Which runs keep their MCAP log in `DIR/logs/<id>.mcap`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(crate) enum KeepLogs {
    All,
    /// Runs that failed a check, blew up or errored.
    Failed,
    None,
}
