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
        "48d8e2e6b36b093707577b3fe30a9c27011ee71f77018f2b16a2aa7654c8d154",
    ),
    (
        "paper-formation-disturbed",
        3.0,
        "6c4e147077866b34182df4151dbf165773ecef5f17dd679ceb8b425b32efab82",
    ),
    (
        "paper-obstacles",
        3.0,
        "a84c55e9f6db0066e575ec7ae972ba7da149c3c27ff33ab615902919746f50ce",
    ),
    (
        "paper-obstacles",
        50.0,
        "4a5b5c6efd831f6fac03d4e00daf415f8e61624cc7b05da8502cd3512659e97f",
    ),
    (
        "paper-obstacles-uncertain",
        3.0,
        "71fa5428d3d793741d6d3c0b494d72d853f82440d0e13449f7c7c4a6e8fe99ce",
    ),
    // Moving obstacles: the first circle crosses the line at about 20 s.
    (
        "crossing",
        22.0,
        "477d5d098253c3c5874f46555f0cb65047e6b28cc6a5a976c1c7c3c2c8933340",
    ),
    // The swarms run their per-agent work on rayon's threads (≥ 512 agents), with separation.
    (
        "swarm-1k",
        1.0,
        "7cafc3f4a0dd5955d7a7331663b384d7b384dc6271dd6e1ec5cb0ff8006ce4bc",
    ),
    (
        "swarm-10k",
        0.2,
        "f6666489c2596bfe2cbfe6e471b05ebf3d3808a384e05a341ef61778bb3ca764",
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
