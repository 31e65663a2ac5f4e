//! Arbitrary text and arbitrary values through the loader and a short run:
//! nothing panics or hangs, and every run that starts writes a log that reads back.

use std::path::Path;

use nsbsim::log::read_log;
use nsbsim::run::{run, Ending, RunOptions};
use nsbsim::world::{Overrides, World};
use proptest::prelude::*;
use proptest::strategy::ValueTree;

const BASE: &str = include_str!("fixtures/base.toml");

/// Every leaf of a TOML value, as a path of keys and indices.
fn leaves(v: &toml::Value, path: &mut Vec<Step>, out: &mut Vec<Vec<Step>>) {
    match v {
        toml::Value::Table(t) => {
            for (k, x) in t {
                path.push(Step::Key(k.clone()));
                leaves(x, path, out);
                path.pop();
            }
        }
        toml::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                path.push(Step::Index(i));
                leaves(x, path, out);
                path.pop();
            }
            out.push(path.clone());
        }
        _ => out.push(path.clone()),
    }
}

#[derive(Debug, Clone)]
enum Step {
    Key(String),
    Index(usize),
}

fn at<'v>(v: &'v mut toml::Value, path: &[Step]) -> &'v mut toml::Value {
    path.iter().fold(v, |v, s| match (s, v) {
        (Step::Key(k), toml::Value::Table(t)) => t.get_mut(k).expect("path exists"),
        (Step::Index(i), toml::Value::Array(a)) => &mut a[*i],
        _ => unreachable!("paths come from the same value"),
    })
}

fn nasty_value() -> impl Strategy<Value = toml::Value> {
    use toml::Value as V;
    prop_oneof![
        Just(V::Float(f64::NAN)),
        Just(V::Float(f64::INFINITY)),
        Just(V::Float(f64::NEG_INFINITY)),
        Just(V::Float(0.0)),
        Just(V::Float(-0.0)),
        Just(V::Float(-1.0)),
        Just(V::Float(1e308)),
        Just(V::Float(-1e308)),
        Just(V::Float(f64::MIN_POSITIVE)),
        Just(V::Float(5e-324)),
        Just(V::Float(1e-9)),
        Just(V::Float(1e12)),
        Just(V::Integer(0)),
        Just(V::Integer(-3)),
        Just(V::Integer(i64::MAX)),
        Just(V::Integer(i64::MIN)),
        Just(V::String("x".into())),
        Just(V::String(String::new())),
        Just(V::Boolean(true)),
        Just(V::Array(vec![])),
        Just(V::Array(vec![V::Float(1.0)])),
        Just(V::Array(vec![V::Float(1e308), V::Float(-1e308)])),
        Just(V::Array(vec![V::Float(0.0), V::Float(0.0), V::Float(0.0)])),
        Just(V::Table(toml::Table::new())),
        (-1e3..1e3f64).prop_map(V::Float),
        (-20i64..20).prop_map(V::Integer),
    ]
}

/// Runs a world that loaded for a few ticks and reads its log back.
fn run_briefly(world: World, dir: &Path) {
    let dt = world.simulation.dt;
    let duration = world.simulation.duration.min(0.2).min(40.0 * dt).max(dt);
    let output = dir.join("fuzz.mcap");
    let opts = RunOptions {
        output: output.clone(),
        command_line: "fuzz".into(),
        ..RunOptions::default()
    };
    let world = world
        .with_overrides(&Overrides {
            duration: Some(duration),
            ..Overrides::default()
        })
        .expect("a shorter duration stays valid");
    let outcome = run(world, &opts).expect("a tempdir is writable");
    let data = read_log(&output).expect("the log reads back");
    assert!(data.truncated.is_none(), "{:?}", data.truncated);
    let summary = data.summary.expect("a summary");
    assert_eq!(summary.completed, outcome.ending == Ending::Completed);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,200}") {
        let _ = World::parse(&text, "fuzz.toml");
    }

    #[test]
    fn spliced_world_lines_never_panic(
        picks in proptest::collection::vec((0usize..60, "[\\[\\]=\"., a-z0-9#\\-]{0,6}"), 0..40)
    ) {
        // Lines of a valid world in a random order, some with junk appended.
        let lines: Vec<&str> = BASE.lines().collect();
        let text: String = picks
            .iter()
            .map(|(i, junk)| format!("{}{}\n", lines[i % lines.len()], junk))
            .collect();
        let _ = World::parse(&text, "fuzz.toml");
    }
}

fn mutations() -> impl Strategy<Value = Vec<(prop::sample::Index, toml::Value)>> {
    proptest::collection::vec((any::<prop::sample::Index>(), nasty_value()), 1..4)
}

/// Applies the mutations to the base world; a world that loads is run and its
/// log read back, one that does not must fail with a located error. Returns
/// whether the world ran.
fn mutate_and_try(
    mutations: Vec<(prop::sample::Index, toml::Value)>,
) -> Result<bool, TestCaseError> {
    let mut doc: toml::Value = toml::from_str(BASE).unwrap();
    for (index, value) in mutations {
        let mut paths = Vec::new();
        leaves(&doc, &mut Vec::new(), &mut paths);
        let path = index.get(&paths).clone();
        *at(&mut doc, &path) = value;
    }
    let text = toml::to_string(&doc).expect("a TOML table serialises");
    match World::parse(&text, "fuzz.toml") {
        Ok(world) => {
            let dir = tempfile::tempdir().unwrap();
            run_briefly(world, dir.path());
            Ok(true)
        }
        Err(errors) => {
            let message = errors.to_string();
            prop_assert!(message.starts_with("error: fuzz.toml:"), "{}", message);
            prop_assert!(!message.contains("NaN ticks"), "{}", message);
            Ok(false)
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_values_load_or_fail_cleanly_and_runs_log(mutations in mutations()) {
        mutate_and_try(mutations)?;
    }
}

#[test]
fn mutation_strategy_reaches_the_runner() {
    // Not every mutation is rejected: a fair share of mutated worlds load and
    // run, so the property above exercises the runner, not only the loader.
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let (mut ran, cases) = (0, 100);
    for _ in 0..cases {
        let m = mutations().new_tree(&mut runner).unwrap().current();
        ran += mutate_and_try(m).unwrap() as usize;
    }
    assert!(
        ran >= cases / 10,
        "only {ran} of {cases} mutated worlds ran"
    );
}
