//! Steps 5-9 of the model ([docs/model.md](../../docs/model.md)): from a
//! reference velocity `vr_i` to the force, for one agent. The NSB law runs it
//! after its missions (step 4); `orca` after ORCA's velocity.

use super::adaptation::{AdaptiveLaw, Regressor, Theta};
use super::law::{control_law, LawGains};
use super::sliding::Surface;
use crate::math::{clamp_length, Vec2};
use crate::world::World;

/// What the controller keeps between ticks, per agent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AgentState {
    /// `q_r,i`, the integrated reference position.
    pub q_r: Vec2,
    /// `vr_prev,i`, last tick's shaped reference velocity.
    pub vr_prev: Vec2,
    /// `Θ̂_i`.
    pub theta: Theta,
}

impl AgentState {
    /// Every agent's state before tick 0: `q_r = q0`, `vr_prev = v0`, `Θ̂` its `estimate`.
    pub(crate) fn initial(world: &World, q0: &[Vec2], v0: &[Vec2]) -> Vec<AgentState> {
        world
            .agents
            .iter()
            .enumerate()
            .map(|(i, a)| AgentState {
                q_r: q0[i],
                vr_prev: v0[i],
                theta: a.estimate,
            })
            .collect()
    }
}

/// Everything the inner loop (and the NSB law's step 4 before it) computed
/// for one agent in one tick: the law's own values, which it logs by name
/// ([`Tracked::logged`]); the simulation sees only the force and flags.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Tracked {
    pub q_r: Vec2,
    pub q_tilde: Vec2,
    pub v_r: Vec2,
    pub a_r: Vec2,
    pub sigma: Vec2,
    /// The force after saturation, `τ_i`.
    pub force: Vec2,
    /// `Θ̂_i` after this tick's adaptive update.
    pub theta: Theta,
    pub avoiding: bool,
    /// Some component of `τ_raw` was clamped to `max_force`.
    pub saturated: bool,
}

/// The inner loop's gains: the same for every agent, read-only during a tick.
#[derive(Debug, Clone)]
pub(crate) struct InnerLoop {
    /// The control period (`dt`, or `1/control_rate`), s.
    pub dt: f64,
    pub surface: Surface,
    gains: LawGains,
    law: AdaptiveLaw,
    freeze_on_saturation: bool,
    accel_limit: Option<f64>,
}

impl InnerLoop {
    /// `world`'s `[controller]` gains; `terminal = false` is the asymptotic
    /// baseline (`c2 = c_s = 0`).
    pub(crate) fn of(world: &World, terminal: bool) -> InnerLoop {
        let k = &world.controller;
        InnerLoop {
            dt: world.control_period(),
            surface: Surface::new(k.c1, if terminal { k.c2 } else { 0.0 }, k.r(), k.eps),
            gains: LawGains {
                c_sigma: k.c_sigma,
                c_s: if terminal { k.c_s } else { 0.0 },
                s: k.s(),
            },
            law: AdaptiveLaw {
                gain: k.adapt_gain,
                leakage: k.leakage,
                min: k.theta_min,
                max: k.theta_max,
            },
            freeze_on_saturation: k.freeze_on_saturation,
            accel_limit: k.accel_limit.is_finite().then_some(k.accel_limit),
        }
    }

    /// Steps 5-9 for one agent with `q_tilde = q − q_r` and its `β(q̃)`
    /// (step 1, computed by the caller, whose step 4 may use them too):
    /// shapes `vr`, evaluates the surface (5), the control law (6) within
    /// `max_force` and the adaptive law (7), and keeps `vr` and `Θ̂` in `state`.
    pub(crate) fn track(
        &self,
        state: &mut AgentState,
        max_force: f64,
        (q_tilde, beta): (Vec2, Vec2),
        v: Vec2,
        vr: Vec2,
    ) -> Tracked {
        // Step 5: reference shaping.
        let vr = match self.accel_limit {
            Some(limit) => state.vr_prev + clamp_length(vr - state.vr_prev, limit * self.dt),
            None => vr,
        };
        let ar = (vr - state.vr_prev) / self.dt;
        // Step 6: the sliding surface (5).
        let s = self.surface.evaluate_with_beta(q_tilde, beta, v, vr, ar);
        // Steps 7-8: regressor and control law (6), saturated per component.
        let y = Regressor {
            a: s.a_nu,
            v: s.v_nu,
        };
        let force = control_law(s.sigma, &y, &state.theta, self.gains, max_force);
        // Step 9: the adaptive law (7).
        let frozen = self.freeze_on_saturation && force.saturated;
        self.law
            .update(&mut state.theta, &y, s.sigma, self.dt, frozen);
        state.vr_prev = vr;
        Tracked {
            q_r: state.q_r,
            q_tilde,
            v_r: vr,
            a_r: ar,
            sigma: s.sigma,
            force: force.tau,
            theta: state.theta,
            avoiding: false,
            saturated: force.saturated,
        }
    }
}
