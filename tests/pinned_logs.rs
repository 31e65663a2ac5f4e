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
        "f679ec98c66420c1026976712aa808637574d9da7bfdf4e25e1517dc6ffada7a",
    ),
    (
        "paper-formation-disturbed",
        3.0,
        "425da17efe7099defc138fe536a85eb36fbbc1e41696244340f56da90c29fdfc",
    ),
    (
        "paper-obstacles",
        3.0,
        "30c84d29e1ee94a23a26cd6f759c55e4ff7ce47a832516ed2a4b1be046ab58ec",
    ),
    (
        "paper-obstacles",
        50.0,
        "351e0728c2af7bff855d5d02a07575af4bd4248c0cbdbbacfcb877de74ce9164",
    ),
    (
        "paper-obstacles-uncertain",
        3.0,
        "de71f60165dae05aad9b2a7cfdc133ef2f50cb46f36850f99cd9e8b74dee7ac7",
    ),
    // Moving obstacles: the first circle crosses the line at about 20 s.
    (
        "crossing",
        22.0,
        "705de6f526402360dab3038312c27843c9f28a63cf71e03552e4496803022759",
    ),
    // The swarms run their per-agent work on rayon's threads (≥ 512 agents), with separation.
    (
        "swarm-1k",
        1.0,
        "43bcba52a35849d22512eb0779ec3a204d1ba90d60cba5e83004f5c04547be07",
    ),
    (
        "swarm-10k",
        0.2,
        "93c3b4d078e4f762d68aae53afbf47971dd7afc7a9b3c54e08384f25b2e969e1",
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
