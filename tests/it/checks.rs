//! `nsbsim check`: worlds broken on purpose fail exactly the check they
//! break, naming the right agent and time.

use std::path::Path;
use std::process::Command;

use crate::common::*;
use nsbsim::world::World;

fn nsbsim(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_nsbsim"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// Runs world text and returns its check results from the log alone (via `check --json`).
fn check_world_text(text: &str, dir: &Path) -> (Vec<serde_json::Value>, nsbsim::log::LogData, i32) {
    let world = World::parse(text, "broken.toml").unwrap_or_else(|e| panic!("{e}"));
    let (_, data) = run_and_read(world, None, None, dir);
    let log = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|x| x == "mcap"))
        .unwrap();
    let out = nsbsim(&["check", log.to_str().unwrap(), "--json"]);
    let json: Vec<serde_json::Value> =
        serde_json::from_slice(&out.stdout).expect("check --json prints JSON");
    (json, data, out.status.code().unwrap())
}

fn failed_names(json: &[serde_json::Value]) -> Vec<String> {
    json.iter()
        .filter(|r| r["pass"] == false)
        .map(|r| r["name"].as_str().unwrap().to_string())
        .collect()
}

fn shipped(name: &str) -> String {
    std::fs::read_to_string(world_path(name)).unwrap()
}

// Every shipped world passing its own checks at full length is `.ci/run`'s
// gate (each world once, through the binary, as docs/ci.md runs it); the
// tests here run short worlds made to pass or fail one check each.

#[test]
fn avoidance_that_activates_too_late_fails_min_clearance_only() {
    let dir = tempfile::tempdir().unwrap();
    // Without the braking margin: with it, the band that keeps its width now
    // holds this world at 5.009 m (it came within 1.90 m without).
    let text = shipped("paper-obstacles")
        .replace("activation_distance = 8.0", "activation_distance = 5.0")
        .replace("robustness = 0.5\n", "robustness = 0.5\nbraking = false\n")
        .replace("velocity = [2.0, 0.0]", "velocity = [6.0, 0.0]");
    let (json, data, code) = check_world_text(&text, dir.path());
    assert_eq!(failed_names(&json), ["min_clearance"]);
    assert_eq!(code, 1);
    // The worst agent and time are those of the smallest clearance in /agents.
    let (t, agent, c) = data
        .agents
        .iter()
        .flat_map(|m| {
            m.agents
                .iter()
                .enumerate()
                .map(move |(id, a)| (m.t, id, a.clearance_m().unwrap()))
        })
        .min_by(|a, b| a.2.total_cmp(&b.2))
        .unwrap();
    let r = json.iter().find(|r| r["name"] == "min_clearance").unwrap();
    assert_eq!(r["agent"], agent);
    assert!((r["t"].as_f64().unwrap() - t).abs() < 1e-9);
    assert!(c < 5.0, "{c}");
}

#[test]
fn a_force_bound_too_low_to_form_fails_the_formation_only() {
    let dir = tempfile::tempdir().unwrap();
    let text = shipped("paper-formation").replace("max_force = 20.0", "max_force = 0.25");
    let (json, data, code) = check_world_text(&text, dir.path());
    assert_eq!(failed_names(&json), ["formation_settled"]);
    assert_eq!(code, 1);
    // The agent named is the one furthest from its point at the end.
    let last = data.agents.last().unwrap();
    let (worst, _) = last
        .agents
        .iter()
        .enumerate()
        .max_by(|(_, a), (_, b)| a.position_error.total_cmp(&b.position_error))
        .unwrap();
    let r = json
        .iter()
        .find(|r| r["name"] == "formation_settled")
        .unwrap();
    assert_eq!(r["agent"], worst);
    assert_eq!(r["measured_text"], "not settled");
    assert_eq!(r["measured"], serde_json::Value::Null);
}

#[test]
fn settle_by_too_early_fails_with_the_last_agent_to_settle() {
    let dir = tempfile::tempdir().unwrap();
    let text = shipped("paper-formation").replace("settle_by = 15.0", "settle_by = 5.0");
    let (json, data, _) = check_world_text(&text, dir.path());
    assert_eq!(failed_names(&json), ["formation_settled"]);
    let r = json
        .iter()
        .find(|r| r["name"] == "formation_settled")
        .unwrap();
    let agent = r["agent"].as_u64().unwrap() as usize;
    let settled = below_from(&data, 0.05, |m| m.agents[agent].position_error()).unwrap();
    assert!((r["t"].as_f64().unwrap() - settled).abs() < 1e-9);
    let overall = below_from(&data, 0.05, max_position_error).unwrap();
    // The first violation after settle_by is an event for every agent not yet settled.
    let events: Vec<foxglove::messages::Log> = data
        .events
        .iter()
        .map(|r| foxglove::Decode::decode(r.data.as_slice()).unwrap())
        .filter(|e: &foxglove::messages::Log| e.name == "nsbsim.constraint")
        .collect();
    assert!(
        events.iter().any(|e| e
            .message
            .starts_with(&format!("agent {agent}: position error"))),
        "{events:?}"
    );
    assert!(
        (settled - overall).abs() < 1e-9,
        "the named agent is the last to settle"
    );
    assert!(settled > 5.0);
}

#[test]
fn agents_sent_through_each_other_fail_no_collisions_only() {
    let dir = tempfile::tempdir().unwrap();
    let text = SWAP_THROUGH_EACH_OTHER;
    let (json, data, code) = check_world_text(text, dir.path());
    assert_eq!(failed_names(&json), ["no_collisions"]);
    assert_eq!(code, 1);
    let r = json.iter().find(|r| r["name"] == "no_collisions").unwrap();
    // rapier reports the contact when the discs meet: centres 1 m apart (two radii of 0.5 m).
    let t = r["t"].as_f64().unwrap();
    let at = data.agents.iter().find(|m| (m.t - t).abs() < 1e-9).unwrap();
    let d = ((at.agents[0].q()[0] - at.agents[1].q()[0]).powi(2)
        + (at.agents[0].q()[1] - at.agents[1].q()[1]).powi(2))
    .sqrt();
    assert!(
        (0.9..1.1).contains(&d),
        "centres {d} m apart at the contact"
    );
    assert!(r["detail"]
        .as_str()
        .unwrap()
        .contains("agent 0 touched agent 1"));
}

#[test]
fn min_separation_is_checked_between_agents() {
    let dir = tempfile::tempdir().unwrap();
    let text = shipped("paper-formation").replace("[checks]", "[checks]\nmin_separation = 30.0");
    let (json, data, _) = check_world_text(&text, dir.path());
    let r = json
        .iter()
        .find(|r| r["name"] == "min_separation")
        .expect("the check runs when asked for");
    assert_eq!(
        r["pass"], false,
        "the pentagon's nearest neighbours are ~30 m apart less radii"
    );
    // The worst pair and time, recomputed from /agents (radii 0.5 m each).
    let (t, i, d) = data
        .agents
        .iter()
        .flat_map(|m| {
            let a = &m.agents;
            (0..a.len()).flat_map(move |i| {
                (0..a.len()).filter(move |&j| j != i).map(move |j| {
                    let d = ((a[i].q()[0] - a[j].q()[0]).powi(2)
                        + (a[i].q()[1] - a[j].q()[1]).powi(2))
                    .sqrt()
                        - 1.0;
                    (m.t, i, d)
                })
            })
        })
        .min_by(|a, b| a.2.total_cmp(&b.2))
        .unwrap();
    // /agents logs positions as f32 (≤ 2 µm off at 30 m): the check, computed
    // in f64 during the run, agrees to that, and at its time the logged
    // separation is the minimum (the argmin tick itself may differ where the
    // separation is flat to f32 precision).
    let measured = r["measured"].as_f64().unwrap();
    assert!((measured - d).abs() < 1e-5, "{measured} vs {d}");
    assert_eq!(r["measured_text"], format!("{measured:.4} m"));
    let at = r["t"].as_f64().unwrap();
    let m = data
        .agents
        .iter()
        .find(|m| (m.t - at).abs() < 1e-9)
        .expect("the check's time is a logged tick");
    let a = &m.agents;
    let at_min = (0..a.len())
        .flat_map(|i| (0..a.len()).filter(move |&j| j != i).map(move |j| (i, j)))
        .map(|(i, j)| {
            ((a[i].q()[0] - a[j].q()[0]).powi(2) + (a[i].q()[1] - a[j].q()[1]).powi(2)).sqrt() - 1.0
        })
        .fold(f64::INFINITY, f64::min);
    assert!((at_min - d).abs() < 1e-5, "{at_min} at {at} vs {d} at {t}");
    let named = r["agent"].as_u64().unwrap() as usize;
    let partner = data.summary.as_ref().unwrap().agents[named]
        .min_separation
        .unwrap()
        .other
        .unwrap() as usize;
    assert!(
        named == i || partner == i,
        "the pair at the minimum includes agent {i}"
    );
    let events: Vec<foxglove::messages::Log> = data
        .events
        .iter()
        .map(|r| foxglove::Decode::decode(r.data.as_slice()).unwrap())
        .collect();
    assert!(events
        .iter()
        .any(|e| e.name == "nsbsim.constraint" && e.message.contains("below min_separation 30 m")));
}

#[test]
fn a_truncated_log_is_reported_incomplete_with_how_far_it_got() {
    let dir = tempfile::tempdir().unwrap();
    let (_, _) = run_and_read(load("paper-formation"), None, None, dir.path());
    let log = dir.path().join("paper-formation-default.mcap");
    let bytes = std::fs::read(&log).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let data = nsbsim::log::read_log(&cut).expect("a cut-off log still reads");
    assert!(data.truncated.is_some());
    assert!(!data.agents.is_empty() && data.last_time() < 40.0);
    let out = nsbsim(&["check", cut.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8_lossy(&out.stdout);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("is truncated") && err.contains("it reaches t ="),
        "{err}"
    );
    assert!(
        text.contains("completed") && text.contains("incomplete"),
        "{text}"
    );
}

#[test]
fn a_corrupted_chunk_is_an_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let (_, _) = run_and_read(load("paper-formation"), None, Some(5.0), dir.path());
    let log = dir.path().join("paper-formation-default.mcap");
    let mut bytes = std::fs::read(&log).unwrap();
    let mid = bytes.len() / 2;
    for b in &mut bytes[mid..mid + 64] {
        *b ^= 0x5a;
    }
    let bad = dir.path().join("bad.mcap");
    std::fs::write(&bad, &bytes).unwrap();
    let out = nsbsim(&["check", bad.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.starts_with("error: ") && err.contains(": chunk ") && err.contains(") is damaged: "),
        "{err}"
    );
    assert!(!err.contains("panicked"));
    let out = nsbsim(&["check", "/nonexistent/x.mcap"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn check_writes_junit_with_one_case_per_check() {
    let dir = tempfile::tempdir().unwrap();
    let (_, _) = run_and_read(load("paper-formation"), None, Some(5.0), dir.path());
    let log = dir.path().join("paper-formation-default.mcap");
    let junit = dir.path().join("checks.xml");
    let out = nsbsim(&[
        "check",
        log.to_str().unwrap(),
        "--junit",
        junit.to_str().unwrap(),
    ]);
    // 5 s is too short to settle by 15 s: the one failure shows as a failing case.
    assert_eq!(out.status.code(), Some(1));
    let xml = std::fs::read_to_string(&junit).unwrap();
    // max_force, formation_settled, max_stall (on by default), no_collisions, completed.
    assert_eq!(xml.matches("<testcase").count(), 5, "{xml}");
    assert_eq!(xml.matches("<failure").count(), 1, "{xml}");
    assert!(xml.contains("name=\"formation_settled\""));
}

#[test]
fn inputs_that_would_corrupt_or_mislead_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (_, _) = run_and_read(load("paper-formation"), None, Some(1.0), dir.path());
    let log = dir.path().join("paper-formation-default.mcap");
    let before = std::fs::read(&log).unwrap();
    // Recovering a file onto itself would destroy it.
    let out = nsbsim(&["recover", log.to_str().unwrap(), log.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("refusing to write over an input"));
    assert_eq!(std::fs::read(&log).unwrap(), before, "the log is untouched");
    // Checking a log against a world with another agent count.
    let other = dir.path().join("two.toml");
    std::fs::write(&other, "name = \"two\"\n[simulation]\nduration = 1.0\n[formation]\npoints = [[0.0, 0.0], [5.0, 0.0]]\n[[agents]]\nstart = [0.0, 0.0]\n[[agents]]\nstart = [5.0, 0.0]\n").unwrap();
    let out = nsbsim(&[
        "check",
        log.to_str().unwrap(),
        "--world",
        other.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("logged 5 agents but the world has 2"));
    // A duration override is validated like the file.
    let world = world_path("paper-formation");
    let out = nsbsim(&[
        "run",
        world.to_str().unwrap(),
        "--duration",
        "1e12",
        "-o",
        dir.path().join("never.mcap").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.starts_with("error: --duration 1000000000000: `simulation.dt`"),
        "{err}"
    );
    assert!(!dir.path().join("never.mcap").exists(), "nothing ran");
}

#[test]
fn check_json_gives_numbers_with_units_and_times_of_ticks() {
    let dir = tempfile::tempdir().unwrap();
    // 10,000 ticks of 0.005 s: the last is 9999 · 0.005 = 49.995000000000005 in f64.
    let text = shipped("paper-formation").replace("duration = 40.0", "duration = 50.0");
    let world = World::parse(&text, "fifty.toml").unwrap();
    let (_, _) = run_and_read(world, None, None, dir.path());
    let log = dir.path().join("paper-formation-default.mcap");
    let out = nsbsim(&["check", log.to_str().unwrap(), "--json"]);
    assert_eq!(out.status.code(), Some(0));
    let raw = String::from_utf8(out.stdout).unwrap();
    assert!(!raw.contains("49.995000000000005"), "{raw}");
    let json: Vec<serde_json::Value> = serde_json::from_str(&raw).unwrap();
    for r in &json {
        assert!(
            [">=", "<=", "<", "=="].contains(&r["comparison"].as_str().unwrap()),
            "{r}"
        );
        assert!(r["unit"].is_string(), "{r}");
        assert!(r["limit"].is_number() || r["limit"].is_null(), "{r}");
        assert!(r["measured"].is_number() || r["measured"].is_null(), "{r}");
        assert!(r["limit_text"].is_string() && r["measured_text"].is_string());
        if let Some(t) = r["t"].as_f64() {
            assert_eq!((t * 1000.0).round() / 1000.0, t, "{r}");
        }
    }
    let force = json.iter().find(|r| r["name"] == "max_force").unwrap();
    assert_eq!(force["limit"], 20.0);
    assert_eq!(force["unit"], "N");
    assert_eq!(force["comparison"], "<=");
    assert!(force["measured"].as_f64().unwrap() <= 20.0);
    assert_eq!(force["limit_text"], "|τ|∞ ≤ 20 N");
    let settled = json
        .iter()
        .find(|r| r["name"] == "formation_settled")
        .unwrap();
    assert_eq!(settled["limit"], 15.0);
    assert_eq!(settled["unit"], "s");
    assert!(settled["measured"].as_f64().unwrap() < 15.0);
    let completed = json.iter().find(|r| r["name"] == "completed").unwrap();
    // The run's end: ticks × dt (the final event and `/summary` say the same).
    assert_eq!(completed["t"].as_f64(), Some(50.0));
    assert_eq!(completed["measured"], 10000.0);
    assert_eq!(completed["limit"], 10000.0);
    assert_eq!(completed["unit"], "ticks");
}

/// One agent whose formation point runs through a circle on its axis: the
/// avoidance mission stops it short (its motion velocity is normal to the
/// circle, NSB's local minimum) and it never moves on.
/// Head-on into a circle with the sidestep off: the agent stops for good (NSB's local minimum).
const STUCK: &str = r#"
name = "stuck"
[simulation]
duration = 40.0
[missions.avoidance]
sidestep = 0.0
[formation]
points = [[0.0, 0.0]]
velocity = [2.0, 0.0]
[[agents]]
start = [0.0, 0.0]
[[obstacles]]
shape = "circle"
at = [30.0, 0.0]
radius = 5.0
[checks]
max_stall = 5.0
"#;

#[test]
fn a_stuck_agent_fails_max_stall_with_an_event_and_is_not_settled() {
    let dir = tempfile::tempdir().unwrap();
    let (json, data, code) = check_world_text(STUCK, dir.path());
    assert_eq!(code, 1);
    let failed = failed_names(&json);
    assert!(failed.contains(&"max_stall".to_string()), "{json:?}");
    let r = json.iter().find(|r| r["name"] == "max_stall").unwrap();
    assert_eq!(r["agent"], 0);
    assert_eq!(r["unit"], "s");
    assert_eq!(r["limit"], 5.0);
    let began = r["t"].as_f64().unwrap();
    let longest = r["measured"].as_f64().unwrap();
    // It stops around t ≈ 8 s (8 m of activation before a circle 25 m ahead) and stays.
    assert!((5.0..15.0).contains(&began), "{r}");
    assert!((longest - (39.995 - began)).abs() < 1e-6, "{r}");
    assert!(r["detail"]
        .as_str()
        .unwrap()
        .starts_with(&format!("agent 0 stalled from t = {began:.3} s")));
    let events: Vec<foxglove::messages::Log> = data
        .events
        .iter()
        .map(|r| foxglove::Decode::decode(r.data.as_slice()).unwrap())
        .filter(|e: &foxglove::messages::Log| e.name == "nsbsim.stalled")
        .collect();
    assert_eq!(events.len(), 1, "{events:?}");
    assert!(
        events[0].message.starts_with("agent 0: stalled"),
        "{events:?}"
    );
    let at = events[0].timestamp.unwrap();
    let t = at.sec() as f64 + at.nsec() as f64 * 1e-9;
    assert!(
        (t - (began + 5.0)).abs() < 0.006,
        "event at {t}, stall from {began}"
    );
    let s = &data.summary.as_ref().unwrap().agents[0];
    assert_eq!(s.settled_since, None);
    // With max_stall = 0 the check is off and no stalled event is logged.
    let dir = tempfile::tempdir().unwrap();
    let (json, data, _) = check_world_text(
        &STUCK.replace("max_stall = 5.0", "max_stall = 0.0"),
        dir.path(),
    );
    assert!(json.iter().all(|r| r["name"] != "max_stall"));
    assert!(data.events.iter().all(|r| {
        let e: foxglove::messages::Log = foxglove::Decode::decode(r.data.as_slice()).unwrap();
        e.name != "nsbsim.stalled"
    }));
}

#[test]
fn a_settle_time_counts_only_when_it_held_for_the_settle_window() {
    let dir = tempfile::tempdir().unwrap();
    let (full, _) = run_and_read(load("paper-formation"), None, None, dir.path());
    let (agent, settled) = full
        .summary
        .agents
        .iter()
        .map(|a| (a.index(), a.settled_since.unwrap()))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    // Cut the run 0.2 s after the last agent settles: it held for less than the
    // default 1 s window, so that agent is not settled (it used to be "settled from" then).
    for (after, expect) in [(0.2, None), (1.5, Some(settled))] {
        let dir = tempfile::tempdir().unwrap();
        let duration = ((settled + after) / 0.005).round() * 0.005;
        let (short, _) = run_and_read(load("paper-formation"), None, Some(duration), dir.path());
        let got = short.summary.agents[agent].settled_since;
        match expect {
            None => assert_eq!(got, None, "held {after} s"),
            Some(t) => assert!((got.unwrap() - t).abs() < 1e-9, "{got:?} vs {t}"),
        }
    }
    // settle_window = 0 gives the old rule back: settled as of the last tick.
    let dir = tempfile::tempdir().unwrap();
    let text = shipped("paper-formation").replace("[checks]", "[checks]\nsettle_window = 0.0");
    let world = World::parse(&text, "w.toml").unwrap();
    let duration = ((settled + 0.2) / 0.005).round() * 0.005;
    let (short, _) = run_and_read(world, None, Some(duration), dir.path());
    assert!((short.summary.agents[agent].settled_since.unwrap() - settled).abs() < 1e-9);
}
