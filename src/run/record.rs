//! The simulation's tick in the log's terms: what `/agents` and `/metrics` record.

use crate::log::{AgentMsg, MetricsMsg, TickRecord};
use crate::math::Vec2;
use crate::sim::Tick;

fn v2(v: Vec2) -> [f64; 2] {
    [v.x, v.y]
}

impl TickRecord for Tick<'_> {
    fn k(&self) -> u64 {
        self.k
    }

    fn t(&self) -> f64 {
        self.t
    }

    fn agent_count(&self) -> usize {
        self.agents.len()
    }

    fn agent(&self, id: usize) -> AgentMsg {
        let a = &self.agents[id];
        let c = &a.command;
        AgentMsg {
            id,
            q: v2(a.q),
            v: v2(a.v),
            q_r: v2(c.q_r),
            v_r: v2(c.v_r),
            q_tilde: v2(c.q_tilde),
            sigma: v2(c.sigma),
            force: v2(c.force),
            theta: c.theta,
            clearance: a.near.map(|n| n.clearance),
            obstacle: a.near.map(|n| n.obstacle),
            avoiding: c.avoiding,
            saturated: c.saturated,
            desired: v2(a.desired),
            position_error: a.position_error,
            failed: a.failed,
            measured_q: a.measured.map(|(q, _)| v2(q)),
            measured_v: a.measured.map(|(_, v)| v2(v)),
            obstacle_velocity: a
                .near
                .filter(|n| n.velocity != Vec2::ZERO)
                .map(|n| v2(n.velocity)),
            speed: a.v.length(),
        }
    }

    fn metrics(&self) -> MetricsMsg {
        let m = &self.metrics;
        MetricsMsg {
            t: self.t,
            max_position_error: m.max_position_error,
            min_clearance: m.min_clearance,
            max_force: m.max_force,
            barycenter_error: m.barycenter_error,
            max_q_tilde: m.max_q_tilde,
            window_min_clearance: None,
            window_max_force: 0.0,
            max_speed: self
                .agents
                .iter()
                .filter(|a| !a.failed)
                .map(|a| a.v.length())
                .fold(0.0, f64::max),
        }
    }
}
