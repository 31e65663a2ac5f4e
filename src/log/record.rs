//! What the log reads of one tick. The log knows nothing of the simulation:
//! the run hands it each tick through this trait, in the log's own terms.

use super::{AgentMsg, MetricsMsg, NetworkMsg};

/// Where an agent is and where it should be, m, in the run's f64: what the
/// scene draws (`/agents` carries the same values rounded to f32).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Place {
    pub q: [f64; 2],
    pub desired: [f64; 2],
}

/// One simulated tick as the log sees it.
pub(crate) trait TickRecord {
    /// The tick index `k` (t = k·dt).
    fn k(&self) -> u64;
    /// Simulated time, s.
    fn t(&self) -> f64;
    fn agent_count(&self) -> usize;
    /// Agent `i` as `/agents` logs it.
    fn agent(&self, i: usize) -> AgentMsg;
    /// Agent `i` as the scene draws it.
    fn place(&self, i: usize) -> Place;
    /// The tick's whole-formation numbers; the `window_` fields are the writer's.
    fn metrics(&self) -> MetricsMsg;
    /// The law's logged values (`/controller`), one per name per agent,
    /// agent after agent; empty when no law ran this tick.
    fn logged(&self) -> &[f64] {
        &[]
    }
    /// The communication graph in force (`t` and the edges; `connectivity`
    /// where the tick computed it), `None` without a distributed `[network]`.
    fn network(&self) -> Option<NetworkMsg> {
        None
    }
}
