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
    /// Time from which the position error stays below the formation tolerance.
    pub settled_since: Option<f64>,
    /// Time from which `‖q̃‖` stays below [`INNER_TOLERANCE`].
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
    pub agents: Vec<AgentSummary>,
    pub collisions: Vec<Collision>,
}

impl RunSummary {
    pub fn new(world: &crate::world::World, controller: &str) -> RunSummary {
        RunSummary {
            world: world.name.clone(),
            controller: controller.to_string(),
            formation_tolerance: world.checks.formation_tolerance,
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
            s.final_theta = a.command.theta;
            s.ticks_avoiding += a.command.avoiding as u64;
            s.ticks_saturated += a.command.saturated as u64;
        }
        self.collisions.extend_from_slice(collisions);
        self.ticks = tick.k + 1;
        self.t_end = tick.t;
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
}
