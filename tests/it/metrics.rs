//! What the run's summary, checks and events report beyond the paper's
//! numbers: stalls on by default, force
//! saturation and avoidance switching, speeds, failed agents, and one time
//! for a contact.

use crate::common::*;
use foxglove::messages::Log;
use nsbsim::log::{AgentSummary, Collision, LogData, RunSummary};
use nsbsim::report::table::{aggregate_table, checks_table, status, summary_table};
use nsbsim::run::checks::{evaluate, CheckResult};
use nsbsim::world::World;

fn world(text: &str) -> World {
    World::parse(text, "w.toml").unwrap_or_else(|e| panic!("{e}"))
}

fn events(data: &LogData, name: &str) -> Vec<(f64, String)> {
    data.events
        .iter()
        .map(|r| foxglove::Decode::decode(r.data.as_slice()).unwrap())
        .filter(|e: &Log| e.name == format!("nsbsim.{name}"))
        .map(|e| {
            let at = e.timestamp.unwrap();
            (at.sec() as f64 + at.nsec() as f64 * 1e-9, e.message)
        })
        .collect()
}

fn result<'a>(results: &'a [CheckResult], name: &str) -> &'a CheckResult {
    results
        .iter()
        .find(|r| r.name == name)
        .unwrap_or_else(|| panic!("no {name} in {results:?}"))
}

/// One agent whose point lies straight behind a 200 m wall across its path:
/// NSB holds it at the wall for good.
const WALL: &str = r#"
name = "wall"
[simulation]
duration = 80.0
log_rate = 200.0
[missions.avoidance]
safe_distance = 1.0
activation_distance = 3.0
[formation]
points = [[40.0, 0.0]]
[[agents]]
start = [0.0, 0.0]
[[obstacles]]
shape = "polyline"
points = [[20.0, -100.0], [20.0, 100.0]]
"#;

#[test]
fn an_agent_held_by_a_long_wall_is_reported_stalled_by_default() {
    let dir = tempfile::tempdir().unwrap();
    let w = world(WALL);
    assert_eq!(w.checks().max_stall, Some(40.0), "on by default");
    let (o, data) = run_and_read(w, None, None, dir.path());
    let a = &o.summary.agents[0];
    let stall = o.summary.stalled(a).expect("stalled");
    // When it stopped progressing, recomputed from /agents (every tick is
    // logged): from then on its error never fell a tolerance below its value then.
    let tol = o.world.checks().formation_tolerance;
    let at = |t: f64| {
        data.agents
            .iter()
            .find(|m| (m.t - t).abs() < 1e-9)
            .unwrap()
            .agents[0]
            .position_error()
    };
    let from = at(stall.t);
    let later_min = data
        .agents
        .iter()
        .filter(|m| m.t > stall.t)
        .map(|m| m.agents[0].position_error())
        .fold(f64::INFINITY, f64::min);
    assert!(later_min > from - tol - 1e-6, "{later_min} vs {from}");
    // …and it had come from 40 m to about 20 m: it stopped at the wall, early.
    assert!(
        (1.0..15.0).contains(&stall.t) && from > 15.0,
        "stalled from {} s at {from} m",
        stall.t
    );
    assert!((stall.value - (79.995 - stall.t)).abs() < 1e-6, "{stall:?}");
    let results = evaluate(&o.world, &o.summary);
    let r = result(&results, "formation_settled");
    let why = format!("; stalled from t = {:.3} s)", stall.t);
    assert!(r.detail.as_deref().unwrap().ends_with(&why), "{r:?}");
    let r = result(&results, "max_stall");
    assert!(!r.pass);
    assert_eq!(r.agent, Some(0));
    assert!((r.t.unwrap() - stall.t).abs() < 1e-9, "{r:?}");
    // The event: when (max_stall after it stopped), since when, the error and the wall.
    let ev = events(&data, "stalled");
    assert_eq!(ev.len(), 1, "{ev:?}");
    assert!((ev[0].0 - (stall.t + 40.0)).abs() < 0.006, "{ev:?}");
    let since = format!(
        "agent 0: stalled since t = {:.3} s: position error ",
        stall.t
    );
    assert!(ev[0].1.starts_with(&since), "{ev:?}");
    assert!(
        ev[0].1.contains("nearest obstacle 0 at clearance "),
        "{ev:?}"
    );
    // The tables say so.
    let s = status(&o.summary, a);
    assert_eq!(
        s,
        format!(
            "stalled from t = {:.3} s ({:.3} s without progress)",
            stall.t, stall.value
        )
    );
    let t = summary_table(&o.summary, None);
    assert!(t.rows[0].iter().any(|c| c.text == s));
    assert_eq!(
        aggregate_table(&o.summary).header[0].text,
        "over 1 agents (1 stalled)"
    );
    // `max_stall = 0` turns it off: no check, no event, no mark.
    let dir = tempfile::tempdir().unwrap();
    let off = world(&format!("{WALL}[checks]\nmax_stall = 0.0\n"));
    assert_eq!(off.checks().max_stall, None);
    assert!(
        off.to_toml().contains("max_stall = 0.0"),
        "written, so it reads back off"
    );
    let (o, data) = run_and_read(off, None, Some(50.0), dir.path());
    assert!(evaluate(&o.world, &o.summary)
        .iter()
        .all(|r| r.name != "max_stall"));
    assert!(events(&data, "stalled").is_empty());
    assert_eq!(status(&o.summary, &o.summary.agents[0]), "—");
}

/// One agent past a circle, reading its state with large noise.
const NOISY: &str = r#"
name = "noisy"
[simulation]
duration = 20.0
log_rate = 200.0
seed = 3
[noise]
position = 0.2
velocity = 0.5
[missions.avoidance]
safe_distance = 1.0
activation_distance = 3.0
[formation]
points = [[30.0, 0.0]]
[[agents]]
start = [0.0, 0.0]
[[obstacles]]
shape = "circle"
at = [15.0, 2.5]
radius = 1.5
"#;

/// Per agent, recomputed from a log of every tick: saturated ticks, touches
/// of the bound (episodes), avoidance switches, ticks.
fn counted(data: &LogData, i: usize) -> (u64, u64, u64, u64) {
    let (mut sat, mut episodes, mut switches, mut ticks) = (0, 0, 0, 0);
    let (mut was_sat, mut was_avoiding) = (false, false);
    for m in &data.agents {
        let a = &m.agents[i];
        sat += a.saturated as u64;
        episodes += (a.saturated && !was_sat) as u64;
        switches += (a.avoiding != was_avoiding) as u64;
        ticks += 1;
        (was_sat, was_avoiding) = (a.saturated, a.avoiding);
    }
    (sat, episodes, switches, ticks)
}

#[test]
fn saturation_and_switching_are_measured_gated_and_their_events_merged() {
    let dir = tempfile::tempdir().unwrap();
    let (o, data) = run_and_read(world(NOISY), None, None, dir.path());
    let a = &o.summary.agents[0];
    let (sat, episodes, switches, ticks) = counted(&data, 0);
    assert_eq!(data.agents.len(), 4000, "every tick logged");
    assert_eq!(
        (a.ticks_saturated, a.ticks_live, a.switches),
        (sat, ticks, switches)
    );
    let share = sat as f64 / ticks as f64;
    let rate = switches as f64 / 20.0;
    assert!(share > 0.3, "noise drives the force to its bound: {share}");
    assert!(rate > 0.0, "and the avoidance on and off: {rate} per s");
    assert!((a.saturated_share() - share).abs() < 1e-12);
    assert!((o.summary.switch_rate(a) - rate).abs() < 1e-9);
    // The checks are off by default…
    let results = evaluate(&o.world, &o.summary);
    assert!(results
        .iter()
        .all(|r| r.name != "max_saturated_share" && r.name != "max_switch_rate"));
    // …and fail below the measured values, pass above them.
    for (factor, pass) in [(0.5, false), (1.5, true)] {
        let limits = format!(
            "{NOISY}[checks]\nmax_saturated_share = {}\nmax_switch_rate = {}\n",
            (share * factor).min(1.0),
            rate * factor
        );
        let results = evaluate(&world(&limits), &o.summary);
        let r = result(&results, "max_saturated_share");
        assert_eq!((r.pass, r.agent), (pass, Some(0)), "{r:?}");
        assert_eq!(r.measured_value, Some(share));
        assert_eq!(r.measured, format!("{:.1} % of ticks", share * 100.0));
        let r = result(&results, "max_switch_rate");
        assert_eq!(r.pass, pass, "{r:?}");
        assert!((r.measured_value.unwrap() - rate).abs() < 1e-9);
    }
    // Touches of the bound closer than 0.5 s are one event with their count and span.
    let ev = events(&data, "saturation");
    assert!(
        ev.len() * 20 < episodes as usize,
        "{} events for {episodes} episodes",
        ev.len()
    );
    let merged: u64 = ev
        .iter()
        .map(|(_, m)| {
            let n = m.split(": ").nth(2).unwrap().split(' ').next().unwrap();
            n.parse::<u64>().unwrap_or_else(|_| panic!("{m}"))
        })
        .sum();
    assert_eq!(merged, episodes, "{ev:?}");
    let at_bound: u64 = ev
        .iter()
        .map(|(_, m)| {
            let n = m.split("merged (gaps < 0.5 s), ").nth(1).unwrap();
            n.split(' ').next().unwrap().parse::<u64>().unwrap()
        })
        .sum();
    assert_eq!(at_bound, sat);
}

#[test]
fn speeds_are_logged_and_max_speed_is_checked() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!("{NOISY}[controller]\nspeed_limit = 2.0\n[checks]\nmax_speed = 2.5\n")
        .replace("position = 0.2", "position = 0.0")
        .replace("velocity = 0.5", "velocity = 0.0");
    let (o, data) = run_and_read(world(&text), None, None, dir.path());
    // Speed in /agents is ‖v‖ (f32); /metrics has the largest.
    let (mut peak, mut when) = (0.0f64, 0.0);
    for (m, metrics) in data.agents.iter().zip(&data.metrics) {
        let a = &m.agents[0];
        let v = a.v()[0].hypot(a.v()[1]);
        assert!(
            (f64::from(a.speed) - v).abs() <= 1e-5 * v.max(1.0),
            "{} vs {v}",
            a.speed
        );
        assert!((metrics.max_speed - v).abs() <= 1e-5 * v.max(1.0));
        if v > peak {
            (peak, when) = (v, m.t);
        }
    }
    let e = o.summary.agents[0].peak_speed.unwrap();
    // f32 may tie neighbouring ticks at a smooth peak: compare values, not ticks.
    let logged = data
        .agents
        .iter()
        .find(|m| (m.t - e.t).abs() < 1e-9)
        .unwrap();
    let v = logged.agents[0].v()[0].hypot(logged.agents[0].v()[1]);
    assert!(
        (e.value - peak).abs() < 1e-5 * peak,
        "{e:?} {peak} at {when}"
    );
    assert!(
        (v - peak).abs() < 1e-5 * peak,
        "{v} at {} vs {peak} at {when}",
        e.t
    );
    // speed_limit clips the motion mission only: the avoidance adds to it.
    assert!(peak > 2.0, "{peak}");
    let results = evaluate(&o.world, &o.summary);
    let r = result(&results, "max_speed");
    assert_eq!(r.pass, peak <= 2.5);
    assert_eq!((r.agent, r.measured_value), (Some(0), Some(e.value)));
    let t = summary_table(&o.summary, None);
    let col = t
        .header
        .iter()
        .position(|c| c.text == "peak ‖v‖ [m/s]")
        .unwrap();
    assert_eq!(t.rows[0][col].text, format!("{:.3}", e.value));
}

fn agent(id: u32, failed_at: Option<f64>) -> AgentSummary {
    AgentSummary {
        id,
        final_position_error: 0.0187,
        settled_since: Some(0.0),
        failed_at,
        ticks_live: 400,
        ..AgentSummary::default()
    }
}

fn contact(t: f64, first: &str, second: &str) -> Collision {
    Collision {
        t,
        first: first.into(),
        second: second.into(),
        agent: 0,
    }
}

#[test]
fn failed_agents_are_marked_and_their_contacts_with_obstacles_not_counted() {
    let w = world(
        r#"
name = "f"
[simulation]
duration = 20.0
[formation]
points = [[0.0, 0.0], [10.0, 0.0]]
[[agents]]
start = [0.0, 0.0]
fail_at = 2.0
[[agents]]
start = [10.0, 0.0]
[[obstacles]]
shape = "circle"
at = [0.0, 30.0]
radius = 1.0
"#,
    );
    let mut s = RunSummary {
        world: "f".into(),
        completed: true,
        ticks: 4000,
        t_end: 20.0,
        formation_tolerance: 0.05,
        agents: vec![agent(0, Some(2.0)), agent(1, None)],
        // Agent 0 coasts into the obstacle after it failed.
        collisions: vec![contact(11.435, "agent 0", "obstacle 0")],
        ..RunSummary::default()
    };
    let results = evaluate(&w, &s);
    let r = result(&results, "no_collisions");
    assert!(r.pass, "{r:?}");
    assert_eq!(
        r.measured,
        "0 contact(s) (and 1 of failed agents only, not counted)"
    );
    let r = result(&results, "formation_settled");
    assert_eq!(
        r.measured,
        "settled from 0.000 s; agent 0 failed at t = 2.000 s (not held)"
    );
    assert_eq!(status(&s, &s.agents[0]), "failed at t = 2.000 s");
    let t = summary_table(&s, None);
    assert!(t.rows[0].iter().any(|c| c.text == "failed at t = 2.000 s"));
    assert!(t.rows[1].iter().any(|c| c.text == "—"));
    assert!(checks_table(&results)
        .rows
        .iter()
        .any(|r| r[2].text.contains("agent 0 failed at t = 2.000 s")));
    // A live agent touching the failed one is a control failure; a contact
    // before the failure too.
    s.collisions.push(contact(12.0, "agent 1", "agent 0"));
    s.collisions
        .insert(0, contact(1.5, "agent 0", "obstacle 0"));
    let results = evaluate(&w, &s);
    let r = result(&results, "no_collisions");
    assert!(!r.pass);
    assert_eq!(r.measured_value, Some(2.0));
    assert_eq!(r.t, Some(1.5));
    // Every agent failed: nothing is held to the formation, and it says so.
    s.agents[1].failed_at = Some(3.0);
    let results = evaluate(&w, &s);
    let r = result(&results, "formation_settled");
    assert_eq!(r.measured, "no live agents");
    assert_eq!(r.detail.as_deref(), Some("no live agents"));
}

#[test]
fn a_failed_agent_coasting_into_a_wall_passes_no_collisions_in_a_run() {
    let dir = tempfile::tempdir().unwrap();
    let text = r#"
name = "coast"
[simulation]
duration = 20.0
[formation]
points = [[40.0, 0.0]]
[[agents]]
start = [0.0, 0.0]
damping = 0.05
fail_at = 2.0
[[obstacles]]
shape = "polyline"
points = [[20.0, -50.0], [20.0, 50.0]]
"#;
    let (o, data) = run_and_read(world(text), None, None, dir.path());
    assert_eq!(o.summary.collisions.len(), 1, "{:?}", o.summary.collisions);
    let results = evaluate(&o.world, &o.summary);
    let r = result(&results, "no_collisions");
    assert!(r.pass, "{r:?}");
    let ev = events(&data, "collision");
    assert_eq!(ev.len(), 1);
    assert!(
        ev[0]
            .1
            .ends_with("(a failed agent: not counted by no_collisions)"),
        "{ev:?}"
    );
    assert_eq!(
        result(&results, "formation_settled").measured,
        "no live agents"
    );
}

#[test]
fn a_contact_has_one_time_in_its_event_and_in_check() {
    let dir = tempfile::tempdir().unwrap();
    let text = SWAP_THROUGH_EACH_OTHER;
    let (o, data) = run_and_read(world(text), None, None, dir.path());
    let results = evaluate(&o.world, &o.summary);
    let r = result(&results, "no_collisions");
    let t = r.t.unwrap();
    let ev = events(&data, "collision");
    assert_eq!(ev.len(), 1, "{ev:?}");
    assert!(
        (ev[0].0 - t).abs() < 1e-9,
        "event at {} s, check at {t} s",
        ev[0].0
    );
    assert!(ev[0].1.ends_with(&format!("at t = {t:.3} s")), "{ev:?}");
}
