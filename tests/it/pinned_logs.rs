//! Behaviour pin: the SHA-256 of the messages of a short run of every shipped
//! world: each message's topic, log time and payload, in file order. Chunking,
//! compression, metadata (the nsbsim version) and attachments are left out, so
//! a version bump or a zstd upgrade moves no pin; what the run computed does.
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
        "f26b6e34f1b1b9e73d8b91456d6770b072b47e0bcecb0da6c3beca488de1b6c0",
    ),
    (
        "paper-formation-disturbed",
        3.0,
        "530c23a12c513e6be099e207dc05edfbb7ebf04a1be17bed231e2d200ba68f69",
    ),
    (
        "paper-obstacles",
        3.0,
        "57b53638462598a6fcff9fcd49b652615285729494f819ad4e072336ed46c969",
    ),
    (
        "paper-obstacles",
        50.0,
        "99d84e66717d395d2a177f004247782c87cfa106d325f4cb4b787a4c14345921",
    ),
    (
        "paper-obstacles-uncertain",
        3.0,
        "4cf7d50df4546e2a69f908c21e18486faca160b7787ebee122493d3cf8b29ebe",
    ),
    // Moving obstacles: the first circle crosses the line at about 20 s.
    (
        "crossing",
        22.0,
        "f3c389a04df2361a3a9d179f42b366832949dce201771dd5cd16e86c9ac8fdc0",
    ),
    // The swarms run their per-agent work on rayon's threads (≥ 512 agents), with separation.
    (
        "swarm-1k",
        1.0,
        "6e9419944f419f9ac66c1ed75ab99e0cf4ab87696ca2385bd0d0de26b39d6ee1",
    ),
    (
        "swarm-10k",
        0.2,
        "12d3073dd49bbb9db3c0de0fa9d2bb14bd71bcd222c5123dcb2f30f570e0ca88",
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
    messages_hash(&bytes)
}

/// SHA-256 over every message's topic, log time and payload, each framed by its length.
fn messages_hash(log: &[u8]) -> String {
    let mut hash = Sha256::new();
    for message in mcap::MessageStream::new(log).expect("an MCAP file") {
        let m = message.expect("a whole message");
        for part in [
            m.channel.topic.as_bytes(),
            &m.log_time.to_le_bytes(),
            &m.data,
        ] {
            hash.update((part.len() as u64).to_le_bytes());
            hash.update(part);
        }
    }
    format!("{:x}", hash.finalize())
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
