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
        "f96f9f2276151d394e1a65086657743a9147c2987fb44e266f7d2408763fd2ca",
    ),
    (
        "paper-formation-disturbed",
        3.0,
        "32f7c96262fd29e02e8e219e6ee0374b38d3c6a81637e15e046e433f481dafe9",
    ),
    (
        "paper-obstacles",
        3.0,
        "c7b4540b7812054b38a60a1ede674079c8cc5e623ce20e8da20b7f1a1b05335b",
    ),
    (
        "paper-obstacles",
        50.0,
        "4d34793f6738494e03a84023271f0ac132545a4fb4af2d889758d3dea4043d68",
    ),
    (
        "paper-obstacles-uncertain",
        3.0,
        "6594bddc12cf5de9605b0cd8bf21d292bc1785c5c6ba5dc70aaa0b2ce2625222",
    ),
    // Moving obstacles: the first circle crosses the line at about 20 s.
    (
        "crossing",
        22.0,
        "8fdeb42af9077d5c50f99cb3b6b1bb9c74e7706f05d85fc98ebadfae5f8b267d",
    ),
    // The swarms run their per-agent work on rayon's threads (≥ 512 agents).
    (
        "swarm-1k",
        1.0,
        "4dbbe35c7fc814b883056263c4765dc69cdf3837b4f89719980a37086bafb321",
    ),
    (
        "swarm-10k",
        0.2,
        "a4639383d22f352c528f86b4c21b6eaa18efa4bcf4778c3669d62ce24350d029",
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
