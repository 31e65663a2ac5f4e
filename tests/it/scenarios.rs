//! Scenarios beyond the paper (spec "Missions beyond the paper"): agents that
//! avoid each other, agents that fail; run on the shipped worlds.

use crate::common::*;
use nsbsim::world::World;

fn without_separation(world: &str) -> World {
    let text = std::fs::read_to_string(world_path(world)).unwrap();
    let text = text.replace(
        "priority = [\"avoidance\", \"separation\", \"motion\"]",
        "priority = [\"avoidance\", \"motion\"]",
    );
    World::parse(&text, &format!("worlds/{world}.toml")).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn swap_20_collides_without_separation_and_keeps_apart_with_it() {
    let dir = tempfile::tempdir().unwrap();
    let (with, _) = run_and_read(load("swap-20"), None, None, dir.path());
    let (without, _) = run_and_read(without_separation("swap-20"), None, None, dir.path());
    let min_sep = |o: &nsbsim::run::RunOutcome| {
        o.summary
            .agents
            .iter()
            .filter_map(|a| a.min_separation.map(|e| e.value))
            .fold(f64::INFINITY, f64::min)
    };
    println!(
        "swap-20: min separation {:.3} m and {} contacts with separation; {:.3} m and {} contacts without",
        min_sep(&with),
        with.summary.collisions.len(),
        min_sep(&without),
        without.summary.collisions.len()
    );
    assert!(with.summary.collisions.is_empty());
    assert!(min_sep(&with) >= 0.5);
    assert!(!without.summary.collisions.is_empty());
    assert!(min_sep(&without) < 0.5);
    let settled = with
        .summary
        .agents
        .iter()
        .all(|a| a.settled_since.is_some());
    assert!(settled, "every agent reaches the other side");
}

#[test]
fn failed_agents_go_limp_and_the_others_reform_around_their_own_points() {
    let dir = tempfile::tempdir().unwrap();
    let world = load("failure");
    let failures: Vec<(usize, f64)> = world
        .agents()
        .iter()
        .enumerate()
        .filter_map(|(i, a)| a.fail_at.map(|t| (i, t)))
        .collect();
    assert_eq!(failures.len(), 2);
    let (outcome, data) = run_and_read(world, None, None, dir.path());
    let s = &outcome.summary;
    for &(i, t) in &failures {
        let at = s.agents[i].failed_at.expect("recorded as failed");
        assert!(
            (at - t).abs() < 0.06,
            "agent {i} failed at {at}, fail_at {t}"
        );
        // From then on: no force, and flagged in /agents.
        for msg in data.agents.iter().filter(|m| m.t >= at) {
            let a = &msg.agents[i];
            assert!(a.failed && a.force() == [0.0, 0.0], "t = {}: {a:?}", msg.t);
        }
    }
    let live: Vec<_> = s.agents.iter().filter(|a| a.failed_at.is_none()).collect();
    assert_eq!(live.len(), 8);
    for a in &live {
        assert!(a.settled_since.is_some(), "agent {} re-forms", a.id);
        assert!(a.final_position_error < 0.05);
    }
    let failure_events = data
        .events
        .iter()
        .map(|r| foxglove::Decode::decode(r.data.as_slice()).unwrap())
        .filter(|e: &foxglove::messages::Log| e.name == "nsbsim.failure")
        .count();
    assert_eq!(failure_events, 2);
    assert!(outcome.summary.collisions.is_empty());
    println!(
        "failure: agents {:?} failed; the 8 live agents settled by {:.2} s",
        failures,
        live.iter()
            .filter_map(|a| a.settled_since)
            .fold(0.0, f64::max)
    );
}

fn errors_of(extra: &str, section: &str) -> String {
    let text = format!(
        "name = \"w\"\n[simulation]\nduration = 1.0\n{section}\n[formation]\npoints = [[0.0, 0.0]]\n[[agents]]\nstart = [0.0, 0.0]\n{extra}\n"
    );
    shown(&World::parse(&text, "w.toml").unwrap_err())
}

#[test]
fn the_new_keys_are_validated_with_located_errors() {
    let e = errors_of(
        "",
        "[missions.avoidance]\nrelease_distance = 7.0\nsidestep = 1.5\nmax_active = 0",
    );
    assert!(
        e.contains(
            "`missions.avoidance.release_distance`: is 7 m, below `activation_distance` = 8 m"
        ),
        "{e}"
    );
    assert!(
        e.contains("`missions.avoidance.sidestep`: is 1.5, expected a fraction in [0, 1]"),
        "{e}"
    );
    assert!(
        e.contains("`missions.avoidance.max_active`: is 0, expected at least 1"),
        "{e}"
    );
    assert!(e.lines().all(|l| l.starts_with("error: w.toml:")), "{e}");
    // One validation for both avoidance-like missions: separation gets the same
    // checks, and `max_active` is avoidance's alone.
    let e = errors_of(
        "",
        "[missions.separation]\nrelease_distance = 1.0\nsidestep = -0.1\nmax_active = 2",
    );
    assert!(
        e.contains(
            "`missions.separation.release_distance`: is 1 m, below `activation_distance` = 2.5 m"
        ),
        "{e}"
    );
    assert!(
        e.contains("`missions.separation.sidestep`: is -0.1, expected a fraction in [0, 1]"),
        "{e}"
    );
    assert!(
        e.contains("`missions.separation.max_active`: is for `[missions.avoidance]` only"),
        "{e}"
    );
    assert_eq!(e.lines().count(), 3, "{e}");
    let e = errors_of("fail_at = -1.0", "");
    assert!(
        e.contains("`agents[0].fail_at`: is -1, expected a number ≥ 0"),
        "{e}"
    );
    let e = errors_of("fail_at = 0.0", "");
    assert!(e.contains("all fail at t = 0"), "{e}");
}

fn noisy(seed: u64) -> World {
    let text = std::fs::read_to_string(world_path("noisy-obstacles")).unwrap();
    let text = text.replace("seed = 0", &format!("seed = {seed}"));
    World::parse(&text, "worlds/noisy-obstacles.toml").unwrap_or_else(|e| panic!("{e}"))
}

fn log_bytes(world: World, path: &std::path::Path) -> Vec<u8> {
    let world = world
        .with_overrides(&nsbsim::world::Overrides {
            duration: Some(20.0),
            ..Default::default()
        })
        .unwrap();
    let opts = nsbsim::run::RunOptions {
        output: path.to_path_buf(),
        ..Default::default()
    };
    nsbsim::run::run(world, &opts).unwrap();
    std::fs::read(path).unwrap()
}

#[test]
fn sensor_noise_is_seeded_logged_beside_the_truth_and_keeps_the_error_bounded() {
    let dir = tempfile::tempdir().unwrap();
    let a = log_bytes(noisy(0), &dir.path().join("a.mcap"));
    let b = log_bytes(noisy(0), &dir.path().join("b.mcap"));
    let c = log_bytes(noisy(1), &dir.path().join("c.mcap"));
    assert!(a == b, "the same seed writes the same bytes");
    assert!(a != c, "another seed, other noise");
    let (outcome, data) = run_and_read(noisy(0), None, None, dir.path());
    let msg = &data.agents[100].agents[0];
    let (mq, mv) = (msg.measured_q.unwrap().xy(), msg.measured_v.unwrap().xy());
    let dq = (mq[0] - msg.q()[0]).hypot(mq[1] - msg.q()[1]);
    let dv = (mv[0] - msg.v()[0]).hypot(mv[1] - msg.v()[1]);
    assert!(dq > 0.0 && dq < 0.2 && dv > 0.0 && dv < 0.5, "{dq} {dv}");
    let worst = outcome
        .summary
        .agents
        .iter()
        .map(|a| a.final_position_error)
        .fold(0.0, f64::max);
    let rms = rms_position_error_since(&data, 80.0);
    println!("noisy-obstacles: final max error {worst:.4} m, RMS over the last 10 s {rms:.4} m");
    assert!(worst < 0.05 && rms < 0.05);
    // Without noise nothing measured is logged.
    let (_, clean) = run_and_read(load("paper-formation"), None, Some(1.0), dir.path());
    assert!(clean.agents[0].agents[0].measured_q.is_none());
}
