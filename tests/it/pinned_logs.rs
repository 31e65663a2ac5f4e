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
        "972769ff098eee1d1f464d71f74431a0a8000bcd8226f822be372fbe80abc0a0",
    ),
    (
        "paper-formation-disturbed",
        3.0,
        "a64f8e16c6ce132ac3ffb65a4c820e23f19e16422e257f6872575919cd0449cc",
    ),
    (
        "paper-obstacles",
        3.0,
        "ae40b8c30de5319e299fef06d379286496011b0f1dd96ded42ba7867f6a364ed",
    ),
    (
        "paper-obstacles",
        50.0,
        "6ec14f21e7eb39d7da21bdf9136b47bcacabb451a63510cfcf92cb570bf5b10d",
    ),
    (
        "paper-obstacles-uncertain",
        3.0,
        "a2c47eee94d6170c32bf0d1181fdef23854320d57e454629e5000287b100227a",
    ),
    // Moving obstacles: the first circle crosses the line at about 20 s.
    (
        "crossing",
        22.0,
        "5aa66f358c09bab345c3fdeaa555356059151f69b4a60376c31e485672e6d8f7",
    ),
    // The swarms run their per-agent work on rayon's threads (≥ 512 agents), with separation.
    (
        "swarm-1k",
        1.0,
        "5a393a3458e042925bac612471bd46c246cfa87ed61a04b2ac0206abfd0b9167",
    ),
    (
        "swarm-10k",
        0.2,
        "7f834bdaf59950f5a2ef98607413ad14a7968fbeaf24ad2438e344dea4e2d818",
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
