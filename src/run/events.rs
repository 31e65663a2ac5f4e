//! What changed during a run: transitions and first violations, per agent,
//! as the `/events` records the log writes.

use foxglove::messages::log::Level;

use super::checks::show_past;
use super::summary::{track_stall, INFEASIBLE, TIME_SLACK};
use crate::log::{Collision, Event, Extreme};
use crate::sim::{NetworkTick, Tick};
use crate::world::Checks;

/// Saturation episodes closer than this are one `saturation` event, s: under
/// sensor noise the force touches its bound and leaves it every few ticks
/// (noisy-obstacles wrote 17,803 events, up to 398 a second, one per touch).
pub(crate) const SATURATION_GAP: f64 = 0.5;

/// An agent's saturation episodes being merged: from `start` to `last` (its
/// latest tick at the bound), `episodes` touches of the bound, `ticks` at it.
#[derive(Debug, Clone, Copy)]
struct Saturation {
    start: f64,
    last: f64,
    episodes: u64,
    ticks: u64,
    /// At the bound in the latest tick.
    now: bool,
}

impl Saturation {
    /// The one event of a merged episode, when it is over at `t`.
    fn event(&self, i: usize, t: f64, dt: f64) -> Event {
        let span = self.last - self.start + dt;
        Event::new(
            t,
            Level::Info,
            "saturation",
            format!(
                "agent {i}: force at its bound from t = {:.3} s to {:.3} s: {} episode(s) merged (gaps < {SATURATION_GAP} s), {} ticks at the bound ({:.1} % of the span)",
                self.start,
                self.last + dt,
                self.episodes,
                self.ticks,
                100.0 * self.ticks as f64 * dt / span
            ),
        )
    }
}

impl Saturation {
    /// The one event of a merged episode of infeasible QPs, when it is over at `t`.
    fn infeasible_event(&self, i: usize, t: f64, dt: f64) -> Event {
        Event::new(
            t,
            Level::Warning,
            "infeasible",
            format!(
                "agent {i}: barrier QP infeasible from t = {:.3} s to {:.3} s: {} episode(s) merged (gaps < {SATURATION_GAP} s), {} ticks on the least-violating input",
                self.start,
                self.last + dt,
                self.episodes,
                self.ticks,
            ),
        )
    }
}

/// Watches ticks for transitions and first violations, per agent.
pub(crate) struct EventTracker {
    avoiding: Vec<Option<usize>>,
    saturation: Vec<Option<Saturation>>,
    /// Per agent, the episode of infeasible QPs being merged (a law logging [`INFEASIBLE`]).
    infeasible: Vec<Option<Saturation>>,
    dt: f64,
    clearance_violated: Vec<bool>,
    force_violated: Vec<bool>,
    separation_violated: Vec<bool>,
    formation_violated: Vec<bool>,
    /// Per agent, the stall being tracked (see [`track_stall`])
    /// and whether it has been reported.
    stall: Vec<Option<Extreme>>,
    stall_reported: Vec<bool>,
    checks: Checks,
    network: NetworkEvents,
}

/// The communication graph's transitions and first violations.
#[derive(Debug, Clone, Default)]
struct NetworkEvents {
    /// Since when the graph has been disconnected (`None`: connected or not yet seen).
    disconnected_since: Option<f64>,
    connectivity_violated: bool,
    disconnected_violated: bool,
}

impl EventTracker {
    pub(crate) fn new(checks: &Checks, n: usize, dt: f64) -> EventTracker {
        EventTracker {
            avoiding: vec![None; n],
            saturation: vec![None; n],
            infeasible: vec![None; n],
            dt,
            clearance_violated: vec![false; n],
            force_violated: vec![false; n],
            separation_violated: vec![false; n],
            formation_violated: vec![false; n],
            stall: vec![None; n],
            stall_reported: vec![false; n],
            checks: checks.clone(),
            network: NetworkEvents::default(),
        }
    }

    /// The events of one tick, appended to `out`; `collisions` are this tick's new contacts.
    pub(crate) fn observe(&mut self, tick: &Tick, collisions: &[Collision], out: &mut Vec<Event>) {
        let t = tick.t;
        if let Some(net) = &tick.network {
            self.network_tick(t, net, out);
        }
        for &i in tick.failing {
            out.push(Event::new(
                t,
                Level::Warning,
                "failure",
                format!("agent {i}: failed (fail_at); uncontrolled from now on, an obstacle to the others"),
            ));
        }
        let width = tick.logged_names.len();
        let infeasible_at = tick.logged_names.iter().position(|&n| n == INFEASIBLE);
        for (i, a) in tick.agents.iter().enumerate() {
            if a.failed {
                // A failed agent's open saturation episode ends with it.
                if let Some(s) = self.saturation[i].take() {
                    out.push(s.event(i, t, self.dt));
                }
                if let Some(s) = self.infeasible[i].take() {
                    out.push(s.infeasible_event(i, t, self.dt));
                }
                continue;
            }
            if let Some(j) = infeasible_at {
                let on = tick.logged.get(i * width + j).is_some_and(|&x| x > 0.0);
                if let Some(s) = merge_tick(&mut self.infeasible[i], t, on) {
                    out.push(s.infeasible_event(i, t, self.dt));
                }
            }
            let c = &a.command;
            let obstacle = a.near.filter(|_| c.avoiding).map(|n| n.obstacle);
            if obstacle != self.avoiding[i] {
                let clearance = a.near.map_or(f64::NAN, |n| n.clearance);
                let message = match (self.avoiding[i], obstacle) {
                    (_, Some(o)) => format!(
                        "agent {i}: avoidance active for obstacle {o}, clearance {clearance:.3} m"
                    ),
                    (Some(o), None) => format!(
                        "agent {i}: avoidance inactive (obstacle {o}), clearance {clearance:.3} m"
                    ),
                    (None, None) => unreachable!("only a change gets here"),
                };
                out.push(Event::new(t, Level::Info, "avoidance", message));
                self.avoiding[i] = obstacle;
            }
            self.saturation_tick(i, t, c.saturated, out);
            if let Some(n) = a.near {
                if n.clearance < self.checks.min_clearance && !self.clearance_violated[i] {
                    self.clearance_violated[i] = true;
                    out.push(Event::new(
                        t,
                        Level::Error,
                        "constraint",
                        format!(
                            "agent {i}: clearance {} m to obstacle {} below min_clearance {} m",
                            show_past(n.clearance, self.checks.min_clearance, true, 3),
                            n.obstacle,
                            self.checks.min_clearance
                        ),
                    ));
                }
            }
            let tol = self.checks.formation_tolerance;
            let after = self.checks.settle_by.is_some_and(|by| t >= by);
            if after && a.position_error >= tol && !self.formation_violated[i] {
                self.formation_violated[i] = true;
                out.push(Event::new(
                    t,
                    Level::Error,
                    "constraint",
                    format!(
                        "agent {i}: position error {} m above formation_tolerance {tol} m after settle_by",
                        show_past(a.position_error, tol, false, 4)
                    ),
                ));
            }
            if let (Some(limit), Some((d, j))) = (self.checks.min_separation, a.nearest_agent) {
                if d < limit && !self.separation_violated[i] {
                    self.separation_violated[i] = true;
                    out.push(Event::new(
                        t,
                        Level::Error,
                        "constraint",
                        format!(
                            "agent {i}: separation {} m to agent {j} below min_separation {limit} m",
                            show_past(d, limit, true, 3)
                        ),
                    ));
                }
            }
            if let Some(limit) = self.checks.max_stall {
                let tracked = track_stall(&mut self.stall[i], a.position_error, t, tol);
                match tracked {
                    Some(d) if d >= limit - TIME_SLACK => {
                        if !self.stall_reported[i] {
                            self.stall_reported[i] = true;
                            let near = a.near.map_or(String::new(), |n| {
                                format!(
                                    "; nearest obstacle {} at clearance {:.3} m",
                                    n.obstacle, n.clearance
                                )
                            });
                            out.push(Event::new(
                                t,
                                Level::Error,
                                "stalled",
                                format!(
                                    "agent {i}: stalled since t = {:.3} s: position error {:.4} m above formation_tolerance {tol} m with no new minimum for {:.3} s (max_stall {limit} s){near}",
                                    t - d,
                                    a.position_error,
                                    d,
                                ),
                            ));
                        }
                    }
                    // Progress (0: a new minimum) or being back within the tolerance ends the stall.
                    Some(d) => self.stall_reported[i] &= d > 0.0,
                    None => self.stall_reported[i] = false,
                }
            }
            let f = crate::math::inf_norm(c.force);
            if f > self.checks.max_force && !self.force_violated[i] {
                self.force_violated[i] = true;
                out.push(Event::new(
                    t,
                    Level::Error,
                    "constraint",
                    format!(
                        "agent {i}: |τ|∞ = {} N above max_force {} N",
                        show_past(f, self.checks.max_force, false, 3),
                        self.checks.max_force
                    ),
                ));
            }
        }
        for c in collisions {
            // Stamped like the summary's contact (the end of its step), so the
            // event and `check` give the same time.
            let failed = |body: &str| {
                body.strip_prefix("agent ")
                    .and_then(|i| i.parse::<usize>().ok())
                    .is_none_or(|i| tick.agents.get(i).is_none_or(|a| a.failed))
            };
            let note = if failed(&c.first) && failed(&c.second) {
                " (a failed agent: not counted by no_collisions)"
            } else {
                ""
            };
            out.push(Event::new(
                c.t,
                Level::Warning,
                "collision",
                format!(
                    "collision: {} touched {} at t = {:.3} s{note}",
                    c.first,
                    c.second,
                    super::checks::tick_time(c.t, self.dt)
                ),
            ));
        }
    }

    /// One tick of agent `i`'s saturation: touches of the bound closer than
    /// [`SATURATION_GAP`] merge; a merged episode is one event, when it is over.
    fn saturation_tick(&mut self, i: usize, t: f64, saturated: bool, out: &mut Vec<Event>) {
        if let Some(s) = merge_tick(&mut self.saturation[i], t, saturated) {
            out.push(s.event(i, t, self.dt));
        }
    }

    /// The graph's events of one tick: disconnected / reconnected, and the first
    /// tick past `min_connectivity` or `max_disconnected`.
    fn network_tick(&mut self, t: f64, net: &NetworkTick, out: &mut Vec<Event>) {
        let s = &mut self.network;
        let edges = net.graph.edge_count();
        match (net.components > 1, s.disconnected_since) {
            (true, None) => {
                s.disconnected_since = Some(t);
                out.push(Event::new(
                    t,
                    Level::Warning,
                    "network",
                    format!(
                        "communication graph disconnected: {} components, {edges} links",
                        net.components
                    ),
                ));
            }
            (false, Some(since)) => {
                s.disconnected_since = None;
                out.push(Event::new(
                    t,
                    Level::Info,
                    "network",
                    format!(
                        "communication graph reconnected after {:.3} s disconnected, {edges} links",
                        t - since
                    ),
                ));
            }
            _ => {}
        }
        if let (Some(limit), Some(l2)) = (self.checks.min_connectivity, net.connectivity) {
            if l2 < limit && !s.connectivity_violated {
                s.connectivity_violated = true;
                out.push(Event::new(
                    t,
                    Level::Error,
                    "constraint",
                    format!(
                        "algebraic connectivity {} below min_connectivity {limit}",
                        show_past(l2, limit, true, 4)
                    ),
                ));
            }
        }
        if let (Some(limit), Some(since)) = (self.checks.max_disconnected, s.disconnected_since) {
            let span = t + self.dt - since;
            if span > limit + TIME_SLACK && !s.disconnected_violated {
                s.disconnected_violated = true;
                out.push(Event::new(
                    t,
                    Level::Error,
                    "constraint",
                    format!("communication graph disconnected for {span:.3} s since t = {since:.3} s, above max_disconnected {limit} s"),
                ));
            }
        }
    }

    /// At the run's end `t`: the saturation (and infeasible) episodes still open.
    pub(crate) fn finish(&mut self, t: f64, out: &mut Vec<Event>) {
        for (i, s) in self.saturation.iter_mut().enumerate() {
            if let Some(s) = s.take() {
                out.push(s.event(i, t, self.dt));
            }
        }
        for (i, s) in self.infeasible.iter_mut().enumerate() {
            if let Some(s) = s.take() {
                out.push(s.infeasible_event(i, t, self.dt));
            }
        }
    }
}

/// One tick of a merged episode in `slot` (on or off at `t`): episodes closer
/// than [`SATURATION_GAP`] merge; returns the merged one when it is over.
fn merge_tick(slot: &mut Option<Saturation>, t: f64, on: bool) -> Option<Saturation> {
    match (slot.as_mut(), on) {
        (None, true) => {
            *slot = Some(Saturation {
                start: t,
                last: t,
                episodes: 1,
                ticks: 1,
                now: true,
            })
        }
        (Some(s), true) => {
            s.episodes += !s.now as u64;
            s.ticks += 1;
            s.last = t;
            s.now = true;
        }
        (Some(s), false) => {
            s.now = false;
            if t - s.last >= SATURATION_GAP - TIME_SLACK {
                return slot.take();
            }
        }
        (None, false) => {}
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec2;
    use crate::sim::{AgentCommand, AgentTick, Metrics};

    #[test]
    fn a_violation_by_less_than_the_printed_digits_still_shows() {
        let w = crate::world::World::default_world();
        let mut checks = w.checks.clone();
        checks.min_separation = Some(0.5);
        let mut tracker = EventTracker::new(&checks, 1, 0.005);
        let agent = AgentTick {
            q: Vec2::ZERO,
            v: Vec2::ZERO,
            desired: Vec2::ZERO,
            position_error: 0.0,
            near: None,
            command: AgentCommand {
                force: Vec2::ZERO,
                avoiding: false,
                saturated: false,
            },
            disturbance: Vec2::ZERO,
            nearest_agent: Some((0.49996, 1)),
            failed: false,
            measured: None,
        };
        let agents = [agent];
        let tick = Tick {
            k: 0,
            t: 0.0,
            agents: &agents,
            metrics: Metrics::default(),
            contacts: &[],
            failing: &[],
            network: None,
            logged_names: &[],
            logged: &[],
        };
        let mut out = Vec::new();
        tracker.observe(&tick, &[], &mut out);
        assert_eq!(out.len(), 1, "{out:?}");
        assert_eq!(
            out[0].message,
            "agent 0: separation 0.49996 m to agent 1 below min_separation 0.5 m"
        );
    }
}
