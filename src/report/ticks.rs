//! The logged ticks as the figures need them, folded in one `/agents`
//! message at a time: decimated series (at most
//! [`MAX_POINTS_PER_SERIES`](super::figures::MAX_POINTS_PER_SERIES) each,
//! extrema kept), a few snapshots of the desired points, where avoidance was
//! active, and the last seconds' errors for `compare`. No message is kept.

use std::collections::VecDeque;

use crate::log::{AgentMsg, AgentsMsg};

use super::figures::{decimate, MAX_POINTS_PER_SERIES};
use super::RMS_WINDOW;

/// A series thinned as it grows: points go into buckets whose extrema are
/// kept; when too many are kept, they are halved and the buckets doubled.
#[derive(Debug, Clone, Default)]
pub(crate) struct Decimator {
    bucket: usize,
    current: Vec<(f64, f64)>,
    kept: Vec<(f64, f64)>,
    keep_x_extrema: bool,
}

impl Decimator {
    fn new(keep_x_extrema: bool) -> Self {
        Decimator {
            bucket: 1,
            keep_x_extrema,
            ..Decimator::default()
        }
    }

    fn push(&mut self, p: (f64, f64)) {
        self.current.push(p);
        if self.current.len() >= self.bucket {
            self.kept
                .extend(decimate(&self.current, 1, self.keep_x_extrema));
            self.current.clear();
            if self.kept.len() > MAX_POINTS_PER_SERIES {
                self.kept = decimate(&self.kept, MAX_POINTS_PER_SERIES / 2, self.keep_x_extrema);
                self.bucket *= 2;
            }
        }
    }

    /// The points kept, in order.
    pub(crate) fn points(&self) -> Vec<(f64, f64)> {
        let mut out = self.kept.clone();
        out.extend(decimate(&self.current, 1, self.keep_x_extrema));
        out
    }
}

/// What a per-agent figure plots.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Quantity {
    Force(usize),
    PositionError,
    QTilde,
    Clearance,
    Theta(usize),
}

const QUANTITIES: usize = 9;

impl Quantity {
    fn index(self) -> usize {
        match self {
            Quantity::Force(axis) => axis.min(1),
            Quantity::PositionError => 2,
            Quantity::QTilde => 3,
            Quantity::Clearance => 4,
            Quantity::Theta(c) => 5 + c.min(3),
        }
    }

    fn of(i: usize, a: &AgentMsg) -> f64 {
        match i {
            0 | 1 => a.force[i],
            2 => a.position_error,
            3 => a.q_tilde[0].hypot(a.q_tilde[1]),
            4 => a.clearance.unwrap_or(f64::NAN),
            _ => a.theta[i - 5],
        }
    }
}

/// One agent's series.
#[derive(Debug, Clone)]
struct AgentSeries {
    values: Vec<Decimator>,
    path: Decimator,
}

/// Snapshots of the desired points kept at most.
const MAX_SNAPSHOTS: usize = 256;

/// Every logged tick, folded.
#[derive(Debug, Clone, Default)]
pub(crate) struct Ticks {
    /// Number of logged ticks.
    pub(crate) count: usize,
    /// Largest number of agents in a tick.
    pub(crate) agents: usize,
    pub(crate) t_first: Option<f64>,
    pub(crate) t_last: f64,
    series: Vec<AgentSeries>,
    max_error: Option<Decimator>,
    max_q_tilde: Option<Decimator>,
    /// `(t, desired points)` every `stride` ticks, and the last tick's.
    snapshots: Vec<(f64, Vec<[f64; 2]>)>,
    last_snapshot: Option<(f64, Vec<[f64; 2]>)>,
    stride: usize,
    /// Positions of agents while avoiding, and which obstacles they avoided.
    pub(crate) avoiding_at: Vec<[f64; 2]>,
    pub(crate) avoided: Vec<bool>,
    /// The last tick's position error per agent.
    pub(crate) final_errors: Vec<f64>,
    /// `(t, Σ error², count)` of the ticks of the last [`RMS_WINDOW`] s.
    tail: VecDeque<(f64, f64, usize)>,
    /// Per quantity: the smallest, median and largest value over all agents
    /// of each tick (the envelope drawn behind the labelled agents).
    envelope: Vec<[Decimator; 3]>,
}

impl Ticks {
    /// Folds one tick in.
    pub(crate) fn add(&mut self, msg: &AgentsMsg) {
        let t = msg.t;
        self.t_first.get_or_insert(t);
        self.t_last = t;
        self.count += 1;
        self.agents = self.agents.max(msg.agents.len());
        while self.series.len() < msg.agents.len() {
            self.series.push(AgentSeries {
                values: (0..QUANTITIES).map(|_| Decimator::new(false)).collect(),
                path: Decimator::new(true),
            });
        }
        for (a, s) in msg.agents.iter().zip(&mut self.series) {
            for (i, d) in s.values.iter_mut().enumerate() {
                d.push((t, Quantity::of(i, a)));
            }
            s.path.push((a.q[0], a.q[1]));
        }
        self.add_extremes(msg);
        self.add_envelope(msg);
        self.add_snapshot(msg);
        self.add_avoidance(msg);
        self.add_tail(msg);
    }

    fn add_extremes(&mut self, msg: &AgentsMsg) {
        if msg.agents.is_empty() {
            return;
        }
        let max =
            |f: fn(&AgentMsg) -> f64| msg.agents.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
        let e = max(|a| a.position_error);
        let q = max(|a| a.q_tilde[0].hypot(a.q_tilde[1]));
        self.max_error
            .get_or_insert_with(|| Decimator::new(false))
            .push((msg.t, e));
        self.max_q_tilde
            .get_or_insert_with(|| Decimator::new(false))
            .push((msg.t, q));
    }

    fn add_envelope(&mut self, msg: &AgentsMsg) {
        if self.envelope.is_empty() {
            self.envelope = (0..QUANTITIES)
                .map(|_| std::array::from_fn(|_| Decimator::new(false)))
                .collect();
        }
        let mut values = Vec::with_capacity(msg.agents.len());
        for (i, env) in self.envelope.iter_mut().enumerate() {
            values.clear();
            values.extend(
                msg.agents
                    .iter()
                    .map(|a| Quantity::of(i, a))
                    .filter(|v| v.is_finite()),
            );
            let n = values.len();
            if n == 0 {
                continue;
            }
            let (_, &mut median, _) = values.select_nth_unstable_by(n / 2, f64::total_cmp);
            let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            env[0].push((msg.t, lo));
            env[1].push((msg.t, median));
            env[2].push((msg.t, hi));
        }
    }

    /// `(t, min)`, `(t, median)` and `(t, max)` of `q` over all agents, per
    /// logged tick, decimated (the upper median for an even count).
    pub(crate) fn envelope(&self, q: Quantity) -> Option<[Vec<(f64, f64)>; 3]> {
        let env = self.envelope.get(q.index())?;
        Some([env[0].points(), env[1].points(), env[2].points()])
    }

    fn add_snapshot(&mut self, msg: &AgentsMsg) {
        let desired: Vec<[f64; 2]> = msg.agents.iter().map(|a| a.desired).collect();
        self.stride = self.stride.max(1);
        if (self.count - 1).is_multiple_of(self.stride) {
            self.snapshots.push((msg.t, desired.clone()));
            if self.snapshots.len() > MAX_SNAPSHOTS {
                // Keep every other one: the stride doubles.
                let mut k = 0;
                self.snapshots.retain(|_| {
                    k += 1;
                    k % 2 == 1
                });
                self.stride *= 2;
            }
        }
        self.last_snapshot = Some((msg.t, desired));
    }

    fn add_avoidance(&mut self, msg: &AgentsMsg) {
        for a in msg.agents.iter().filter(|a| a.avoiding) {
            self.avoiding_at.push(a.q);
            if let Some(j) = a.obstacle {
                if self.avoided.len() <= j {
                    self.avoided.resize(j + 1, false);
                }
                self.avoided[j] = true;
            }
        }
        if self.avoiding_at.len() > 4 * MAX_POINTS_PER_SERIES {
            // Only their extent matters: keep the extreme ones.
            let pts: Vec<(f64, f64)> = self.avoiding_at.iter().map(|p| (p[0], p[1])).collect();
            self.avoiding_at = decimate(&pts, MAX_POINTS_PER_SERIES, true)
                .into_iter()
                .map(|p| [p.0, p.1])
                .collect();
        }
    }

    fn add_tail(&mut self, msg: &AgentsMsg) {
        self.final_errors = msg.agents.iter().map(|a| a.position_error).collect();
        let sum: f64 = msg.agents.iter().map(|a| a.position_error.powi(2)).sum();
        self.tail.push_back((msg.t, sum, msg.agents.len()));
        while self
            .tail
            .front()
            .is_some_and(|&(t0, _, _)| t0 < msg.t - RMS_WINDOW - 1e-9)
        {
            self.tail.pop_front();
        }
    }

    /// `(t, quantity)` of one agent, decimated.
    pub(crate) fn series(&self, agent: usize, q: Quantity) -> Vec<(f64, f64)> {
        self.series
            .get(agent)
            .map_or_else(Vec::new, |s| s.values[q.index()].points())
    }

    /// One agent's path `(x, y)`, decimated.
    pub(crate) fn path(&self, agent: usize) -> Vec<(f64, f64)> {
        self.series
            .get(agent)
            .map_or_else(Vec::new, |s| s.path.points())
    }

    /// `(t, largest position error)` or, with `q_tilde`, the largest ‖q̃‖, per tick.
    pub(crate) fn max_series(&self, q_tilde: bool) -> Vec<(f64, f64)> {
        let d = if q_tilde {
            &self.max_q_tilde
        } else {
            &self.max_error
        };
        d.as_ref().map_or_else(Vec::new, Decimator::points)
    }

    /// The kept snapshot of the desired points nearest to `t`.
    pub(crate) fn desired_near(&self, t: f64) -> Option<(f64, &[[f64; 2]])> {
        self.snapshots
            .iter()
            .chain(self.last_snapshot.iter())
            .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
            .map(|(t, d)| (*t, d.as_slice()))
    }

    /// RMS position error over the agents and the last [`RMS_WINDOW`] s, and
    /// the window it covers.
    pub(crate) fn tail_rms(&self) -> (f64, (f64, f64)) {
        let (sum, n) = self
            .tail
            .iter()
            .fold((0.0, 0usize), |(s, n), &(_, v, k)| (s + v, n + k));
        let start = self.tail.front().map_or(self.t_last, |x| x.0);
        let rms = if n > 0 {
            (sum / n as f64).sqrt()
        } else {
            f64::NAN
        };
        (rms, (start, self.t_last))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn agent(id: usize, error: f64, clearance: Option<f64>) -> AgentMsg {
        AgentMsg {
            id,
            q: [0.0; 2],
            v: [0.0; 2],
            q_r: [0.0; 2],
            v_r: [0.0; 2],
            q_tilde: [0.0; 2],
            sigma: [0.0; 2],
            force: [id as f64, 0.0],
            theta: [1.0; 4],
            clearance,
            obstacle: clearance.map(|_| 0),
            avoiding: false,
            saturated: false,
            desired: [0.0; 2],
            position_error: error,
            failed: false,
            measured_q: None,
            measured_v: None,
            obstacle_velocity: None,
            speed: 0.0,
        }
    }

    #[test]
    fn the_envelope_is_min_median_max_over_all_agents_per_tick() {
        let mut ticks = Ticks::default();
        for k in 0..3 {
            let t = k as f64 * 0.1;
            let errors = [3.0, 0.5 + t, 9.0, 1.0, 2.0];
            let agents = errors
                .iter()
                .enumerate()
                // Agents without a clearance are left out of its envelope.
                .map(|(i, &e)| agent(i, e, (i % 2 == 0).then_some(10.0 * i as f64)))
                .collect();
            ticks.add(&AgentsMsg { t, agents });
        }
        let [lo, mid, hi] = ticks.envelope(Quantity::PositionError).unwrap();
        assert_eq!(lo, [(0.0, 0.5), (0.1, 0.6), (0.2, 0.7)]);
        assert_eq!(mid, [(0.0, 2.0), (0.1, 2.0), (0.2, 2.0)]);
        assert_eq!(hi, [(0.0, 9.0), (0.1, 9.0), (0.2, 9.0)]);
        let [lo, mid, hi] = ticks.envelope(Quantity::Clearance).unwrap();
        assert_eq!(
            (lo[0], mid[0], hi[0]),
            ((0.0, 0.0), (0.0, 20.0), (0.0, 40.0))
        );
        let [_, mid, _] = ticks.envelope(Quantity::Force(0)).unwrap();
        assert_eq!(mid[2], (0.2, 2.0));
    }

    #[test]
    fn a_long_series_stays_short_and_keeps_its_peak() {
        let mut d = Decimator::new(false);
        for i in 0..1_000_000 {
            let y = if i == 654_321 {
                100.0
            } else {
                (i as f64 * 1e-3).sin()
            };
            d.push((i as f64, y));
        }
        let pts = d.points();
        assert!(
            pts.len() <= MAX_POINTS_PER_SERIES + 8,
            "{} points",
            pts.len()
        );
        assert!(pts.iter().any(|p| p.1 == 100.0), "the peak survives");
        assert_eq!(pts.first().unwrap().0, 0.0);
        assert_eq!(pts.last().unwrap().0, 999_999.0);
    }
}
