//! `/network` and `/scene/network`: the communication graph in the log, read
//! back with the `mcap` crate and checked against the graph the simulation used.

use std::collections::BTreeMap;

use foxglove::messages::SceneUpdate;
use nsbsim::log::{MetricsMsg, NetworkMsg, NETWORK_SCENE_TOPIC, NETWORK_TOPIC};
use nsbsim::run::{run, RunOptions};
use nsbsim::sim::Simulation;
use nsbsim::world::World;
use prost::Message;

use super::common::{load, with_duration};

/// Every message of the log, decoded by topic: `/network`, `/metrics` and `/scene/network`.
struct Read {
    network: Vec<NetworkMsg>,
    metrics: Vec<MetricsMsg>,
    scene: Vec<SceneUpdate>,
    topics: BTreeMap<String, usize>,
}

fn run_and_decode(world: World, dir: &std::path::Path) -> Read {
    let output = dir.join(format!("{}.mcap", world.name()));
    let opts = RunOptions {
        output: output.clone(),
        ..RunOptions::default()
    };
    run(world, &opts).expect("the run writes its log");
    let bytes = std::fs::read(&output).unwrap();
    let mut read = Read {
        network: Vec::new(),
        metrics: Vec::new(),
        scene: Vec::new(),
        topics: BTreeMap::new(),
    };
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        *read.topics.entry(m.channel.topic.clone()).or_default() += 1;
        match m.channel.topic.as_str() {
            NETWORK_TOPIC => read.network.push(NetworkMsg::decode(&*m.data).unwrap()),
            "/metrics" => read.metrics.push(MetricsMsg::decode(&*m.data).unwrap()),
            NETWORK_SCENE_TOPIC => read.scene.push(SceneUpdate::decode(&*m.data).unwrap()),
            _ => {}
        }
    }
    read
}

/// The graph the simulation used at one logged tick.
struct Logged {
    t: f64,
    /// Directed edges `(from, to)`, by receiver then sender.
    edges: Vec<(u32, u32)>,
    lambda2: f64,
    components: usize,
}

/// The graph the simulation used at each logged tick (every `every`-th and the last).
fn graphs_of(world: World, every: u64) -> Vec<Logged> {
    let last = world.ticks() - 1;
    let mut sim = Simulation::new(world);
    let mut out = Vec::new();
    let mut k = 0u64;
    while !sim.finished() {
        let tick = sim.step().expect("finite");
        let net = tick.network.expect("a distributed world");
        if k.is_multiple_of(every) || k == last {
            let edges = net
                .graph
                .edges()
                .map(|(j, i)| (j as u32, i as u32))
                .collect();
            let l2 = net.connectivity.expect("computed at logged ticks");
            out.push(Logged {
                t: tick.t,
                edges,
                lambda2: l2,
                components: net.components,
            });
        }
        k += 1;
    }
    out
}

fn ring_world(duration: f64) -> World {
    with_duration(load("distributed-ring"), duration)
}

#[test]
fn the_network_channel_carries_the_graph_the_sim_used_and_its_lambda2() {
    let dir = tempfile::tempdir().unwrap();
    let world = ring_world(30.0);
    // log_rate = 20 Hz at dt = 5 ms: every 10th tick.
    let want = graphs_of(world.clone(), 10);
    let read = run_and_decode(world, dir.path());
    assert_eq!(read.network.len(), read.metrics.len());
    assert_eq!(read.network.len(), want.len());
    let ring: Vec<(u32, u32)> = {
        let mut e: Vec<(u32, u32)> = (0..10u32)
            .flat_map(|i| [(i, (i + 1) % 10), ((i + 1) % 10, i)])
            .collect();
        e.sort_unstable_by_key(|&(j, i)| (i, j));
        e
    };
    let mut fewer = 0;
    for ((msg, metrics), w) in read.network.iter().zip(&read.metrics).zip(&want) {
        let (t, edges, l2, components) = (&w.t, &w.edges, &w.lambda2, &w.components);
        assert_eq!(msg.t, *t);
        let got: Vec<(u32, u32)> = msg
            .sender
            .iter()
            .copied()
            .zip(msg.receiver.iter().copied())
            .collect();
        assert_eq!(&got, edges, "t = {t}");
        assert_eq!(msg.edge_count as usize, edges.len());
        assert_eq!(msg.connectivity, *l2, "t = {t}");
        assert_eq!(metrics.connectivity, Some(*l2), "t = {t}");
        assert_eq!(msg.components as usize, *components);
        assert_eq!((msg.live, msg.complete), (10, false));
        // Every logged graph is the ring minus the links that are out.
        assert!(got.iter().all(|e| ring
            .binary_search_by_key(&(e.1, e.0), |&(j, i)| (i, j))
            .is_ok()));
        fewer += (got.len() < ring.len()) as usize;
        if *components > 1 {
            assert_eq!(msg.connectivity, 0.0);
        }
    }
    assert_eq!(
        read.network[0].sender.len(),
        ring.len(),
        "the whole ring at t = 0"
    );
    assert!(
        fewer > 0,
        "drop-outs (0.1 per link per second) remove links in 30 s"
    );
    // The scene draws each link once, as a LINE_LIST between the agents.
    let last = read.scene.last().expect("/scene/network is written");
    let line = &last.entities[0].lines[0];
    assert_eq!(
        line.r#type,
        foxglove::messages::line_primitive::Type::LineList as i32
    );
    let last_graph = read.network.last().unwrap();
    let mut links: Vec<(u32, u32)> = last_graph
        .sender
        .iter()
        .zip(&last_graph.receiver)
        .map(|(&a, &b)| (a.min(b), a.max(b)))
        .collect();
    links.sort_unstable();
    links.dedup();
    assert_eq!(line.points.len(), 2 * links.len());
}

#[test]
fn a_centralised_world_writes_no_network_channel_and_no_connectivity() {
    let dir = tempfile::tempdir().unwrap();
    let world = with_duration(load("paper-obstacles"), 1.0);
    let read = run_and_decode(world, dir.path());
    assert!(
        !read.topics.contains_key(NETWORK_TOPIC),
        "{:?}",
        read.topics
    );
    assert!(!read.topics.contains_key(NETWORK_SCENE_TOPIC));
    assert!(read.metrics.iter().all(|m| m.connectivity.is_none()));
}

#[test]
fn the_log_reader_returns_the_network_messages() {
    let dir = tempfile::tempdir().unwrap();
    let (_, data) =
        super::common::run_and_read(load("leader-follower"), None, Some(2.0), dir.path());
    assert_eq!(data.network.len(), data.metrics.len());
    assert!(data.network.iter().all(|n| !n.complete && n.live == 5));
    // At t = 0 the five agents stand 10 m apart in a column: within 40 m of each other.
    let first = &data.network[0];
    assert_eq!(
        (first.t, first.sender.len(), first.components),
        (0.0, 20, 1),
        "{first:?}"
    );
    assert!(data.scene.iter().any(|m| m.topic == NETWORK_SCENE_TOPIC));
}

#[test]
fn a_cut_off_log_rebuilds_the_network_summary_from_its_network_messages() {
    let dir = tempfile::tempdir().unwrap();
    let world = ring_world(30.0);
    let (outcome, _) = super::common::run_and_read(world.clone(), None, None, dir.path());
    let full = outcome.summary.network.expect("a distributed run has one");
    // The first 60 % of the file: a killed run, no summary.
    let path = dir.path().join("distributed-ring-default.mcap");
    let bytes = std::fs::read(&path).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 6 / 10]).unwrap();
    let data_cut = nsbsim::log::read_log(&cut).unwrap();
    assert!(data_cut.summary.is_none() && !data_cut.network.is_empty());
    let rebuilt = nsbsim::run::summary_of(&data_cut, &world);
    let net = rebuilt.network.expect("rebuilt from /network");
    // λ₂ at the logged ticks it has: their smallest, as the run's own up to there.
    let logged_min = data_cut
        .network
        .iter()
        .map(|n| n.connectivity)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(net.min_connectivity.map(|e| e.value), Some(logged_min));
    assert!(logged_min >= full.min_connectivity.unwrap().value);
    assert_eq!(net.ticks, 10 * data_cut.network.len() as u64);
    assert!(net.disconnections <= full.disconnections);
}
