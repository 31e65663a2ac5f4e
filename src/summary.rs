//! Per-agent statistics over every tick of a run (not only the logged ones), so
//! decimated logging cannot hide a violation; written as the log's `/summary`.

use serde::{Deserialize, Serialize};

use crate::physics::{Body, Contact};
use crate::sim::Tick;

/// The inner-loop tolerance for "q̃ has converged" (the paper's Figure 4 comparison), m.
pub const INNER_TOLERANCE: f64 = 1e-3;

/// Tracks the time from which a quantity stays below a bound: `None` while above.
fn below_since(slot: &mut Option<f64>, t: f64, below: bool) {
    if !below {
        *slot = None;
    } else if slot.is_none() {
        *slot = Some(t);
    }
}

/// One tick of stall tracking. `slot` holds, while the error is at or above
/// `tol`, the smallest error since it left the tolerance and when it was
/// reached; a new minimum is one at least `tol` below that (so creeping by
/// rounding-sized steps is no progress). Returns how long the agent has gone
/// without a new minimum (0 on a new minimum, `None` within the tolerance).
pub fn track_stall(slot: &mut Option<Extreme>, error: f64, t: f64, tol: f64) -> Option<f64> {
    if error < tol {
        *slot = None;
        return None;
    }
    match slot {
        Some(best) if error > best.value - tol => Some(t - best.t),
        _ => {
            *slot = Some(Extreme {
                value: error,
                t,
                other: None,
            });
            Some(0.0)
        }
    }
}

/// Slack on comparisons of tick times (k·dt carries rounding).
pub const TIME_SLACK: f64 = 1e-9;

/// An extreme value and when (and against what) it happened.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Extreme {
    pub value: f64,
    pub t: f64,
    /// The obstacle or agent involved, where there is one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub other: Option<usize>,
}

fn keep_min(slot: &mut Option<Extreme>, value: f64, t: f64, other: Option<usize>) {
    if slot.is_none_or(|e| value < e.value) {
        *slot = Some(Extreme { value, t, other });
    }
}

fn keep_max(slot: &mut Option<Extreme>, value: f64, t: f64) {
    if slot.is_none_or(|e| value > e.value) {
        *slot = Some(Extreme {
            value,
            t,
            other: None,
        });
    }
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
pub struct AgentSummary {
    pub id: usize,
    pub final_position_error: f64,
    /// Time from which the position error stays below the formation tolerance
    /// (after [`RunSummary::finish`]: only if that held for `settle_window`).
    pub settled_since: Option<f64>,
    /// Time from which `‖q̃‖` stays below [`INNER_TOLERANCE`] (same window rule).
    pub inner_settled_since: Option<f64>,
    /// Minimum clearance to any obstacle (`other` = obstacle index).
    pub min_clearance: Option<Extreme>,
    /// Minimum surface distance to another agent (`other` = agent index), when checked.
    pub min_separation: Option<Extreme>,
    /// Peak `‖τ‖∞`.
    pub peak_force: Option<Extreme>,
    pub final_theta: [f64; 4],
    pub ticks_avoiding: u64,
    pub ticks_saturated: u64,
    /// While the error is above the formation tolerance: its smallest value since
    /// it left the tolerance (by at least the tolerance, see [`track_stall`]) and
    /// when; `None` within the tolerance. The current stall began at `t`.
    #[serde(default)]
    pub stall: Option<Extreme>,
    /// The longest time above the tolerance without a new minimum (`value`, s)
    /// and when that stall began (`t`); `None` if never above the tolerance.
    #[serde(default)]
    pub longest_stall: Option<Extreme>,
}

/// A contact reported by rapier.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Collision {
    pub t: f64,
    /// `"agent 2"`, `"obstacle 0"`.
    pub first: String,
    pub second: String,
    pub agent: usize,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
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
    /// s: settle times count only when held this long before the end (see [`RunSummary::finish`]).
    #[serde(default)]
    pub settle_window: f64,
    pub agents: Vec<AgentSummary>,
    pub collisions: Vec<Collision>,
}

impl RunSummary {
    pub fn new(world: &crate::world::World, controller: &str) -> RunSummary {
        RunSummary {
            world: world.name.clone(),
            controller: controller.to_string(),
            formation_tolerance: world.checks.formation_tolerance,
            settle_window: world.checks.settle_window,
            agents: (0..world.agents.len())
                .map(|id| AgentSummary {
                    id,
                    ..AgentSummary::default()
                })
                .collect(),
            ..RunSummary::default()
        }
    }

    /// Folds one tick in; `collisions` are the contacts that started this tick.
    pub fn observe(&mut self, tick: &Tick, collisions: &[Collision]) {
        let tol = self.formation_tolerance;
        for (s, a) in self.agents.iter_mut().zip(tick.agents) {
            s.final_position_error = a.position_error;
            below_since(&mut s.settled_since, tick.t, a.position_error < tol);
            below_since(
                &mut s.inner_settled_since,
                tick.t,
                a.command.q_tilde.length() < INNER_TOLERANCE,
            );
            if let Some(n) = a.near {
                keep_min(&mut s.min_clearance, n.clearance, tick.t, Some(n.obstacle));
            }
            keep_max(
                &mut s.peak_force,
                crate::math::inf_norm(a.command.force),
                tick.t,
            );
            if let Some((d, other)) = a.nearest_agent {
                keep_min(&mut s.min_separation, d, tick.t, Some(other));
            }
            if let Some(d) = track_stall(&mut s.stall, a.position_error, tick.t, tol) {
                let since = tick.t - d;
                if s.longest_stall.is_none_or(|e| d > e.value) {
                    s.longest_stall = Some(Extreme {
                        value: d,
                        t: since,
                        other: None,
                    });
                }
            }
            s.final_theta = a.command.theta;
            s.ticks_avoiding += a.command.avoiding as u64;
            s.ticks_saturated += a.command.saturated as u64;
        }
        self.collisions.extend_from_slice(collisions);
        self.ticks = tick.k + 1;
        self.t_end = tick.t;
    }

    /// After the last tick: a settle time stands only if the error stayed
    /// below its bound for at least `settle_window` s up to the last tick;
    /// otherwise the agent is "not settled" (`None`). So an agent that
    /// dips below the tolerance at the last tick is not reported as settled then.
    pub fn finish(&mut self) {
        let (end, window) = (self.t_end, self.settle_window);
        let held = |since: Option<f64>| since.filter(|s| end - s >= window - TIME_SLACK);
        for a in &mut self.agents {
            a.settled_since = held(a.settled_since);
            a.inner_settled_since = held(a.inner_settled_since);
        }
    }
}

/// A contact as the summary and the events name it.
pub fn collision(t: f64, c: &Contact) -> Collision {
    let name = |b: Body| match b {
        Body::Agent(i) => format!("agent {i}"),
        Body::Obstacle(j) => format!("obstacle {j}"),
    };
    let agent = match c.first {
        Body::Agent(i) => i,
        Body::Obstacle(_) => match c.second {
            Body::Agent(i) => i,
            Body::Obstacle(j) => j,
        },
    };
    Collision {
        t,
        first: name(c.first),
        second: name(c.second),
        agent,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn below_since_restarts_on_every_excursion() {
        let mut s = None;
        for (t, below) in [
            (0.0, false),
            (1.0, true),
            (2.0, true),
            (3.0, false),
            (4.0, true),
            (5.0, true),
        ] {
            below_since(&mut s, t, below);
        }
        assert_eq!(s, Some(4.0));
        below_since(&mut s, 6.0, false);
        assert_eq!(s, None);
    }

    #[test]
    fn a_stall_is_time_above_the_tolerance_without_a_new_minimum_by_the_tolerance() {
        let tol = 0.05;
        let mut slot = None;
        assert_eq!(track_stall(&mut slot, 0.01, 0.0, tol), None);
        assert_eq!(track_stall(&mut slot, 1.0, 1.0, tol), Some(0.0));
        assert_eq!(
            track_stall(&mut slot, 0.99, 2.0, tol),
            Some(1.0),
            "creeping"
        );
        assert_eq!(
            track_stall(&mut slot, 3.0, 3.0, tol),
            Some(2.0),
            "moving away"
        );
        assert_eq!(track_stall(&mut slot, 0.9, 4.0, tol), Some(0.0), "progress");
        assert_eq!(track_stall(&mut slot, 0.04, 5.0, tol), None);
        assert_eq!(slot, None);
    }

    #[test]
    fn settle_times_stand_only_when_held_for_the_window() {
        let mut s = RunSummary {
            t_end: 10.0,
            settle_window: 1.0,
            agents: vec![
                AgentSummary {
                    settled_since: Some(9.5),
                    inner_settled_since: Some(10.0),
                    ..AgentSummary::default()
                },
                AgentSummary {
                    settled_since: Some(9.0),
                    ..AgentSummary::default()
                },
            ],
            ..RunSummary::default()
        };
        s.finish();
        assert_eq!(s.agents[0].settled_since, None);
        assert_eq!(s.agents[0].inner_settled_since, None);
        assert_eq!(s.agents[1].settled_since, Some(9.0));
    }
}
