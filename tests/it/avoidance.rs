//! Avoidance that neither chatters, overshoots nor gets stuck (spec step 4):
//! hysteresis, the braking margin and the sidestep, measured on real worlds.

use crate::common::*;
use nsbsim::log::LogData;
use nsbsim::world::World;

/// paper-obstacles with `[missions.avoidance]` keys replaced by `keys`.
fn paper_obstacles_with(keys: &str) -> World {
    let text = std::fs::read_to_string(world_path("paper-obstacles")).unwrap();
    let text = text.replace("robustness = 0.5\n", &format!("robustness = 0.5\n{keys}\n"));
    World::parse(&text, "worlds/paper-obstacles.toml").unwrap_or_else(|e| panic!("{e}"))
}

/// Avoidance on/off transitions summed over the agents, from every logged tick.
fn switches(data: &LogData) -> usize {
    data.agents
        .windows(2)
        .map(|w| {
            w[0].agents
                .iter()
                .zip(&w[1].agents)
                .filter(|(a, b)| a.avoiding != b.avoiding)
                .count()
        })
        .sum()
}

fn min_clearance(data: &LogData) -> f64 {
    data.agents
        .iter()
        .flat_map(|m| m.agents.iter().filter_map(|a| a.clearance_m()))
        .fold(f64::INFINITY, f64::min)
}

fn peak_force(data: &LogData) -> f64 {
    data.agents.iter().map(max_force).fold(0.0, f64::max)
}

#[test]
fn hysteresis_braking_and_sidestep_stop_the_chatter_on_paper_world_b() {
    let dir = tempfile::tempdir().unwrap();
    let (_, new) = run_and_read(load("paper-obstacles"), None, None, dir.path());
    let old_world = paper_obstacles_with("release_distance = 8.0\nbraking = false\nsidestep = 0.0");
    let (_, old) = run_and_read(old_world, None, None, dir.path());
    let (n_new, n_old) = (switches(&new), switches(&old));
    println!(
        "paper-obstacles: {n_new} switches (single threshold: {n_old}), peak |τ|∞ {:.2} N (was {:.2} N), min clearance {:.3} m (was {:.3} m)",
        peak_force(&new),
        peak_force(&old),
        min_clearance(&new),
        min_clearance(&old)
    );
    assert!(n_new <= 40, "{n_new} switches");
    assert_eq!(
        n_old, 184,
        "the single threshold reproduces the old behaviour"
    );
    assert!(min_clearance(&new) >= 5.0);
    assert!(peak_force(&new) < peak_force(&old));
}

/// The head-on fixture, with `[missions.avoidance]` keys added.
fn head_on(keys: &str) -> World {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/head-on-circle.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let text = text.replace(
        "[checks]",
        &format!("[missions.avoidance]\n{keys}\n\n[checks]"),
    );
    World::parse(&text, "tests/fixtures/head-on-circle.toml").unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn braking_keeps_an_agent_coming_back_at_the_speed_limit_outside_the_safe_distance() {
    let dir = tempfile::tempdir().unwrap();
    let (with, _) = run_and_read(head_on(""), None, None, dir.path());
    let (without, _) = run_and_read(head_on("braking = false"), None, None, dir.path());
    let clearance = |o: &nsbsim::run::RunOutcome| o.summary.agents[0].min_clearance.unwrap().value;
    println!(
        "head-on circle: min clearance {:.3} m with braking, {:.3} m without",
        clearance(&with),
        clearance(&without)
    );
    assert!(clearance(&with) >= 5.0);
    assert!(
        clearance(&without) < 5.0,
        "without the margin it overshoots"
    );
}

#[test]
fn sidestep_gets_an_agent_round_a_circle_it_meets_head_on() {
    let dir = tempfile::tempdir().unwrap();
    let (with, _) = run_and_read(head_on(""), None, None, dir.path());
    let (without, _) = run_and_read(head_on("sidestep = 0.0"), None, None, dir.path());
    let settled = |o: &nsbsim::run::RunOutcome| o.summary.agents[0].settled_since;
    println!(
        "head-on circle: settled from {:?} s with sidestep, {:?} without (final error {:.1} m)",
        settled(&with),
        settled(&without),
        without.summary.agents[0].final_position_error
    );
    assert!(settled(&with).is_some_and(|t| t < 80.0));
    assert_eq!(
        settled(&without),
        None,
        "without it the agent stops for good"
    );
    assert!(without.summary.agents[0].final_position_error > 10.0);
}

/// The corner fixture with `max_active = k`.
fn corner(k: usize) -> World {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/corner.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let text = text.replace("max_active = 1", &format!("max_active = {k}"));
    World::parse(&text, "tests/fixtures/corner.toml").unwrap_or_else(|e| panic!("{e}"))
}

/// Per wall of the corner (the floor y = 0 for x ≤ 0, the wall x = 0 for
/// y ≥ 0), the smallest clearance of the agent (radius 0.5) over the log, and
/// which wall the avoidance mission first acted on.
fn corner_clearances(data: &LogData) -> ([f64; 2], usize) {
    let mut min = [f64::INFINITY; 2];
    let mut first = None;
    for msg in &data.agents {
        let a = &msg.agents[0];
        let [x, y] = a.q();
        let floor = if x <= 0.0 { y.abs() } else { x.hypot(y) };
        let wall = if y >= 0.0 { x.abs() } else { x.hypot(y) };
        min[0] = min[0].min(floor - 0.5);
        min[1] = min[1].min(wall - 0.5);
        if a.avoiding && first.is_none() {
            first = a.obstacle.map(|j| j as usize);
        }
    }
    (min, first.expect("the mission acts"))
}

#[test]
fn corner_one_row_lets_the_second_wall_in_two_rows_hold_both() {
    let dir = tempfile::tempdir().unwrap();
    let (_, one) = run_and_read(corner(1), None, None, dir.path());
    let (_, two) = run_and_read(corner(2), None, None, dir.path());
    let (one_min, one_first) = corner_clearances(&one);
    let (two_min, two_first) = corner_clearances(&two);
    println!(
        "corner: max_active = 1: clearance {one_min:?} (first wall {one_first}); max_active = 2: {two_min:?} (first wall {two_first})"
    );
    let second = 1 - one_first;
    // One row: the agent slides along the first wall into the second one.
    assert!(one_min[second] < 2.0, "{one_min:?}");
    assert!(one_min[second] < 0.1, "it reaches the wall: {one_min:?}");
    // Two rows: both clearances stay above safe_distance = 2 m.
    assert!(two_min.iter().all(|&c| c >= 2.0), "{two_min:?}");
}

#[test]
fn the_corridor_is_passed_with_its_checks() {
    let dir = tempfile::tempdir().unwrap();
    let (out, data) = run_and_read(load("corridor"), None, None, dir.path());
    for c in nsbsim::run::checks::evaluate(&out.world, &out.summary) {
        assert!(c.pass, "{}: {}", c.name, c.measured);
    }
    let clearance = min_clearance(&data);
    let avoiding = data
        .agents
        .iter()
        .filter(|m| m.agents.iter().any(|a| a.avoiding))
        .count();
    println!("corridor: min clearance {clearance:.4} m, avoidance on in {avoiding} logged ticks");
    // The mission acts at the bends, and every agent comes out at the far end.
    assert!(avoiding > 0);
    assert!((1.0..3.0).contains(&clearance), "{clearance}");
    let last = data.agents.last().unwrap();
    assert!(
        last.agents.iter().all(|a| a.q()[0] > 150.0),
        "{:?}",
        last.agents[0].q
    );
}

/// One agent resting at the origin with `[missions.avoidance]` safe 1 m,
/// activation 3 m, and `obstacles` (TOML) around it.
fn resting_agent_with(duration: f64, velocity: [f64; 2], obstacles: &str) -> World {
    let text = format!(
        "name = \"t\"\n[simulation]\nduration = {duration}\n\
         [formation]\npoints = [[0.0, 0.0]]\nvelocity = [{}, {}]\n\
         [missions.avoidance]\nsafe_distance = 1.0\nactivation_distance = 3.0\n\
         [[agents]]\nstart = [0.0, 0.0]\n{obstacles}",
        velocity[0], velocity[1]
    );
    World::parse(&text, "t.toml").unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn a_resting_agent_passed_by_a_fast_circle_keeps_its_band_and_switches_at_most_ten_times() {
    // A circle at 20 m/s whose centre passes 3 m off the agent's centre: the
    // braking margin is 20 m at that closing speed. With the band closed
    // (off above max(d_rel, d_act + b)) this switched 74 times in 6 s.
    let world = resting_agent_with(
        6.0,
        [0.0, 0.0],
        "[[obstacles]]\nshape = \"circle\"\nat = [-60.0, 3.0]\nradius = 0.5\nvelocity = [20.0, 0.0]\n",
    );
    let dir = tempfile::tempdir().unwrap();
    let (outcome, data) = run_and_read(world, None, None, dir.path());
    let n = switches(&data);
    println!(
        "fast circle: {n} switches, min clearance {:.3} m",
        min_clearance(&data)
    );
    assert!(n <= 10, "{n} switches");
    assert!(n >= 2, "the mission acted: {n} switches");
    assert!(outcome.summary.agents[0].min_clearance.unwrap().value >= 1.0);
}

#[test]
fn an_agent_aimed_at_a_circles_centre_leaves_on_the_plus_90_side_and_never_crosses_back() {
    let dir = tempfile::tempdir().unwrap();
    let (outcome, data) = run_and_read(head_on(""), None, None, dir.path());
    // Approached from −x, r̂ = −x̂ and r̂ turned +90° is −ŷ: the agent passes below.
    let mut lowest = 0.0f64;
    for tick in &data.agents {
        let a = &tick.agents[0];
        let (x, y) = (a.q()[0], a.q()[1]);
        if x < 60.0 {
            assert!(y <= 1e-9, "crossed the axis at t = {} s: y = {y}", tick.t);
        }
        lowest = lowest.min(y);
    }
    println!(
        "head-on circle: lowest y {lowest:.2} m, settled from {:?} s",
        outcome.summary.agents[0].settled_since
    );
    assert!(lowest < -5.0, "went round the circle: lowest y {lowest}");
    assert!(outcome.summary.agents[0]
        .settled_since
        .is_some_and(|t| t < 80.0));
}

#[test]
fn one_agent_passes_a_20_m_wall_across_its_path_and_settles() {
    // The wall stands across the formation's straight path 40 m ahead. Keeping
    // the side only while the mission is on, the agent slid a little at each
    // activation and was pulled back to the middle: it stayed at the wall.
    let world = resting_agent_with(
        100.0,
        [2.0, 0.0],
        "[[obstacles]]\nshape = \"polyline\"\npoints = [[40.0, -10.0], [40.0, 10.0]]\n",
    );
    let dir = tempfile::tempdir().unwrap();
    let (outcome, data) = run_and_read(world, None, None, dir.path());
    let agent = &outcome.summary.agents[0];
    println!(
        "20 m wall: settled from {:?} s, final error {:.2e} m, {} switches, min clearance {:.3} m",
        agent.settled_since,
        agent.final_position_error,
        switches(&data),
        min_clearance(&data)
    );
    assert!(agent.settled_since.is_some(), "not settled");
    assert!(agent.final_position_error < 0.05);
    assert!(min_clearance(&data) >= 1.0);
}
