//! The paper's claims, measured on the shipped worlds from the logs the runs wrote.

use crate::common::*;
use nsbsim::world::ControllerKind;

fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("a temporary folder")
}

#[test]
fn paper_formation_settles_and_respects_the_force_bound() {
    let dir = tempdir();
    let (outcome, data) = run_and_read(load("paper-formation"), None, None, dir.path());
    assert!(outcome.summary.completed);
    // Every tick is logged (no log_rate), so these hold at every tick.
    assert_eq!(data.agents.len() as u64, outcome.world.ticks());
    let settled = below_from(&data, 0.05, max_position_error).expect("the formation settles");
    println!("paper-formation: error < 0.05 m from t = {settled:.3} s");
    assert!(settled <= 15.0, "settled only from {settled} s");
    let last = data.agents.last().unwrap();
    let final_error = max_position_error(last);
    println!("paper-formation: final max error {final_error:.3e} m");
    assert!(final_error < 1e-4, "final error {final_error}");
    let peak = data.agents.iter().map(max_force).fold(0.0, f64::max);
    println!("paper-formation: peak |τ|∞ = {peak:.4} N");
    assert!(peak <= 20.0 + 1e-9, "peak force {peak}");
    assert!(peak > 5.0, "the controller did work: {peak}");
}

#[test]
fn nftsm_converges_faster_and_finer_than_the_asymptotic_baseline() {
    let dir = tempdir();
    let world = load("paper-formation");
    let (_, nftsm) = run_and_read(world.clone(), Some(ControllerKind::Nftsm), None, dir.path());
    let (_, asym) = run_and_read(world, Some(ControllerKind::Asymptotic), None, dir.path());
    let t_nftsm = q_tilde_below_from(&nftsm, 1e-3).expect("NFTSM's q̃ converges");
    let t_asym = q_tilde_below_from(&asym, 1e-3).expect("the baseline's q̃ converges");
    println!(
        "max|q̃| < 1e-3 m for good: nftsm {t_nftsm:.3} s, asymptotic {t_asym:.3} s, ratio {:.2}",
        t_asym / t_nftsm
    );
    assert!(
        t_asym >= 3.0 * t_nftsm,
        "nftsm {t_nftsm} s vs asymptotic {t_asym} s"
    );
    let e_nftsm = max_position_error(nftsm.agents.last().unwrap());
    let e_asym = max_position_error(asym.agents.last().unwrap());
    println!("final max position error: nftsm {e_nftsm:.3e} m, asymptotic {e_asym:.3e} m");
    assert!(e_nftsm < e_asym);
}

#[test]
fn nftsm_rejects_an_unknown_disturbance_better() {
    let dir = tempdir();
    let world = load("paper-formation-disturbed");
    assert!(world.disturbance().is_some());
    let from = world.duration() - 10.0;
    let (_, nftsm) = run_and_read(world.clone(), Some(ControllerKind::Nftsm), None, dir.path());
    let (_, asym) = run_and_read(world, Some(ControllerKind::Asymptotic), None, dir.path());
    let (r_nftsm, r_asym) = (
        rms_position_error_since(&nftsm, from),
        rms_position_error_since(&asym, from),
    );
    println!("RMS error over the last 10 s: nftsm {r_nftsm:.4e} m, asymptotic {r_asym:.4e} m, ratio {:.2}", r_asym / r_nftsm);
    assert!(
        r_asym >= 2.0 * r_nftsm,
        "nftsm {r_nftsm} vs asymptotic {r_asym}"
    );
    let peak = nftsm.agents.iter().map(max_force).fold(0.0, f64::max);
    assert!(peak <= 20.0 + 1e-9);
}

fn obstacle_world_keeps_clearance_and_reforms(name: &str) {
    let dir = tempdir();
    let (outcome, data) = run_and_read(load(name), None, None, dir.path());
    assert!(outcome.summary.completed);
    let min_clearance = data
        .agents
        .iter()
        .flat_map(|m| {
            m.agents
                .iter()
                .map(|a| a.clearance_m().expect("obstacles are present"))
        })
        .fold(f64::INFINITY, f64::min);
    println!("{name}: minimum clearance {min_clearance:.4} m");
    assert!(min_clearance >= 5.0, "clearance {min_clearance}");
    // Avoidance really engaged: the obstacles are on the formation's path.
    let avoiding_ticks = data
        .agents
        .iter()
        .filter(|m| m.agents.iter().any(|a| a.avoiding))
        .count();
    println!("{name}: {avoiding_ticks} ticks with avoidance active");
    assert!(avoiding_ticks > 100);
    let final_error = max_position_error(data.agents.last().unwrap());
    let settled = below_from(&data, 0.05, max_position_error);
    println!("{name}: final max error {final_error:.3e} m, re-formed from {settled:?} s");
    assert!(final_error < 0.05 && settled.is_some());
    let peak = data.agents.iter().map(max_force).fold(0.0, f64::max);
    println!("{name}: peak |τ|∞ = {peak:.4} N");
    assert!(peak <= 20.0 + 1e-9);
}

#[test]
fn paper_obstacles_keeps_clearance_and_reforms() {
    obstacle_world_keeps_clearance_and_reforms("paper-obstacles");
}

#[test]
fn paper_obstacles_uncertain_keeps_clearance_and_reforms() {
    obstacle_world_keeps_clearance_and_reforms("paper-obstacles-uncertain");
}

#[test]
fn uncertain_model_differs_from_the_estimate() {
    let w = load("paper-obstacles-uncertain");
    let a = &w.agents()[0];
    assert_eq!((a.mass, a.damping, a.bias), (1.5, 0.3, [0.5, -0.5]));
    assert_eq!(a.estimate, [1.0, 0.0, 0.0, 0.0]);
}

#[test]
fn default_world_is_the_shipped_obstacle_world() {
    let embedded = nsbsim::world::World::default_world();
    let shipped = load("paper-obstacles");
    assert_eq!(embedded.to_toml(), shipped.to_toml());
}

/// The README's "Writing a world" example is a world that runs and passes its checks.
#[test]
fn the_readme_example_world_runs_and_passes_its_checks() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let start = readme.find("```toml\n").expect("the README shows a world") + 8;
    let text = &readme[start..start + readme[start..].find("```").unwrap()];
    let world = nsbsim::world::World::parse(text, "README.md").unwrap_or_else(|e| panic!("{e}"));
    let dir = tempdir();
    let (outcome, _) = run_and_read(world, None, None, dir.path());
    let checks = nsbsim::run::checks::evaluate(&outcome.world, &outcome.summary);
    assert!(checks.len() >= 4, "{checks:?}");
    for c in checks {
        assert!(c.pass, "{}: {}", c.name, c.measured);
    }
}
