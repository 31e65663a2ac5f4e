//! The `/summary` record: per-agent statistics over every tick of a run (not
//! only the logged ones), so decimated logging cannot hide a violation. The
//! run computes it (`run::summary`); the log writes and reads it.

use serde::{Deserialize, Serialize};

/// The inner-loop tolerance for "q̃ has converged" (the paper's Figure 4 comparison), m.
pub const INNER_TOLERANCE: f64 = 1e-3;

/// An extreme value and when (and against what) it happened.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Extreme {
    pub value: f64,
    pub t: f64,
    /// The obstacle or agent involved, where there is one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub other: Option<usize>,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct AgentSummary {
    pub id: usize,
    pub final_position_error: f64,
    /// Time from which the position error stays below the formation tolerance
    /// to the end of the run, if that held for the summary's `settle_window`.
    pub settled_since: Option<f64>,
    /// For a law that logs a tracking error `q_tilde.x`, `q_tilde.y` (the
    /// NSB law, `orca`): the time from which `‖q̃‖` stays below
    /// [`INNER_TOLERANCE`] (same window rule); `None` for other laws.
    pub inner_settled_since: Option<f64>,
    /// Minimum clearance to any obstacle (`other` = obstacle index).
    pub min_clearance: Option<Extreme>,
    /// Minimum surface distance to another agent (`other` = agent index), when checked.
    pub min_separation: Option<Extreme>,
    /// Peak `‖τ‖∞`.
    pub peak_force: Option<Extreme>,
    pub ticks_avoiding: u64,
    pub ticks_saturated: u64,
    /// While the error is above the formation tolerance: its smallest value since
    /// it left the tolerance (by at least the tolerance) and when; `None` within
    /// the tolerance. The current stall began at `t`.
    #[serde(default)]
    pub stall: Option<Extreme>,
    /// The longest time above the tolerance without a new minimum (`value`, s)
    /// and when that stall began (`t`); `None` if never above the tolerance.
    #[serde(default)]
    pub longest_stall: Option<Extreme>,
    /// When the agent failed (`fail_at`), if it did; its formation error is not
    /// followed from then on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failed_at: Option<f64>,
    /// Ticks folded in while the agent was live (what `ticks_saturated` and
    /// `switches` are shares and rates of).
    #[serde(default)]
    pub ticks_live: u64,
    /// Times the avoidance mission switched on or off (a summary rebuilt from
    /// a decimated log counts only the switches between logged ticks).
    #[serde(default)]
    pub switches: u64,
    /// Whether avoidance was on at the last live tick (what the next switch is counted from).
    #[serde(default)]
    pub avoiding: bool,
    /// The largest speed `‖v‖`, m/s, and when.
    #[serde(default)]
    pub peak_speed: Option<Extreme>,
    /// Control effort `∫‖τ‖² dt` over the live ticks, N²·s (from a cut-off
    /// log: over the logged ticks, each standing for the stretch up to the next).
    #[serde(default)]
    pub effort: f64,
    /// Live ticks at which the law logged `infeasible` above 0 (`cbf`: its
    /// barrier QP was infeasible); 0 for a law that logs no `infeasible`.
    #[serde(default)]
    pub ticks_infeasible: u64,
    /// Each value the law logs ([`RunSummary::controller_values`], in that
    /// order) at the agent's last live tick; empty for a law that logs none.
    #[serde(default)]
    pub final_values: Vec<f64>,
}

/// A contact reported by rapier.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Collision {
    pub t: f64,
    /// `"agent 2"`, `"obstacle 0"`.
    pub first: String,
    pub second: String,
    pub agent: usize,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RunSummary {
    pub world: String,
    pub controller: String,
    /// The run reached its duration.
    pub completed: bool,
    /// Why it stopped early, when it did.
    pub stop_reason: Option<String>,
    pub ticks: u64,
    pub t_end: f64,
    pub formation_tolerance: f64,
    /// s: settle times count only when held this long before the end.
    #[serde(default)]
    pub settle_window: f64,
    pub agents: Vec<AgentSummary>,
    pub collisions: Vec<Collision>,
    /// With `[[formation.phases]]` or `[checks] settle_within`: one entry per
    /// formation phase, the first being the formation as written (from t = 0).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub phases: Vec<PhaseSummary>,
    /// s: the world's `[checks] max_stall` (an agent is stalled once its
    /// `longest_stall` reaches it); `None` when the check is off.
    #[serde(default)]
    pub max_stall: Option<f64>,
    /// With `[network]`: the communication graph over the run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub network: Option<NetworkSummary>,
    /// The names of the values the law logs per agent (`/controller`'s
    /// fields): what each agent's `final_values` holds, in order.
    #[serde(default)]
    pub controller_values: Vec<String>,
}

impl AgentSummary {
    /// The law's logged value `name` at the agent's last live tick, by the
    /// summary's names; `None` when the law logs no such value.
    pub fn final_value(&self, names: &[String], name: &str) -> Option<f64> {
        let j = names.iter().position(|n| n == name)?;
        self.final_values.get(j).copied()
    }
}

/// The communication graph over a run (`[network]`, src/sim/network.rs).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct NetworkSummary {
    /// The smallest λ₂ at a logged tick.
    pub min_connectivity: Option<Extreme>,
    /// s: the longest stretch disconnected, and when it began.
    pub longest_disconnected: Option<Extreme>,
    /// How many times the graph went from connected to disconnected (a start disconnected counts).
    pub disconnections: u64,
    /// The tick the current disconnected stretch began (while folding).
    #[serde(skip)]
    pub disconnected_since: Option<f64>,
    /// Directed edges summed over ticks, and ticks: their mean is the graph's size.
    pub edge_ticks: u64,
    pub ticks: u64,
}

impl AgentSummary {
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

/// How fast the formation settled after one phase started.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PhaseSummary {
    /// s: when the phase starts.
    pub start: f64,
    /// s: the start of the first stretch within the phase in which every
    /// agent's position error stayed below the formation tolerance for the
    /// summary's `settle_window`; `None` if there was none.
    pub settled_at: Option<f64>,
    /// While every error is below the tolerance in this phase: since when.
    #[serde(default)]
    pub below_since: Option<f64>,
}
