//! `[simulation] control_rate`: perception and the controller on control
//! ticks only, the force held between them (zero-order hold).

use crate::common::{load, with_duration, with_set};

use nsbsim::log::RunSummary;
use nsbsim::run::checks::evaluate;
use nsbsim::run::{run, RunOptions};
use nsbsim::world::World;

/// Every message of a log: topic, log time and payload, in file order (the
/// attachments, which hold the resolved world, are left out).
fn messages(log: &std::path::Path) -> Vec<(String, u64, Vec<u8>)> {
    let bytes = std::fs::read(log).expect("the log reads");
    mcap::MessageStream::new(&bytes)
        .expect("an MCAP file")
        .map(|m| {
            let m = m.expect("a whole message");
            (m.channel.topic.clone(), m.log_time, m.data.into_owned())
        })
        .collect()
}

fn run_at(
    world: &World,
    rate: Option<f64>,
    duration: Option<f64>,
    log: &std::path::Path,
) -> (World, RunSummary) {
    let mut w = match rate {
        Some(rate) => with_set(world, &[("simulation.control_rate", rate.into())]),
        None => world.clone(),
    };
    if let Some(d) = duration {
        w = with_duration(w, d);
    }
    let opts = RunOptions {
        output: log.to_path_buf(),
        command_line: "nsbsim run (control rate)".into(),
        ..RunOptions::default()
    };
    let outcome = run(w, &opts).expect("the log is written");
    (outcome.world, outcome.summary)
}

#[test]
fn a_control_rate_of_one_over_dt_writes_the_same_messages_as_none() {
    let dir = tempfile::tempdir().unwrap();
    let world = load("paper-obstacles");
    let full_rate = 1.0 / world.dt();
    let (a, b) = (dir.path().join("none.mcap"), dir.path().join("full.mcap"));
    // 30 s: avoidance starts after about 25 s.
    let (_, summary) = run_at(&world, None, Some(30.0), &a);
    run_at(&world, Some(full_rate), Some(30.0), &b);
    assert!(summary.agents.iter().any(|s| s.ticks_avoiding > 0));
    let (none, full) = (messages(&a), messages(&b));
    assert!(none.len() > 100);
    assert!(
        none == full,
        "control_rate = 1/dt changed the log's messages"
    );
}

/// Settled from (the last agent), minimum clearance and peak |τ|∞ of a run.
fn claims(s: &RunSummary) -> (f64, f64, f64) {
    let settled = s
        .agents
        .iter()
        .map(|a| a.settled_since.unwrap_or(f64::INFINITY))
        .fold(0.0, f64::max);
    let clearance = s
        .agents
        .iter()
        .filter_map(|a| a.min_clearance)
        .map(|e| e.value)
        .fold(f64::INFINITY, f64::min);
    let peak = s
        .agents
        .iter()
        .filter_map(|a| a.peak_force)
        .map(|e| e.value)
        .fold(0.0, f64::max);
    (settled, clearance, peak)
}

#[test]
fn paper_obstacles_at_a_50_hz_control_rate_keeps_its_checks() {
    let dir = tempfile::tempdir().unwrap();
    let world = load("paper-obstacles");
    let (full_world, full) = run_at(&world, None, None, &dir.path().join("full.mcap"));
    let (held_world, held) = run_at(&world, Some(50.0), None, &dir.path().join("50hz.mcap"));
    assert_eq!(held_world.control_every(), 4);
    for (w, s) in [(&full_world, &full), (&held_world, &held)] {
        let checks = evaluate(w, s);
        assert!(checks.len() >= 4, "{checks:?}");
        for c in checks {
            assert!(c.pass, "{}: {}", c.name, c.measured);
        }
    }
    let ((s_full, c_full, p_full), (s_held, c_held, p_held)) = (claims(&full), claims(&held));
    eprintln!(
        "200 Hz: settled from {s_full:.2} s, min clearance {c_full:.3} m, peak |τ|∞ {p_full:.2} N"
    );
    eprintln!(
        " 50 Hz: settled from {s_held:.2} s, min clearance {c_held:.3} m, peak |τ|∞ {p_held:.2} N"
    );
    // The held law is another run (not the same one sampled): the claims
    // stay close to the full rate's, and the force within its bound.
    assert!((s_held - s_full).abs() < 1.0, "{s_held} against {s_full}");
    assert!((c_held - c_full).abs() < 0.5, "{c_held} against {c_full}");
    assert!(p_held <= world.agents()[0].max_force + 1e-9);
}
