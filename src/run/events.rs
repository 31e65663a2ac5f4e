//! What changed during a run: transitions and first violations, per agent,
//! as the `/events` records the log writes.

use foxglove::messages::log::Level;

use super::checks::show_past;
use super::summary::{track_stall, TIME_SLACK};
use crate::log::{Collision, Event, Extreme};
use crate::sim::Tick;
use crate::world::Checks;

/// Watches ticks for transitions and first violations, per agent.
pub(crate) struct EventTracker {
    avoiding: Vec<Option<usize>>,
    saturated: Vec<bool>,
    clearance_violated: Vec<bool>,
    force_violated: Vec<bool>,
    separation_violated: Vec<bool>,
    formation_violated: Vec<bool>,
    /// Per agent, the stall being tracked (see [`track_stall`])
    /// and whether it has been reported.
    stall: Vec<Option<Extreme>>,
    stall_reported: Vec<bool>,
    checks: Checks,
}

impl EventTracker {
    pub(crate) fn new(checks: &Checks, n: usize) -> EventTracker {
        EventTracker {
            avoiding: vec![None; n],
            saturated: vec![false; n],
            clearance_violated: vec![false; n],
            force_violated: vec![false; n],
            separation_violated: vec![false; n],
            formation_violated: vec![false; n],
            stall: vec![None; n],
            stall_reported: vec![false; n],
            checks: checks.clone(),
        }
    }

    /// The events of one tick, appended to `out`; `collisions` are this tick's new contacts.
    pub(crate) fn observe(&mut self, tick: &Tick, collisions: &[Collision], out: &mut Vec<Event>) {
        let t = tick.t;
        for &i in tick.failing {
            out.push(Event::new(
                t,
                Level::Warning,
                "failure",
                format!("agent {i}: failed (fail_at); uncontrolled from now on, an obstacle to the others"),
            ));
        }
        for (i, a) in tick.agents.iter().enumerate() {
            if a.failed {
                continue;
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
            if c.saturated != self.saturated[i] {
                let what = if c.saturated { "started" } else { "ended" };
                let message = format!(
                    "agent {i}: force saturation {what}, τ = [{:.3}, {:.3}] N",
                    c.force.x, c.force.y
                );
                out.push(Event::new(t, Level::Info, "saturation", message));
                self.saturated[i] = c.saturated;
            }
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
                            out.push(Event::new(
                                t,
                                Level::Error,
                                "stalled",
                                format!(
                                    "agent {i}: stalled: position error {:.4} m above formation_tolerance {tol} m with no new minimum for {:.3} s (since t = {:.3} s, max_stall {limit} s)",
                                    a.position_error,
                                    d,
                                    t - d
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
            out.push(Event::new(
                t,
                Level::Warning,
                "collision",
                format!("collision: {} touched {}", c.first, c.second),
            ));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::AgentCommand;
    use crate::math::Vec2;
    use crate::sim::{AgentTick, Metrics};

    #[test]
    fn a_violation_by_less_than_the_printed_digits_still_shows() {
        let w = crate::world::World::default_world();
        let mut checks = w.checks.clone();
        checks.min_separation = Some(0.5);
        let mut tracker = EventTracker::new(&checks, 1);
        let agent = AgentTick {
            q: Vec2::ZERO,
            v: Vec2::ZERO,
            desired: Vec2::ZERO,
            position_error: 0.0,
            near: None,
            command: AgentCommand {
                q_r: Vec2::ZERO,
                q_tilde: Vec2::ZERO,
                v_r: Vec2::ZERO,
                a_r: Vec2::ZERO,
                sigma: Vec2::ZERO,
                force: Vec2::ZERO,
                theta: [1.0, 0.0, 0.0, 0.0],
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
