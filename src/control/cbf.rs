//! The `cbf` baseline: a nominal PD formation tracker filtered, per agent and
//! per tick, by a control barrier function QP for double integrators.
//!
//! The barrier is the braking-distance certificate of L. Wang, A. D. Ames,
//! M. Egerstedt, "Safety barrier certificates for collisions-free multirobot
//! systems", IEEE Trans. Robotics 33(3), 2017: for a pair at distance `c`
//! that must stay beyond `D_s`, with closing rate `ċ = r̂·Δv` and a combined
//! braking acceleration `A`,
//! `h = √(2A(c − D_s)) + r̂·Δv`, kept by `ḣ ≥ −γ h³` (their class-K choice).
//! `ḣ` is affine in the agent's acceleration `u`, so each barrier is one
//! half-plane `−r̂·u ≤ b`; the QP is `min ‖u − u_nom‖²` over those and the
//! box `|u_x|, |u_y| ≤ max_force/m` (docs/controllers.md has the algebra).

use super::seam::{ControlInput, ControlOutput, FormationController};
use crate::geometry::Nearest;
use crate::math::Vec2;
use crate::world::{CbfParams, World};

/// The gap `c − D_s`, m, below which the barrier is taken at this gap: keeps
/// `√` and its derivative finite once the safe distance is crossed (the
/// constraint then asks for the hardest push away, usually infeasible).
const MIN_GAP: f64 = 1e-6;

/// Slack, m/s², on a constraint `a·u ≤ b` when checking a point against it.
const FEASIBLE_SLACK: f64 = 1e-9;

/// The logged per-agent values, in order: the smallest barrier value of the
/// tick (m/s, 0 with no constraint), the number of barrier constraints, 1
/// when this tick's QP was infeasible (the events and summary read
/// `infeasible`), and the agent's infeasible ticks so far.
pub(crate) const LOGGED: &[&str] = &[
    "barrier_min",
    "constraints",
    "infeasible",
    "infeasible_ticks",
];

/// One barrier: a pair (agent and obstacle, or two agents) at `gap` beyond
/// its safe distance, `away` the unit vector from the other towards the
/// agent, `dv` the agent's velocity relative to the other's, `brake` the
/// braking acceleration `A` the barrier counts on, `curvature` `1/‖Δp‖` for
/// two discs (0 for an obstacle: the term it scales is ≥ 0 for a convex
/// shape, so leaving it out is conservative, and exact for a straight edge).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Barrier {
    pub gap: f64,
    pub away: Vec2,
    pub dv: Vec2,
    pub brake: f64,
    pub curvature: f64,
}

impl Barrier {
    /// `h = √(2A(c − D_s)) + r̂·Δv`, m/s.
    pub(crate) fn h(&self) -> f64 {
        (2.0 * self.brake * self.gap.max(MIN_GAP)).sqrt() + self.away.dot(self.dv)
    }

    /// `ḣ − r̂·Δa`: the part of `ḣ` the accelerations do not enter,
    /// `A (r̂·Δv)/√(2A(c − D_s)) + (‖Δv‖² − (r̂·Δv)²)/‖Δp‖`.
    pub(crate) fn drift(&self) -> f64 {
        let s = self.away.dot(self.dv);
        let root = (2.0 * self.brake * self.gap.max(MIN_GAP)).sqrt();
        self.brake * s / root + self.curvature * (self.dv.length_squared() - s * s)
    }

    /// `ḣ ≥ −γh³` as a bound on `−r̂·Δa`: `−r̂·Δa ≤ γh³ + drift`.
    fn bound(&self, gamma: f64) -> f64 {
        gamma * self.h().powi(3) + self.drift()
    }
}

/// A linear constraint `a·u ≤ b` on an agent's acceleration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct HalfPlane {
    pub a: Vec2,
    pub b: f64,
}

impl HalfPlane {
    fn holds(&self, u: Vec2) -> bool {
        self.a.dot(u) <= self.b + FEASIBLE_SLACK
    }
}

/// How a tick's QP was solved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Filtered {
    /// In closed form: the nominal input, its clamp to the box, or its
    /// projection onto one half-plane (exact: each is the minimiser over a
    /// superset of the feasible set that lies in the feasible set).
    Closed(Vec2),
    /// By clarabel, with two or more constraints active.
    Solved(Vec2),
    /// No input meets every barrier within the box: the least-violating one
    /// (the smallest largest violation, then nearest the nominal input).
    Infeasible(Vec2),
}

impl Filtered {
    pub(crate) fn input(self) -> Vec2 {
        match self {
            Filtered::Closed(u) | Filtered::Solved(u) | Filtered::Infeasible(u) => u,
        }
    }
}

/// `min ‖u − nominal‖²` s.t. every row `a·u ≤ b` (`a` of unit length) and `|u_x|, |u_y| ≤ bound`.
pub(crate) fn filter(nominal: Vec2, rows: &[HalfPlane], bound: f64) -> Filtered {
    let in_box = |u: Vec2| u.x.abs() <= bound && u.y.abs() <= bound;
    let feasible = |u: Vec2| in_box(u) && rows.iter().all(|r| r.holds(u));
    if feasible(nominal) {
        return Filtered::Closed(nominal);
    }
    let clamped = clamp_box(nominal, bound);
    if feasible(clamped) {
        return Filtered::Closed(clamped);
    }
    let projected = rows
        .iter()
        .filter(|r| !r.holds(nominal))
        .map(|r| nominal - (r.a.dot(nominal) - r.b) / r.a.length_squared() * r.a)
        .find(|&u| feasible(u));
    if let Some(u) = projected {
        return Filtered::Closed(u);
    }
    match qp(nominal, rows, bound, 0.0) {
        Some(u) => Filtered::Solved(u),
        None => Filtered::Infeasible(least_violating(nominal, rows, bound)),
    }
}

/// `u` with each component within `±bound`.
fn clamp_box(u: Vec2, bound: f64) -> Vec2 {
    u.clamp(Vec2::splat(-bound), Vec2::splat(bound))
}

/// The box as four rows, then `rows` loosened by `slack`.
fn constraint_rows(rows: &[HalfPlane], bound: f64, slack: f64) -> (Vec<[f64; 2]>, Vec<f64>) {
    let mut a = vec![[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]];
    let mut b = vec![bound; 4];
    for r in rows {
        a.push([r.a.x, r.a.y]);
        b.push(r.b + slack);
    }
    (a, b)
}

fn quiet() -> clarabel::solver::DefaultSettings<f64> {
    clarabel::solver::DefaultSettings {
        verbose: false,
        ..Default::default()
    }
}

/// The QP by clarabel (`½uᵀu − nominalᵀu`), `None` unless it is solved.
fn qp(nominal: Vec2, rows: &[HalfPlane], bound: f64, slack: f64) -> Option<Vec2> {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus};
    let (a, b) = constraint_rows(rows, bound, slack);
    let p = CscMatrix::identity(2);
    let q = [-nominal.x, -nominal.y];
    let cones = [NonnegativeConeT(b.len())];
    let mut solver = DefaultSolver::new(&p, &q, &CscMatrix::from(&a), &b, &cones, quiet()).ok()?;
    solver.solve();
    let x = &solver.solution.x;
    matches!(
        solver.solution.status,
        SolverStatus::Solved | SolverStatus::AlmostSolved
    )
    .then(|| Vec2::new(x[0], x[1]))
}

/// The box-feasible input whose largest barrier violation `δ` is smallest
/// (an LP in `(u, δ)`), then the nearest the nominal one among those.
fn least_violating(nominal: Vec2, rows: &[HalfPlane], bound: f64) -> Vec2 {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus};
    let (rows2, mut b) = constraint_rows(rows, bound, 0.0);
    // Columns u_x, u_y, δ: the box rows leave δ out, each barrier row loses δ, and δ ≥ 0.
    let mut a: Vec<[f64; 3]> = rows2
        .iter()
        .enumerate()
        .map(|(k, r)| [r[0], r[1], if k < 4 { 0.0 } else { -1.0 }])
        .collect();
    a.push([0.0, 0.0, -1.0]);
    b.push(0.0);
    let cones = [NonnegativeConeT(b.len())];
    let p = CscMatrix::zeros((3, 3));
    let q = [0.0, 0.0, 1.0];
    let lp = DefaultSolver::new(&p, &q, &CscMatrix::from(&a), &b, &cones, quiet()).ok();
    let Some(mut lp) = lp else {
        return clamp_box(nominal, bound);
    };
    lp.solve();
    let x = &lp.solution.x;
    if !matches!(
        lp.solution.status,
        SolverStatus::Solved | SolverStatus::AlmostSolved
    ) {
        return clamp_box(nominal, bound);
    }
    let (u, delta) = (Vec2::new(x[0], x[1]), x[2].max(0.0));
    // A hair of slack past δ so the second problem is strictly feasible.
    let slack = delta * (1.0 + 1e-6) + 1e-9;
    qp(nominal, rows, bound, slack).map_or(clamp_box(u, bound), |u| clamp_box(u, bound))
}

/// Live agents bucketed in square cells of side `cell`, sorted by cell: the
/// agents within `cell` of a point are in the 3×3 cells round it. O(n log n)
/// to build, O(log n + found) a query: no pass over pairs.
#[derive(Debug, Default)]
struct Grid {
    cell: f64,
    cells: Vec<((i64, i64), usize)>,
}

impl Grid {
    fn key(&self, p: Vec2) -> (i64, i64) {
        (
            (p.x / self.cell).floor() as i64,
            (p.y / self.cell).floor() as i64,
        )
    }

    fn build(&mut self, q: &[Vec2], live: &[bool], cell: f64) {
        self.cell = cell;
        self.cells.clear();
        let keyed = (0..q.len())
            .filter(|&i| live[i])
            .map(|i| (self.key(q[i]), i));
        self.cells.extend(keyed.collect::<Vec<_>>());
        self.cells.sort_unstable();
    }

    /// The agents in the 3×3 cells round `p`, in index order within each cell.
    fn around(&self, p: Vec2, out: &mut Vec<usize>) {
        out.clear();
        let (cx, cy) = self.key(p);
        for x in cx - 1..=cx + 1 {
            for y in cy - 1..=cy + 1 {
                let from = self.cells.partition_point(|&(k, _)| k < (x, y));
                let found = self.cells[from..].iter().take_while(|&&(k, _)| k == (x, y));
                out.extend(found.map(|&(_, i)| i));
            }
        }
    }
}

/// An agent's nominal model: mass and damping from the world.
#[derive(Debug, Clone, Copy)]
struct Model {
    mass: f64,
    damping: f64,
}

pub(crate) struct Cbf {
    k: CbfParams,
    model: Vec<Model>,
    infeasible_ticks: Vec<u64>,
    rows: Vec<HalfPlane>,
    /// The live agents by cell, this tick's pair distance, a query's agents.
    grid: Grid,
    pair_reach: f64,
    near: Vec<usize>,
    /// `network.sensing_range`: no agent farther is seen (`inf` without one).
    sensing_range: f64,
    /// The smallest `max_force/m` of any agent: how far perception must look.
    slowest_brake: f64,
}

impl Cbf {
    pub(crate) fn new(world: &World) -> Self {
        let model: Vec<Model> = world
            .agents
            .iter()
            .map(|a| Model {
                mass: a.mass,
                damping: a.damping,
            })
            .collect();
        Self {
            k: world.controller.cbf.clone(),
            infeasible_ticks: vec![0; model.len()],
            grid: Grid::default(),
            pair_reach: 0.0,
            near: Vec::new(),
            sensing_range: world.network.sensing_range,
            slowest_brake: world
                .agents
                .iter()
                .map(|a| a.max_force / a.mass)
                .fold(f64::INFINITY, f64::min),
            model,
            rows: Vec::new(),
        }
    }
}

/// What one agent's barriers are built from this tick.
struct Agent<'a> {
    i: usize,
    v: Vec2,
    /// `max_force/m`: the box, and the braking the barriers count on (the
    /// box holds the disc of this radius, so it brakes along any `r̂`).
    brake: f64,
    /// `−(d/m) v`: the acceleration the damping adds to `u`.
    drift: Vec2,
    input: &'a ControlInput<'a>,
}

impl Cbf {
    fn brake(&self, input: &ControlInput, i: usize) -> f64 {
        input.max_force[i] / self.model[i].mass
    }

    fn damping_drift(&self, i: usize, v: Vec2) -> Vec2 {
        -(self.model[i].damping / self.model[i].mass) * v
    }

    /// The constraint of obstacle `n` (fixed, moving, or a failed agent):
    /// it does not brake, so the agent's own braking is all of `A`.
    fn obstacle_row(&self, me: &Agent, n: &Nearest) -> (HalfPlane, f64) {
        let barrier = Barrier {
            gap: n.clearance - self.k.safe_distance,
            away: n.away,
            dv: me.v - n.velocity,
            brake: me.brake,
            curvature: 0.0,
        };
        // −r̂·(u + drift) ≤ bound.
        let b = barrier.bound(self.k.gamma) + n.away.dot(me.drift);
        (HalfPlane { a: -n.away, b }, barrier.h())
    }

    /// The constraint of agent `j` at `clearance`, `away` the unit vector
    /// from it towards this agent, moving at `v_j`. Both ends of every pair
    /// filter it (see [`Cbf::neighbours`]), so the paper's split applies:
    /// `A = ū_i + ū_j`, each taking its share `ū_i/(ū_i + ū_j)` of the bound.
    fn agent_row(
        &self,
        me: &Agent,
        j: usize,
        clearance: f64,
        away: Vec2,
        v_j: Vec2,
    ) -> (HalfPlane, f64) {
        let input = me.input;
        let centres = clearance + input.radius[me.i] + input.radius[j];
        let other = self.brake(input, j);
        let barrier = Barrier {
            gap: clearance - self.k.safe_distance_agent,
            away,
            dv: me.v - v_j,
            brake: me.brake + other,
            curvature: 1.0 / centres.max(MIN_GAP),
        };
        let pair = barrier.bound(self.k.gamma) + away.dot(me.drift - self.damping_drift(j, v_j));
        let share = me.brake / (me.brake + other);
        (
            HalfPlane {
                a: -away,
                b: share * pair,
            },
            barrier.h(),
        )
    }

    /// This tick's pair distance and the grid of live agents it is found by.
    /// Pairs within `R = max(reach, D_s + 2 v_max²/ū_min)` of clearance are
    /// constrained: twice the braking distance of the fastest closing speed
    /// `2 v_max` at the slowest pair's braking `2 ū_min`. `R` is one number
    /// for every agent and the positions are the ones every agent reads, so
    /// both ends of a pair see it, which the split of [`Cbf::agent_row`] needs.
    fn neighbours(&mut self, input: &ControlInput) {
        let live = input.seen.live;
        let v_max = (0..live.len())
            .filter(|&i| live[i])
            .map(|i| input.v[i].length())
            .fold(0.0, f64::max);
        let safe = self.k.safe_distance_agent;
        self.pair_reach = self
            .k
            .reach
            .max(safe + 2.0 * v_max * v_max / self.slowest_brake);
        let widest = input.radius.iter().copied().fold(0.0, f64::max);
        self.grid
            .build(input.q, live, self.pair_reach + 2.0 * widest);
    }

    /// Obstacles beyond `reach` get a constraint too while they are within
    /// twice the braking distance of the closing speed `s`: a barrier first
    /// seen already negative cannot be kept.
    fn matters(&self, clearance: f64, safe: f64, closing: f64, brake: f64) -> bool {
        clearance <= self.k.reach.max(safe + closing.max(0.0).powi(2) / brake)
    }

    /// This tick's rows of agent `i`; returns the smallest barrier value.
    fn fill_rows(&mut self, me: &Agent) -> f64 {
        let seen = &me.input.seen;
        let mut rows = std::mem::take(&mut self.rows);
        rows.clear();
        let mut h_min = f64::INFINITY;
        // `around` (max_active ≥ 2) holds the nearest one too; otherwise the nearest alone.
        let around = seen.around.get(me.i).filter(|a| !a.is_empty());
        let obstacles = around.map_or(seen.nearest[me.i].as_slice(), |a| a.as_slice());
        for n in obstacles {
            let closing = -n.away.dot(me.v - n.velocity);
            if self.matters(n.clearance, self.k.safe_distance, closing, me.brake) {
                let (row, h) = self.obstacle_row(me, n);
                rows.push(row);
                h_min = h_min.min(h);
            }
        }
        let input = me.input;
        let mut near = std::mem::take(&mut self.near);
        self.grid.around(input.q[me.i], &mut near);
        for &j in near.iter().filter(|&&j| j != me.i) {
            let dp = input.q[me.i] - input.q[j];
            let centres = dp.length();
            let clearance = centres - input.radius[me.i] - input.radius[j];
            if clearance > self.pair_reach.min(self.sensing_range) || centres == 0.0 {
                continue;
            }
            let (row, h) = self.agent_row(me, j, clearance, dp / centres, input.v[j]);
            rows.push(row);
            h_min = h_min.min(h);
        }
        self.near = near;
        self.rows = rows;
        if h_min.is_finite() {
            h_min
        } else {
            0.0
        }
    }
}

impl FormationController for Cbf {
    fn name(&self) -> &str {
        "cbf"
    }

    fn logged_names(&self) -> &[&'static str] {
        LOGGED
    }

    fn compute(&mut self, input: &ControlInput, out: &mut [ControlOutput], logged: &mut [f64]) {
        let (k, f) = (self.k.clone(), &input.formation);
        self.neighbours(input);
        for (i, o) in out.iter_mut().enumerate() {
            let values = &mut logged[i * LOGGED.len()..(i + 1) * LOGGED.len()];
            if !input.seen.live[i] {
                *o = ControlOutput::default();
                values.copy_from_slice(&[0.0, 0.0, 0.0, self.infeasible_ticks[i] as f64]);
                continue;
            }
            let v = input.v[i];
            let me = Agent {
                i,
                v,
                brake: self.brake(input, i),
                drift: self.damping_drift(i, v),
                input,
            };
            // The PD acceleration, with the damping's share cancelled.
            let nominal = k.kp * (f.desired[i] - input.q[i]) + k.kd * (f.velocity - v) - me.drift;
            let h_min = self.fill_rows(&me);
            let solved = filter(nominal, &self.rows, me.brake);
            let infeasible = matches!(solved, Filtered::Infeasible(_));
            self.infeasible_ticks[i] += infeasible as u64;
            let u = solved.input();
            let bound = input.max_force[i];
            o.force = clamp_box(self.model[i].mass * u, bound);
            let at_box =
                u.x.abs() >= me.brake * (1.0 - 1e-9) || u.y.abs() >= me.brake * (1.0 - 1e-9);
            o.saturated = at_box && u != nominal;
            o.avoiding = self.rows.iter().any(|r| r.a.dot(u) >= r.b - 1e-6) && u != nominal;
            let rows = self.rows.len() as f64;
            values.copy_from_slice(&[
                h_min,
                rows,
                infeasible as u8 as f64,
                self.infeasible_ticks[i] as f64,
            ]);
        }
    }

    /// Obstacles matter out to the constraints' reach, or twice the braking
    /// distance of the fastest closing speed there can be ([`Cbf::matters`]).
    fn reach(&self, v: Vec2, max_obstacle_speed: f64) -> f64 {
        let closing = v.length() + max_obstacle_speed;
        let braking = closing * closing / self.slowest_brake;
        self.k.reach.max(self.k.safe_distance + braking)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_violated_half_plane_is_a_projection_onto_its_edge() {
        // u_nom = (2, 1) against x ≤ 0.5: the projection is (0.5, 1).
        let rows = [HalfPlane {
            a: Vec2::new(1.0, 0.0),
            b: 0.5,
        }];
        let got = filter(Vec2::new(2.0, 1.0), &rows, 10.0);
        assert_eq!(got, Filtered::Closed(Vec2::new(0.5, 1.0)));
        // A slanted edge: a = (1, 1)/√2, b = 0; u_nom = (1, 0) → (1/2, −1/2).
        let a = Vec2::new(1.0, 1.0) / 2f64.sqrt();
        let got = filter(Vec2::new(1.0, 0.0), &[HalfPlane { a, b: 0.0 }], 10.0).input();
        assert!((got - Vec2::new(0.5, -0.5)).length() < 1e-12, "{got:?}");
        // Clarabel agrees with the closed form where the projection is the answer.
        let by_qp = qp(Vec2::new(1.0, 0.0), &[HalfPlane { a, b: 0.0 }], 10.0, 0.0).unwrap();
        assert!((by_qp - Vec2::new(0.5, -0.5)).length() < 1e-6, "{by_qp:?}");
    }

    #[test]
    fn two_active_constraints_go_to_clarabel_and_meet_at_the_corner() {
        // x ≤ 1 and y ≤ 1 from u_nom = (3, 3): the corner (1, 1).
        let rows = [
            HalfPlane {
                a: Vec2::new(1.0, 0.0),
                b: 1.0,
            },
            HalfPlane {
                a: Vec2::new(0.0, 1.0),
                b: 1.0,
            },
        ];
        let got = filter(Vec2::new(3.0, 3.0), &rows, 10.0);
        assert!(matches!(got, Filtered::Solved(_)), "{got:?}");
        assert!(
            (got.input() - Vec2::new(1.0, 1.0)).length() < 1e-6,
            "{got:?}"
        );
    }

    #[test]
    fn a_barrier_past_the_box_is_infeasible_and_the_least_violating_input_brakes_hardest() {
        // −x ≤ −3 (u_x ≥ 3) with |u| ≤ 2: the best is u_x = 2, y kept at its nominal.
        let rows = [HalfPlane {
            a: Vec2::new(-1.0, 0.0),
            b: -3.0,
        }];
        let got = filter(Vec2::new(0.0, 0.5), &rows, 2.0);
        let Filtered::Infeasible(u) = got else {
            panic!("{got:?}")
        };
        assert!((u - Vec2::new(2.0, 0.5)).length() < 1e-5, "{u:?}");
    }

    #[test]
    fn the_grid_finds_every_agent_within_a_cell_and_skips_the_failed() {
        let q = [
            Vec2::new(0.0, 0.0),
            Vec2::new(2.9, 0.0),
            Vec2::new(-0.5, -2.9),
            Vec2::new(6.5, 0.0),
            Vec2::new(0.1, 0.1),
        ];
        let mut grid = Grid::default();
        grid.build(&q, &[true, true, true, true, false], 3.0);
        let mut near = Vec::new();
        grid.around(q[0], &mut near);
        near.sort_unstable();
        // 1 and 2 are within a cell of 0 (across cell borders); 3 is two cells
        // away; 4 has failed (it is an obstacle to perception).
        assert_eq!(near, [0, 1, 2]);
        // Every pair within the cell side is found, by brute force over pairs.
        for i in 0..4 {
            grid.around(q[i], &mut near);
            for j in (0..4).filter(|&j| (q[i] - q[j]).length() <= 3.0) {
                assert!(near.contains(&j), "{i} misses {j}");
            }
        }
    }

    /// `h` of two discs with centres `dp` apart, `D_s` = `ds` between centres.
    fn discs(dp: Vec2, dv: Vec2, ds: f64, brake: f64) -> Barrier {
        Barrier {
            gap: dp.length() - ds,
            away: dp.normalize(),
            dv,
            brake,
            curvature: 1.0 / dp.length(),
        }
    }

    #[test]
    fn the_barriers_derivative_matches_finite_differences() {
        // Two discs closing at an angle, relative acceleration `da`.
        let (p0, v0, da) = (
            Vec2::new(3.0, 1.0),
            Vec2::new(-1.5, 0.4),
            Vec2::new(0.3, -0.7),
        );
        let (ds, brake) = (1.2, 2.5);
        let at = |t: f64| discs(p0 + v0 * t + 0.5 * da * t * t, v0 + da * t, ds, brake).h();
        let eps = 1e-5;
        let numeric = (at(eps) - at(-eps)) / (2.0 * eps);
        let b = discs(p0, v0, ds, brake);
        let analytic = b.drift() + b.away.dot(da);
        assert!((numeric - analytic).abs() < 1e-7, "{numeric} vs {analytic}");
        // A straight edge (the obstacle form, no curvature term) is exact too:
        // the clearance is y, r̂ = ŷ.
        let wall = |t: f64| {
            let (y, vy) = (2.0 + v0.y * t + 0.5 * da.y * t * t, v0.y + da.y * t);
            Barrier {
                gap: y - ds,
                away: Vec2::new(0.0, 1.0),
                dv: Vec2::new(v0.x + da.x * t, vy),
                brake,
                curvature: 0.0,
            }
        };
        let numeric = (wall(eps).h() - wall(-eps).h()) / (2.0 * eps);
        let analytic = wall(0.0).drift() + da.y;
        assert!((numeric - analytic).abs() < 1e-7, "{numeric} vs {analytic}");
    }
}
