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
        "96d911f417228b8d00b74954594bf26fc4415365a424fddd248fef70b43c0f46",
    ),
    (
        "paper-formation-disturbed",
        3.0,
        "b253849089b8bbca7d4f5624f7d3a83c2d14f4bc2cf1a2f3ff5534427ee36c5e",
    ),
    (
        "paper-obstacles",
        3.0,
        "a5ae14c1ea44ce8830a384b48b93984430bcf3018370cb039e782e7f62357175",
    ),
    (
        "paper-obstacles",
        50.0,
        "2d509332257d94984f60d72798861026d33802f170606bac9a2c43a796c2f8b6",
    ),
    (
        "paper-obstacles-uncertain",
        3.0,
        "84e28aa3db1b427f9b968b1e8c49fb8251d27b891d92246d1fa415b0c6db443f",
    ),
    // The swarms run their per-agent work on rayon's threads (≥ 512 agents).
    (
        "swarm-1k",
        1.0,
        "bdd4cf453a4eea08df45ca1186676f3ed6631cb6eed1754a4f85188e860d5ee4",
    ),
    (
        "swarm-10k",
        0.2,
        "00000899753022f409155428971300ebb54209a60bf59433c770cc0960b87b74",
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
