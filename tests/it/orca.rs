//! The `orca` kind: ORCA velocities (dodgy_2d) tracked by the NFTSM inner
//! loop. Agents kept apart with no separation mission, obstacles of every
//! shape (points, moving circles, polylines) kept at the margin, failed agents
//! avoided, and what the kind cannot use refused at validation.

use std::path::Path;

use crate::common::*;
use nsbsim::run::checks::{evaluate, CheckResult};
use nsbsim::world::{ControllerKind, MissionKind, World};

/// `worlds/NAME.toml` with `kind = "orca"` and the dotted `overrides`.
fn orca_world(name: &str, text: Option<String>, overrides: &[(&str, toml::Value)]) -> World {
    let text = text.unwrap_or_else(|| std::fs::read_to_string(world_path(name)).unwrap());
    kind_with(&text, &format!("worlds/{name}.toml"), "orca", overrides)
        .unwrap_or_else(|e| panic!("{e:?}"))
}

fn checks(world: World, dir: &Path) -> Vec<CheckResult> {
    let (outcome, _) = run_and_read(world, None, None, dir);
    assert_eq!(outcome.summary.controller, "orca");
    evaluate(&outcome.world, &outcome.summary)
}

fn measured(results: &[CheckResult], name: &str) -> f64 {
    named(results, name).measured_value.unwrap()
}

/// swap-20 without the separation mission: nothing but ORCA keeps the agents apart.
fn swap_without_separation() -> String {
    let text = std::fs::read_to_string(world_path("swap-20")).unwrap();
    let from = "priority = [\"avoidance\", \"separation\", \"motion\"]";
    assert!(text.contains(from));
    text.replace(from, "priority = [\"avoidance\", \"motion\"]")
}

#[test]
fn orca_keeps_agents_apart_in_swap_20_without_a_separation_mission() {
    let dir = tempfile::tempdir().unwrap();
    let world = orca_world("swap-20", Some(swap_without_separation()), &[]);
    assert!(!world.missions().priority.contains(&MissionKind::Separation));
    let results = checks(world, dir.path());
    // Surfaces at least agent_margin = 0.2 m apart (0.200 at the closest, t ≈
    // 4.25 s): centres ≥ 1.2 m, the radii's sum being 1.0 m. Inside the world's
    // min_separation of 0.5 m, which a larger margin keeps (below).
    let gap = measured(&results, "min_separation");
    assert!((0.19..0.3).contains(&gap), "{gap}");
    assert!(named(&results, "no_collisions").pass);
    // Every agent within 0.05 m of its point from 11.9 s on (the NSB law with
    // the separation mission: 47.3 s).
    assert!(named(&results, "formation_settled").pass);
    let settled = measured(&results, "formation_settled");
    assert!(settled < 15.0, "{settled}");
}

#[test]
fn orca_keeps_the_agent_margin_it_is_given() {
    let dir = tempfile::tempdir().unwrap();
    let world = orca_world(
        "swap-20",
        Some(swap_without_separation()),
        &[("controller.orca.agent_margin", 0.6.into())],
    );
    let results = checks(world, dir.path());
    let gap = measured(&results, "min_separation");
    assert!(named(&results, "min_separation").pass, "{gap}");
    assert!((0.59..0.7).contains(&gap), "{gap}");
    assert!(named(&results, "formation_settled").pass);
}

#[test]
fn orca_passes_the_paper_obstacle_world_at_its_obstacle_margin() {
    let dir = tempfile::tempdir().unwrap();
    // Default obstacle_margin 0.5 m: no contact; the closest is agent 4 passing
    // point 3 at 1.5 m in formation (ORCA only acts inside the margin's reach),
    // so the world's min_clearance of 5 m fails.
    let results = checks(orca_world("paper-obstacles", None, &[]), dir.path());
    assert!(named(&results, "no_collisions").pass);
    let clearance = measured(&results, "min_clearance");
    assert!((1.4..1.6).contains(&clearance), "{clearance}");
    assert!(named(&results, "formation_settled").pass);
    // obstacle_margin = 5 m: 5.01 m (the point's 1 cm polygon), every check passes.
    let world = orca_world(
        "paper-obstacles",
        None,
        &[("controller.orca.obstacle_margin", 5.0.into())],
    );
    let results = checks(world, dir.path());
    let clearance = measured(&results, "min_clearance");
    assert!((5.0..5.1).contains(&clearance), "{clearance}");
    assert!(results.iter().all(|r| r.pass), "{results:?}");
}

#[test]
fn orca_avoids_moving_circles_and_polyline_walls() {
    let dir = tempfile::tempdir().unwrap();
    // Moving circles as non-reciprocal discs: held at 0.4999 m (margin 0.5 m).
    let results = checks(orca_world("crossing", None, &[]), dir.path());
    assert!(named(&results, "no_collisions").pass);
    let clearance = measured(&results, "min_clearance");
    assert!((0.45..1.0).contains(&clearance), "{clearance}");
    assert!(named(&results, "formation_settled").pass);
    // The corridor's walls (polylines) as thin rectangles: 0.72 m at the closest.
    let results = checks(orca_world("corridor", None, &[]), dir.path());
    assert!(named(&results, "no_collisions").pass);
    let clearance = measured(&results, "min_clearance");
    assert!((0.45..1.0).contains(&clearance), "{clearance}");
    assert!(named(&results, "formation_settled").pass);
}

#[test]
fn orca_goes_round_failed_agents() {
    let dir = tempfile::tempdir().unwrap();
    let (outcome, _) = run_and_read(orca_world("failure", None, &[]), None, None, dir.path());
    let results = evaluate(&outcome.world, &outcome.summary);
    // Agents 3 and 7 fail (t = 5 s, 8 s) and stand; the others keep 0.2 m
    // (agent_margin) from them and from each other.
    assert!(named(&results, "no_collisions").pass);
    let gap = measured(&results, "min_separation");
    assert!((0.19..0.5).contains(&gap), "{gap}");
    assert!(named(&results, "formation_settled").pass);
}

/// The first located error of `text` as shown.
fn first_error(text: &str) -> String {
    let errors = World::parse(text, "w.toml").expect_err("refused");
    shown(&errors).lines().next().unwrap().to_string()
}

const BASE: &str = "name = \"w\"\n[simulation]\nduration = 1.0\n\
                    [controller]\nkind = \"orca\"\n\
                    [formation]\npoints = [[5.0, 0.0]]\nvelocity = [0.0, 0.0]\n\
                    [[agents]]\nstart = [0.0, 0.0]\n";

#[test]
fn what_orca_cannot_use_is_a_located_error() {
    let moving_wall = format!(
        "{BASE}[[obstacles]]\nshape = \"polyline\"\npoints = [[20.0, -1.0], [20.0, 1.0]]\nvelocity = [0.0, 1.0]\n"
    );
    assert_eq!(
        first_error(&moving_wall),
        "error: w.toml:14:12: `obstacles[0].velocity`: moves a polyline, which kind = \"orca\" cannot avoid (it treats a moving obstacle as a disc); expected a fixed polyline, or a moving point, circle, rectangle or polygon"
    );
    // The same wall fixed, or another kind with the moving wall: accepted.
    assert!(World::parse(
        &moving_wall.replace("velocity = [0.0, 1.0]\n", ""),
        "w.toml"
    )
    .is_ok());
    assert!(World::parse(&moving_wall.replace("\"orca\"", "\"nftsm\""), "w.toml").is_ok());
    let graph = format!("{BASE}[network]\nkind = \"range\"\nrange = 10.0\n");
    assert_eq!(
        first_error(&graph),
        "error: w.toml:12:8: `network.kind`: makes the motion mission distributed, which kind = \"orca\" does not have (each agent steers to its own P_i(t)); expected no communication graph (kind = \"complete\", no drop_rate), or another controller kind"
    );
    let drops = format!("{BASE}[network]\ndrop_rate = 0.1\n");
    assert!(
        first_error(&drops).contains("`network.drop_rate`: makes the motion mission distributed")
    );
}

#[test]
fn a_bad_orca_parameter_is_a_located_error() {
    let with = |table: &str| {
        BASE.replace(
            "[formation]",
            &format!("[controller.orca]\n{table}\n[formation]"),
        )
    };
    assert_eq!(
        first_error(&with("max_neighbours = 0")),
        "error: w.toml:7:18: `controller.orca.max_neighbours`: is 0, expected at least 1 (0 would let agents run into each other)"
    );
    assert_eq!(
        first_error(&with("time_horizon = -1.0")),
        "error: w.toml:7:16: `controller.orca.time_horizon`: is -1, expected a number > 0"
    );
    assert!(first_error(&with("horizon = 1.0")).starts_with(
        "error: w.toml:7:1: `controller.orca.horizon`: unknown key `horizon`, expected one of `time_horizon`"
    ));
}

#[test]
fn orca_parameters_are_sweepable_and_written_out_only_when_set() {
    let text = std::fs::read_to_string(world_path("swap-20")).unwrap();
    let w = World::with_dotted(
        &text,
        "swap-20.toml",
        &[
            ("controller.kind".to_string(), "orca".into()),
            ("controller.orca.time_horizon".to_string(), 3.5.into()),
        ],
    )
    .unwrap();
    assert_eq!(w.controller_kind(), ControllerKind::Orca);
    assert_eq!(w.controller().orca.time_horizon, 3.5);
    assert!(
        w.to_toml()
            .contains("[controller.orca]\ntime_horizon = 3.5\n"),
        "{}",
        w.to_toml()
    );
    assert!(
        !load("swap-20").to_toml().contains("orca"),
        "defaults are not written"
    );
    let problems = World::with_dotted(
        &text,
        "swap-20.toml",
        &[("controller.orca.max_speed".to_string(), (-1.0).into())],
    )
    .unwrap_err();
    assert_eq!(
        problems[0].key.as_deref(),
        Some("controller.orca.max_speed")
    );
}

/// Every parallel path under `orca`, with a moving circle too.
#[test]
fn orca_writes_the_same_log_bytes_with_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    let circle = "[[obstacles]]\nshape = \"circle\"\nat = [30.0, -10.0]\nradius = 1.0\nvelocity = [0.0, 2.0]\n";
    let many = orca_world(
        "orca-threads",
        Some(format!("{EVERY_PARALLEL_PATH}{circle}")),
        &[("name", "orca-threads".into())],
    );
    assert!(many.agents().len() >= 512);
    assert!(!many.motions().iter().all(|m| m.is_fixed()));
    let summary = same_bytes_on_1_and_2_threads(&many, dir.path());
    assert_eq!(summary.controller, "orca");
}
