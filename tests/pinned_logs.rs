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
        "0bae580589aac4534d06a274d9a0611cc267ca7917ac9df3960ca39ff1b129f9",
    ),
    (
        "paper-formation-disturbed",
        3.0,
        "d281c448096ed7e51abe5a429853427c614f2edc27ee0cbdcacbae6f1e1dbaca",
    ),
    (
        "paper-obstacles",
        3.0,
        "4beadd521c8adc1bdfd9c79e9f9053ddda3ac325c6d610748cc1a56ccec8475b",
    ),
    (
        "paper-obstacles",
        50.0,
        "53232ff1e0e30d7cd88c5976a920ee32d53ae5bfcd2f5cf3f4afbbd002eb2cb9",
    ),
    (
        "paper-obstacles-uncertain",
        3.0,
        "5bb3641ad67ceb647c0dc28bb86a76b81d1ce4fd5737cb0722c95f0604bf1e2a",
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
