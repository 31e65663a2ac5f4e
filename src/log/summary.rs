//! The `/summary` record: per-agent statistics over every tick of a run (not
//! only the logged ones), so decimated logging cannot hide a violation. The
//! run computes it (`run::summary`); the log writes and reads it.

// The summary is the `/summary` record's messages themselves, generated from
// `proto/nsbsim.proto` (every field's unit and meaning is there), with serde
// derives (`build.rs`) for the JSON the Python package hands out. Indices
// (`id`, `other`, `agent`) are u32 on the wire and here.
/// How fast the formation settled after one phase started.
pub use super::proto::Phase as PhaseSummary;
/// The run's summary: what the checks and the reports read.
pub use super::proto::Summary as RunSummary;
pub use super::proto::{AgentSummary, Collision, Extreme, NetworkSummary};

/// The inner-loop tolerance for "q̃ has converged" (the paper's Figure 4 comparison), m.
pub const INNER_TOLERANCE: f64 = 1e-3;

impl AgentSummary {
    /// The agent's index in the world (`id`).
    pub fn index(&self) -> usize {
        self.id as usize
    }

    /// The law's logged value `name` at the agent's last live tick, by the
    /// summary's names; `None` when the law logs no such value.
    pub fn final_value(&self, names: &[String], name: &str) -> Option<f64> {
        let j = names.iter().position(|n| n == name)?;
        self.final_values.get(j).copied()
    }

    /// The share (0–1) of its live ticks with the force at the bound.
    pub fn saturated_share(&self) -> f64 {
        if self.ticks_live == 0 {
            0.0
        } else {
            self.ticks_saturated as f64 / self.ticks_live as f64
        }
    }
}

impl RunSummary {
    /// The simulated time one folded tick stands for, s (`t_end / ticks`).
    fn tick_seconds(&self) -> f64 {
        if self.ticks == 0 {
            0.0
        } else {
            self.t_end / self.ticks as f64
        }
    }

    /// Agent `a`'s avoidance switches per simulated second it was live.
    pub fn switch_rate(&self, a: &AgentSummary) -> f64 {
        let live = a.ticks_live as f64 * self.tick_seconds();
        if live > 0.0 {
            a.switches as f64 / live
        } else {
            0.0
        }
    }

    /// The stall that makes agent `a` stalled (its longest, once it reached
    /// `max_stall`): `value` its length, `t` its start.
    pub fn stalled(&self, a: &AgentSummary) -> Option<Extreme> {
        let limit = self.max_stall?;
        a.longest_stall.filter(|e| e.value >= limit - STALL_SLACK)
    }
}

/// Slack on comparing a stall's length with `max_stall` (k·dt carries rounding), s.
pub(crate) const STALL_SLACK: f64 = 1e-9;
