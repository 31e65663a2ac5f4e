//! The seam between the simulation and a control law: steps 3-9 of the spec.
//!
//! The simulation reads the agents (step 1), perceives (step 2), hands both to
//! a [`FormationController`] and applies the forces it returns (step 10). What
//! lies between is the law's own business: the NSB/NFTSM controller, its
//! asymptotic variant, the baselines and a user's law are all implementations.

use crate::geometry::Nearest;
use crate::math::Vec2;

/// What step 2 perceived, per agent.
#[derive(Debug, Clone, Copy)]
pub struct Perceived<'a> {
    /// The nearest obstacle by clearance.
    pub nearest: &'a [Option<Nearest>],
    /// With `max_active` ≥ 2: every obstacle within [`FormationController::reach`], nearest first.
    pub around: &'a [Vec<Nearest>],
    /// With separation: the nearest other live agent, as a moving obstacle.
    pub nearest_agent: &'a [Option<Nearest>],
    /// Which agents are alive (not failed, "Failed agents" of the spec).
    pub live: &'a [bool],
    /// With `[network]`: who hears whom this tick (`None`: the centralised mission).
    pub graph: Option<&'a crate::geometry::Graph>,
}

/// The formation's reference at one tick (`world::reference`).
#[derive(Debug, Clone, Copy)]
pub struct FormationRef<'a> {
    /// Each agent's desired point `P_i(t)`.
    pub desired: &'a [Vec2],
    /// `p_i − mean p` at `t`: the formation in the barycenter frame (all agents).
    pub offsets: &'a [Vec2],
    /// The desired barycenter `b_d(t)` (of all agents).
    pub barycenter: Vec2,
    /// Its velocity `V(t)`.
    pub velocity: Vec2,
}

/// Everything a law is given at one tick.
#[derive(Debug, Clone, Copy)]
pub struct ControlInput<'a> {
    /// The tick's time `k·dt`, s, and the tick `dt`, s.
    pub t: f64,
    pub dt: f64,
    /// The read positions and velocities (through the sensor, with `[noise]`).
    pub q: &'a [Vec2],
    pub v: &'a [Vec2],
    pub formation: FormationRef<'a>,
    /// What perception found, and which agents are alive.
    pub seen: Perceived<'a>,
    /// Each agent's force bound `max_force` (per component, N) and radius, m.
    pub max_force: &'a [f64],
    pub radius: &'a [f64],
}

/// What a law decided for one agent.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlOutput {
    /// The control force `τ_i`, N.
    pub force: Vec2,
    /// Some avoidance acted on this agent this tick.
    pub avoiding: bool,
    /// The force was clipped to the agent's bound.
    pub saturated: bool,
}

/// A formation control law at the spec's steps 3-9 boundary.
///
/// `Send + Sync` because perception asks [`FormationController::reach`] from
/// rayon's threads.
pub trait FormationController: Send + Sync {
    /// The law's name, as the log's metadata and the summary name it.
    fn name(&self) -> &str;

    /// The per-agent values the law logs each tick, in order (e.g. `"sigma.x"`).
    fn logged_names(&self) -> &[&'static str] {
        &[]
    }

    /// Steps 3-9 for every agent: one output per agent into `out`, and
    /// `logged_names().len()` values per agent into `logged`, agent after
    /// agent. A failed agent (`!input.seen.live[i]`) gets no force whatever
    /// is written for it.
    fn compute(&mut self, input: &ControlInput, out: &mut [ControlOutput], logged: &mut [f64]);

    /// Called after the physics step of a tick this law computed (step 10's
    /// reference update for the NSB law).
    fn after_step(&mut self) {}

    /// How far from an agent moving at `v` perception should list obstacles
    /// (`max_active` ≥ 2; `seen.around`), with obstacles moving at up to
    /// `max_obstacle_speed`.
    fn reach(&self, v: Vec2, max_obstacle_speed: f64) -> f64 {
        let _ = (v, max_obstacle_speed);
        0.0
    }
}
