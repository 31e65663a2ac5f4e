//! The distributed motion mission (`[network]` with a graph other than the
//! complete one): step 3 of the spec computed by each agent from its own state
//! and its in-neighbours' messages only. Equations and references: the
//! "Distributed motion mission" section of docs/model.md.
//!
//! - formation, consensus form: `vf_i = λ_f Σ_{j∈N_i} ((p_i − p_j) − (q_i − q̂_j))`;
//! - the formation's velocity `V(t)` and desired barycenter `b_d(t)` are known to
//!   the leaders only and spread by a first-order distributed leader observer,
//!   `v̂̇_i = −κ Σ_j (v̂_i − v̂_j)`, `ξ̂̇_i = v̂_i − κ Σ_j (ξ̂_i − ξ̂_j)` (leaders
//!   hold `v̂ = V`, `ξ̂ = b_d`), discretised implicitly in the agent's own
//!   state so any gain is stable;
//! - `vm_i = vf_i + v̂_i + λ_b (ξ̂_i + (p_i − p̄) − q_i)`.
//!
//! With `delay` = d ticks every message is d ticks old; the receiver
//! extrapolates it by the sender's velocity (`q̂_j = q_j + d·dt·v_j`,
//! `ξ̂_j + d·dt·v̂_j`), as a time-stamped message allows.

use std::collections::VecDeque;

use super::seam::ControlInput;
use crate::geometry::Graph;
use crate::math::Vec2;
use crate::world::reference::Reference;
use crate::world::World;

/// What agent j sends each tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Message {
    q: Vec2,
    v: Vec2,
    v_hat: Vec2,
    xi_hat: Vec2,
}

/// The estimator state of every agent and the messages in flight.
#[derive(Debug, Clone)]
pub(crate) struct Distributed {
    leader: Vec<bool>,
    formation_gain: f64,
    barycenter_gain: f64,
    kappa: f64,
    dt: f64,
    delay: usize,
    /// `v̂_i`, the estimate of the formation's velocity.
    v_hat: Vec<Vec2>,
    /// `ξ̂_i`, the estimate of the desired barycenter `b_d(t)`.
    xi_hat: Vec<Vec2>,
    /// The last `delay + 1` ticks' messages, oldest first.
    sent: VecDeque<Vec<Message>>,
    started: bool,
}

impl Distributed {
    /// The mission of a world with a communication graph (`None` for the
    /// centralised one), from the agents' start `q0`.
    pub fn of(world: &World, q0: &[Vec2]) -> Option<Distributed> {
        world
            .network
            .is_distributed()
            .then(|| Distributed::new(world, q0, &Reference::new(world).offsets()))
    }

    /// The mission from the agents' start `q0` and the formation's offsets
    /// `p_i − p̄` at t = 0: a follower starts believing it is on its point at rest.
    fn new(world: &World, q0: &[Vec2], offsets: &[Vec2]) -> Distributed {
        let n = q0.len();
        let net = &world.network;
        let mut leader = vec![false; n];
        for &l in net.leaders.iter().filter(|&&l| l < n) {
            leader[l] = true;
        }
        let dt = world.control_period();
        Distributed {
            leader,
            formation_gain: world.missions.formation.gain,
            barycenter_gain: world.missions.barycenter.gain,
            kappa: net.estimator_gain,
            dt,
            delay: (net.delay / dt).round() as usize,
            v_hat: vec![Vec2::ZERO; n],
            xi_hat: q0.iter().zip(offsets).map(|(&q, &o)| q - o).collect(),
            sent: VecDeque::with_capacity((net.delay / dt).round() as usize + 1),
            started: false,
        }
    }

    /// One tick: updates the estimates over `graph` and writes each live
    /// agent's motion velocity `vm_i` (before saturation) into `out`, zero for
    /// failed agents.
    pub fn motion(&mut self, input: &ControlInput, graph: &Graph, out: &mut [Vec2]) {
        let (q, v, live) = (input.q, input.v, input.seen.live);
        let offsets = input.formation.offsets;
        self.predict(input.formation.velocity, input.formation.barycenter);
        self.send(q, v);
        let old = &self.sent[0];
        let ahead = self.delay as f64 * self.dt;
        let step = self.dt * self.kappa;
        let (mut v_hat, mut xi_hat) = (self.v_hat.clone(), self.xi_hat.clone());
        for i in 0..q.len() {
            if !live[i] {
                out[i] = Vec2::ZERO;
                continue;
            }
            let (mut vf, mut sum_v, mut sum_xi, mut deg) =
                (Vec2::ZERO, Vec2::ZERO, Vec2::ZERO, 0.0);
            for &j in graph.neighbours(i) {
                let (j, m) = (j as usize, old[j as usize]);
                if !live[j] {
                    continue;
                }
                vf += (offsets[i] - offsets[j]) - (q[i] - (m.q + ahead * m.v));
                sum_v += m.v_hat;
                sum_xi += m.xi_hat + ahead * m.v_hat;
                deg += 1.0;
            }
            if !self.leader[i] {
                v_hat[i] = (self.v_hat[i] + step * sum_v) / (1.0 + step * deg);
                xi_hat[i] = (self.xi_hat[i] + step * sum_xi) / (1.0 + step * deg);
            }
            let own_point = xi_hat[i] + offsets[i];
            out[i] =
                self.formation_gain * vf + v_hat[i] + self.barycenter_gain * (own_point - q[i]);
        }
        (self.v_hat, self.xi_hat) = (v_hat, xi_hat);
    }

    /// The estimates carried to this tick: leaders read `V(t)`, `b_d(t)`;
    /// followers integrate their velocity estimate over the tick.
    fn predict(&mut self, velocity: Vec2, barycenter: Vec2) {
        for i in 0..self.leader.len() {
            if self.leader[i] {
                self.v_hat[i] = velocity;
                self.xi_hat[i] = barycenter;
            } else if self.started {
                self.xi_hat[i] += self.dt * self.v_hat[i];
            }
        }
        self.started = true;
    }

    /// This tick's messages; the oldest kept is `delay` ticks old (at the
    /// start, before any is that old, the first one sent).
    fn send(&mut self, q: &[Vec2], v: &[Vec2]) {
        let mut msgs = if self.sent.len() > self.delay {
            self.sent.pop_front().unwrap_or_default()
        } else {
            Vec::with_capacity(q.len())
        };
        msgs.clear();
        msgs.extend((0..q.len()).map(|i| Message {
            q: q[i],
            v: v[i],
            v_hat: self.v_hat[i],
            xi_hat: self.xi_hat[i],
        }));
        self.sent.push_back(msgs);
    }
}
