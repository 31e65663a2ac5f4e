//! The log does not depend on the thread count: a world that takes every
//! parallel path (≥ 512 agents, so per-agent work runs on rayon's threads;
//! separation; `max_active = 2`; sensor noise; a failed agent) written with
//! 1 and with 2 threads gives the same bytes.

use nsbsim::run::{run, RunOptions};
use nsbsim::world::World;

const WORLD: &str = r#"name = "threads"
[simulation]
dt = 0.005
duration = 0.4
seed = 11
log_rate = 50.0
[noise]
position = 0.01
velocity = 0.02
[missions]
priority = ["avoidance", "separation", "motion"]
[missions.avoidance]
max_active = 2
[missions.separation]
safe_distance = 1.0
activation_distance = 2.5
release_distance = 3.0
[formation]
shape = {kind = "grid", spacing = 4.0}
velocity = [1.0, 0.0]
[[agents]]
start = [-10.0, 30.0]
fail_at = 0.1
[[agent_groups]]
grid = {rows = 24, cols = 24, spacing = 3.0, origin = [0.0, 0.0]}
[[obstacle_fields]]
random = {count = 30, region = [[72.0, 0.0], [100.0, 69.0]], min_gap = 5.0, seed = 4}
shape = "point"
[checks]
min_clearance = 0.0
min_separation = 0.0
"#;

fn log_with(threads: usize, dir: &std::path::Path) -> (Vec<u8>, nsbsim::log::RunSummary) {
    let world = World::parse(WORLD, "threads.toml").unwrap_or_else(|e| panic!("{e}"));
    let output = dir.join(format!("threads-{threads}.mcap"));
    let opts = RunOptions {
        output: output.clone(),
        command_line: "nsbsim run (threads)".into(),
        threads: Some(threads),
        ..RunOptions::default()
    };
    let outcome = run(world, &opts).expect("the log is written");
    (
        std::fs::read(&output).expect("the log reads"),
        outcome.summary,
    )
}

#[test]
fn one_and_two_threads_write_the_same_log_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let (one, summary) = log_with(1, dir.path());
    let (two, _) = log_with(2, dir.path());
    // The world does take every path: many agents, a failure, avoidance
    // with stacked rows and separation acting.
    assert_eq!(summary.agents.len(), 577);
    assert_eq!(summary.ticks, 80);
    assert!(summary.agents[0].failed_at.is_some());
    let avoiding: u64 = summary.agents.iter().map(|a| a.ticks_avoiding).sum();
    assert!(avoiding > 0, "no agent avoided an obstacle");
    assert!(summary.agents.iter().any(|a| a.min_separation.is_some()));
    assert_eq!(one.len(), two.len());
    assert!(one == two, "the logs of 1 and 2 threads differ");
}
