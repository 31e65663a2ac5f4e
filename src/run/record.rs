//! The simulation's tick in the log's terms: what `/agents` and `/metrics`
//! record (the messages of `proto/nsbsim.proto`) and where the scene draws.

use crate::log::{AgentMsg, MetricsMsg, NetworkMsg, Place, TickRecord};
use crate::math::Vec2;
use crate::sim::Tick;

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

    /// The one copy of an agent's record into the log's message (f64 → f32).
    fn agent(&self, id: usize) -> AgentMsg {
        let a = &self.agents[id];
        let c = &a.command;
        AgentMsg {
            q: Some(a.q.into()),
            v: Some(a.v.into()),
            force: Some(c.force.into()),
            clearance: a.near.map(|n| n.clearance as f32),
            obstacle: a.near.map(|n| n.obstacle as u32),
            avoiding: c.avoiding,
            saturated: c.saturated,
            desired: Some(a.desired.into()),
            position_error: a.position_error as f32,
            failed: a.failed,
            measured_q: a.measured.map(|(q, _)| q.into()),
            measured_v: a.measured.map(|(_, v)| v.into()),
            obstacle_velocity: a
                .near
                .filter(|n| n.velocity != Vec2::ZERO)
                .map(|n| n.velocity.into()),
            speed: a.v.length() as f32,
        }
    }

    fn place(&self, id: usize) -> Place {
        let a = &self.agents[id];
        Place {
            q: [a.q.x, a.q.y],
            desired: [a.desired.x, a.desired.y],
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
            window_min_clearance: None,
            window_max_force: 0.0,
            max_speed: self
                .agents
                .iter()
                .filter(|a| !a.failed)
                .map(|a| a.v.length())
                .fold(0.0, f64::max),
            connectivity: self.network.and_then(|n| n.connectivity),
        }
    }

    fn logged(&self) -> &[f64] {
        self.logged
    }

    /// The graph as the sim used it this tick; a `complete` one without its edges.
    fn network(&self) -> Option<NetworkMsg> {
        let net = self.network?;
        let (sender, receiver) = if net.complete {
            (Vec::new(), Vec::new())
        } else {
            net.graph.edges().map(|(j, i)| (j as u32, i as u32)).unzip()
        };
        Some(NetworkMsg {
            t: self.t,
            sender,
            receiver,
            connectivity: net.connectivity.unwrap_or(0.0),
            components: net.components as u32,
            live: self.agents.iter().filter(|a| !a.failed).count() as u32,
            complete: net.complete,
            edge_count: net.graph.edge_count() as u32,
        })
    }
}
