//! Formation changes and paths (`[[formation.phases]]`, `waypoints`, `rotate`)
//! and the `settle_within` check.

use crate::common::*;
use nsbsim::log::{AgentsMsg, LogData};
use nsbsim::run::checks::evaluate;
use nsbsim::world::World;

fn mean(points: impl Iterator<Item = [f64; 2]>) -> [f64; 2] {
    let (mut sum, mut n) = ([0.0, 0.0], 0.0);
    for p in points {
        sum = [sum[0] + p[0], sum[1] + p[1]];
        n += 1.0;
    }
    [sum[0] / n, sum[1] / n]
}

fn at(data: &LogData, t: f64) -> &AgentsMsg {
    data.agents
        .iter()
        .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
        .unwrap()
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

#[test]
fn reshape_settles_within_settle_within_after_each_phase() {
    let dir = tempfile::tempdir().unwrap();
    let world = load("reshape");
    let limit = world
        .checks()
        .settle_within
        .expect("reshape sets settle_within");
    let tol = world.checks().formation_tolerance;
    let (outcome, data) = run_and_read(world, None, None, dir.path());
    let phases = &outcome.summary.phases;
    let starts: Vec<f64> = phases.iter().map(|p| p.start).collect();
    assert_eq!(starts, [0.0, 22.0, 48.0]);
    for (k, p) in phases.iter().enumerate() {
        let settled = p
            .settled_at
            .unwrap_or_else(|| panic!("phase {k} never settled"));
        let delay = settled - p.start;
        println!(
            "reshape: phase {k} (from {} s) settled after {delay:.3} s",
            p.start
        );
        assert!(
            delay <= limit,
            "phase {k} settled after {delay} s > {limit} s"
        );
        if k > 0 {
            // The new shape really was asked for: right after the change the error is large.
            let just_after = crate::common::max_position_error(at(&data, p.start + 0.5));
            assert!(just_after > 10.0 * tol, "phase {k}: {just_after} m");
        }
    }
    let results = evaluate(&outcome.world, &outcome.summary);
    let failing: Vec<_> = results.iter().filter(|r| !r.pass).map(|r| r.name).collect();
    assert!(failing.is_empty(), "{failing:?}");
    // Before each phase ends the agents hold that phase's shape (the last
    // segment has the first one's heading, so the circle is as written).
    let circle = &outcome.world.formation().phases[1].points.clone().unwrap();
    let end = at(&data, 79.0);
    let (b, c) = (
        mean(end.agents.iter().map(|a| a.q())),
        mean(circle.iter().copied()),
    );
    for (a, p) in end.agents.iter().zip(circle) {
        let rel = [a.q()[0] - b[0], a.q()[1] - b[1]];
        assert!(
            dist(rel, [p[0] - c[0], p[1] - c[1]]) < tol,
            "{rel:?} vs {p:?}"
        );
    }
}

#[test]
fn too_short_a_settle_within_fails_the_check() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(world_path("reshape"))
        .unwrap()
        .replace("settle_within = 15.0", "settle_within = 2.0");
    let world = World::parse(&text, "reshape.toml").unwrap();
    let (outcome, _) = run_and_read(world, None, None, dir.path());
    let results = evaluate(&outcome.world, &outcome.summary);
    let r = results.iter().find(|r| r.name == "settle_within").unwrap();
    assert!(!r.pass, "{r:?}");
    assert!(r.detail.as_deref().unwrap().starts_with("phase "), "{r:?}");
}

fn path_world(rotate: bool) -> World {
    let text = format!(
        "name = \"path\"\n[simulation]\nduration = 40.0\nlog_rate = 20.0\n\
         [formation]\npoints = [[-2.0, 0.0], [2.0, 0.0]]\n\
         waypoints = [[0.0, 0.0], [20.0, 0.0], [20.0, 20.0]]\nspeed = 2.0\nrotate = {rotate}\n\
         [[agents]]\nstart = [-2.0, 0.0]\n[[agents]]\nstart = [2.0, 0.0]\n"
    );
    World::parse(&text, "path.toml").unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn the_barycenter_follows_the_waypoints_and_stops_at_the_last() {
    let dir = tempfile::tempdir().unwrap();
    let (_, data) = run_and_read(path_world(false), None, None, dir.path());
    // The desired barycenter is on the polyline at speed·t, then at its end.
    for (t, expected) in [
        (5.0, [10.0, 0.0]),
        (15.0, [20.0, 10.0]),
        (30.0, [20.0, 20.0]),
    ] {
        let msg = at(&data, t);
        let desired = mean(msg.agents.iter().map(|a| a.desired()));
        assert!(dist(desired, expected) < 1e-9, "t = {t}: {desired:?}");
        // After the start-up transient the agents' barycenter is on it too.
        let b = mean(msg.agents.iter().map(|a| a.q()));
        assert!(dist(b, expected) < 0.5, "t = {t}: {b:?}");
    }
    let end = data.agents.last().unwrap();
    let b = mean(end.agents.iter().map(|a| a.q()));
    assert!(dist(b, [20.0, 20.0]) < 0.05, "{b:?}");
    for a in &end.agents {
        assert!(dist(a.v(), [0.0, 0.0]) < 0.01, "stopped: {:?}", a.v);
    }
    // Only translated: agent 1 is still 4 m to +x of agent 0.
    let rel = [
        end.agents[1].q()[0] - end.agents[0].q()[0],
        end.agents[1].q()[1] - end.agents[0].q()[1],
    ];
    assert!(dist(rel, [4.0, 0.0]) < 0.05, "{rel:?}");
}

#[test]
fn rotate_turns_the_formation_with_the_heading() {
    let dir = tempfile::tempdir().unwrap();
    let (_, data) = run_and_read(path_world(true), None, None, dir.path());
    // On the first segment (heading +x) the line is as written; on the second
    // (heading +y, a quarter turn left) and after the end it is turned by 90°.
    for (t, expected) in [(8.0, [4.0, 0.0]), (18.0, [0.0, 4.0]), (39.0, [0.0, 4.0])] {
        let msg = at(&data, t);
        let desired = [
            msg.agents[1].desired()[0] - msg.agents[0].desired()[0],
            msg.agents[1].desired()[1] - msg.agents[0].desired()[1],
        ];
        assert!(dist(desired, expected) < 1e-9, "t = {t}: {desired:?}");
        let rel = [
            msg.agents[1].q()[0] - msg.agents[0].q()[0],
            msg.agents[1].q()[1] - msg.agents[0].q()[1],
        ];
        assert!(dist(rel, expected) < 0.2, "t = {t}: {rel:?}");
    }
}
