//! Behaviour pin: the SHA-256 of the log of a short run of every shipped world.
//!
//! A refactor must leave these unchanged. Update a hash only when behaviour
//! changes on purpose, and say so in the commit message.

use std::path::Path;

use nsbsim::run::{run, RunOptions};
use nsbsim::world::World;
use sha2::{Digest, Sha256};

/// World, simulated seconds, SHA-256 of the log. A few seconds exercise every
/// channel, the chunking and the summary; the 50 s run of paper-obstacles
/// also covers avoidance, which starts there after about 25 s.
const PINNED: &[(&str, f64, &str)] = &[
    (
        "paper-formation",
        3.0,
        "c74ac15af474d40dfc997a1f33120a89842eb7d516e09238156bf4d60036a774",
    ),
    (
        "paper-formation-disturbed",
        3.0,
        "3cdf50c4b7c144d19c7214e92cbe3e505e4ee0874c63560dfc89feb8aa6413ca",
    ),
    (
        "paper-obstacles",
        3.0,
        "11c82da02d646ef71c7e33c7e4751da75e048b29cb8ea8d4a9b1466ca8ef9932",
    ),
    (
        "paper-obstacles",
        50.0,
        "02d810da76c310b6cd593b32b49e181ee35f5ece7abe25ed5ee6cc82bd6068a5",
    ),
    (
        "paper-obstacles-uncertain",
        3.0,
        "ffe77a20220cac0d031a98df4b6ab2abee2f4373e12b4efd5f4173b71a932278",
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
    let opts = RunOptions {
        duration: Some(seconds),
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
