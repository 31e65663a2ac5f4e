//! Round trips through the MCAP file: what a run writes reads back with the
//! `mcap` crate and decodes with Foxglove's own schema types.

use std::collections::BTreeMap;

use crate::common::*;
use foxglove::messages::{Log, SceneUpdate};
use foxglove::Decode;

#[test]
fn the_log_explains_itself() {
    let dir = tempfile::tempdir().unwrap();
    let world = load("paper-obstacles");
    let source = world.source().to_string();
    let (outcome, data) = run_and_read(world, None, Some(2.0), dir.path());
    assert_eq!(data.world_text.as_deref(), Some(source.as_str()));
    // The resolved world holds the command-line override of the duration.
    let resolved =
        nsbsim::world::World::parse(data.resolved_text.as_deref().unwrap(), "resolved").unwrap();
    assert_eq!(resolved.duration(), 2.0);
    assert_eq!(data.metadata["controller"], "nftsm");
    assert_eq!(data.metadata["seed"], "0");
    assert_eq!(data.metadata["version"], env!("CARGO_PKG_VERSION"));
    let summary = data.summary.expect("the summary record");
    assert_eq!(summary, outcome.summary);
    assert_eq!(data.metrics.len(), data.agents.len());
}

#[test]
fn channels_use_their_declared_encodings_and_log_time_is_simulated_time() {
    let dir = tempfile::tempdir().unwrap();
    let (_, _) = run_and_read(load("paper-obstacles"), None, Some(1.0), dir.path());
    let bytes = std::fs::read(dir.path().join("paper-obstacles-default.mcap")).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a summary section");
    let channels: BTreeMap<String, (String, String, String)> = summary
        .channels
        .values()
        .map(|c| {
            let s = c.schema.as_ref().unwrap();
            (
                c.topic.clone(),
                (
                    c.message_encoding.clone(),
                    s.name.clone(),
                    s.encoding.clone(),
                ),
            )
        })
        .collect();
    for (topic, schema) in [
        ("/agents", "nsbsim.Agents"),
        ("/metrics", "nsbsim.Metrics"),
        ("/summary", "nsbsim.Summary"),
    ] {
        assert_eq!(
            channels[topic],
            ("protobuf".into(), schema.into(), "protobuf".into())
        );
    }
    let mut times = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == "/agents" {
            let msg = <nsbsim::log::proto::Agents as prost::Message>::decode(&*m.data).unwrap();
            assert_eq!(m.log_time, (msg.t * 1e9).round() as u64);
            times.push(m.log_time);
        }
    }
    assert_eq!(times.len(), 200);
    assert!(
        times.windows(2).all(|w| w[1] - w[0] == 5_000_000),
        "every 5 ms tick"
    );
    // Chunks are zstd-compressed and close at least every simulated second.
    let chunks = &summary.chunk_indexes;
    assert!(chunks.iter().all(|c| c.compression == "zstd"));
    assert!(chunks.len() >= 2, "{} chunks", chunks.len());
}

#[test]
fn scene_messages_decode_as_foxglove_scene_updates_matching_the_agents() {
    let dir = tempfile::tempdir().unwrap();
    let world = load("paper-obstacles");
    let n_obstacles = world.obstacles().len();
    let (_, data) = run_and_read(world, None, Some(3.0), dir.path());
    assert!(!data.scene.is_empty());
    let by_time: BTreeMap<u64, &nsbsim::log::AgentsMsg> = data
        .agents
        .iter()
        .map(|m| ((m.t * 1e9).round() as u64, m))
        .collect();
    let mut obstacles_seen = std::collections::BTreeSet::new();
    // One update is one message per entity type, all at one log time.
    let mut updates: BTreeMap<u64, Vec<foxglove::messages::SceneEntity>> = BTreeMap::new();
    for raw in &data.scene {
        let update = SceneUpdate::decode(raw.data.as_slice()).expect("a foxglove.SceneUpdate");
        updates
            .entry(raw.log_time)
            .or_default()
            .extend(update.entities);
    }
    assert_eq!(updates.len(), 61, "3 s at 20 Hz");
    for (log_time, entities) in &updates {
        let agents = by_time[log_time];
        for e in entities {
            assert_eq!(e.frame_id, "world");
            if let Some(rest) = e.id.strip_prefix("obstacle/") {
                assert!(e.lifetime.is_none(), "static entities never expire");
                if let Some(j) = rest.strip_suffix("/rings") {
                    // Two rings per point obstacle: safe_distance and activation_distance.
                    assert_eq!(e.lines.len(), 2);
                    assert!(obstacles_seen.contains(&j.parse::<usize>().unwrap()));
                } else {
                    obstacles_seen.insert(rest.parse::<usize>().unwrap());
                    assert!(e.lines.is_empty(), "the rings are an entity of their own");
                }
            }
            if let Some(i) =
                e.id.strip_prefix("agent/")
                    .and_then(|s| s.parse::<usize>().ok())
            {
                let disc = &e.cylinders[0];
                let p = disc.pose.as_ref().unwrap().position.as_ref().unwrap();
                // /agents logs the same position as the nearest f32.
                let q = agents.agents[i].q();
                let f = |x: f64| f64::from(x as f32);
                assert!(
                    f(p.x) == q[0] && f(p.y) == q[1] && (p.x - q[0]).abs() < 1e-5,
                    "agent {i} at {:?} vs {q:?}",
                    (p.x, p.y)
                );
                assert!(
                    (disc.size.as_ref().unwrap().x - 1.0).abs() < 1e-12,
                    "a disc of the agent's diameter"
                );
            }
        }
        let agent_entities = entities
            .iter()
            .filter(|e| e.id.starts_with("agent/") && !e.id.contains("trail"))
            .count();
        assert_eq!(agent_entities, 5);
    }
    assert_eq!(obstacles_seen.len(), n_obstacles, "every obstacle sent");
    // Statics go out once, one message per entity type: obstacles, rings,
    // agents, trails, ghosts.
    let mut all = updates.values();
    let (first, second) = (all.next().unwrap(), all.next().unwrap());
    assert!(first.iter().any(|e| e.id.starts_with("obstacle/")));
    assert!(!second.iter().any(|e| e.id.starts_with("obstacle/")));
    let at_first = data
        .scene
        .iter()
        .filter(|m| m.log_time == data.scene[0].log_time);
    assert_eq!(at_first.count(), 5);
    assert_eq!(
        data.scene.len(),
        5 + 3 * (updates.len() - 1),
        "agents, trails, ghosts after the first"
    );
}

#[test]
fn events_decode_as_foxglove_logs_and_the_run_end_is_logged() {
    let dir = tempfile::tempdir().unwrap();
    let (_, data) = run_and_read(load("paper-obstacles"), None, None, dir.path());
    let events: Vec<Log> = data
        .events
        .iter()
        .map(|r| Log::decode(r.data.as_slice()).unwrap())
        .collect();
    assert!(events
        .iter()
        .any(|e| e.name == "nsbsim.avoidance" && e.message.contains("avoidance active")));
    assert!(events
        .iter()
        .any(|e| e.name == "nsbsim.avoidance" && e.message.contains("avoidance inactive")));
    let last = events.last().unwrap();
    assert_eq!(last.name, "nsbsim.run");
    assert!(last.message.contains("completed"));
}

#[test]
fn decimated_logging_keeps_every_ticks_extremes() {
    // The same run logged every tick and at 10 Hz: the 10 Hz log has a tenth of
    // the /agents messages (+ the final tick), yet its window fields and its
    // summary hold the extremes of every tick.
    let dir = tempfile::tempdir().unwrap();
    let full_world = load("paper-obstacles");
    let sparse_world = super::common::with_set(
        &full_world,
        &[
            ("simulation.log_rate", 10.0.into()),
            ("name", "paper-obstacles-10hz".into()),
        ],
    );
    let (full_outcome, full) = run_and_read(full_world, None, None, dir.path());
    let (_, sparse) = run_and_read(sparse_world, None, None, dir.path());
    assert_eq!(full.agents.len(), 18_000);
    assert_eq!(sparse.agents.len(), 900 + 1, "every 20th tick and the last");
    let every_tick_min = full
        .metrics
        .iter()
        .filter_map(|m| m.min_clearance)
        .fold(f64::INFINITY, f64::min);
    let sampled_min = sparse
        .metrics
        .iter()
        .filter_map(|m| m.min_clearance)
        .fold(f64::INFINITY, f64::min);
    let window_min = sparse
        .metrics
        .iter()
        .filter_map(|m| m.window_min_clearance)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(window_min, every_tick_min);
    assert!(sampled_min >= every_tick_min);
    let every_tick_force = full.metrics.iter().map(|m| m.max_force).fold(0.0, f64::max);
    let window_force = sparse
        .metrics
        .iter()
        .map(|m| m.window_max_force)
        .fold(0.0, f64::max);
    assert_eq!(window_force, every_tick_force);
    // The summaries agree agent by agent (they are computed over every tick either way).
    let sparse_summary = sparse.summary.unwrap();
    assert_eq!(sparse_summary.agents, full_outcome.summary.agents);
    let peak = full_outcome
        .summary
        .agents
        .iter()
        .filter_map(|a| a.peak_force)
        .map(|e| e.value)
        .fold(0.0, f64::max);
    assert_eq!(peak, every_tick_force);
}

/// Agents and obstacles are labelled in small worlds only (`scene::LABEL_LIMIT` = 100).
#[test]
fn labels_are_drawn_up_to_a_hundred_agents() {
    let dir = tempfile::tempdir().unwrap();
    let texts = |rows: usize, dir: &std::path::Path| {
        let text = format!(
            "name = \"labels\"\n[simulation]\nduration = 0.05\n\
             [formation]\nvelocity = [1.0, 0.0]\nshape = {{kind = \"grid\", spacing = 3.0}}\n\
             [[agent_groups]]\ngrid = {{rows = {rows}, cols = 10, spacing = 3.0, origin = [0.0, 0.0]}}\n\
             [[obstacles]]\nshape = \"point\"\nat = [100.0, 100.0]\n"
        );
        let world =
            nsbsim::world::World::parse(&text, "labels.toml").unwrap_or_else(|e| panic!("{e}"));
        let (_, data) = run_and_read(world, None, None, dir);
        let mut labels = Vec::new();
        for m in &data.scene {
            let u = SceneUpdate::decode(&*m.data).unwrap();
            labels.extend(
                u.entities
                    .iter()
                    .flat_map(|e| e.texts.iter().map(|t| t.text.clone())),
            );
        }
        labels
    };
    let small = texts(10, dir.path());
    assert!(small.contains(&"agent 99".to_string()), "{small:?}");
    assert!(small.contains(&"obstacle 0".to_string()));
    let large = texts(11, dir.path());
    assert!(large.iter().all(|l| l.starts_with("obstacle")), "{large:?}");
    assert!(large.contains(&"obstacle 0".to_string()));
}
