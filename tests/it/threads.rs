//! The log does not depend on the thread count: a world that takes every
//! parallel path (≥ 512 agents, so per-agent work runs on rayon's threads;
//! separation; `max_active = 2`; sensor noise; a failed agent) written with
//! 1 and with 2 threads gives the same bytes.

use crate::common::{same_bytes_on_1_and_2_threads, EVERY_PARALLEL_PATH};
use nsbsim::world::World;

#[test]
fn one_and_two_threads_write_the_same_log_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let world = World::parse(EVERY_PARALLEL_PATH, "threads.toml").unwrap_or_else(|e| panic!("{e}"));
    let summary = same_bytes_on_1_and_2_threads(&world, dir.path());
    // The world does take every path: many agents, a failure, avoidance
    // with stacked rows and separation acting.
    assert_eq!(summary.agents.len(), 577);
    assert_eq!(summary.ticks, 80);
    assert!(summary.agents[0].failed_at.is_some());
    let avoiding: u64 = summary.agents.iter().map(|a| a.ticks_avoiding).sum();
    assert!(avoiding > 0, "no agent avoided an obstacle");
    assert!(summary.agents.iter().any(|a| a.min_separation.is_some()));
}
