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
        "56a8d6e6ff627e3079c2bd7a3c3e2c47938d2887dd5efc63ac3525eecf3c14b3",
    ),
    (
        "paper-formation-disturbed",
        3.0,
        "8194fe2118375aac0568853006ba9ae50ae5cc1d6fa62fbdf22b186ec6088581",
    ),
    (
        "paper-obstacles",
        3.0,
        "41d9565a535c05d29de1cb86211b24c8a5817b31c2931f516e713bf7c9476d1b",
    ),
    (
        "paper-obstacles",
        50.0,
        "18605a896a8c3e84daaa4e539607eff16b8cc021a9520bf9575b55ac64cdc7ea",
    ),
    (
        "paper-obstacles-uncertain",
        3.0,
        "a9840bb53eb5141ca3b69e8bb897e2ca6b8766f201e185b38bdba65a1d62c0cb",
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
