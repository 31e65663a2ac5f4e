//! The `cbf` kind: a PD tracker filtered by the double-integrator barrier
//! certificates of Wang, Ames and Egerstedt (2017). Clearances in the
//! crossing world, a head-on pair, an infeasible QP reported, its keys.

use crate::common::*;
use foxglove::messages::Log;
use nsbsim::log::{LogData, RunSummary};
use nsbsim::report::table::status;
use nsbsim::world::{ControllerKind, World};

fn world(text: &str) -> World {
    World::parse(text, "w.toml").unwrap_or_else(|e| panic!("{e}"))
}

fn events(data: &LogData, name: &str) -> Vec<String> {
    data.events
        .iter()
        .map(|r| foxglove::Decode::decode(r.data.as_slice()).unwrap())
        .filter(|e: &Log| e.name == format!("nsbsim.{name}"))
        .map(|e| e.message)
        .collect()
}

/// The smallest of a per-agent extreme over every agent.
fn smallest(s: &RunSummary, of: impl Fn(&nsbsim::log::AgentSummary) -> Option<f64>) -> f64 {
    s.agents.iter().filter_map(of).fold(f64::INFINITY, f64::min)
}

fn infeasible_ticks(s: &RunSummary) -> u64 {
    s.agents.iter().map(|a| a.ticks_infeasible).sum()
}

#[test]
fn cbf_keeps_every_clearance_beyond_its_safe_distance_in_the_crossing_world() {
    let dir = tempfile::tempdir().unwrap();
    let crossing = load("crossing");
    assert_eq!(crossing.controller().cbf.safe_distance, 1.5);
    let (o, _) = run_and_read(crossing, Some(ControllerKind::Cbf), None, dir.path());
    let s = &o.summary;
    let clearance = smallest(s, |a| a.min_clearance.map(|e| e.value));
    let separation = smallest(s, |a| a.min_separation.map(|e| e.value));
    eprintln!(
        "cbf crossing: min clearance {clearance:.4} m, min separation {separation:.4} m, infeasible ticks {}, settled {:?}",
        infeasible_ticks(s),
        s.agents.iter().map(|a| a.settled_since).collect::<Vec<_>>()
    );
    assert!(s.collisions.is_empty(), "{:?}", s.collisions);
    assert!(clearance >= 1.5, "{clearance}");
    assert!(separation >= 1.0, "{separation}");
    assert_eq!(infeasible_ticks(s), 0);
    // The world is not safe by itself: the same PD tracker without its
    // filter (apf with no push) runs into the circles.
    let bare = with_set(
        &load("crossing"),
        &[
            ("controller.apf.kp", 1.0.into()),
            ("controller.apf.kd", 2.0.into()),
            ("controller.apf.eta", 0.0.into()),
        ],
    );
    let (o, _) = run_and_read(bare, Some(ControllerKind::Apf), None, dir.path());
    assert!(!o.summary.collisions.is_empty());
}

/// Two agents swapping places along the x axis (a hair apart in y, so the
/// pair is not exactly symmetric), agents perceived through `separation`.
const HEAD_ON: &str = r#"
name = "head-on"
[simulation]
dt = 0.005
duration = 40.0
[controller]
kind = "cbf"
[missions]
priority = ["separation", "motion"]
[formation]
points = [[10.0, 0.1], [-10.0, -0.1]]
velocity = [0.0, 0.0]
[agent_defaults]
radius = 0.5
max_force = 20.0
[[agents]]
start = [-10.0, 0.0]
[[agents]]
start = [10.0, 0.0]
[checks]
min_clearance = 0.0
min_separation = 1.0
max_force = 20.0
"#;

#[test]
fn a_head_on_pair_keeps_the_agent_safe_distance() {
    let dir = tempfile::tempdir().unwrap();
    let (o, _) = run_and_read(world(HEAD_ON), None, None, dir.path());
    let s = &o.summary;
    let separation = smallest(s, |a| a.min_separation.map(|e| e.value));
    eprintln!(
        "cbf head-on: min separation {separation:.4} m, infeasible ticks {}",
        infeasible_ticks(s)
    );
    assert!(s.collisions.is_empty(), "{:?}", s.collisions);
    assert!(separation >= 1.0, "{separation}");
    // cbf finds its neighbours itself: the same without the separation mission.
    let alone = HEAD_ON.replace("[\"separation\", \"motion\"]", "[\"motion\"]");
    let (o, _) = run_and_read(world(&alone), None, None, dir.path());
    let separation = smallest(&o.summary, |a| a.min_separation.map(|e| e.value));
    assert!(separation >= 1.0, "{separation}");
    // Without the agent barrier (apf, no agent push) the two collide.
    let (o, _) = run_and_read(world(HEAD_ON), Some(ControllerKind::Apf), None, dir.path());
    let separation = smallest(&o.summary, |a| a.min_separation.map(|e| e.value));
    assert!(separation < 0.5, "{separation}");
}

/// One slow agent (1 m/s² at most) at rest, a circle coming at it at `speed`.
fn rammed(speed: f64) -> World {
    world(&format!(
        r#"
name = "rammed"
[simulation]
dt = 0.005
duration = 6.0
[controller]
kind = "cbf"
[formation]
points = [[0.0, 0.0]]
velocity = [0.0, 0.0]
[agent_defaults]
radius = 0.5
max_force = 1.0
[[agents]]
start = [0.0, 0.0]
[[obstacles]]
shape = "circle"
at = [12.0, 0.0]
radius = 1.0
velocity = [{}, 0.0]
[checks]
min_clearance = 0.0
max_force = 20.0
"#,
        -speed
    ))
}

#[test]
fn an_obstacle_too_fast_to_escape_makes_the_qp_infeasible_and_it_is_reported() {
    let dir = tempfile::tempdir().unwrap();
    let (o, data) = run_and_read(rammed(10.0), None, None, dir.path());
    let a = &o.summary.agents[0];
    let lines = events(&data, "infeasible");
    eprintln!(
        "cbf rammed at 10 m/s: {} infeasible ticks, {} events: {lines:?}",
        a.ticks_infeasible,
        lines.len()
    );
    assert!(a.ticks_infeasible > 10, "{a:?}");
    // Merged: one line per episode, not one per tick.
    assert!(!lines.is_empty() && (lines.len() as u64) * 10 < a.ticks_infeasible);
    assert!(lines[0].starts_with("agent 0: barrier QP infeasible from t = "));
    let merged: u64 = lines
        .iter()
        .map(|m| m.split("merged (gaps < 0.5 s), ").nth(1).unwrap())
        .map(|m| m.split(' ').next().unwrap().parse::<u64>().unwrap())
        .sum();
    assert_eq!(merged, a.ticks_infeasible);
    assert!(status(&o.summary, a).contains("barrier QP infeasible on"));
    // The least-violating input brakes away as hard as the box allows.
    assert!(a.peak_force.unwrap().value > 0.999, "{a:?}");
    // A slow one is avoided with every QP feasible.
    let (o, data) = run_and_read(rammed(0.5), None, None, dir.path());
    assert_eq!(o.summary.agents[0].ticks_infeasible, 0);
    assert!(events(&data, "infeasible").is_empty());
}

#[test]
fn a_bad_cbf_key_is_a_located_error() {
    let text = HEAD_ON.replace("[missions]", "[controller.cbf]\ngamma = -1.0\n[missions]");
    let errors = World::parse(&text, "w.toml").expect_err("γ < 0 is refused");
    assert_eq!(
        shown(&errors),
        "error: w.toml:9:9: `controller.cbf.gamma`: is -1, expected a number > 0"
    );
    let text = HEAD_ON.replace("[missions]", "[controller.cbf]\nreach = 1.0\n[missions]");
    let errors = World::parse(&text, "w.toml").expect_err("reach within D_s is refused");
    assert_eq!(
        shown(&errors),
        "error: w.toml:9:9: `controller.cbf.reach`: is 1 m, not beyond the safe distance 1.5 m; expected reach > safe_distance and > safe_distance_agent"
    );
    // What cbf does not use is said at validation: the communication graph.
    let text = format!("{HEAD_ON}[network]\nkind = \"edges\"\nedges = [[0, 1]]\nleaders = [0]\n");
    let warned: Vec<String> = world(&text)
        .warnings()
        .iter()
        .map(|e| e.to_string())
        .collect();
    assert!(
        warned
            .iter()
            .any(|m| m.contains("`network`: is not used by `cbf`")),
        "{warned:?}"
    );
}

#[test]
fn cbf_keys_are_sweepable_and_written_out_only_when_set() {
    let set = |key: &str, value: toml::Value| kind_with(HEAD_ON, "w.toml", "cbf", &[(key, value)]);
    let w = set("controller.cbf.gamma", 4.0.into()).unwrap();
    assert_eq!(w.controller_kind(), ControllerKind::Cbf);
    assert_eq!(w.controller().cbf.gamma, 4.0);
    assert!(
        w.to_toml().contains("[controller.cbf]\n") && w.to_toml().contains("gamma = 4.0\n"),
        "{}",
        w.to_toml()
    );
    assert!(!world(HEAD_ON).to_toml().contains("[controller.cbf]"));
    let problems = set("controller.cbf.safe_distance", (-1.0).into()).unwrap_err();
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert_eq!(
        problems[0].key.as_deref(),
        Some("controller.cbf.safe_distance")
    );
}

/// Every parallel path under `cbf`, whose per-agent work runs on one thread.
#[test]
fn cbf_writes_the_same_log_bytes_on_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    let many = world(EVERY_PARALLEL_PATH);
    let many = with_set(
        &many,
        &[
            ("controller.kind", "cbf".into()),
            ("name", "cbf-threads".into()),
        ],
    );
    let summary = same_bytes_on_1_and_2_threads(&many, dir.path());
    assert_eq!(summary.agents.len(), 577);
    assert_eq!(summary.controller, "cbf");
}
