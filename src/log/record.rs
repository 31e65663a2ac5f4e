//! What the log reads of one tick. The log knows nothing of the simulation:
//! the run hands it each tick through this trait, in the log's own terms.

use super::{AgentMsg, MetricsMsg};

/// One simulated tick as the log sees it.
pub(crate) trait TickRecord {
    /// The tick index `k` (t = k·dt).
    fn k(&self) -> u64;
    /// Simulated time, s.
    fn t(&self) -> f64;
    fn agent_count(&self) -> usize;
    /// Agent `i` as `/agents` logs it.
    fn agent(&self, i: usize) -> AgentMsg;
    /// The tick's whole-formation numbers; the `window_` fields are the writer's.
    fn metrics(&self) -> MetricsMsg;
}
