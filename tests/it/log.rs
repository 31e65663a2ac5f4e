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

/// One `/controller` message as a viewer decodes it: `t` and each agent's message.
type ViewedTick = (f64, Vec<prost_reflect::DynamicMessage>);

/// Every `/controller` message of a log decoded as a generic viewer does:
/// with `prost-reflect` from the schema the file itself carries. Returns the
/// channel's metadata, the schema's name and, per message, `t` and the agents.
fn controller_as_a_viewer(bytes: &[u8]) -> (BTreeMap<String, String>, String, Vec<ViewedTick>) {
    use prost_reflect::{DescriptorPool, DynamicMessage};
    let mut out = Vec::new();
    let mut meta = None;
    for m in mcap::MessageStream::new(bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic != "/controller" {
            continue;
        }
        let schema = m.channel.schema.as_ref().unwrap();
        meta.get_or_insert((m.channel.metadata.clone(), schema.name.clone()));
        let desc = DescriptorPool::decode(&*schema.data)
            .unwrap()
            .get_message_by_name(&schema.name)
            .unwrap_or_else(|| panic!("the schema names {}", schema.name));
        let msg = DynamicMessage::decode(desc, &*m.data).unwrap();
        assert_eq!(msg.unknown_fields().count(), 0);
        let t = msg.get_field_by_name("t").unwrap().as_f64().unwrap();
        assert_eq!(nsbsim::log::nanos(t), m.log_time);
        let agents = msg.get_field_by_name("agents").unwrap();
        let agents = agents.as_list().unwrap();
        out.push((
            t,
            agents
                .iter()
                .map(|a| a.as_message().unwrap().clone())
                .collect(),
        ));
    }
    let (meta, name) = meta.expect("a /controller channel");
    (meta, name, out)
}

/// A field path `group.field` or `field` of one agent's `/controller` message.
fn viewer_value(agent: &prost_reflect::DynamicMessage, name: &str) -> f64 {
    let mut msg = agent.clone();
    let mut parts: Vec<&str> = name.split('.').collect();
    let last = parts.pop().unwrap();
    for p in parts {
        msg = msg
            .get_field_by_name(p)
            .unwrap()
            .as_message()
            .unwrap()
            .clone();
    }
    assert!(
        msg.has_field_by_name(last),
        "{name} is written, zero or not"
    );
    f64::from(msg.get_field_by_name(last).unwrap().as_f32().unwrap())
}

#[test]
fn controller_carries_the_nsb_laws_own_values_under_the_files_own_schema() {
    use nsbsim::run::Recorder;
    use nsbsim::sim::Simulation;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("nsb.mcap");
    let world = load("paper-obstacles")
        .with_overrides(&nsbsim::world::Overrides {
            duration: Some(0.5),
            ..Default::default()
        })
        .unwrap();
    let mut sim = Simulation::new(world);
    let mut rec = Recorder::create(&sim, &path, "test").unwrap();
    // The sim's own values as it computed them (f64), tick by tick.
    let mut own: Vec<Vec<[f64; 3]>> = Vec::new();
    while !sim.finished() {
        let tick = sim.step().unwrap();
        own.push(
            (0..tick.agents.len())
                .map(|i| {
                    let v = |n| tick.value(i, n).unwrap();
                    [v("sigma.x"), v("theta.mass"), v("q_tilde.y")]
                })
                .collect(),
        );
        rec.observe(&tick).unwrap();
    }
    let summary = rec.finish(&sim, None).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let (meta, schema, messages) = controller_as_a_viewer(&bytes);
    assert_eq!(schema, "nsbsim.controller.nftsm.Controller");
    assert_eq!(meta["law"], "nftsm");
    assert!(
        meta["names"].starts_with("q_r.x,q_r.y,q_tilde.x"),
        "{meta:?}"
    );
    // Every tick is logged at dt = 5 ms, five agents each.
    assert_eq!(messages.len(), own.len());
    let mut nonzero = 0;
    for ((t, agents), own) in messages.iter().zip(&own) {
        assert_eq!(agents.len(), 5, "t = {t}");
        for (a, o) in agents.iter().zip(own) {
            for (name, v) in ["sigma.x", "theta.mass", "q_tilde.y"].iter().zip(o) {
                // The log's f32 is the nearest to the sim's f64.
                assert_eq!(viewer_value(a, name), f64::from(*v as f32), "{name} at {t}");
            }
            nonzero += (o[0] != 0.0) as usize;
        }
    }
    assert!(nonzero > 100, "σ moves: {nonzero} non-zero values");
    // nsbsim's own reader, by name, reads the same.
    let data = nsbsim::log::read_log(&path).unwrap();
    let c = data.controller.as_ref().unwrap();
    assert_eq!(c.law, "nftsm");
    assert_eq!(c.ticks.len(), own.len());
    let k = own.len() - 1;
    assert_eq!(
        c.value(k, 3, "sigma.x"),
        Some(f64::from(own[k][3][0] as f32))
    );
    assert_eq!(c.value(k, 3, "no.such"), None);
    // The summary: each value at the last live tick, in f64, by its names.
    assert_eq!(summary.controller_values, c.names);
    let s = &summary.agents[3];
    assert_eq!(
        s.final_value(&summary.controller_values, "sigma.x"),
        Some(own[k][3][0])
    );
    assert_eq!(data.summary.as_ref(), Some(&summary));
}

/// A user's law with a value and a group, logging what a test can predict.
struct Logs;

impl nsbsim::sim::FormationController for Logs {
    fn name(&self) -> &str {
        "My Law 2"
    }

    fn logged_names(&self) -> &[&'static str] {
        &["gain", "pull.x", "pull.y", "k"]
    }

    fn compute(
        &mut self,
        input: &nsbsim::sim::ControlInput,
        out: &mut [nsbsim::sim::ControlOutput],
        logged: &mut [f64],
    ) {
        for (i, o) in out.iter_mut().enumerate() {
            let pull = input.formation.desired[i] - input.q[i];
            o.force = 0.5 * pull;
            let k = (input.t / input.dt).round();
            logged[4 * i..4 * i + 4].copy_from_slice(&[0.5, pull.x, pull.y, k]);
        }
    }
}

#[test]
fn a_users_laws_values_land_in_controller_like_any_other() {
    use nsbsim::run::{run_simulation, RunOptions};
    let dir = tempfile::tempdir().unwrap();
    let world = load("paper-formation")
        .with_overrides(&nsbsim::world::Overrides {
            duration: Some(0.1),
            ..Default::default()
        })
        .unwrap();
    let opts = RunOptions {
        output: dir.path().join("mine.mcap"),
        ..RunOptions::default()
    };
    let sim = nsbsim::sim::Simulation::with_controller(world, Box::new(Logs));
    let outcome = run_simulation(sim, &opts).unwrap();
    let bytes = std::fs::read(&opts.output).unwrap();
    let (meta, schema, messages) = controller_as_a_viewer(&bytes);
    assert_eq!(schema, "nsbsim.controller.my_law_2.Controller");
    assert_eq!(
        (meta["law"].as_str(), meta["names"].as_str()),
        ("My Law 2", "gain,pull.x,pull.y,k")
    );
    assert_eq!(messages.len(), 20, "0.1 s at 5 ms");
    let data = nsbsim::log::read_log(&opts.output).unwrap();
    for (k, ((t, agents), logged)) in messages.iter().zip(&data.agents).enumerate() {
        assert_eq!(*t, logged.t);
        for (a, l) in agents.iter().zip(&logged.agents) {
            assert_eq!(viewer_value(a, "gain"), 0.5);
            assert_eq!(viewer_value(a, "k"), k as f64, "the tick's index");
            // pull = P_i − q_i, as /agents has both (each rounded to f32).
            let want = l.desired()[0] - l.q()[0];
            assert!((viewer_value(a, "pull.x") - want).abs() < 1e-5, "{want}");
        }
    }
    let s = &outcome.summary;
    assert_eq!(s.controller_values, ["gain", "pull.x", "pull.y", "k"]);
    assert_eq!(s.agents[0].final_values[3], 19.0, "the last tick");
    assert_eq!(
        s.agents[0].inner_settled_since, None,
        "no q_tilde: no inner loop"
    );
}

#[test]
fn a_law_that_logs_nothing_writes_no_controller_channel() {
    struct Quiet;
    impl nsbsim::sim::FormationController for Quiet {
        fn name(&self) -> &str {
            "quiet"
        }
        fn compute(
            &mut self,
            _: &nsbsim::sim::ControlInput,
            _: &mut [nsbsim::sim::ControlOutput],
            _: &mut [f64],
        ) {
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let opts = nsbsim::run::RunOptions {
        output: dir.path().join("quiet.mcap"),
        ..Default::default()
    };
    let world = load("paper-formation")
        .with_overrides(&nsbsim::world::Overrides {
            duration: Some(0.05),
            ..Default::default()
        })
        .unwrap();
    let sim = nsbsim::sim::Simulation::with_controller(world, Box::new(Quiet));
    nsbsim::run::run_simulation(sim, &opts).unwrap();
    let bytes = std::fs::read(&opts.output).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert!(summary.channels.values().all(|c| c.topic != "/controller"));
    let data = nsbsim::log::read_log(&opts.output).unwrap();
    assert!(data.controller.is_none());
    assert!(data.summary.unwrap().controller_values.is_empty());
}
