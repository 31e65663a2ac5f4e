//! Arbitrary text and arbitrary values through the loader and a short run:
//! nothing panics or hangs, and every run that starts writes a log that reads back.

use crate::common::shown;

use std::path::Path;

use nsbsim::log::read_log;
use nsbsim::run::{run, Ending, RunOptions};
use nsbsim::world::{Overrides, World};
use proptest::prelude::*;
use proptest::strategy::ValueTree;

const BASE: &str = include_str!("../fixtures/base.toml");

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
    let dt = world.dt();
    let duration = world.duration().min(0.2).min(40.0 * dt).max(dt);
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
            let message = shown(&errors);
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

/// Where each chunk's compressed records lie in an MCAP file: walks the
/// top-level records by their framing (the file is known to be whole).
fn chunk_records_ranges(bytes: &[u8]) -> Vec<std::ops::Range<usize>> {
    let u64_at = |i: usize| u64::from_le_bytes(bytes[i..i + 8].try_into().unwrap()) as usize;
    let u32_at = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap()) as usize;
    let (mut at, mut out) = (8, Vec::new());
    while at + 9 <= bytes.len() {
        let (opcode, len) = (bytes[at], u64_at(at + 1));
        if opcode == 0x06 {
            // start, end, uncompressed size (8 each), CRC (4), compression, compressed size.
            let body = at + 9;
            let compression = u32_at(body + 28);
            let size_at = body + 32 + compression;
            let start = size_at + 8;
            out.push(start..start + u64_at(size_at));
        }
        if opcode == 0x02 {
            break; // the footer
        }
        at += 9 + len;
    }
    out
}

/// splitmix64: the flips are the same on every machine.
struct Flips(u64);

impl Flips {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// One flipped bit through every reader of the library: `check` (read, world,
/// summary, checks), `--replay`'s comparison, and `recover`. None may panic
/// or abort; damage inside a chunk is always an error (or, for `recover`, a
/// skipped part), and whatever `recover` writes reads back whole.
fn every_reader_survives(
    original: &nsbsim::log::raw::RawLog,
    bytes: &[u8],
    in_chunk: bool,
    dir: &Path,
    what: &str,
) {
    use nsbsim::log::{parse_log, LogReadError};
    let path = dir.join("flipped.mcap");
    match parse_log(bytes, &path) {
        Ok(data) => {
            assert!(
                !in_chunk,
                "{what}: a flip inside a chunk read as a good log"
            );
            if let Ok((world, _)) = nsbsim::log::world_of(&data, &path) {
                if data.agents.first().map(|m| m.agents.len()) == Some(world.agents().len()) {
                    let summary = nsbsim::run::summary_of(&data, &world);
                    let _ = nsbsim::run::checks::evaluate(&world, &summary);
                }
            }
        }
        Err(LogReadError::Damaged { message, .. }) => {
            assert!(!message.is_empty(), "{what}");
        }
        Err(e) => assert!(!in_chunk, "{what}: not reported as damage: {e}"),
    }
    match nsbsim::log::raw::parse_raw(bytes, &path) {
        Ok(raw) => {
            assert!(
                !in_chunk,
                "{what}: a flip inside a chunk read as good records"
            );
            let _ = nsbsim::log::raw::first_difference(original, &raw);
        }
        Err(e) => {
            if in_chunk {
                assert!(matches!(e, LogReadError::Damaged { .. }), "{what}: {e}");
            }
        }
    }
    std::fs::write(&path, bytes).unwrap();
    let out = dir.join("recovered.mcap");
    let _ = std::fs::remove_file(&out);
    if let Ok(r) = nsbsim::run::recover(&path, &out) {
        assert!(
            !(in_chunk && r.was_complete()),
            "{what}: recover called a damaged log complete"
        );
        if in_chunk {
            assert!(
                !r.damaged.is_empty(),
                "{what}: recover did not say what it skipped"
            );
        }
        let again = read_log(&out).unwrap_or_else(|e| panic!("{what}: recovered log: {e}"));
        assert!(again.truncated.is_none(), "{what}: {:?}", again.truncated);
    }
}

#[test]
fn seeded_bit_flips_never_panic_and_damaged_chunks_are_always_reported() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("small.mcap");
    let world = World::parse(BASE, "base.toml")
        .unwrap()
        .with_overrides(&Overrides {
            duration: Some(2.5),
            ..Overrides::default()
        })
        .unwrap();
    run(
        world,
        &RunOptions {
            output: log.clone(),
            command_line: "fuzz".into(),
            ..RunOptions::default()
        },
    )
    .unwrap();
    let good = std::fs::read(&log).unwrap();
    let chunks = chunk_records_ranges(&good);
    assert!(chunks.len() >= 3, "a log of several chunks: {chunks:?}");
    let original = nsbsim::log::raw::parse_raw(&good, &log).unwrap();
    let in_chunk = |at: usize| chunks.iter().any(|c| c.contains(&at));
    let mut flips = Flips(15);
    let (mut chunk_flips, mut cases) = (0, 0);
    let mut binary_cases = Vec::new();
    for case in 0..1200 {
        // Two flips in three inside a chunk's records, the rest anywhere.
        let at = if case % 3 < 2 {
            let c = &chunks[flips.below(chunks.len())];
            c.start + flips.below(c.len())
        } else {
            flips.below(good.len())
        };
        let bit = flips.below(8);
        let mut bytes = good.clone();
        bytes[at] ^= 1 << bit;
        let what = format!("byte {at} bit {bit}");
        every_reader_survives(&original, &bytes, in_chunk(at), dir.path(), &what);
        chunk_flips += in_chunk(at) as usize;
        cases += 1;
        if case % 120 == 0 {
            binary_cases.push((bytes, what));
        }
    }
    assert!(
        chunk_flips >= 700,
        "{chunk_flips} of {cases} flips in chunks"
    );
    // A few through the binary: exit 0, 1 or 2, never a signal or a panic.
    let bin = env!("CARGO_BIN_EXE_nsbsim");
    let flipped = dir.path().join("bin.mcap");
    for (k, (bytes, what)) in binary_cases.iter().enumerate() {
        std::fs::write(&flipped, bytes).unwrap();
        let out_log = dir.path().join(format!("bin-recovered-{k}.mcap"));
        let report_dir = dir.path().join(format!("report-{k}"));
        let f = flipped.to_str().unwrap();
        let mut commands = vec![
            vec!["check", f],
            vec!["recover", f, out_log.to_str().unwrap()],
        ];
        if k < 3 {
            commands.push(vec!["report", f, "-o", report_dir.to_str().unwrap()]);
        }
        for args in commands {
            let out = std::process::Command::new(bin)
                .args(&args)
                .output()
                .unwrap();
            let code = out.status.code();
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert!(
                matches!(code, Some(0..=2)) && !stderr.contains("panicked"),
                "{what}: nsbsim {args:?} ended with {:?}: {stderr}",
                out.status
            );
        }
    }
}
