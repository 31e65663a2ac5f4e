//! Moving obstacles on `worlds/crossing.toml`: the
//! avoidance mission keeps its clearance to circles crossing the formation's
//! path, and without it the agents run into them; `/agents` reports the
//! obstacle velocity each agent sees and `/scene` draws the circles where
//! they are.

use crate::common::*;
use foxglove::messages::SceneUpdate;
use foxglove::Decode;
use nsbsim::run::checks::evaluate;
use nsbsim::world::World;

fn crossing_with(priority: &str) -> World {
    let text = std::fs::read_to_string(world_path("crossing")).unwrap();
    let from = "priority = [\"avoidance\", \"separation\", \"motion\"]";
    assert!(text.contains(from));
    let text = text.replace(from, &format!("priority = {priority}"));
    World::parse(&text, "worlds/crossing.toml").unwrap_or_else(|e| panic!("{e}"))
}

fn check(outcome: &nsbsim::run::RunOutcome, name: &str) -> (bool, f64) {
    let results = evaluate(&outcome.world, &outcome.summary);
    let c = results.iter().find(|c| c.name == name).unwrap();
    (c.pass, c.measured_value.unwrap())
}

#[test]
fn avoidance_keeps_clear_of_crossing_circles_and_without_it_they_are_hit() {
    let dir = tempfile::tempdir().unwrap();
    let (on, on_log) = run_and_read(load("crossing"), None, None, dir.path());
    let (off, _) = run_and_read(
        crossing_with("[\"separation\", \"motion\"]"),
        None,
        None,
        dir.path(),
    );
    let (on_pass, on_clear) = check(&on, "min_clearance");
    let (off_pass, off_clear) = check(&off, "min_clearance");
    let contacts = |o: &nsbsim::run::RunOutcome| {
        o.summary
            .collisions
            .iter()
            .filter(|c| c.second.starts_with("obstacle"))
            .count()
    };
    println!(
        "crossing: min clearance {on_clear:.4} m with avoidance ({} obstacle contacts), {off_clear:.4} m without ({} contacts)",
        contacts(&on),
        contacts(&off)
    );
    assert!(on_pass && on_clear >= 1.5, "{on_clear}");
    assert_eq!(contacts(&on), 0);
    assert!(
        !off_pass && off_clear < 0.0,
        "{off_clear}: the circles are hit"
    );
    assert!(contacts(&off) >= 1);
    // Every check of the shipped world passes.
    for c in evaluate(&on.world, &on.summary) {
        assert!(c.pass, "{}: {}", c.name, c.measured);
    }
    // Moving circles, seen as such: whenever an agent's nearest obstacle is a
    // circle its logged velocity is that circle's at that time; the path of
    // obstacle 0 ends at t = 40 s and from then on it is still (no velocity).
    let mut seen = [0usize; 3];
    let close = |a: Option<[f64; 2]>, b: [f64; 2]| {
        a.is_some_and(|a| (a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12)
    };
    for msg in &on_log.agents {
        for a in &msg.agents {
            let v = a.obstacle_velocity.map(nsbsim::log::proto::Vec2::xy);
            match a.obstacle.expect("every agent has an obstacle") {
                0 if msg.t < 40.0 - 1e-6 => assert!(close(v, [0.0, 3.0]), "t = {}: {v:?}", msg.t),
                0 if msg.t > 40.0 + 1e-6 => assert_eq!(v, None, "t = {}", msg.t),
                0 => continue,
                1 => assert_eq!(v, Some([0.0, -1.5]), "t = {}", msg.t),
                _ => {
                    let v = v.expect("the looping circle never stops");
                    assert!((v[0].hypot(v[1]) - 2.0).abs() < 1e-12, "{v:?}");
                }
            }
            seen[a.obstacle.unwrap() as usize] += 1;
        }
    }
    assert!(seen.iter().all(|&n| n > 0), "{seen:?}");
}

#[test]
fn the_scene_draws_moving_circles_where_they_are() {
    let dir = tempfile::tempdir().unwrap();
    let (_, data) = run_and_read(load("crossing"), None, Some(4.0), dir.path());
    let mut centres = Vec::new();
    let mut times = std::collections::BTreeSet::new();
    for raw in &data.scene {
        let t = raw.log_time as f64 * 1e-9;
        times.insert(raw.log_time);
        let update = SceneUpdate::decode(raw.data.as_slice()).unwrap();
        // One message per entity type: the moving obstacles' is one of each update's.
        let Some(circle) = update.entities.iter().find(|e| e.id == "obstacle/0") else {
            continue;
        };
        let p = circle.cylinders[0]
            .pose
            .as_ref()
            .unwrap()
            .position
            .as_ref()
            .unwrap();
        // at = [40, −60], along +y at 3 m/s.
        assert!(
            (p.x - 40.0).abs() < 1e-12 && (p.y - (-60.0 + 3.0 * t)).abs() < 1e-9,
            "t = {t}: ({}, {})",
            p.x,
            p.y
        );
        centres.push(p.y);
    }
    assert_eq!(
        centres.len(),
        times.len(),
        "a moving obstacle is in every update"
    );
    assert!(centres.len() >= 40, "{} updates", centres.len());
    assert!(centres.windows(2).all(|w| w[1] > w[0]));
}

#[test]
fn moving_obstacles_survive_the_resolved_round_trip() {
    let w = load("crossing");
    let text = w.to_toml();
    assert!(text.contains("velocity = [0.0, -1.5]\n"), "{text}");
    assert!(
        text.contains(
            "path = [\n    [100.0, -20.0],\n    [100.0, 20.0],\n]\nspeed = 2.0\nloop = true\n"
        ),
        "{text}"
    );
    let again = World::parse(&text, "resolved.toml").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(again.motions(), w.motions());
    assert_eq!(again.obstacles(), w.obstacles());
    assert!(w.motions().iter().all(|m| !m.is_fixed()));
}
