//! Shared helpers for the integration tests: run a shipped world, read its log back.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use nsbsim::log::{read_log, LogData};
use nsbsim::run::{run, RunOptions, RunOutcome};
use nsbsim::world::{ControllerKind, Overrides, World};

pub fn world_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("worlds")
        .join(format!("{name}.toml"))
}

pub fn load(name: &str) -> World {
    World::load(&world_path(name)).unwrap_or_else(|e| panic!("{e}"))
}

/// Runs a world (optionally with another controller or duration) into `dir` and reads the log back.
pub fn run_and_read(
    world: World,
    controller: Option<ControllerKind>,
    duration: Option<f64>,
    dir: &Path,
) -> (RunOutcome, LogData) {
    let output = dir.join(format!(
        "{}-{}.mcap",
        world.name,
        controller.map_or("default".into(), |c| c.to_string())
    ));
    let world = world
        .with_overrides(&Overrides {
            controller,
            duration,
        })
        .expect("valid overrides");
    let opts = RunOptions {
        output: output.clone(),
        ..RunOptions::default()
    };
    let outcome = run(world, &opts).expect("the log is writable");
    let data = read_log(&output).expect("the log reads back");
    assert!(data.truncated.is_none(), "{:?}", data.truncated);
    (outcome, data)
}

/// The time from which `value(tick)` stays below `bound` for every later logged tick.
pub fn below_from(
    data: &LogData,
    bound: f64,
    value: impl Fn(&nsbsim::log::AgentsMsg) -> f64,
) -> Option<f64> {
    let mut since = None;
    for msg in &data.agents {
        if value(msg) < bound {
            since.get_or_insert(msg.t);
        } else {
            since = None;
        }
    }
    since
}

pub fn max_position_error(msg: &nsbsim::log::AgentsMsg) -> f64 {
    msg.agents
        .iter()
        .map(|a| a.position_error())
        .fold(0.0, f64::max)
}

/// The time from which the largest ‖q̃‖ the law logged (`q_tilde.x`/`.y`
/// of `/controller`) stays below `bound` for every later logged tick.
pub fn q_tilde_below_from(data: &LogData, bound: f64) -> Option<f64> {
    let c = data.controller.as_ref().expect("the law logs values");
    let mut since = None;
    for tick in &c.ticks {
        let max = c
            .norms(tick, "q_tilde")
            .expect("the law logs q_tilde")
            .fold(0.0, f64::max);
        if max < bound {
            since.get_or_insert(tick.t);
        } else {
            since = None;
        }
    }
    since
}

/// Agent `agent`'s logged value `name` at every `/controller` tick.
pub fn logged_values(data: &LogData, agent: usize, name: &str) -> Vec<f64> {
    let c = data.controller.as_ref().expect("the law logs values");
    (0..c.ticks.len())
        .map(|k| {
            c.value(k, agent, name)
                .unwrap_or_else(|| panic!("no {name}"))
        })
        .collect()
}

pub fn max_force(msg: &nsbsim::log::AgentsMsg) -> f64 {
    msg.agents
        .iter()
        .map(|a| a.force()[0].abs().max(a.force()[1].abs()))
        .fold(0.0, f64::max)
}

/// RMS over agents and logged ticks with `t ≥ from` of the position error.
pub fn rms_position_error_since(data: &LogData, from: f64) -> f64 {
    let (mut sum, mut count) = (0.0, 0usize);
    for msg in data.agents.iter().filter(|m| m.t >= from) {
        for a in &msg.agents {
            let e = a.position_error();
            sum += e * e;
            count += 1;
        }
    }
    (sum / count as f64).sqrt()
}

/// World errors as the CLI prints them: `error: ` before each line (the
/// library's `WorldErrors` carries no prefix).
pub fn shown(errors: &impl ToString) -> String {
    errors
        .to_string()
        .lines()
        .map(|l| format!("error: {l}"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Two agents sent through each other head-on, nearly on one line: without
/// separation they collide.
pub const SWAP_THROUGH_EACH_OTHER: &str = r#"
name = "swap"
[simulation]
duration = 30.0
[formation]
points = [[10.0, 0.0], [-10.0, 0.0]]
[[agents]]
start = [-10.0, 0.3]
[[agents]]
start = [10.0, -0.3]
"#;
