//! Behaviour pin: the SHA-256 of the log of a short run of every shipped world.
//!
//! A refactor must leave these unchanged. Update a hash only when behaviour
//! changes on purpose, and say so in the commit message.

use std::path::Path;

use nsbsim::run::{run, RunOptions};
use nsbsim::world::{Overrides, World};
use sha2::{Digest, Sha256};

/// World, simulated seconds, SHA-256 of the log. A few seconds exercise every
/// channel, the chunking and the summary; the 50 s run of paper-obstacles
/// also covers avoidance, which starts there after about 25 s.
const PINNED: &[(&str, f64, &str)] = &[
    (
        "paper-formation",
        3.0,
        "0b7c43280eeb2968ae748f13c3a3ba8f884f41d707591ad9927cf724aa181a8d",
    ),
    (
        "paper-formation-disturbed",
        3.0,
        "4da7b7dceb82094deb8ee5b3c923e1028d4d738e744dab0cc38916d0a272e7df",
    ),
    (
        "paper-obstacles",
        3.0,
        "e5a4b384442c14ffa6f9d045b30a0f42062ff704477bdd8d55c3dc83b8375668",
    ),
    (
        "paper-obstacles",
        50.0,
        "21db73ca7518069e68a397110e0e078b28e1ed4cc8e7e614cec713a7e94a7014",
    ),
    (
        "paper-obstacles-uncertain",
        3.0,
        "0fd0bad6af8d82ee4176616616d4917bf85cb8d7d7193df5f3ae0b3a9180e2c6",
    ),
];

fn log_hash(world: &str, seconds: f64, dir: &Path) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("worlds")
        .join(format!("{world}.toml"));
    // Named by its path inside the repository: the log records the world's file
    // name, and the hash must not depend on where the repository is checked out.
    let text = std::fs::read_to_string(&path).expect("the world reads");
    let world =
        World::parse(&text, &format!("worlds/{world}.toml")).unwrap_or_else(|e| panic!("{e}"));
    let output = dir.join("pinned.mcap");
    let world = world
        .with_overrides(&Overrides {
            duration: Some(seconds),
            ..Overrides::default()
        })
        .expect("a valid duration");
    let opts = RunOptions {
        output: output.clone(),
        command_line: "nsbsim run (pinned)".into(),
        ..RunOptions::default()
    };
    run(world, &opts).expect("the log is written");
    let bytes = std::fs::read(&output).expect("the log reads");
    format!("{:x}", Sha256::digest(&bytes))
}

#[test]
fn short_runs_of_every_shipped_world_write_the_pinned_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let mut wrong = Vec::new();
    for &(world, seconds, pinned) in PINNED {
        let got = log_hash(world, seconds, dir.path());
        if got != pinned {
            wrong.push(format!(
                "(\"{world}\", {seconds:?}, \"{got}\"), // was {pinned}"
            ));
        }
    }
    assert!(wrong.is_empty(), "logs changed:\n{}", wrong.join("\n"));
}
