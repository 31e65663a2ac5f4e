//! Shared helpers for the integration tests: run a shipped world, read its log back.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use nsbsim::log::{read_log, LogData, RunSummary};
use nsbsim::run::checks::CheckResult;
use nsbsim::run::{run, RunOptions, RunOutcome};
use nsbsim::world::{ControllerKind, DottedProblem, Overrides, World};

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
        world.name(),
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

/// `world` with each dotted `key = value` set in its file's text, loaded and
/// validated again: the one way to change a world's keys (what a sweep and
/// Python's `World.with_overrides` do). Overrides applied before are not kept.
pub fn with_set(world: &World, set: &[(&str, toml::Value)]) -> World {
    let set: Vec<(String, toml::Value)> = set
        .iter()
        .map(|(key, value)| (key.to_string(), value.clone()))
        .collect();
    World::with_dotted(world.source(), world.file(), &set).unwrap_or_else(|e| panic!("{e:?}"))
}

/// `world` run for `duration` s instead (validated like `--duration`).
pub fn with_duration(world: World, duration: f64) -> World {
    world
        .with_overrides(&Overrides {
            duration: Some(duration),
            ..Overrides::default()
        })
        .expect("a valid duration")
}

/// The standard output of a command that must have exited 0 (both streams
/// shown when it did not).
pub fn succeeded(out: &std::process::Output) -> String {
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

/// The check `name` of `results`.
pub fn named<'a>(results: &'a [CheckResult], name: &str) -> &'a CheckResult {
    results
        .iter()
        .find(|r| r.name == name)
        .unwrap_or_else(|| panic!("no {name} check in {results:?}"))
}

/// World text `text` (named `file`) under controller `kind` with the dotted
/// keys `set`, loaded and validated: the problems, or the world.
pub fn kind_with(
    text: &str,
    file: &str,
    kind: &str,
    set: &[(&str, toml::Value)],
) -> Result<World, Vec<DottedProblem>> {
    let mut all = vec![("controller.kind".to_string(), kind.into())];
    all.extend(
        set.iter()
            .map(|(key, value)| (key.to_string(), value.clone())),
    );
    World::with_dotted(text, file, &all)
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

/// A world that takes every parallel path: ≥ 512 agents (so per-agent work
/// runs on rayon's threads), separation, `max_active = 2`, sensor noise and a
/// failed agent. Each controller kind's thread test sets `controller.kind` on it.
pub const EVERY_PARALLEL_PATH: &str = r#"name = "threads"
[simulation]
dt = 0.005
duration = 0.4
seed = 11
log_rate = 50.0
[noise]
position = 0.01
velocity = 0.02
[missions]
priority = ["avoidance", "separation", "motion"]
[missions.avoidance]
max_active = 2
[missions.separation]
safe_distance = 1.0
activation_distance = 2.5
release_distance = 3.0
[formation]
shape = {kind = "grid", spacing = 4.0}
velocity = [1.0, 0.0]
[[agents]]
start = [-10.0, 30.0]
fail_at = 0.1
[[agent_groups]]
grid = {rows = 24, cols = 24, spacing = 3.0, origin = [0.0, 0.0]}
[[obstacle_fields]]
random = {count = 30, region = [[72.0, 0.0], [100.0, 69.0]], min_gap = 5.0, seed = 4}
shape = "point"
[checks]
min_clearance = 0.0
min_separation = 0.0
"#;

/// Logs `world` with 1 and with 2 threads, asserts the two logs are the same
/// bytes, and returns the run's summary.
pub fn same_bytes_on_1_and_2_threads(world: &World, dir: &Path) -> RunSummary {
    let log = |threads: usize| {
        let output = dir.join(format!("{}-{threads}-threads.mcap", world.name()));
        let opts = RunOptions {
            output: output.clone(),
            command_line: format!("nsbsim run ({} threads)", world.name()),
            threads: Some(threads),
            ..RunOptions::default()
        };
        let outcome = run(world.clone(), &opts).expect("the log is written");
        (
            std::fs::read(&output).expect("the log reads"),
            outcome.summary,
        )
    };
    let (one, summary) = log(1);
    let (two, _) = log(2);
    assert_eq!(one.len(), two.len());
    assert!(one == two, "the logs of 1 and 2 threads differ");
    summary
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
