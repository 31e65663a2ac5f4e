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
        "bed54eb28f562bdb7f193f6ba487deffbc2e603b7176f33ab92e2df32654ae40",
    ),
    (
        "paper-formation-disturbed",
        3.0,
        "49094bff395192b09f45bf4638538081a3a93b43154b850c40d85b84faa454ad",
    ),
    (
        "paper-obstacles",
        3.0,
        "8a7d85467b7a19d135e27829aa02872f95575f0b69c9d0ca2255b66a5e6e25bb",
    ),
    (
        "paper-obstacles",
        50.0,
        "f69deb944674939836952abb60ffd2f3d2ddf31270906d3fe5461025b60284b4",
    ),
    (
        "paper-obstacles-uncertain",
        3.0,
        "1a750d5d018bd052d03de437c002ce2c36d7e9bf62fec0b0cfcd878fe0250911",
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
