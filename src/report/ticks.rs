//! The logged ticks as the figures need them, folded in one `/agents` (and
//! `/controller`) message at a time: decimated series (at most
//! [`MAX_POINTS_PER_SERIES`](super::figures::MAX_POINTS_PER_SERIES) each,
//! extrema kept), a few snapshots of the desired points, where avoidance was
//! active, and the last seconds' errors for `compare`. No message is kept.

use std::collections::VecDeque;

use crate::log::{AgentMsg, AgentsMsg, ControllerTick};
// The law's values the `QTilde` figure plots (the NSB law's, `orca`'s), by their `/controller` names.
use crate::run::Q_TILDE;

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

const THETA: [&str; 4] = [
    "theta.mass",
    "theta.damping",
    "theta.bias_x",
    "theta.bias_y",
];

/// Whether quantity `i` is one of the law's values (from `/controller`).
fn of_law(i: usize) -> bool {
    i == 3 || i >= 5
}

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

    /// Quantity `i` of `/agents` (not [`of_law`]).
    fn of(i: usize, a: &AgentMsg) -> f64 {
        match i {
            0 | 1 => a.force()[i],
            2 => a.position_error(),
            _ => a.clearance_m().unwrap_or(f64::NAN),
        }
    }

    /// Quantity `i` ([`of_law`]) of each agent of a `/controller` tick with
    /// values `names`, into `out`; `false` when the law logs none of it.
    fn of_law(i: usize, tick: &ControllerTick, names: &[String], out: &mut Vec<f64>) -> bool {
        let at = |n: &str| names.iter().position(|m| m == n);
        let width = names.len();
        out.clear();
        if width == 0 {
            return false;
        }
        let agents = tick.values.chunks_exact(width);
        if i == 3 {
            let Some((x, y)) = at(Q_TILDE[0]).zip(at(Q_TILDE[1])) else {
                return false;
            };
            out.extend(agents.map(|v| v[x].hypot(v[y])));
        } else {
            let Some(j) = at(THETA[i - 5]) else {
                return false;
            };
            out.extend(agents.map(|v| v[j]));
        }
        true
    }
}

/// One agent's series.
#[derive(Debug, Clone)]
struct AgentSeries {
    values: Vec<Decimator>,
    path: Decimator,
}

/// Snapshots kept at most; past it, their time grid coarsens.
const MAX_SNAPSHOTS: usize = 64;

/// Step of the snapshots' time grid at `level`, s: 0.01, 0.05, 0.1, 0.5, 1, 5…
/// Each step divides the next, so a coarser grid keeps a subset of the
/// snapshots; and every time-mark step (1, 2 or 5 × 10^k, at least 4 steps
/// of the grid, see `trajectories`) is a multiple of the grid's step, so a
/// time mark always has the snapshot of the first tick at or after it.
fn grid_step(level: u32) -> f64 {
    let decade = 10f64.powi(level as i32 / 2 - 2);
    if level % 2 == 1 {
        5.0 * decade
    } else {
        decade
    }
}

/// Whether a multiple of `step` lies in `(a, b]` (with a little slack for
/// the rounding of tick times).
fn crosses(a: f64, b: f64, step: f64) -> bool {
    (b / step + 1e-6).floor() > (a / step + 1e-6).floor()
}

/// Where the agents and their desired points were at one tick.
#[derive(Debug, Clone)]
pub(crate) struct Snapshot {
    pub(crate) t: f64,
    pub(crate) q: Vec<[f64; 2]>,
    pub(crate) desired: Vec<[f64; 2]>,
}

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
    /// The first tick, and the first tick at or after each multiple of
    /// [`grid_step`]`(grid_level)`; and the last tick.
    snapshots: Vec<Snapshot>,
    last_snapshot: Option<Snapshot>,
    grid_level: u32,
    /// Per agent: the time and position of its first tick logged as failed.
    pub(crate) failed: Vec<Option<(f64, [f64; 2])>>,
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
                if !of_law(i) {
                    d.push((t, Quantity::of(i, a)));
                }
            }
            let [x, y] = a.q();
            s.path.push((x, y));
        }
        self.failed.resize(self.series.len(), None);
        for (a, f) in msg.agents.iter().zip(&mut self.failed) {
            if a.failed && f.is_none() {
                *f = Some((t, a.q()));
            }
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
        let e = max(|a| a.position_error());
        self.max_error
            .get_or_insert_with(|| Decimator::new(false))
            .push((msg.t, e));
    }

    /// Folds in one `/controller` message (its values named `names`): the
    /// law's quantities of the figures, where the law logs them.
    pub(crate) fn add_controller(&mut self, tick: &ControllerTick, names: &[String]) {
        let t = tick.t;
        let mut values = Vec::new();
        for i in (0..QUANTITIES).filter(|&i| of_law(i)) {
            if !Quantity::of_law(i, tick, names, &mut values) || values.is_empty() {
                continue;
            }
            while self.series.len() < values.len() {
                self.series.push(AgentSeries {
                    values: (0..QUANTITIES).map(|_| Decimator::new(false)).collect(),
                    path: Decimator::new(true),
                });
            }
            for (s, &v) in self.series.iter_mut().zip(&values) {
                s.values[i].push((t, v));
            }
            if i == Quantity::QTilde.index() {
                let q = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                self.max_q_tilde
                    .get_or_insert_with(|| Decimator::new(false))
                    .push((t, q));
            }
            self.push_envelope(i, t, &mut values);
        }
    }

    fn add_envelope(&mut self, msg: &AgentsMsg) {
        let mut values = Vec::with_capacity(msg.agents.len());
        for i in (0..QUANTITIES).filter(|&i| !of_law(i)) {
            values.clear();
            values.extend(msg.agents.iter().map(|a| Quantity::of(i, a)));
            self.push_envelope(i, msg.t, &mut values);
        }
    }

    /// The smallest, median and largest of the finite `values` of quantity `i` at `t`.
    fn push_envelope(&mut self, i: usize, t: f64, values: &mut Vec<f64>) {
        if self.envelope.is_empty() {
            self.envelope = (0..QUANTITIES)
                .map(|_| std::array::from_fn(|_| Decimator::new(false)))
                .collect();
        }
        values.retain(|v| v.is_finite());
        let n = values.len();
        if n == 0 {
            return;
        }
        let (_, &mut median, _) = values.select_nth_unstable_by(n / 2, f64::total_cmp);
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let env = &mut self.envelope[i];
        env[0].push((t, lo));
        env[1].push((t, median));
        env[2].push((t, hi));
    }

    /// `(t, min)`, `(t, median)` and `(t, max)` of `q` over all agents, per
    /// logged tick, decimated (the upper median for an even count).
    pub(crate) fn envelope(&self, q: Quantity) -> Option<[Vec<(f64, f64)>; 3]> {
        let env = self.envelope.get(q.index())?;
        Some([env[0].points(), env[1].points(), env[2].points()])
    }

    fn add_snapshot(&mut self, msg: &AgentsMsg) {
        let snap = Snapshot {
            t: msg.t,
            q: msg.agents.iter().map(AgentMsg::q).collect(),
            desired: msg.agents.iter().map(AgentMsg::desired).collect(),
        };
        let prev = self.last_snapshot.as_ref().map(|s| s.t);
        let take = prev.is_none_or(|p| crosses(p, msg.t, grid_step(self.grid_level)));
        if take {
            self.snapshots.push(snap.clone());
            while self.snapshots.len() > MAX_SNAPSHOTS {
                self.coarsen();
            }
        }
        self.last_snapshot = Some(snap);
    }

    /// Keeps the snapshots of the next coarser grid: the first one, and each
    /// one a grid point lies before (since its predecessor).
    fn coarsen(&mut self) {
        self.grid_level += 1;
        let step = grid_step(self.grid_level);
        let times: Vec<f64> = self.snapshots.iter().map(|s| s.t).collect();
        let mut i = 0;
        self.snapshots.retain(|_| {
            i += 1;
            i == 1 || crosses(times[i - 2], times[i - 1], step)
        });
    }

    /// The snapshot of the first tick at or after `t` (the last tick's
    /// when `t` is later), if it was kept.
    pub(crate) fn snapshot_at(&self, t: f64) -> Option<&Snapshot> {
        let eps = 1e-9 * t.abs().max(1.0);
        let first_after = self
            .snapshots
            .iter()
            .chain(self.last_snapshot.iter())
            .find(|s| s.t >= t - eps)?;
        // Kept snapshots hold every grid point's first tick; a later one is
        // the right one only if no unkept tick lies between.
        let step = grid_step(self.grid_level);
        let on_grid = ((t / step).round() - t / step).abs() < 1e-6;
        let last = self.last_snapshot.as_ref().map(|s| s.t);
        let is_first = self.t_first.is_some_and(|t0| t <= t0 + eps);
        (on_grid || is_first || Some(first_after.t) == last).then_some(first_after)
    }

    fn add_avoidance(&mut self, msg: &AgentsMsg) {
        for a in msg.agents.iter().filter(|a| a.avoiding) {
            self.avoiding_at.push(a.q());
            if let Some(j) = a.obstacle.map(|j| j as usize) {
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
        self.final_errors = msg.agents.iter().map(AgentMsg::position_error).collect();
        let sum: f64 = msg.agents.iter().map(|a| a.position_error().powi(2)).sum();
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

    /// `(t, largest position error)` or, with `q_tilde`, the largest ‖q̃‖ the
    /// law logged (`q_tilde.x`/`.y` of `/controller`; empty for a law that
    /// logs none), per tick.
    pub(crate) fn max_series(&self, q_tilde: bool) -> Vec<(f64, f64)> {
        let d = if q_tilde {
            &self.max_q_tilde
        } else {
            &self.max_error
        };
        d.as_ref().map_or_else(Vec::new, Decimator::points)
    }

    /// Step of the snapshots' time grid now, s.
    pub(crate) fn snapshot_step(&self) -> f64 {
        grid_step(self.grid_level)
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

    /// Values that f32 holds exactly, so the expected numbers are the ones written.
    fn agent(id: usize, error: f32, clearance: Option<f32>) -> AgentMsg {
        AgentMsg {
            force: Some(crate::log::proto::Vec2 {
                x: id as f32,
                y: 0.0,
            }),
            clearance,
            obstacle: clearance.map(|_| 0),
            position_error: error,
            ..AgentMsg::default()
        }
    }

    #[test]
    fn the_envelope_is_min_median_max_over_all_agents_per_tick() {
        let mut ticks = Ticks::default();
        for k in 0..3 {
            let t = k as f64 * 0.1;
            let errors = [3.0, 0.5 + 0.25 * k as f32, 9.0, 1.0, 2.0];
            let agents = errors
                .iter()
                .enumerate()
                // Agents without a clearance are left out of its envelope.
                .map(|(i, &e)| agent(i, e, (i % 2 == 0).then_some(10.0 * i as f32)))
                .collect();
            ticks.add(&AgentsMsg { t, agents });
        }
        let [lo, mid, hi] = ticks.envelope(Quantity::PositionError).unwrap();
        assert_eq!(lo, [(0.0, 0.5), (0.1, 0.75), (0.2, 1.0)]);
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
    fn the_laws_quantities_are_read_by_name_from_controller() {
        let mut ticks = Ticks::default();
        let names = ["q_tilde.x", "theta.mass", "q_tilde.y"].map(String::from);
        // Two agents: q̃ = (3, 4), norm 5, and (0, 0); masses 1.5 and 2.
        let values = vec![3.0, 1.5, 4.0, 0.0, 2.0, 0.0];
        ticks.add_controller(&ControllerTick { t: 0.5, values }, &names);
        assert_eq!(ticks.series(0, Quantity::QTilde), [(0.5, 5.0)]);
        assert_eq!(ticks.series(1, Quantity::QTilde), [(0.5, 0.0)]);
        assert_eq!(ticks.series(1, Quantity::Theta(0)), [(0.5, 2.0)]);
        assert_eq!(ticks.max_series(true), [(0.5, 5.0)]);
        assert!(
            ticks.series(0, Quantity::Theta(1)).is_empty(),
            "no theta.damping"
        );
        // A law that logs neither: no inner-loop series.
        let mut other = Ticks::default();
        let values = vec![1.0, 2.0];
        other.add_controller(&ControllerTick { t: 0.5, values }, &["repulsion".into()]);
        assert!(other.max_series(true).is_empty());
        assert!(other.series(0, Quantity::QTilde).is_empty());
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

    #[test]
    fn a_long_run_keeps_a_snapshot_at_every_round_time() {
        // 100 s logged at 50 Hz: snapshots stay few, and each of 0, 20, … 100 s
        // has the one of its own tick.
        let mut ticks = Ticks::default();
        for k in 0..=5000 {
            let t = k as f64 * 0.02;
            let mut a = agent(0, 0.0, None);
            a.q = Some(crate::math::Vec2::new(t, 0.0).into());
            a.failed = t >= 33.3;
            ticks.add(&AgentsMsg { t, agents: vec![a] });
        }
        assert!(ticks.snapshots.len() <= MAX_SNAPSHOTS);
        for mark in [0.0, 20.0, 40.0, 60.0, 80.0, 100.0] {
            let s = ticks.snapshot_at(mark).expect("a snapshot at the mark");
            assert!((s.t - mark).abs() < 1e-9, "{} for {mark}", s.t);
            assert!((s.q[0][0] - mark).abs() < 1e-9);
        }
        assert!(ticks.snapshot_step() <= 5.0);
        let (t, q) = ticks.failed[0].expect("the failure is recorded");
        // The position as logged: t in f32.
        assert!(
            (t - 33.3).abs() < 0.011 && q[0] == f64::from(t as f32),
            "{t}"
        );
    }
}
