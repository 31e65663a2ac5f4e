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
        "edb829d2319fc96d8a6ea0737cd1bd7b1dfe280b698423388dd5ff3dc6fe8345",
    ),
    (
        "paper-formation-disturbed",
        3.0,
        "b69bcf6311583594e3bb0e48b6848dcd5b7d316304492063d64a373c14de00ed",
    ),
    (
        "paper-obstacles",
        3.0,
        "ad9c92c4e19f37003db30b037e7f70735de0b6dfa76f8dbb4951424ed8974d5b",
    ),
    (
        "paper-obstacles",
        50.0,
        "0238cba551a6312d79fffdb4650329d792ef172c0bc8c66345e61006b0b9f234",
    ),
    (
        "paper-obstacles-uncertain",
        3.0,
        "81641fb478f86cbd568b7f2551622e859218d10920cbbad4600f0b2ea8f8c881",
    ),
    // Moving obstacles: the first circle crosses the line at about 20 s.
    (
        "crossing",
        22.0,
        "845a5c8930b6efdb7074be8c30e4f40601b2f8aae220061636d7707c0e19fc10",
    ),
    // The swarms run their per-agent work on rayon's threads (≥ 512 agents), with separation.
    (
        "swarm-1k",
        1.0,
        "99247f5532e21e242d581058a967ecf903ec8e4864cb3c901b977a5932a3a800",
    ),
    (
        "swarm-10k",
        0.2,
        "3d18b50a5c34db901018efc7a10058af1baf76d4add481cd808a8edc6f4d9b7b",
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
