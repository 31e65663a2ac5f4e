//! The `apf` baseline: artificial potential fields (Khatib 1986).
//!
//! `τ_i = kp (P_i − q_i) + kd (V − v_i) + Σ η (1/d − 1/d0)/d² r̂` over the
//! perceived obstacles with clearance `d < d0` (the nearest one, or every one
//! in reach with `max_active` ≥ 2), plus the same term for the nearest other
//! agent with `eta_agent`, `d0_agent`; clamped per component to the agent's
//! bound. A pure gradient law: where attraction and repulsion cancel it stops.

use super::seam::{ControlInput, ControlOutput, FormationController};
use crate::geometry::Nearest;
use crate::math::Vec2;
use crate::world::ApfParams;

/// The clearance, m, below which the push is taken at this clearance: keeps an
/// overlap's push finite (it is clamped to the force bound anyway).
const MIN_CLEARANCE: f64 = 1e-3;

/// The logged per-agent values, in order.
pub(crate) const LOGGED: &[&str] = &["repulsion"];

pub(crate) struct Apf {
    k: ApfParams,
}

impl Apf {
    pub(crate) fn new(k: &ApfParams) -> Self {
        Self { k: k.clone() }
    }
}

/// Khatib's repulsive force `η (1/d − 1/d0)/d² r̂` of `n`, zero beyond `d0`.
fn push(n: &Nearest, eta: f64, d0: f64) -> Vec2 {
    if n.clearance >= d0 {
        return Vec2::ZERO;
    }
    let d = n.clearance.max(MIN_CLEARANCE);
    eta * (1.0 / d - 1.0 / d0) / (d * d) * n.away
}

impl FormationController for Apf {
    fn name(&self) -> &str {
        "apf"
    }

    fn logged_names(&self) -> &[&'static str] {
        LOGGED
    }

    fn compute(&mut self, input: &ControlInput, out: &mut [ControlOutput], logged: &mut [f64]) {
        let (k, f, seen) = (&self.k, &input.formation, &input.seen);
        for (i, o) in out.iter_mut().enumerate() {
            let attract = k.kp * (f.desired[i] - input.q[i]) + k.kd * (f.velocity - input.v[i]);
            // `around` (max_active ≥ 2) holds the nearest one too; otherwise the nearest alone.
            let around = seen.around.get(i).filter(|a| !a.is_empty());
            let mut repel: Vec2 = match around {
                Some(a) => a.iter().map(|n| push(n, k.eta, k.d0)).sum(),
                None => seen.nearest[i].map_or(Vec2::ZERO, |n| push(&n, k.eta, k.d0)),
            };
            if k.eta_agent > 0.0 {
                if let Some(n) = seen.nearest_agent.get(i).copied().flatten() {
                    repel += push(&n, k.eta_agent, k.d0_agent);
                }
            }
            let raw = attract + repel;
            let bound = Vec2::splat(input.max_force[i]);
            o.force = raw.clamp(-bound, bound);
            (o.avoiding, o.saturated) = (repel != Vec2::ZERO, o.force != raw);
            logged[i] = repel.length();
        }
    }

    /// Obstacles matter out to the influence distance.
    fn reach(&self, _v: Vec2, _max_obstacle_speed: f64) -> f64 {
        self.k.d0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_push_is_khatibs_inside_d0_and_zero_beyond() {
        let n = |clearance| Nearest {
            obstacle: 0,
            clearance,
            away: Vec2::new(0.0, 1.0),
            velocity: Vec2::ZERO,
        };
        // η = 8, d0 = 4, d = 2: 8·(1/2 − 1/4)/4 = 0.5 N.
        assert_eq!(push(&n(2.0), 8.0, 4.0), Vec2::new(0.0, 0.5));
        assert_eq!(push(&n(4.0), 8.0, 4.0), Vec2::ZERO);
        assert_eq!(push(&n(9.0), 8.0, 4.0), Vec2::ZERO);
        assert!(push(&n(-1.0), 8.0, 4.0).y.is_finite());
    }
}
