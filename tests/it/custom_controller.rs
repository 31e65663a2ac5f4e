//! `examples/custom_controller.rs`: a law of one's own through the controller
//! seam, checked against its first tick worked by hand, and its log read back.

#[path = "../../examples/custom_controller.rs"]
#[allow(dead_code)] // its `main` is the example's, not the tests'
mod example;

use crate::common::load;
use example::Pd;
use nsbsim::log::read_log;
use nsbsim::run::{run_simulation, Ending, RunOptions};
use nsbsim::sim::{Simulation, Vec2};
use nsbsim::world::{Overrides, World};

const LAW: Pd = Pd {
    kp: 0.5,
    kd: 2.0,
    kr: 10.0,
    d0: 6.0,
};

#[test]
fn the_first_tick_of_the_paper_obstacle_world_is_the_hand_computed_one() {
    let mut sim = Simulation::with_controller(load("paper-obstacles"), Box::new(LAW));
    let tick = sim.step().unwrap();
    let forces: Vec<Vec2> = tick.agents.iter().map(|a| a.command.force).collect();
    // At rest on the column x = −50, V = (2, 0), obstacles 125 m away (no push):
    // agent 0: 0.5·((−14, 28) − (−50, 0)) + 2·(2, 0) = (22, 14) → clamped to (20, 14);
    // agent 1: 0.5·((14, 14) − (−50, −10)) + (4, 0) = (36, 12) → (20, 12);
    // agent 4: 0.5·((−14, −28) − (−50, −40)) + (4, 0) = (22, 6) → (20, 6).
    assert_eq!(forces[0], Vec2::new(20.0, 14.0));
    assert_eq!(forces[1], Vec2::new(20.0, 12.0));
    assert_eq!(forces[4], Vec2::new(20.0, 6.0));
    assert!(tick
        .agents
        .iter()
        .all(|a| a.command.saturated && !a.command.avoiding));
    assert_eq!(tick.logged, [0.0; 5]);
}

#[test]
fn inside_the_influence_distance_the_obstacle_pushes_by_the_hand_computed_amount() {
    let text = "name = \"push\"\n[simulation]\nduration = 1.0\n\
                [formation]\npoints = [[0.0, 0.0]]\nvelocity = [0.0, 0.0]\n\
                [[agents]]\nstart = [0.0, 0.0]\nradius = 0.5\n\
                [[obstacles]]\nshape = \"circle\"\nat = [3.0, 0.0]\nradius = 1.0\n\
                [checks]\nmin_clearance = 0.0\n";
    let world = World::parse(text, "push.toml").unwrap_or_else(|e| panic!("{e}"));
    let mut sim = Simulation::with_controller(world, Box::new(LAW));
    let tick = sim.step().unwrap();
    // Clearance 3 − 1 − 0.5 = 1.5 m along −x̂: 10·(1/1.5 − 1/6) = 5 N.
    let a = &tick.agents[0];
    assert!(
        (a.command.force - Vec2::new(-5.0, 0.0)).length() < 1e-12,
        "{:?}",
        a.command.force
    );
    assert!(a.command.avoiding && !a.command.saturated);
    assert!((tick.logged[0] - 5.0).abs() < 1e-12);
}

#[test]
fn its_run_writes_a_log_named_after_the_law() {
    let dir = tempfile::tempdir().unwrap();
    let world = load("paper-obstacles")
        .with_overrides(&Overrides {
            duration: Some(3.0),
            ..Overrides::default()
        })
        .unwrap();
    let opts = RunOptions {
        output: dir.path().join("pd.mcap"),
        ..RunOptions::default()
    };
    let sim = Simulation::with_controller(world, Box::new(LAW));
    let outcome = run_simulation(sim, &opts).unwrap();
    assert_eq!(outcome.ending, Ending::Completed);
    let log = read_log(&opts.output).unwrap();
    assert_eq!(
        log.metadata.get("controller").map(String::as_str),
        Some("pd-repulsion")
    );
    let summary = log.summary.unwrap();
    assert_eq!(summary.ticks, 600);
    assert_eq!(log.agents.len(), 600);
    // Its own value, `repulsion`, is in /controller and the summary by its name.
    let c = log.controller.expect("the law logs a value");
    assert_eq!(
        (c.law.as_str(), c.names.as_slice()),
        ("pd-repulsion", &["repulsion".to_string()][..])
    );
    assert_eq!(c.ticks.len(), 600);
    assert_eq!(summary.controller_values, ["repulsion"]);
    // Obstacles 125 m away for these 3 s: no push, and no inner loop to settle.
    assert!(c.ticks.iter().all(|t| t.values == [0.0; 5]));
    assert!(summary
        .agents
        .iter()
        .all(|a| a.final_values == [0.0] && a.inner_settled_since.is_none()));
}
