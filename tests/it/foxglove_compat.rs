//! The log as a generic viewer (Foxglove) sees it: every message of every
//! channel decoded with the protobuf descriptors the file itself carries (not
//! with nsbsim's Rust types), the nsbsim schemas checked against `proto/nsbsim.proto`,
//! every path of the shipped Foxglove layout checked against the schemas, and
//! the log's end.

use std::collections::BTreeMap;

use crate::common::*;
use prost_reflect::{DescriptorPool, DynamicMessage, Kind, MessageDescriptor, ReflectMessage};

/// `proto/nsbsim.proto`, read as text: message → [(rule, type, field, number)].
/// Read here independently of `build.rs`, so a log whose descriptors do not
/// say what the file says fails.
fn proto_file_schema() -> BTreeMap<String, Vec<(String, String, String, u32)>> {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/proto/nsbsim.proto"))
        .unwrap();
    let mut out = BTreeMap::new();
    let mut current: Option<String> = None;
    for line in text.lines().map(|l| l.split("//").next().unwrap().trim()) {
        if let Some(name) = line.strip_prefix("message ") {
            current = Some(name.trim_end_matches(" {").to_string());
            out.insert(current.clone().unwrap(), Vec::new());
        } else if line == "}" {
            current = None;
        } else if let Some(m) = current.as_ref().filter(|_| !line.is_empty()) {
            if line.starts_with("reserved ") {
                continue;
            }
            let words: Vec<&str> = line.trim_end_matches(';').split_whitespace().collect();
            let (rule, rest) = match words[0] {
                "optional" | "repeated" => (words[0], &words[1..]),
                _ => ("", &words[..]),
            };
            assert_eq!(rest[2], "=", "nsbsim.proto line {line:?}");
            out.get_mut(m).unwrap().push((
                rule.to_string(),
                rest[0].to_string(),
                rest[1].to_string(),
                rest[3].parse().unwrap(),
            ));
        }
    }
    out
}

fn kind_name(k: &Kind) -> String {
    match k {
        Kind::Double => "double".into(),
        Kind::Float => "float".into(),
        Kind::Uint32 => "uint32".into(),
        Kind::Uint64 => "uint64".into(),
        Kind::Int32 => "int32".into(),
        Kind::Int64 => "int64".into(),
        Kind::Bool => "bool".into(),
        Kind::String => "string".into(),
        Kind::Bytes => "bytes".into(),
        Kind::Message(m) => m.name().into(),
        Kind::Enum(e) => e.name().into(),
        other => format!("{other:?}"),
    }
}

/// The fields of a message as nsbsim.proto writes them.
fn described(m: &MessageDescriptor) -> Vec<(String, String, String, u32)> {
    m.fields()
        .map(|f| {
            let rule = if f.is_list() {
                "repeated"
            } else if f.field_descriptor_proto().proto3_optional() {
                "optional"
            } else {
                ""
            };
            (
                rule.to_string(),
                kind_name(&f.kind()),
                f.name().to_string(),
                f.number(),
            )
        })
        .collect()
}

struct Decoded {
    /// topic → (schema name, every message decoded, log time).
    channels: BTreeMap<String, (String, Vec<(u64, DynamicMessage)>)>,
    /// (topic, log time) in file order.
    order: Vec<(String, u64)>,
}

/// Decodes every message of every channel the way a generic viewer does.
fn decode_as_a_viewer(bytes: &[u8]) -> Decoded {
    let mut channels: BTreeMap<String, (String, Vec<(u64, DynamicMessage)>)> = BTreeMap::new();
    let mut order = Vec::new();
    let mut pools: BTreeMap<u16, MessageDescriptor> = BTreeMap::new();
    for m in mcap::MessageStream::new(bytes).unwrap() {
        let m = m.unwrap();
        let c = &m.channel;
        let schema = c.schema.as_ref().expect("every channel has a schema");
        assert_eq!(c.message_encoding, "protobuf", "{}", c.topic);
        assert_eq!(schema.encoding, "protobuf", "{}", c.topic);
        let desc = pools.entry(schema.id).or_insert_with(|| {
            DescriptorPool::decode(&*schema.data)
                .unwrap_or_else(|e| panic!("{}: the descriptor set decodes: {e}", c.topic))
                .get_message_by_name(&schema.name)
                .unwrap_or_else(|| panic!("{} names {} in its descriptors", c.topic, schema.name))
        });
        let msg = DynamicMessage::decode(desc.clone(), &*m.data)
            .unwrap_or_else(|e| panic!("a {} message at {} ns: {e}", c.topic, m.log_time));
        assert_eq!(
            msg.unknown_fields().count(),
            0,
            "{} at {} ns has fields its schema does not name",
            c.topic,
            m.log_time
        );
        // Nothing is lost: the viewer's message re-encodes to the same bytes.
        assert_eq!(
            prost::Message::encode_to_vec(&msg),
            &*m.data,
            "{} at {} ns",
            c.topic,
            m.log_time
        );
        order.push((c.topic.clone(), m.log_time));
        channels
            .entry(c.topic.clone())
            .or_insert_with(|| (schema.name.clone(), Vec::new()))
            .1
            .push((m.log_time, msg));
    }
    Decoded { channels, order }
}

fn run_world(name: &str, seconds: Option<f64>, dir: &std::path::Path) -> Vec<u8> {
    let world = load(name);
    let (_, _) = run_and_read(world, None, seconds, dir);
    std::fs::read(dir.join(format!("{name}-default.mcap"))).unwrap()
}

#[test]
fn every_message_of_every_channel_decodes_with_the_files_own_descriptors() {
    let dir = tempfile::tempdir().unwrap();
    let file = proto_file_schema();
    // With obstacles (clearances present) and without (absent).
    for (world, seconds) in [
        ("paper-obstacles", Some(20.0)),
        ("paper-formation", Some(5.0)),
    ] {
        let bytes = run_world(world, seconds, dir.path());
        let d = decode_as_a_viewer(&bytes);
        let topics: Vec<&str> = d.channels.keys().map(String::as_str).collect();
        // Sorted; fixed obstacles and their rings only where there are any,
        // and no moving obstacle in either world.
        let mut expected = vec![
            "/agents",
            "/controller",
            "/events",
            "/metrics",
            "/scene/agents",
        ];
        expected.push("/scene/formation");
        if world == "paper-obstacles" {
            expected.extend(["/scene/obstacles", "/scene/rings"]);
        }
        expected.extend(["/scene/trails", "/summary"]);
        assert_eq!(topics, expected, "{world}");
        for (topic, (schema, messages)) in &d.channels {
            assert!(!messages.is_empty(), "{world}: {topic}");
            if topic == "/controller" {
                controller_schema_is_the_laws_names(schema, &messages[0].1);
                continue;
            }
            let Some(name) = schema.strip_prefix("nsbsim.") else {
                assert!(schema.starts_with("foxglove."), "{topic}: {schema}");
                continue;
            };
            // The field set of the schema and of every message it references is
            // proto/nsbsim.proto's.
            let desc = messages[0].1.descriptor();
            let mut todo = vec![desc.clone()];
            let mut seen = std::collections::BTreeSet::new();
            while let Some(m) = todo.pop() {
                if !seen.insert(m.full_name().to_string()) {
                    continue;
                }
                assert_eq!(m.package_name(), "nsbsim");
                let documented = file
                    .get(m.name())
                    .unwrap_or_else(|| panic!("{name}: nsbsim.proto declares {}", m.name()));
                assert_eq!(&described(&m), documented, "{}", m.full_name());
                todo.extend(m.fields().filter_map(|f| match f.kind() {
                    Kind::Message(m) => Some(m),
                    _ => None,
                }));
            }
        }
        // Absent means absent: clearance is set exactly when the world has obstacles.
        let (_, agents) = &d.channels["/agents"];
        let last = &agents.last().unwrap().1;
        let list = last.get_field_by_name("agents").unwrap();
        let first = list.as_list().unwrap()[0].as_message().unwrap().clone();
        assert_eq!(
            first.has_field_by_name("clearance"),
            world == "paper-obstacles",
            "{world}"
        );
        assert_eq!(
            d.channels["/metrics"].1[0]
                .1
                .has_field_by_name("min_clearance"),
            world == "paper-obstacles"
        );
    }
}

/// `/controller`'s schema, built at run time: the NSB law's 14 names (spelled
/// here, not taken from nsbsim) as floats and nested groups, in their order.
fn controller_schema_is_the_laws_names(schema: &str, first: &DynamicMessage) {
    assert_eq!(schema, "nsbsim.controller.nftsm.Controller");
    let desc = first.descriptor();
    assert_eq!(desc.package_name(), "nsbsim.controller.nftsm");
    let fields: Vec<(String, String, u32)> = desc
        .fields()
        .map(|f| (f.name().into(), kind_name(&f.kind()), f.number()))
        .collect();
    assert_eq!(
        fields,
        [
            ("t".to_string(), "double".to_string(), 1),
            ("agents".into(), "Agent".into(), 2)
        ]
    );
    let Kind::Message(agent) = desc.get_field_by_name("agents").unwrap().kind() else {
        panic!("agents is a message")
    };
    let mut names = Vec::new();
    for (f, number) in agent.fields().zip(1..) {
        assert_eq!(f.number(), number, "numbered in the names' order");
        match f.kind() {
            Kind::Message(group) => {
                for (m, k) in group.fields().zip(1..) {
                    assert_eq!((kind_name(&m.kind()), m.number()), ("float".into(), k));
                    names.push(format!("{}.{}", f.name(), m.name()));
                }
            }
            k => {
                assert_eq!(kind_name(&k), "float");
                names.push(f.name().to_string());
            }
        }
    }
    let want = "q_r.x q_r.y q_tilde.x q_tilde.y v_r.x v_r.y a_r.x a_r.y sigma.x sigma.y \
                theta.mass theta.damping theta.bias_x theta.bias_y";
    assert_eq!(names, want.split_whitespace().collect::<Vec<_>>());
    // Every value is written, zeros too: each agent has all six groups.
    let agents = first.get_field_by_name("agents").unwrap();
    for a in agents.as_list().unwrap() {
        let a = a.as_message().unwrap();
        assert_eq!(a.fields().count(), 6, "{a:?}");
    }
}

#[test]
fn the_log_format_doc_links_the_proto_file_and_keeps_no_copy_of_it() {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/log-format.md"))
        .unwrap();
    assert!(
        doc.contains("](../proto/nsbsim.proto)"),
        "docs/log-format.md links the file"
    );
    // A copy would drift: the file is the one definition.
    assert!(
        !doc.contains("```proto"),
        "docs/log-format.md copies the schema"
    );
}

/// A Foxglove message path (`/agents.agents[2].q.x`) against the descriptors:
/// every step names a field, indices only on repeated fields, and the path
/// ends at a number or a bool (something a plot draws).
fn check_path(path: &str, schemas: &BTreeMap<String, MessageDescriptor>) -> Result<(), String> {
    let rest = path.strip_prefix('/').ok_or("not a topic path")?;
    let mut parts = rest.split('.');
    let topic = format!("/{}", parts.next().unwrap());
    let mut desc = schemas
        .get(&topic)
        .ok_or(format!("no topic {topic}"))?
        .clone();
    let mut kind = None;
    for part in parts {
        if let Some(Kind::Message(m)) = &kind {
            desc = m.clone();
        } else if kind.is_some() {
            return Err(format!("{part}: its parent is not a message"));
        }
        let (name, index) = match part.split_once('[') {
            Some((n, i)) => (n, Some(i.trim_end_matches(']'))),
            None => (part, None),
        };
        let f = desc
            .get_field_by_name(name)
            .ok_or(format!("{} has no field {name}", desc.full_name()))?;
        if index.is_some() != f.is_list() {
            return Err(format!("{name}: index on a non-list or list without index"));
        }
        if let Some(i) = index {
            i.parse::<usize>()
                .map_err(|e| format!("{name}[{i}]: {e}"))?;
        }
        kind = Some(f.kind());
    }
    match kind {
        Some(Kind::Message(_)) | Some(Kind::String) | Some(Kind::Bytes) | None => {
            Err("does not end at a number".into())
        }
        Some(_) => Ok(()),
    }
}

fn layout_paths(v: &serde_json::Value, out: &mut Vec<String>) {
    match v {
        serde_json::Value::Object(o) => {
            for (k, v) in o {
                match v {
                    serde_json::Value::String(s) if k == "value" && s.starts_with('/') => {
                        out.push(s.clone())
                    }
                    _ => layout_paths(v, out),
                }
            }
        }
        serde_json::Value::Array(a) => a.iter().for_each(|v| layout_paths(v, out)),
        _ => {}
    }
}

#[test]
fn every_path_of_the_shipped_layout_exists_in_the_logs_schema() {
    let dir = tempfile::tempdir().unwrap();
    let bytes = run_world("paper-obstacles", Some(1.0), dir.path());
    let d = decode_as_a_viewer(&bytes);
    let schemas: BTreeMap<String, MessageDescriptor> = d
        .channels
        .iter()
        .map(|(t, (_, m))| (t.clone(), m[0].1.descriptor()))
        .collect();
    let layout: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/foxglove/nsbsim-layout.json"
        ))
        .unwrap(),
    )
    .unwrap();
    // The 3D panel shows every scene topic (it draws only the topics it lists as visible).
    let three_d = layout["configById"]
        .as_object()
        .unwrap()
        .iter()
        .find(|(id, _)| id.starts_with("3D!"))
        .map(|(_, config)| config)
        .expect("the layout has a 3D panel");
    for topic in nsbsim::log::SCENE_TOPICS {
        assert_eq!(three_d["topics"][topic]["visible"], true, "{topic}");
    }
    let mut paths = Vec::new();
    layout_paths(&layout, &mut paths);
    assert!(paths.len() > 20, "{} paths", paths.len());
    let bad: Vec<String> = paths
        .iter()
        .filter_map(|p| check_path(p, &schemas).err().map(|e| format!("{p}: {e}")))
        .collect();
    assert!(
        bad.is_empty(),
        "layout paths not in the schema:\n{}",
        bad.join("\n")
    );
    // The checker itself rejects what a viewer would not plot.
    for wrong in [
        "/agents.agents[0].force[0]",
        "/agents.agents[0].q",
        "/agents.agents.q.x",
        "/metrics.nope",
        "/agents.agents[0].theta.mass",
        "/controller.agents[0].theta.g_x",
        "/controller.agents[0].sigma",
    ] {
        assert!(check_path(wrong, &schemas).is_err(), "{wrong}");
    }
}

#[test]
fn the_log_ends_once_with_the_summary_last() {
    let dir = tempfile::tempdir().unwrap();
    let bytes = run_world("paper-obstacles", Some(4.0), dir.path());
    let d = decode_as_a_viewer(&bytes);
    let (topic, end) = d.order.last().unwrap().clone();
    assert_eq!(topic, "/summary", "the last message in file order");
    assert!(d.order.iter().all(|(_, t)| *t <= end), "and in log time");
    assert_eq!(end, 4_000_000_000);
    let summary = &d.channels["/summary"].1[0].1;
    let t_end = summary
        .get_field_by_name("t_end")
        .unwrap()
        .as_f64()
        .unwrap();
    assert_eq!(nsbsim::log::nanos(t_end), end);
    let (t_event, last_event) = d.channels["/events"].1.last().unwrap();
    assert_eq!(*t_event, end);
    let message = last_event.get_field_by_name("message").unwrap();
    assert_eq!(message.as_str().unwrap(), "run completed at t = 4.000 s");
}

/// What the 3D panel shows after a seek to `t`: Foxglove (and Lichtblick)
/// clear the scene and backfill the last message of each topic at or before
/// `t` (the last one written when several share a log time). The entity ids
/// of those messages, scene topics only.
fn shown_after_seek(data: &nsbsim::log::LogData, t: u64) -> std::collections::BTreeSet<String> {
    let mut last: BTreeMap<&str, &nsbsim::log::RawMessage> = BTreeMap::new();
    for m in data.scene.iter().filter(|m| m.log_time <= t) {
        last.insert(&m.topic, m);
    }
    last.values()
        .flat_map(|m| {
            let u: foxglove::messages::SceneUpdate = prost::Message::decode(&*m.data).unwrap();
            u.entities.into_iter().map(|e| e.id)
        })
        .collect()
}

#[test]
fn a_seek_shows_the_whole_scene() {
    let dir = tempfile::tempdir().unwrap();
    // Fixed and moving obstacles (the circles cross at about 20 s).
    let world = load("crossing");
    let fixed: Vec<bool> = world.trajectories().iter().map(Option::is_none).collect();
    let (n, o) = (world.agents().len(), world.obstacles().len());
    let (_, data) = run_and_read(world, None, Some(22.0), dir.path());
    let mut expected: std::collections::BTreeSet<String> = (0..n)
        .flat_map(|i| [format!("agent/{i}"), format!("formation/{i}")])
        .chain((0..o).map(|j| format!("obstacle/{j}")))
        .chain(
            (0..o)
                .filter(|&j| fixed[j])
                .map(|j| format!("obstacle/{j}/rings")),
        )
        .collect();
    assert!(fixed.iter().any(|&f| !f), "crossing has moving obstacles");
    let first = data.scene[0].log_time;
    for seconds in [0.0, 7.3, 19.95, 21.9] {
        let t = first + nsbsim::log::nanos(seconds);
        let shown = shown_after_seek(&data, t);
        let missing: Vec<&String> = expected.difference(&shown).collect();
        assert!(
            missing.is_empty(),
            "after a seek to {seconds} s: {missing:?} missing"
        );
        // Each agent's live trail segment is there too.
        for i in 0..n {
            let prefix = format!("agent/{i}/trail/");
            assert!(
                shown.iter().any(|id| id.starts_with(&prefix)),
                "{prefix} at {seconds} s"
            );
        }
    }
    // On the one topic of before, a seek showed only the last message's type.
    let mut one_topic = data.clone();
    for m in &mut one_topic.scene {
        m.topic = "/scene".to_string();
    }
    let shown = shown_after_seek(&one_topic, first + nsbsim::log::nanos(7.3));
    assert!(
        shown.iter().all(|id| id.starts_with("formation/")),
        "{shown:?}"
    );
    expected.retain(|id| !id.starts_with("formation/"));
    assert!(expected.is_disjoint(&shown));
}

/// A seek draws the last message of each topic, so a large world's fixed
/// obstacles and rings must be one message each: 10,000 point obstacles'
/// rings are about 40 MB.
#[test]
fn ten_thousand_obstacles_keep_each_scene_type_in_one_message() {
    let dir = tempfile::tempdir().unwrap();
    let text = "name = \"field\"\n[simulation]\nduration = 0.01\n\
        [formation]\npoints = [[0.0, 0.0]]\nvelocity = [1.0, 0.0]\n\
        [[agents]]\nstart = [-50.0, -50.0]\n\
        [[obstacle_fields]]\nshape = \"point\"\n\
        random = {count = 10000, region = [[0.0, 0.0], [2000.0, 2000.0]], min_gap = 5.0, seed = 1}\n";
    let world = nsbsim::world::World::parse(text, "field.toml").unwrap_or_else(|e| panic!("{e}"));
    let (_, data) = run_and_read(world, None, None, dir.path());
    let first = data.scene[0].log_time;
    for topic in ["/scene/obstacles", "/scene/rings"] {
        let parts: Vec<usize> = data
            .scene
            .iter()
            .filter(|m| m.topic == topic && m.log_time == first)
            .map(|m| m.data.len())
            .collect();
        assert_eq!(parts.len(), 1, "{topic}: {parts:?}");
    }
    let rings = data
        .scene
        .iter()
        .find(|m| m.topic == "/scene/rings")
        .unwrap();
    assert!(rings.data.len() > 16 << 20, "{} B", rings.data.len());
    let shown = shown_after_seek(&data, first);
    assert!((0..10_000).all(|j| shown.contains(&format!("obstacle/{j}/rings"))));
}

/// The agent indices a layout's paths name (`/agents.agents[i]…`), per plot
/// panel in path order, without repeats.
fn plotted_agents(layout: &serde_json::Value) -> BTreeMap<String, Vec<usize>> {
    let mut out = BTreeMap::new();
    for (id, config) in layout["configById"].as_object().unwrap() {
        let mut paths = Vec::new();
        layout_paths(config, &mut paths);
        let mut agents: Vec<usize> = Vec::new();
        for p in paths {
            let rest = p
                .strip_prefix("/agents.agents[")
                .or_else(|| p.strip_prefix("/controller.agents["));
            if let Some(rest) = rest {
                let i: usize = rest.split(']').next().unwrap().parse().unwrap();
                if !agents.contains(&i) {
                    agents.push(i);
                }
            }
        }
        if id.starts_with("Plot!") {
            out.insert(id.clone(), agents);
        }
    }
    out
}

/// `nsbsim layout INPUT -o OUT` and the layout it wrote.
fn layout_of(input: &std::path::Path, out: &std::path::Path) -> serde_json::Value {
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_nsbsim"))
        .arg("layout")
        .arg(input)
        .arg("-o")
        .arg(out)
        .output()
        .unwrap();
    assert_eq!(
        run.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap()
}

#[test]
fn a_generated_layout_plots_the_worlds_own_agents_worst_first_within_the_schema() {
    let dir = tempfile::tempdir().unwrap();
    let bytes = run_world("failure", Some(3.0), dir.path());
    let log = dir.path().join("failure-default.mcap");
    let d = decode_as_a_viewer(&bytes);
    let schemas: BTreeMap<String, MessageDescriptor> = d
        .channels
        .iter()
        .map(|(t, (_, m))| (t.clone(), m[0].1.descriptor()))
        .collect();
    let worlds = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds");
    let from_world = layout_of(&worlds.join("failure.toml"), &dir.path().join("w.json"));
    let from_log = layout_of(&log, &dir.path().join("l.json"));
    let corridor = layout_of(&worlds.join("corridor.toml"), &dir.path().join("c.json"));
    let ring = layout_of(
        &worlds.join("distributed-ring.toml"),
        &dir.path().join("r.json"),
    );

    // Every path names a field of the log's own schema (decoded with
    // prost-reflect from the file), and every index is an agent of the world.
    for (name, layout, agents) in [
        ("failure", &from_world, 10),
        ("failure log", &from_log, 10),
        ("corridor", &corridor, 4),
        ("distributed-ring", &ring, 10),
    ] {
        let mut paths = Vec::new();
        layout_paths(layout, &mut paths);
        let bad: Vec<String> = paths
            .iter()
            .filter_map(|p| check_path(p, &schemas).err().map(|e| format!("{p}: {e}")))
            .collect();
        assert!(
            bad.is_empty(),
            "{name}: not in the schema:\n{}",
            bad.join("\n")
        );
        for m in [
            "/metrics.max_position_error",
            "/metrics.min_clearance",
            "/metrics.max_force",
        ] {
            assert!(paths.iter().any(|p| p == m), "{name}: no {m}");
        }
        // The six per-agent plots: error, force, clearance and the NSB law's
        // θ̂, σ and q̃ from /controller (λ₂'s, for a graph, plots no agent).
        let mut plotted = plotted_agents(layout);
        plotted.retain(|_, shown| !shown.is_empty());
        assert_eq!(plotted.len(), 6, "{name}: {plotted:?}");
        for (panel, shown) in &plotted {
            assert!(
                shown.iter().all(|&i| i < agents),
                "{name} {panel}: {shown:?}"
            );
        }
        let three_d = &layout["configById"]["3D!nsbscene"];
        for topic in nsbsim::log::SCENE_TOPICS {
            assert_eq!(three_d["topics"][topic]["visible"], true, "{name}: {topic}");
        }
    }
    // λ₂ is plotted for the world with a communication graph only.
    let mut ring_paths = Vec::new();
    layout_paths(&ring, &mut ring_paths);
    assert!(ring_paths.iter().any(|p| p == "/metrics.connectivity"));
    let mut corridor_paths = Vec::new();
    layout_paths(&corridor, &mut corridor_paths);
    assert!(!corridor_paths.iter().any(|p| p == "/metrics.connectivity"));
    // A world: its agents by index, up to 8 of failure's 10; corridor's four, no fifth.
    for shown in plotted_agents(&from_world).values() {
        assert_eq!(shown, &(0..8).collect::<Vec<_>>());
    }
    for shown in plotted_agents(&corridor).values() {
        assert_eq!(shown, &vec![0, 1, 2, 3]);
    }
    // A log: the eight largest final errors of its summary, largest first.
    let summary = nsbsim::log::read_log(&log).unwrap().summary.unwrap();
    let mut worst: Vec<(f64, usize)> = summary
        .agents
        .iter()
        .enumerate()
        .map(|(i, a)| (a.final_position_error, i))
        .collect();
    worst.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let want: Vec<usize> = worst.iter().take(8).map(|w| w.1).collect();
    assert_ne!(
        want,
        (0..8).collect::<Vec<_>>(),
        "a ranking that is the index order proves nothing"
    );
    for shown in plotted_agents(&from_log).values() {
        assert_eq!(shown, &want);
    }
}
