//! The baseline laws behind `[controller] kind`: `apf` (artificial potential
//! fields, Khatib 1986) against the NSB law in a wall world where the
//! potential has a minimum, and in the paper's obstacle world.

use std::path::Path;

use crate::common::*;
use nsbsim::run::checks::{evaluate, CheckResult};
use nsbsim::world::{ControllerKind, World};

const WALL: &str = include_str!("../fixtures/wall.toml");

fn wall() -> World {
    World::parse(WALL, "wall.toml").unwrap_or_else(|e| panic!("{e}"))
}

/// The checks of `world` run with `kind`.
fn checks(world: World, kind: ControllerKind, dir: &Path) -> Vec<CheckResult> {
    let (outcome, _) = run_and_read(world, Some(kind), None, dir);
    evaluate(&outcome.world, &outcome.summary)
}

#[test]
fn apf_stalls_in_front_of_the_wall_that_the_nsb_law_goes_round() {
    let dir = tempfile::tempdir().unwrap();
    // apf: the attraction kp·(P_i − q_i) and the wall's push cancel along −x̂
    // about 0.5 m in front of it (t ≈ 2.35 s); no new minimum for the 57.6 s left.
    let apf = checks(wall(), ControllerKind::Apf, dir.path());
    let stall = named(&apf, "max_stall");
    assert!(!stall.pass, "{stall:?}");
    assert!(stall.measured_value.unwrap() > 55.0, "{stall:?}");
    assert!(!named(&apf, "formation_settled").pass);
    assert!(named(&apf, "no_collisions").pass, "a stall, not a crash");
    let clearance = named(&apf, "min_clearance").measured_value.unwrap();
    assert!((0.3..1.0).contains(&clearance), "{clearance}");
    // The NSB law: every check passes; its longest wait is 24.0 s (agent 2).
    let nsb = checks(wall(), ControllerKind::Nftsm, dir.path());
    assert!(nsb.iter().all(|r| r.pass), "{nsb:?}");
    let longest = named(&nsb, "max_stall").measured_value.unwrap();
    assert!((20.0..30.0).contains(&longest), "{longest}");
}

#[test]
fn apf_keeps_clearance_in_the_paper_obstacle_world() {
    let dir = tempfile::tempdir().unwrap();
    let apf = checks(load("paper-obstacles"), ControllerKind::Apf, dir.path());
    // 2.66 m at the closest (agent 4, obstacle 3): no contact and every agent
    // formed, but inside the world's min_clearance of 5 m, which the NSB law
    // keeps (8.0 m): apf has no safe distance, only a push that grows inside d0.
    let clearance = named(&apf, "min_clearance").measured_value.unwrap();
    assert!((2.5..5.0).contains(&clearance), "{clearance}");
    assert!(named(&apf, "no_collisions").pass);
    assert!(named(&apf, "formation_settled").pass);
    assert!(named(&apf, "max_stall").pass);
    assert!(named(&apf, "max_force").pass);
}

#[test]
fn a_bad_apf_gain_is_a_located_error() {
    let text = WALL.replace(
        "[simulation]",
        "[controller]\nkind = \"apf\"\n[controller.apf]\nkp = 1.0\nd0 = -2.0\n\n[simulation]",
    );
    let errors = World::parse(&text, "wall.toml").expect_err("d0 < 0 is refused");
    assert_eq!(
        shown(&errors),
        "error: wall.toml:12:6: `controller.apf.d0`: is -2, expected a number > 0"
    );
    let text = WALL.replace("[simulation]", "[controller.apf]\nkpp = 1.0\n[simulation]");
    let errors = World::parse(&text, "wall.toml").expect_err("an unknown key is refused");
    assert_eq!(
        shown(&errors),
        "error: wall.toml:9:1: `controller.apf.kpp`: unknown key `kpp`, expected one of `kp`, `kd`, `eta`, `d0`, `eta_agent`, `d0_agent`; did you mean `kp`?"
    );
}

#[test]
fn apf_gains_are_sweepable_by_dotted_keys_and_written_out_only_when_set() {
    let set = |key: &str, value: toml::Value| kind_with(WALL, "wall.toml", "apf", &[(key, value)]);
    let w = set("controller.apf.kp", 2.5.into()).unwrap();
    assert_eq!(w.controller_kind(), ControllerKind::Apf);
    assert_eq!(w.controller().apf.kp, 2.5);
    assert!(
        w.to_toml().contains("[controller.apf]\nkp = 2.5\n"),
        "{}",
        w.to_toml()
    );
    assert!(
        !wall().to_toml().contains("apf"),
        "defaults are not written"
    );
    let problems = set("controller.apf.eta", (-1.0).into()).unwrap_err();
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert_eq!(problems[0].override_index, Some(1));
    assert_eq!(problems[0].key.as_deref(), Some("controller.apf.eta"));
}
