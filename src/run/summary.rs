//! The run's summary, folded tick by tick: per-agent statistics over every
//! tick (not only the logged ones), written as the log's `/summary`.

use crate::geometry::nearest_agents;
use crate::log::{
    AgentMsg, AgentSummary, Collision, Extreme, LogData, NetworkSummary, PhaseSummary, RunSummary,
    INNER_TOLERANCE,
};
use crate::math::{inf_norm, Vec2};
use crate::sim::{AgentTick, Body, Contact};
use crate::world::World;

/// Tracks the time from which a quantity stays below a bound: `None` while above.
fn below_since(slot: &mut Option<f64>, t: f64, below: bool) {
    if !below {
        *slot = None;
    } else if slot.is_none() {
        *slot = Some(t);
    }
}

/// One tick of stall tracking. `slot` holds, while the error is at or above
/// `tol`, the smallest error since it left the tolerance and when it was
/// reached; a new minimum is one at least `tol` below that (so creeping by
/// rounding-sized steps is no progress). Returns how long the agent has gone
/// without a new minimum (0 on a new minimum, `None` within the tolerance).
pub(crate) fn track_stall(slot: &mut Option<Extreme>, error: f64, t: f64, tol: f64) -> Option<f64> {
    if error < tol {
        *slot = None;
        return None;
    }
    match slot {
        Some(best) if error > best.value - tol => Some(t - best.t),
        _ => {
            *slot = Some(Extreme {
                value: error,
                t,
                other: None,
            });
            Some(0.0)
        }
    }
}

/// The logged value by which a law says its tick's QP was infeasible (1) or not (0): `cbf`'s.
pub(crate) const INFEASIBLE: &str = "infeasible";

/// The logged values of a law's tracking error `q̃` (the NSB law's, `orca`'s),
/// whose norm `inner_settled_since` follows.
pub(crate) const Q_TILDE: [&str; 2] = ["q_tilde.x", "q_tilde.y"];

/// Slack on comparisons of tick times (k·dt carries rounding).
pub(crate) const TIME_SLACK: f64 = 1e-9;

fn keep_min(slot: &mut Option<Extreme>, value: f64, t: f64, other: Option<usize>) {
    if slot.is_none_or(|e| value < e.value) {
        *slot = Some(Extreme {
            value,
            t,
            other: other.map(|o| o as u32),
        });
    }
}

/// The largest `value`, stamped with `since` (when the stretch it measures began).
fn keep_max_from(slot: &mut Option<Extreme>, value: f64, since: f64) {
    if slot.is_none_or(|e| value > e.value) {
        *slot = Some(Extreme {
            value,
            t: since,
            other: None,
        });
    }
}

fn keep_max(slot: &mut Option<Extreme>, value: f64, t: f64) {
    if slot.is_none_or(|e| value > e.value) {
        *slot = Some(Extreme {
            value,
            t,
            other: None,
        });
    }
}

/// What the summary reads of one agent in one tick: the same from a live tick
/// and from a logged one, so a cut-off log's summary is rebuilt by the same fold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct AgentSample {
    pub position_error: f64,
    /// Clearance to the nearest obstacle, and its index.
    pub clearance: Option<(f64, usize)>,
    /// `‖τ‖∞`.
    pub force_inf: f64,
    /// `‖τ‖²`, N².
    pub force_sq: f64,
    /// Surface distance to the nearest other agent, and its index.
    pub separation: Option<(f64, usize)>,
    pub avoiding: bool,
    pub saturated: bool,
    pub failed: bool,
    /// `‖v‖`, m/s.
    pub speed: f64,
}

impl From<&AgentTick> for AgentSample {
    fn from(a: &AgentTick) -> AgentSample {
        AgentSample {
            position_error: a.position_error,
            clearance: a.near.map(|n| (n.clearance, n.obstacle)),
            force_inf: inf_norm(a.command.force),
            force_sq: a.command.force.length_squared(),
            separation: a.nearest_agent,
            avoiding: a.command.avoiding,
            saturated: a.command.saturated,
            failed: a.failed,
            speed: a.v.length(),
        }
    }
}

impl From<&AgentMsg> for AgentSample {
    /// A logged agent; the log does not keep separations (see [`summary_of`]).
    fn from(a: &AgentMsg) -> AgentSample {
        AgentSample {
            position_error: a.position_error(),
            clearance: a.clearance_m().map(|c| (c, a.obstacle() as usize)),
            force_inf: inf_norm(Vec2::from(a.force())),
            force_sq: Vec2::from(a.force()).length_squared(),
            separation: None,
            avoiding: a.avoiding,
            saturated: a.saturated,
            failed: a.failed,
            // From `v` (as before `speed` was logged): a rebuilt summary reports what it did.
            speed: Vec2::from(a.v()).length(),
        }
    }
}

impl RunSummary {
    pub fn new(world: &World, controller: &str) -> RunSummary {
        RunSummary {
            world: world.name.clone(),
            controller: controller.to_string(),
            formation_tolerance: world.checks.formation_tolerance,
            settle_window: world.checks.settle_window,
            max_stall: world.checks.max_stall,
            agents: (0..world.agents.len())
                .map(|i| AgentSummary {
                    id: i as u32,
                    ..AgentSummary::default()
                })
                .collect(),
            phases: phase_starts(world)
                .map(|start| PhaseSummary {
                    start,
                    ..PhaseSummary::default()
                })
                .collect(),
            ..RunSummary::default()
        }
    }

    /// Folds tick `k` (at time `t`, lasting `dt`) in; `collisions` are the contacts that started in it.
    pub(crate) fn observe(
        &mut self,
        k: u64,
        (t, dt): (f64, f64),
        agents: impl IntoIterator<Item = AgentSample>,
        collisions: &[Collision],
    ) {
        let tol = self.formation_tolerance;
        let mut all_below = true;
        for (s, a) in self.agents.iter_mut().zip(agents) {
            if a.failed {
                // Checks follow live agents only; a failed one is an obstacle now.
                s.failed_at.get_or_insert(t);
                continue;
            }
            all_below &= a.position_error < tol;
            s.final_position_error = a.position_error;
            below_since(&mut s.settled_since, t, a.position_error < tol);
            if let Some((c, obstacle)) = a.clearance {
                keep_min(&mut s.min_clearance, c, t, Some(obstacle));
            }
            keep_max(&mut s.peak_force, a.force_inf, t);
            s.effort += a.force_sq * dt;
            if let Some((d, other)) = a.separation {
                keep_min(&mut s.min_separation, d, t, Some(other));
            }
            if let Some(d) = track_stall(&mut s.stall, a.position_error, t, tol) {
                if s.longest_stall.is_none_or(|e| d > e.value) {
                    s.longest_stall = Some(Extreme {
                        value: d,
                        t: t - d,
                        other: None,
                    });
                }
            }
            // The first live tick counts from "off": an agent that starts avoiding switched on.
            s.switches += (a.avoiding != s.avoiding) as u64;
            s.avoiding = a.avoiding;
            s.ticks_live += 1;
            s.ticks_avoiding += a.avoiding as u64;
            s.ticks_saturated += a.saturated as u64;
            keep_max(&mut s.peak_speed, a.speed, t);
        }
        self.observe_phase(t, all_below);
        self.collisions.extend_from_slice(collisions);
        self.ticks = k + 1;
        self.t_end = t;
    }

    /// Folds in what the law logged at tick time `t`: `values`, one per name
    /// of [`RunSummary::controller_values`] per agent, agent after agent
    /// (empty when no law ran this tick: nothing is folded), and which agents
    /// have `failed`. Read by name: each live agent's `final_values`, its
    /// `inner_settled_since` from `q_tilde.x`/`.y` ([`Q_TILDE`]) and its
    /// `ticks_infeasible` from [`INFEASIBLE`], where the law logs them.
    pub(crate) fn observe_logged(
        &mut self,
        t: f64,
        values: &[f64],
        failed: impl Fn(usize) -> bool,
    ) {
        let width = self.controller_values.len();
        if width == 0 || values.len() != width * self.agents.len() {
            return;
        }
        let at = |name: &str| self.controller_values.iter().position(|n| n == name);
        let q_tilde = at(Q_TILDE[0]).zip(at(Q_TILDE[1]));
        let infeasible = at(INFEASIBLE);
        for (i, (s, v)) in self
            .agents
            .iter_mut()
            .zip(values.chunks_exact(width))
            .enumerate()
        {
            if failed(i) {
                continue;
            }
            s.final_values.clear();
            s.final_values.extend_from_slice(v);
            if let Some((x, y)) = q_tilde {
                let norm = Vec2::new(v[x], v[y]).length();
                below_since(&mut s.inner_settled_since, t, norm < INNER_TOLERANCE);
            }
            if let Some(j) = infeasible {
                s.ticks_infeasible += (v[j] > 0.0) as u64;
            }
        }
    }

    /// One tick of the communication graph (`t`: the tick's time, `dt`: its
    /// length). `disconnected_since`: when the current disconnected stretch
    /// began, the folding's own state (the record has no such field).
    pub(crate) fn observe_network(
        &mut self,
        t: f64,
        dt: f64,
        net: &crate::sim::NetworkTick,
        disconnected_since: &mut Option<f64>,
    ) {
        let edges = net.graph.edge_count() as u64;
        let graph = (net.connectivity, net.components, edges);
        self.observe_graph(t, (dt, 1), graph, disconnected_since);
    }

    /// The graph at `t` standing for `ticks` ticks of `dt` each (1 in a run;
    /// a log's ticks between logged ones when rebuilt from `/network`).
    fn observe_graph(
        &mut self,
        t: f64,
        (dt, ticks): (f64, u64),
        (connectivity, components, edges): (Option<f64>, usize, u64),
        disconnected_since: &mut Option<f64>,
    ) {
        let s = self.network.get_or_insert_with(NetworkSummary::default);
        if let Some(l2) = connectivity {
            keep_min(&mut s.min_connectivity, l2, t, None);
        }
        let connected = components <= 1;
        match (connected, *disconnected_since) {
            (false, None) => {
                *disconnected_since = Some(t);
                s.disconnections += 1;
            }
            (true, Some(_)) => *disconnected_since = None,
            _ => {}
        }
        if let Some(since) = *disconnected_since {
            // Through the end of this tick (of the ticks it stands for).
            keep_max_from(
                &mut s.longest_disconnected,
                t + dt * ticks as f64 - since,
                since,
            );
        }
        s.edge_ticks += edges * ticks;
        s.ticks += ticks;
    }

    /// One tick of the current phase's settling: `all_below` when every
    /// agent's error is below the tolerance.
    fn observe_phase(&mut self, t: f64, all_below: bool) {
        let k = self
            .phases
            .partition_point(|p| p.start <= t + TIME_SLACK)
            .saturating_sub(1);
        let window = self.settle_window;
        let Some(p) = self.phases.get_mut(k) else {
            return;
        };
        if !all_below {
            p.below_since = None;
            return;
        }
        let since = *p.below_since.get_or_insert(t);
        if p.settled_at.is_none() && t - since >= window - TIME_SLACK {
            p.settled_at = Some(since);
        }
    }

    /// After the last tick: a settle time stands only if the error stayed
    /// below its bound for at least `settle_window` s up to the last tick;
    /// otherwise the agent is "not settled" (`None`). So an agent that
    /// dips below the tolerance at the last tick is not reported as settled then.
    pub(crate) fn finish(&mut self) {
        let (end, window) = (self.t_end, self.settle_window);
        let held = |since: Option<f64>| since.filter(|s| end - s >= window - TIME_SLACK);
        for a in &mut self.agents {
            a.settled_since = held(a.settled_since);
            a.inner_settled_since = held(a.inner_settled_since);
        }
    }
}

/// When each formation phase starts (the formation as written at 0), for
/// worlds with `[[formation.phases]]` or `[checks] settle_within`; none otherwise.
fn phase_starts(world: &World) -> impl Iterator<Item = f64> + '_ {
    let phases = &world.formation.phases;
    let tracked = !phases.is_empty() || world.checks.settle_within.is_some();
    std::iter::once(0.0)
        .chain(phases.iter().map(|p| p.at))
        .filter(move |_| tracked)
}

/// The run's summary: the one its log wrote, or, for a log cut off before the
/// end, one rebuilt from the ticks it logged (marked incomplete, saying how far it got).
pub fn summary_of(data: &LogData, world: &World) -> RunSummary {
    if let Some(s) = &data.summary {
        return s.clone();
    }
    let controller = data.metadata.get("controller").cloned().unwrap_or_default();
    let mut summary = RunSummary::new(world, &controller);
    let logged = data.controller.as_ref();
    summary.controller_values = logged.map_or(Vec::new(), |c| c.names.clone());
    // `/controller`'s messages are at `/agents`' ticks (none where no law ran).
    let mut values = logged.map_or(&[][..], |c| &c.ticks[..]).iter().peekable();
    let radii: Vec<f64> = world.agents.iter().map(|a| a.radius).collect();
    let check_separation = world.checks.min_separation.is_some();
    let dt = world.simulation.dt;
    let (mut positions, mut separations) = (Vec::new(), Vec::new());
    for (m, msg) in data.agents.iter().enumerate() {
        // Each logged tick stands for the stretch up to the next one.
        let lasts = data.agents.get(m + 1).map_or(dt, |next| next.t - msg.t);
        let mut samples: Vec<AgentSample> = msg.agents.iter().map(AgentSample::from).collect();
        if check_separation && samples.len() == radii.len() {
            positions.clear();
            positions.extend(msg.agents.iter().map(|a| Vec2::from(a.q())));
            separations.resize(positions.len(), None);
            nearest_agents(&positions, &radii, &mut separations);
            for (s, sep) in samples.iter_mut().zip(&separations) {
                s.separation = *sep;
            }
        }
        summary.observe((msg.t / dt).round() as u64, (msg.t, lasts), samples, &[]);
        while values.next_if(|c| c.t < msg.t).is_some() {}
        if let Some(c) = values.next_if(|c| c.t == msg.t) {
            summary.observe_logged(msg.t, &c.values, |i| {
                msg.agents.get(i).is_none_or(|a| a.failed)
            });
        }
    }
    // The graph from `/network`: each logged tick stands for the ticks up to
    // the next one, so a disconnection shorter than that can be missed.
    let every = crate::log::log_every(world);
    let mut disconnected_since = None;
    for n in &data.network {
        let graph = (
            Some(n.connectivity),
            n.components as usize,
            n.edge_count as u64,
        );
        summary.observe_graph(n.t, (dt, every), graph, &mut disconnected_since);
    }
    summary.finish();
    summary.completed = false;
    summary.stop_reason = Some(format!(
        "the log is incomplete ({}); it reaches t = {:.3} s of {} s",
        data.truncated.as_deref().unwrap_or("no summary record"),
        data.last_time(),
        world.simulation.duration
    ));
    summary
}

/// A contact as the summary and the events name it.
pub(crate) fn collision(t: f64, c: &Contact) -> Collision {
    let name = |b: Body| match b {
        Body::Agent(i) => format!("agent {i}"),
        Body::Obstacle(j) => format!("obstacle {j}"),
    };
    let agent = match c.first {
        Body::Agent(i) => i,
        Body::Obstacle(_) => match c.second {
            Body::Agent(i) => i,
            Body::Obstacle(j) => j,
        },
    };
    Collision {
        t,
        first: name(c.first),
        second: name(c.second),
        agent: agent as u32,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn effort_integrates_the_squared_force_of_live_ticks_only() {
        let world = World::default_world();
        let mut s = RunSummary::new(&world, "test");
        let n = world.agents.len();
        // ‖(3, 4)‖² = 25 N² for 0.1 s, then 0.3 s failed: 2.5 N²·s.
        let sample = |failed| AgentSample {
            position_error: 1.0,
            clearance: None,
            force_inf: 4.0,
            force_sq: 25.0,
            separation: None,
            avoiding: false,
            saturated: false,
            failed,
            speed: 0.0,
        };
        s.observe(0, (0.0, 0.1), vec![sample(false); n], &[]);
        s.observe(1, (0.1, 0.3), vec![sample(true); n], &[]);
        assert!(
            (s.agents[0].effort - 2.5).abs() < 1e-12,
            "{}",
            s.agents[0].effort
        );
    }

    #[test]
    fn logged_values_are_folded_by_name_for_live_agents_only() {
        let world = World::default_world();
        let n = world.agents.len();
        let mut s = RunSummary::new(&world, "t");
        s.controller_values = ["q_tilde.x", "infeasible", "q_tilde.y"]
            .map(String::from)
            .to_vec();
        let tick =
            |qx: f64, inf: f64| -> Vec<f64> { (0..n).flat_map(|_| [qx, inf, 0.0]).collect() };
        s.observe_logged(0.0, &tick(0.5, 1.0), |_| false);
        s.observe_logged(0.1, &tick(1e-4, 0.0), |i| i == 1);
        s.observe_logged(0.2, &tick(2e-4, 1.0), |i| i == 1);
        // ‖q̃‖ = 0.5 m, then 1e-4 and 2e-4 m: below 1e-3 m from 0.1 s.
        assert_eq!(s.agents[0].inner_settled_since, Some(0.1));
        assert_eq!(s.agents[0].ticks_infeasible, 2);
        assert_eq!(s.agents[0].final_values, [2e-4, 1.0, 0.0]);
        // Agent 1 failed at 0.1 s: its values stop at its last live tick.
        assert_eq!(s.agents[1].final_values, [0.5, 1.0, 0.0]);
        assert_eq!(s.agents[1].ticks_infeasible, 1);
        assert_eq!(s.agents[1].inner_settled_since, None);
        // A tick no law ran (no values) folds nothing.
        s.observe_logged(0.3, &[], |_| false);
        assert_eq!(s.agents[0].final_values, [2e-4, 1.0, 0.0]);
        // A law without q_tilde has no inner-loop settle time at all.
        let mut other = RunSummary::new(&world, "t");
        other.controller_values = vec!["repulsion".into()];
        other.observe_logged(0.0, &vec![0.0; n], |_| false);
        assert_eq!(other.agents[0].inner_settled_since, None);
    }

    #[test]
    fn below_since_restarts_on_every_excursion() {
        let mut s = None;
        for (t, below) in [
            (0.0, false),
            (1.0, true),
            (2.0, true),
            (3.0, false),
            (4.0, true),
            (5.0, true),
        ] {
            below_since(&mut s, t, below);
        }
        assert_eq!(s, Some(4.0));
        below_since(&mut s, 6.0, false);
        assert_eq!(s, None);
    }

    #[test]
    fn a_stall_is_time_above_the_tolerance_without_a_new_minimum_by_the_tolerance() {
        let tol = 0.05;
        let mut slot = None;
        assert_eq!(track_stall(&mut slot, 0.01, 0.0, tol), None);
        assert_eq!(track_stall(&mut slot, 1.0, 1.0, tol), Some(0.0));
        assert_eq!(
            track_stall(&mut slot, 0.99, 2.0, tol),
            Some(1.0),
            "creeping"
        );
        assert_eq!(
            track_stall(&mut slot, 3.0, 3.0, tol),
            Some(2.0),
            "moving away"
        );
        assert_eq!(track_stall(&mut slot, 0.9, 4.0, tol), Some(0.0), "progress");
        assert_eq!(track_stall(&mut slot, 0.04, 5.0, tol), None);
        assert_eq!(slot, None);
    }

    #[test]
    fn settle_times_stand_only_when_held_for_the_window() {
        let mut s = RunSummary {
            t_end: 10.0,
            settle_window: 1.0,
            agents: vec![
                AgentSummary {
                    settled_since: Some(9.5),
                    inner_settled_since: Some(10.0),
                    ..AgentSummary::default()
                },
                AgentSummary {
                    settled_since: Some(9.0),
                    ..AgentSummary::default()
                },
            ],
            ..RunSummary::default()
        };
        s.finish();
        assert_eq!(s.agents[0].settled_since, None);
        assert_eq!(s.agents[0].inner_settled_since, None);
        assert_eq!(s.agents[1].settled_since, Some(9.0));
    }
}
