//! The NSB/NFTSM controller, steps 1 and 3-9 of the spec, one tick at a time.

use super::adaptation::{AdaptiveLaw, Regressor, Theta};
use super::law::{control_law, LawGains};
use super::missions::{self, TaskOutput};
use super::reference::Reference;
use super::sliding::Surface;
use crate::geometry::Nearest;
use crate::math::{clamp_length, Vec2};
use crate::world::{ControllerKind, MissionKind, World};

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

/// Everything the controller computed for one agent in one tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AgentCommand {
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

pub struct Controller {
    dt: f64,
    surface: Surface,
    gains: LawGains,
    law: AdaptiveLaw,
    freeze_on_saturation: bool,
    speed_limit: Option<f64>,
    accel_limit: Option<f64>,
    priority: Vec<MissionKind>,
    formation_gain: f64,
    barycenter_gain: f64,
    safe_distance: f64,
    activation_distance: f64,
    robustness: f64,
    reference: Reference,
    /// `p_i − mean p`, the formation in the barycenter frame.
    offsets: Vec<Vec2>,
    max_force: Vec<f64>,
    agents: Vec<AgentState>,
    vf: Vec<Vec2>,
}

fn finite_limit(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

impl Controller {
    /// The controller of `world`'s `[controller] kind`; `asymptotic` is the
    /// same law with `c2 = c_s = 0`. `q0`, `v0`: the agents' initial state.
    pub fn new(world: &World, q0: &[Vec2], v0: &[Vec2]) -> Controller {
        let k = &world.controller;
        let terminal = k.kind == ControllerKind::Nftsm;
        let reference = Reference::new(world);
        let m = &world.missions;
        Controller {
            dt: world.simulation.dt,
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
            speed_limit: finite_limit(k.speed_limit),
            accel_limit: finite_limit(k.accel_limit),
            priority: m.priority.clone(),
            formation_gain: m.formation.gain,
            barycenter_gain: m.barycenter.gain,
            safe_distance: m.avoidance.safe_distance,
            activation_distance: m.avoidance.activation_distance,
            robustness: m.avoidance.robustness,
            offsets: reference.offsets(),
            reference,
            max_force: world.agents.iter().map(|a| a.max_force).collect(),
            agents: world
                .agents
                .iter()
                .enumerate()
                .map(|(i, a)| AgentState {
                    q_r: q0[i],
                    vr_prev: v0[i],
                    theta: a.estimate,
                })
                .collect(),
            vf: vec![Vec2::ZERO; world.agents.len()],
        }
    }

    /// The formation's reference trajectory.
    pub fn reference(&self) -> &Reference {
        &self.reference
    }

    /// Steps 1 and 3-9 for every agent: from the read state and perception to forces
    /// and updated estimates. Writes one command per agent into `out`.
    pub fn compute(
        &mut self,
        t: f64,
        q: &[Vec2],
        v: &[Vec2],
        near: &[Option<Nearest>],
        out: &mut [AgentCommand],
    ) {
        // Step 3: the motion mission.
        let b = missions::mean(q);
        missions::formation_velocities(q, &self.offsets, b, self.formation_gain, &mut self.vf);
        let vb = missions::barycenter_velocity(
            self.reference.velocity(),
            self.barycenter_gain,
            self.reference.desired_barycenter(t),
            b,
        );
        for i in 0..q.len() {
            let vm = missions::motion_velocity(self.vf[i], vb, self.speed_limit);
            out[i] = self.agent_tick(i, q[i], v[i], vm, near[i]);
        }
    }

    fn agent_tick(
        &mut self,
        i: usize,
        q: Vec2,
        v: Vec2,
        vm: Vec2,
        near: Option<Nearest>,
    ) -> AgentCommand {
        let state = self.agents[i];
        // Step 1.
        let q_tilde = q - state.q_r;
        // Step 4: the avoidance mission and the composition by priority (13).
        let (vr, avoiding) = self.reference_velocity(q_tilde, v, vm, near);
        // Step 5: reference shaping.
        let vr = match self.accel_limit {
            Some(limit) => state.vr_prev + clamp_length(vr - state.vr_prev, limit * self.dt),
            None => vr,
        };
        let ar = (vr - state.vr_prev) / self.dt;
        // Step 6: the sliding surface (5).
        let s = self.surface.evaluate(q_tilde, v, vr, ar);
        // Steps 7-8: regressor and control law (6), saturated per component.
        let y = Regressor {
            a: s.a_nu,
            v: s.v_nu,
        };
        let force = control_law(s.sigma, &y, &state.theta, self.gains, self.max_force[i]);
        // Step 9: the adaptive law (7).
        let mut theta = state.theta;
        self.law.update(
            &mut theta,
            &y,
            s.sigma,
            self.dt,
            self.freeze_on_saturation && force.saturated,
        );
        let st = &mut self.agents[i];
        st.vr_prev = vr;
        st.theta = theta;
        AgentCommand {
            q_r: state.q_r,
            q_tilde,
            v_r: vr,
            a_r: ar,
            sigma: s.sigma,
            force: force.tau,
            theta,
            avoiding,
            saturated: force.saturated,
        }
    }

    /// Step 4: `vr_i` from the missions in priority order, and whether avoidance is active.
    fn reference_velocity(
        &self,
        q_tilde: Vec2,
        v: Vec2,
        vm: Vec2,
        near: Option<Nearest>,
    ) -> (Vec2, bool) {
        let avoidance = near
            .filter(|n| {
                n.clearance < self.activation_distance
                    && self.priority.contains(&MissionKind::Avoidance)
            })
            .map(|n| {
                let rho = missions::avoidance_error(
                    self.safe_distance,
                    n.clearance,
                    (v - n.velocity).length(),
                );
                let beta = self.surface.beta2(q_tilde).length();
                let u = missions::avoidance_speed(
                    v.length(),
                    q_tilde.length(),
                    beta,
                    self.surface.c1,
                    self.surface.c2,
                );
                TaskOutput::Along {
                    velocity: missions::avoidance_velocity(u, self.robustness, rho, n.away),
                    direction: n.away,
                }
            });
        let mut tasks = [TaskOutput::Full(Vec2::ZERO); 2];
        let mut count = 0;
        for mission in &self.priority {
            let task = match mission {
                MissionKind::Motion => Some(TaskOutput::Full(vm)),
                MissionKind::Avoidance => avoidance,
            };
            if let Some(task) = task {
                tasks[count] = task;
                count += 1;
            }
        }
        // Avoidance below motion is in the motion task's (empty) null space: it has no effect.
        let effective =
            avoidance.is_some() && self.priority.first() == Some(&MissionKind::Avoidance);
        (missions::compose(&tasks[..count]), effective)
    }

    /// Step 10's reference update, after the physics step: `q_r,i ← q_r,i + dt·vr_i`.
    pub fn advance_references(&mut self) {
        for st in &mut self.agents {
            st.q_r += self.dt * st.vr_prev;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::World;

    fn world(kind: &str, extra: &str) -> World {
        let text = format!(
            "name = \"t\"\n[simulation]\nduration = 1.0\n[controller]\nkind = \"{kind}\"\n\
             [formation]\npoints = [[0.0, 0.0]]\nvelocity = [0.0, 0.0]\n\
             [[agents]]\nstart = [0.0, 0.0]\n{extra}"
        );
        World::parse(&text, "t.toml").unwrap_or_else(|e| panic!("{e}"))
    }

    fn one_tick(c: &mut Controller, q: Vec2, v: Vec2, near: Option<Nearest>) -> AgentCommand {
        let mut out = [AgentCommand::default()];
        c.compute(0.0, &[q], &[v], &[near], &mut out);
        out[0]
    }

    #[test]
    fn an_agent_at_rest_on_its_point_needs_no_force() {
        let w = world("nftsm", "");
        let mut c = Controller::new(&w, &[Vec2::ZERO], &[Vec2::ZERO]);
        let cmd = one_tick(&mut c, Vec2::ZERO, Vec2::ZERO, None);
        assert_eq!(cmd.force, Vec2::ZERO);
        assert_eq!(cmd.v_r, Vec2::ZERO);
        assert!(!cmd.avoiding && !cmd.saturated);
    }

    #[test]
    fn avoidance_acts_inside_the_activation_distance_along_r_hat() {
        let w = world("nftsm", "");
        let near = |clearance| Nearest {
            obstacle: 0,
            clearance,
            away: Vec2::new(0.0, 1.0),
            velocity: Vec2::ZERO,
        };
        let mut c = Controller::new(&w, &[Vec2::ZERO], &[Vec2::ZERO]);
        assert!(!one_tick(&mut c, Vec2::ZERO, Vec2::ZERO, Some(near(8.5))).avoiding);
        let mut c = Controller::new(&w, &[Vec2::ZERO], &[Vec2::ZERO]);
        let cmd = one_tick(&mut c, Vec2::ZERO, Vec2::ZERO, Some(near(4.0)));
        assert!(cmd.avoiding);
        // At rest with q̃ = 0: u = 0, so vo = ϱ ρ̃ r̂ = 0.5·(5 − 4)·ŷ, then shaped by accel_limit·dt.
        assert!(cmd.v_r.x.abs() < 1e-12);
        assert!(
            (cmd.v_r.y - (0.5f64).min(10.0 * w.simulation.dt)).abs() < 1e-12,
            "{:?}",
            cmd.v_r
        );
    }

    #[test]
    fn the_asymptotic_baseline_drops_the_fractional_terms() {
        let (q, v) = (Vec2::new(0.3, -0.2), Vec2::new(0.1, 0.0));
        let mut nftsm = Controller::new(&world("nftsm", ""), &[Vec2::ZERO], &[Vec2::ZERO]);
        let mut asym = Controller::new(&world("asymptotic", ""), &[Vec2::ZERO], &[Vec2::ZERO]);
        let (a, b) = (
            one_tick(&mut nftsm, q, v, None),
            one_tick(&mut asym, q, v, None),
        );
        assert_eq!(a.v_r, b.v_r);
        // c2 = 0: σ = v − (v_r − c1 q̃) exactly.
        let expected = v - (b.v_r - q);
        assert!((b.sigma - expected).length() < 1e-12);
        assert!((a.sigma - b.sigma).length() > 1e-3);
    }

    #[test]
    fn references_integrate_the_shaped_velocity() {
        let w = world("nftsm", "");
        let mut c = Controller::new(&w, &[Vec2::ZERO], &[Vec2::ZERO]);
        let cmd = one_tick(&mut c, Vec2::new(1.0, 0.0), Vec2::ZERO, None);
        c.advance_references();
        let next = one_tick(&mut c, Vec2::new(1.0, 0.0), Vec2::ZERO, None);
        assert!((next.q_r - w.simulation.dt * cmd.v_r).length() < 1e-15);
    }
}
