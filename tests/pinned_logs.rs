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
        "a56759080f82231a35f8549c7666d91d622bba998c8b1d7194d48ba2a0363a38",
    ),
    (
        "paper-formation-disturbed",
        3.0,
        "0a8b4645862dc6bcfec11ec16aac6a03064b1963287b5a1963be58beaa06e5fd",
    ),
    (
        "paper-obstacles",
        3.0,
        "53f7760b7b2425a128646a8079a68d63bc954659c799eb90faafb2c1ad1c8f5b",
    ),
    (
        "paper-obstacles",
        50.0,
        "df22ed87e6aaa9c188d831f8bce11d8e3328192ce20d5e0e5ce4b66d47ca0d89",
    ),
    (
        "paper-obstacles-uncertain",
        3.0,
        "ecc680d4ed2591993e86cd175c7eaa0ad781cfa7e1df69eadd8af7c2334663a3",
    ),
    // Moving obstacles: the first circle crosses the line at about 20 s.
    (
        "crossing",
        22.0,
        "8c790a0ed90f374f037804aa2132260162e2a6bc2ff8d7678106f7da8bf5ac31",
    ),
    // The swarms run their per-agent work on rayon's threads (≥ 512 agents).
    (
        "swarm-1k",
        1.0,
        "5794a93371f9379f91e0dcd9e1de19ccf2bb51f7a06637368349dcf3a11db10b",
    ),
    (
        "swarm-10k",
        0.2,
        "6267b3fac4ba884db7f417d33e3c9477c13ef8e3944d9cc5d58a467d0a5d5b07",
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
