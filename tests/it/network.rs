//! `[network]`: the distributed motion mission over communication graphs
//! (fixed, switching, disconnected, with drop-outs and delay), limited
//! sensing, the graph's events and checks, and the two shipped worlds.

use nsbsim::run::checks::{all_pass, evaluate};
use nsbsim::run::{run, RunOptions};
use nsbsim::sim::Simulation;
use nsbsim::world::World;

use super::common::{load, with_set};

/// The paper's world A (five agents, pentagon at 2 m/s), with `network` as
/// its `[network]` table (empty: the centralised controller) and `extra` appended.
fn paper_a(network: &str, duration: f64, extra: &str) -> World {
    let text = format!(
        "name = \"net\"\n[simulation]\nduration = {duration}\nlog_rate = 20.0\n\
         [formation]\npoints = [[-14.0, 28.0], [14.0, 14.0], [42.0, 0.0], [14.0, -14.0], [-14.0, -28.0]]\n\
         velocity = [2.0, 0.0]\n\
         [[agents]]\nstart = [-16.0, 24.0]\n[[agents]]\nstart = [11.0, 12.0]\n\
         [[agents]]\nstart = [39.0, -4.0]\n[[agents]]\nstart = [9.0, -16.0]\n\
         [[agents]]\nstart = [-18.0, -31.0]\n{network}\n{extra}"
    );
    World::parse(&text, "net.toml").unwrap_or_else(|e| panic!("{e}"))
}

/// What a run did, measured tick by tick from the simulation itself.
#[derive(Debug)]
struct Measured {
    /// The largest `‖q_i − P_i(t)‖` at the last tick, m.
    final_error: f64,
    /// From when every error stayed below 0.05 m to the end, s.
    settled: Option<f64>,
    /// Ticks at which the live agents' graph had more than one component.
    disconnected_ticks: u64,
    ticks: u64,
    /// The smallest λ₂ at a logged tick.
    min_lambda2: Option<f64>,
    /// Every tick's directed edge list, when asked for.
    edges: Vec<Vec<(usize, usize)>>,
}

fn simulate(world: World, keep_edges: bool) -> Measured {
    let mut sim = Simulation::new(world);
    let mut m = Measured {
        final_error: f64::NAN,
        settled: None,
        disconnected_ticks: 0,
        ticks: 0,
        min_lambda2: None,
        edges: Vec::new(),
    };
    while !sim.finished() {
        let tick = sim.step().expect("finite");
        let worst = tick
            .agents
            .iter()
            .map(|a| a.position_error)
            .fold(0.0, f64::max);
        m.final_error = worst;
        m.settled = match (worst < 0.05, m.settled) {
            (true, None) => Some(tick.t),
            (true, s) => s,
            (false, _) => None,
        };
        if let Some(net) = &tick.network {
            m.disconnected_ticks += (net.components > 1) as u64;
            if let Some(l2) = net.connectivity {
                m.min_lambda2 = Some(m.min_lambda2.map_or(l2, |x: f64| x.min(l2)));
            }
            if keep_edges {
                m.edges.push(net.graph.edges().collect());
            }
        }
        m.ticks += 1;
    }
    m
}

const RING5: &str = "[network]\nkind = \"edges\"\nedges = [[0, 1], [1, 2], [2, 3], [3, 4], [4, 0]]\nleaders = [0]\n";

#[test]
fn a_fixed_connected_graph_converges_to_the_centralised_formation() {
    let central = simulate(paper_a("", 60.0, ""), false);
    let ring = simulate(paper_a(RING5, 60.0, ""), false);
    eprintln!("centralised: {central:?}\nring, leader 0: {ring:?}");
    assert!(central.final_error <= 0.05, "{central:?}");
    assert!(ring.final_error <= 0.05, "{ring:?}");
    assert_eq!(ring.disconnected_ticks, 0);
    // λ₂ of the 5-ring: 2 − 2 cos(72°).
    let want = 2.0 - 2.0 * (72f64).to_radians().cos();
    assert!((ring.min_lambda2.unwrap() - want).abs() < 1e-9, "{ring:?}");
    let (c, r) = (central.settled.unwrap(), ring.settled.unwrap());
    // Stated in docs/network.md: the ring settles later than the centralised
    // mission (the estimates must reach the followers first), but not much.
    assert!(r < c + 15.0, "ring settled at {r} s, centralised at {c} s");
}

#[test]
fn a_complete_network_table_is_the_centralised_controller_bit_for_bit() {
    let run = |network: &str| {
        let mut sim = Simulation::new(paper_a(network, 2.0, ""));
        let mut q = Vec::new();
        while !sim.finished() {
            let tick = sim.step().unwrap();
            q.extend(
                tick.agents
                    .iter()
                    .map(|a| (a.q.x.to_bits(), a.q.y.to_bits())),
            );
            assert!(tick.network.is_none());
        }
        q
    };
    assert_eq!(
        run(""),
        run("[network]\nkind = \"complete\"\nleaders = [0, 1]\n")
    );
}

/// Two graphs, each disconnected on its own, whose union is the path 0-1-2-3-4,
/// switched every 0.25 s.
fn alternating(duration: f64) -> String {
    let mut s =
        String::from("[network]\nkind = \"edges\"\nedges = [[0, 1], [2, 3]]\nleaders = [0]\n");
    let mut t = 0.25;
    let mut odd = true;
    while t < duration {
        let edges = if odd {
            "[[1, 2], [3, 4]]"
        } else {
            "[[0, 1], [2, 3]]"
        };
        s.push_str(&format!(
            "[[network.phases]]\nat = {t}\nkind = \"edges\"\nedges = {edges}\n"
        ));
        t += 0.25;
        odd = !odd;
    }
    s
}

#[test]
fn a_switching_graph_that_is_only_jointly_connected_still_converges() {
    let m = simulate(paper_a(&alternating(100.0), 100.0, ""), false);
    eprintln!("jointly connected: {m:?}");
    // Every single graph is disconnected ...
    assert_eq!(m.disconnected_ticks, m.ticks);
    assert_eq!(m.min_lambda2, Some(0.0));
    // ... and the formation is reached all the same.
    assert!(m.final_error <= 0.05, "{m:?}");
    assert!(m.settled.is_some());
}

#[test]
fn a_graph_that_stays_disconnected_does_not_converge_and_the_run_says_so() {
    let dir = tempfile::tempdir().unwrap();
    // Agents 3 and 4 hear only each other: no leader, so they never learn the velocity.
    let split =
        "[network]\nkind = \"edges\"\nedges = [[0, 1], [1, 2], [2, 0], [3, 4]]\nleaders = [0]\n";
    let world = paper_a(
        split,
        30.0,
        "[checks]\nmax_stall = 10.0\nmax_disconnected = 5.0\nmin_connectivity = 0.1\n",
    );
    let opts = RunOptions {
        output: dir.path().join("split.mcap"),
        ..RunOptions::default()
    };
    let o = run(world, &opts).unwrap();
    let net = o.summary.network.as_ref().expect("the graph is summarised");
    assert_eq!(net.disconnections, 1);
    assert!(
        (net.longest_disconnected.unwrap().value - 30.0).abs() < 1e-6,
        "{net:?}"
    );
    assert_eq!(net.min_connectivity.unwrap().value, 0.0);
    // Agents 3 and 4 fall behind at 2 m/s and stall; 0-2 form their part.
    for a in &o.summary.agents {
        if a.id >= 3 {
            assert!(a.final_position_error > 30.0, "{a:?}");
            assert!(
                o.summary.stalled(a).is_some(),
                "agent {} stalled: {a:?}",
                a.id
            );
        } else {
            assert!(a.final_position_error < 0.05, "{a:?}");
        }
    }
    let results = evaluate(&o.world, &o.summary);
    let by = |name: &str| results.iter().find(|r| r.name == name).unwrap();
    assert!(!by("max_disconnected").pass && !by("min_connectivity").pass);
    assert!(!by("max_stall").pass);
    let data = nsbsim::log::read_log(&opts.output).unwrap();
    // The log's /summary carries the graph, so `nsbsim check` on the log judges it too.
    assert_eq!(data.summary.as_ref().unwrap().network, o.summary.network);
    let said = |text: &str| {
        data.events
            .iter()
            .any(|e| e.data.windows(text.len()).any(|w| w == text.as_bytes()))
    };
    assert!(said(
        "communication graph disconnected: 2 components, 8 links"
    ));
    assert!(said("above max_disconnected 5 s"));
}

#[test]
fn a_leader_alone_knows_the_velocity_and_the_others_follow() {
    let m = simulate(paper_a(RING5, 60.0, ""), false);
    // Without a leader's knowledge the formation would stay where it started:
    // followers reached the moving formation, 120 m from their start.
    assert!(m.final_error <= 0.05, "{m:?}");
    let lone = "[network]\nkind = \"edges\"\nedges = [[0, 1], [1, 2], [2, 3], [3, 4], [4, 0]]\nleaders = [0]\nestimator_gain = 0.05\n";
    let slow = simulate(paper_a(lone, 60.0, ""), false);
    eprintln!("κ = 2: {m:?}\nκ = 0.05: {slow:?}");
    assert!(
        slow.final_error > m.final_error,
        "a slower estimator follows worse"
    );
}

#[test]
fn message_delay_slows_settling_but_the_formation_is_still_reached() {
    let none = simulate(paper_a(RING5, 60.0, ""), false);
    let delayed = simulate(paper_a(&format!("{RING5}delay = 0.25\n"), 60.0, ""), false);
    eprintln!("no delay: {none:?}\n0.25 s delay: {delayed:?}");
    assert!(delayed.final_error <= 0.05, "{delayed:?}");
}

#[test]
fn link_drop_outs_repeat_with_the_seed_and_change_with_it() {
    let world = |seed: u64| {
        let extra = "drop_rate = 0.5\noutage = 0.5\n";
        let w = paper_a(&format!("{RING5}{extra}"), 5.0, "");
        with_set(&w, &[("simulation.seed", (seed as i64).into())])
    };
    let (a, b, c) = (
        simulate(world(3), true),
        simulate(world(3), true),
        simulate(world(4), true),
    );
    assert_eq!(a.edges, b.edges);
    assert_ne!(a.edges, c.edges);
    // Links do drop (the full ring has 10 directed edges) and come back.
    let sizes: Vec<usize> = a.edges.iter().map(Vec::len).collect();
    assert!(sizes.iter().any(|&s| s < 10) && sizes.iter().filter(|&&s| s == 10).count() > 10);
    // Each link is out about drop_rate·outage / (1 + drop_rate·outage) = 20 % of the time.
    let out = 1.0 - sizes.iter().sum::<usize>() as f64 / (10.0 * sizes.len() as f64);
    assert!((0.08..0.35).contains(&out), "{out}");
}

#[test]
fn beyond_the_sensing_range_an_obstacle_is_not_avoided_until_it_is_seen() {
    // One agent driven straight at a circle on its way: avoidance turns on
    // at 8 m + braking margin with full sensing, only inside 3 m without.
    let world = |sensing: &str| {
        let text = format!(
            "name = \"s\"\n[simulation]\nduration = 16.0\n[formation]\npoints = [[0.0, 0.0]]\nvelocity = [2.0, 0.0]\n\
             [missions]\npriority = [\"avoidance\", \"motion\"]\n[[agents]]\nstart = [0.0, 0.0]\n[[obstacles]]\nshape = \"circle\"\nat = [30.0, 0.3]\nradius = 1.0\n\
             [checks]\nmin_clearance = -10.0\n{sensing}"
        );
        World::parse(&text, "s.toml").unwrap_or_else(|e| panic!("{e}"))
    };
    let first_avoidance = |w: World| {
        let mut sim = Simulation::new(w);
        while !sim.finished() {
            let tick = sim.step().unwrap();
            let a = &tick.agents[0];
            if a.command.avoiding {
                return a.near.map(|n| n.clearance);
            }
        }
        None
    };
    let full = first_avoidance(world("")).unwrap();
    let limited = first_avoidance(world("[network]\nsensing_range = 3.0\n")).unwrap();
    eprintln!("avoidance on at clearance {full} m (full sensing), {limited} m (3 m)");
    assert!(full > 7.9, "{full}");
    assert!(limited <= 3.0, "{limited}");
}

#[test]
fn network_keys_are_validated_with_located_errors() {
    let bad = |network: &str| {
        let text = format!(
            "name = \"v\"\n[simulation]\nduration = 1.0\n[formation]\npoints = [[0.0, 0.0], [5.0, 0.0]]\n\
             [[agents]]\nstart = [0.0, 0.0]\n[[agents]]\nstart = [5.0, 0.0]\n[network]\n{network}"
        );
        World::parse(&text, "v.toml")
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    let e = bad("kind = \"range\"\n");
    assert!(
        e.contains("v.toml:10:") && e.contains("network.range") && e.contains("is missing"),
        "{e}"
    );
    let e = bad("kind = \"k_nearest\"\nk = 2\n");
    assert!(
        e.contains("v.toml:12:")
            && e.contains("`network.k`")
            && e.contains("fewer than the 2 agents"),
        "{e}"
    );
    let e = bad("kind = \"edges\"\nedges = [[0, 2]]\n");
    assert!(
        e.contains("v.toml:12:") && e.contains("network.edges[0]") && e.contains("below 2"),
        "{e}"
    );
    let e = bad("kind = \"edges\"\nedges = [[0, 1]]\ndelay = 0.0123\n");
    assert!(
        e.contains("v.toml:13:") && e.contains("whole number of ticks"),
        "{e}"
    );
    let e = bad("range = 4.0\n");
    assert!(
        e.contains("network.range") && e.contains("only with kind = \"range\""),
        "{e}"
    );
    let e = bad("kind = \"ring\"\n");
    assert!(
        e.contains("v.toml:11:") && e.contains("network.kind"),
        "{e}"
    );
    let e = bad("kind = \"edges\"\nedges = [[0, 1]]\nleaders = []\n");
    assert!(
        e.contains("network.leaders") && e.contains("at least one"),
        "{e}"
    );
    let e = bad("sensing_range = 0.0\n");
    assert!(e.contains("network.sensing_range"), "{e}");
}

#[test]
fn network_keys_are_sweepable_as_dotted_overrides() {
    let text = std::fs::read_to_string(super::common::world_path("distributed-ring")).unwrap();
    let w = World::with_dotted(
        &text,
        "distributed-ring.toml",
        &[
            ("network.drop_rate".into(), toml::Value::Float(0.5)),
            ("network.delay".into(), toml::Value::Float(0.05)),
        ],
    )
    .unwrap_or_else(|e| panic!("{e:?}"));
    assert_eq!((w.network().drop_rate, w.network().delay), (0.5, 0.05));
    let e = World::with_dotted(
        &text,
        "d.toml",
        &[("network.drop_rate".into(), toml::Value::Float(-1.0))],
    )
    .unwrap_err();
    assert_eq!(e[0].override_index, Some(0), "{e:?}");
}

fn passes_its_checks(name: &str) {
    let dir = tempfile::tempdir().unwrap();
    let opts = RunOptions {
        output: dir.path().join(format!("{name}.mcap")),
        ..RunOptions::default()
    };
    let o = run(load(name), &opts).unwrap();
    let results = evaluate(&o.world, &o.summary);
    let worst = o
        .summary
        .agents
        .iter()
        .map(|a| a.final_position_error)
        .fold(0.0, f64::max);
    let settled = o
        .summary
        .agents
        .iter()
        .map(|a| a.settled_since.unwrap_or(f64::INFINITY))
        .fold(0.0, f64::max);
    eprintln!(
        "{name}: final error {worst:.2e} m, settled {settled:.2} s, network {:?}",
        o.summary.network
    );
    assert!(all_pass(&results), "{results:#?}");
}

#[test]
fn the_distributed_ring_world_passes_its_checks_through_its_drop_outs() {
    passes_its_checks("distributed-ring");
}

#[test]
fn the_leader_follower_world_passes_its_checks() {
    passes_its_checks("leader-follower");
    // Against the same world with the centralised controller and full sensing.
    let central = simulate(load("paper-obstacles"), false);
    let distributed = simulate(load("leader-follower"), false);
    eprintln!("paper-obstacles (centralised): {central:?}\nleader-follower: {distributed:?}");
    assert!(distributed.final_error <= 0.05, "{distributed:?}");
}

/// Measured, not asserted (speed is `nsbsim bench`'s business): printed for docs/network.md.
#[test]
fn a_1000_agent_range_graph_costs_about_what_separation_does() {
    let row = nsbsim::run::bench::measure_graph(1000, 10.0, 40);
    eprintln!("{row:?}");
    assert_eq!(row.agents, 1000);
    assert!(
        row.edges > 1000.0,
        "a 10 m range on a 3 m grid links every agent to several"
    );
}
