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
        "a11ab5371ecd526dda612a3be9e48c1fd46e0a1009791f50cc949e8504ec67f9",
    ),
    (
        "paper-formation-disturbed",
        3.0,
        "5c1de47f2667d8d9aad740cdf26972b06082d36dde015cda79cc1d512e01b09d",
    ),
    (
        "paper-obstacles",
        3.0,
        "a8a64bab25ffddd5ca950aaf8127c607073e8654245485408ddd231f62b22e50",
    ),
    (
        "paper-obstacles",
        50.0,
        "a320dc5f0b702102fcb9ea69f4f4b5a710abdb5fe9e2f4ec11f053ae325121eb",
    ),
    (
        "paper-obstacles-uncertain",
        3.0,
        "8844e5b510c296164435836217fa983bfd572df2b6791908abb9d523e1c7f782",
    ),
    // Moving obstacles: the first circle crosses the line at about 20 s.
    (
        "crossing",
        22.0,
        "947f4e8df0db7acc1f663570cb8f911262076503d790764e434b376d82f9f0ed",
    ),
    // The swarms run their per-agent work on rayon's threads (≥ 512 agents), with separation.
    (
        "swarm-1k",
        1.0,
        "ebd2828d4efb30a13046b7e3d0353946c99d587bf16f3920ce39d70e69953722",
    ),
    (
        "swarm-10k",
        0.2,
        "038e60f54729f8678a369523a539a2a1ba3d68436ac495f413439104f1842323",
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
