//! The NSB/NFTSM controller, steps 1 and 3-9 of the spec, one tick at a time.

use super::avoidance::{self, KeptSide, Repulsion, Tracking};
use super::distributed::Distributed;
use super::inner_loop::{AgentState, InnerLoop, Tracked};
use super::missions::{self, TaskOutput};
use super::seam::{ControlInput, ControlOutput, FormationController, Perceived};
use crate::geometry::Nearest;
use crate::math::{each_agent_pair, Vec2};
use crate::world::{ControllerKind, MissionKind, World};

/// What the controller keeps between ticks for one agent.
#[derive(Debug, Clone, PartialEq)]
struct Slot {
    state: AgentState,
    /// Whether avoidance was on last tick (`None` before tick 0).
    avoid_on: Option<bool>,
    /// With `max_active` ≥ 2: the obstacles whose own state is on.
    active: Vec<usize>,
    /// Whether separation was on last tick.
    separate_on: Option<bool>,
    /// The side each sidestep keeps (step 4), for avoidance and separation.
    avoid_side: Option<KeptSide>,
    separate_side: Option<KeptSide>,
    max_force: f64,
}

/// The controller's gains and rules: the same for every agent, read-only
/// during a tick (so agents can be computed on any thread).
#[derive(Debug, Clone)]
struct Rules {
    /// Steps 5-9.
    inner: InnerLoop,
    speed_limit: Option<f64>,
    priority: Vec<MissionKind>,
    avoidance: Repulsion,
    /// `max_active`: up to this many obstacles give rows at once.
    max_active: usize,
    /// The separation mission's rules, when `priority` names it.
    separation: Option<Repulsion>,
}

pub struct Controller {
    rules: Rules,
    /// `nftsm` or `asymptotic`.
    name: &'static str,
    formation_gain: f64,
    barycenter_gain: f64,
    slots: Vec<Slot>,
    vf: Vec<Vec2>,
    /// With a communication graph: the distributed motion mission (step 3 per agent).
    distributed: Option<Distributed>,
    /// This tick's commands, what [`FormationController::compute`] hands out.
    commands: Vec<Tracked>,
}

/// What the NSB law logs per agent, in the order [`Tracked::logged`] writes it.
pub(crate) const NSB_LOGGED: [&str; 14] = [
    "q_r.x",
    "q_r.y",
    "q_tilde.x",
    "q_tilde.y",
    "v_r.x",
    "v_r.y",
    "a_r.x",
    "a_r.y",
    "sigma.x",
    "sigma.y",
    "theta.mass",
    "theta.damping",
    "theta.bias_x",
    "theta.bias_y",
];

impl Tracked {
    /// The values of `NSB_LOGGED`, in its order.
    pub(crate) fn logged(&self) -> [f64; 14] {
        let [m, d, gx, gy] = self.theta;
        let (q, e, v, a, s) = (self.q_r, self.q_tilde, self.v_r, self.a_r, self.sigma);
        [
            q.x, q.y, e.x, e.y, v.x, v.y, a.x, a.y, s.x, s.y, m, d, gx, gy,
        ]
    }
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
        let m = &world.missions;
        Controller {
            name: if terminal { "nftsm" } else { "asymptotic" },
            commands: vec![Tracked::default(); world.agents.len()],
            rules: Rules {
                inner: InnerLoop::of(world, terminal),
                speed_limit: finite_limit(k.speed_limit),
                priority: m.priority.clone(),
                avoidance: Repulsion::from_params(&m.avoidance, k.accel_limit),
                max_active: m.avoidance.max_active(),
                separation: m
                    .priority
                    .contains(&MissionKind::Separation)
                    .then(|| Repulsion::from_params(&m.separation, k.accel_limit)),
            },
            formation_gain: m.formation.gain,
            barycenter_gain: m.barycenter.gain,
            slots: AgentState::initial(world, q0, v0)
                .into_iter()
                .zip(&world.agents)
                .map(|(state, a)| Slot {
                    state,
                    avoid_on: None,
                    active: Vec::new(),
                    separate_on: None,
                    avoid_side: None,
                    separate_side: None,
                    max_force: a.max_force,
                })
                .collect(),
            vf: vec![Vec2::ZERO; world.agents.len()],
            distributed: Distributed::of(world, q0),
        }
    }

    /// Steps 1 and 3-9 for every agent: from the read state and perception to forces
    /// and updated estimates. Writes one command per agent into `out`.
    pub(crate) fn commands(&mut self, input: &ControlInput, out: &mut [Tracked]) {
        // Step 3: the motion mission, over the live agents.
        if let (Some(d), Some(g)) = (self.distributed.as_mut(), input.seen.graph) {
            // Each agent's whole motion velocity from its neighbours: no common barycenter term.
            d.motion(input, g, &mut self.vf);
            return self.motion_and_rest(input, Vec2::ZERO, out);
        }
        let (q, live, f) = (input.q, input.seen.live, &input.formation);
        let (b, bd) = if live.iter().all(|&l| l) {
            let b = missions::mean(q);
            missions::formation_velocities(q, f.offsets, b, self.formation_gain, &mut self.vf);
            (b, f.barycenter)
        } else {
            let (b, shift) = missions::live_formation_velocities(
                q,
                f.offsets,
                live,
                self.formation_gain,
                &mut self.vf,
            );
            (b, f.barycenter + shift)
        };
        let vb =
            missions::barycenter_velocity(input.formation.velocity, self.barycenter_gain, bd, b);
        self.motion_and_rest(input, vb, out);
    }

    /// Steps 3 (`vm_i = vf_i + vb`, saturated) to 9 for every agent, once `vf`
    /// holds the formation velocities and `vb` is the barycenter's.
    fn motion_and_rest(&mut self, input: &ControlInput, vb: Vec2, out: &mut [Tracked]) {
        let (rules, vf) = (&self.rules, &self.vf);
        let (q, v, seen) = (input.q, input.v, &input.seen);
        // Each agent reads its own slot and the tick's shared inputs only.
        each_agent_pair(out, &mut self.slots, |i, out, slot| {
            *out = if seen.live[i] {
                let vm = missions::motion_velocity(vf[i], vb, rules.speed_limit);
                rules.agent_tick(slot, i, q[i], v[i], vm, seen)
            } else {
                slot.failed(q[i], v[i])
            };
        });
    }

    /// Step 10's reference update, after the physics step: `q_r,i ← q_r,i + dt·vr_i`.
    pub fn advance_references(&mut self) {
        let dt = self.rules.inner.dt;
        for st in &mut self.slots {
            st.state.q_r += dt * st.state.vr_prev;
        }
    }
}

impl FormationController for Controller {
    fn name(&self) -> &str {
        self.name
    }

    fn logged_names(&self) -> &[&'static str] {
        &NSB_LOGGED
    }

    fn compute(&mut self, input: &ControlInput, out: &mut [ControlOutput], logged: &mut [f64]) {
        let mut commands = std::mem::take(&mut self.commands);
        self.commands(input, &mut commands);
        let chunks = logged.chunks_exact_mut(NSB_LOGGED.len());
        for ((c, o), values) in commands.iter().zip(out.iter_mut()).zip(chunks) {
            *o = ControlOutput {
                force: c.force,
                avoiding: c.avoiding,
                saturated: c.saturated,
            };
            values.copy_from_slice(&c.logged());
        }
        self.commands = commands;
    }

    fn after_step(&mut self) {
        self.advance_references();
    }

    fn reach(&self, v: Vec2, max_obstacle_speed: f64) -> f64 {
        self.rules.reach(v, max_obstacle_speed)
    }
}

impl Slot {
    /// A failed agent: no force, nothing integrated; its estimate is kept as it was.
    fn failed(&mut self, q: Vec2, v: Vec2) -> Tracked {
        let st = &mut self.state;
        st.q_r = q;
        st.vr_prev = v;
        Tracked {
            q_r: q,
            q_tilde: Vec2::ZERO,
            v_r: v,
            a_r: Vec2::ZERO,
            sigma: Vec2::ZERO,
            force: Vec2::ZERO,
            theta: st.theta,
            avoiding: false,
            saturated: false,
        }
    }
}

impl Rules {
    fn reach(&self, v: Vec2, max_obstacle_speed: f64) -> f64 {
        let a = &self.avoidance;
        let closing = v.length() + max_obstacle_speed;
        let b = a
            .braking_accel
            .map_or(0.0, |acc| closing * closing / (2.0 * acc));
        a.release + b
    }

    fn agent_tick(
        &self,
        slot: &mut Slot,
        i: usize,
        q: Vec2,
        v: Vec2,
        vm: Vec2,
        seen: &Perceived,
    ) -> Tracked {
        // Step 1.
        let q_tilde = q - slot.state.q_r;
        // β(q̃) of (5), once: the avoidance rows' tracking terms and step 6 both use it.
        let surface = &self.inner.surface;
        let beta = surface.beta2(q_tilde);
        let tracking = Tracking {
            q_tilde_norm: q_tilde.length(),
            beta_norm: beta.length(),
            c1: surface.c1,
            c2: surface.c2,
        };
        // Step 4: the avoidance mission and the composition by priority (13).
        let (vr, avoiding) = self.reference_velocity(slot, i, &tracking, v, vm, seen);
        // Steps 5-9.
        let max_force = slot.max_force;
        let cmd = self
            .inner
            .track(&mut slot.state, max_force, (q_tilde, beta), v, vr);
        Tracked { avoiding, ..cmd }
    }

    /// Step 4: `vr_i` from the missions in priority order, and whether avoidance acts.
    fn reference_velocity(
        &self,
        slot: &mut Slot,
        i: usize,
        tracking: &Tracking,
        v: Vec2,
        vm: Vec2,
        seen: &Perceived,
    ) -> (Vec2, bool) {
        let mut levels = [None; 3];
        // The obstacle of a single-row task, for its sidestep.
        let mut rows = [None; 3];
        let mut avoiding = false;
        let mut below_motion = false;
        for (m, mission) in self.priority.iter().enumerate() {
            let task = match mission {
                MissionKind::Motion => {
                    below_motion = true;
                    Some((TaskOutput::Full(vm), None))
                }
                MissionKind::Avoidance => {
                    let task = self.avoidance_task(slot, i, v, seen, tracking);
                    // Below motion it lies in the motion task's (empty) null space.
                    avoiding = task.is_some() && !below_motion;
                    task
                }
                MissionKind::Separation => self.separation_task(slot, i, v, seen, tracking),
            };
            (levels[m], rows[m]) = task.map_or((None, None), |(t, row)| (Some(t), row));
        }
        let levels = &levels[..self.priority.len()];
        let vr = missions::compose(levels, |k, task, x| {
            self.null_space_with_sidestep(slot, i, seen, self.priority[k], (task, rows[k]), x)
        });
        (vr, avoiding)
    }

    /// `N_k x` for one level of (13): the plain projection, except that a
    /// single avoidance or separation row slides along the side its sidestep
    /// keeps, and that side is released (mission on or off) by step 4's rule.
    fn null_space_with_sidestep(
        &self,
        slot: &mut Slot,
        i: usize,
        seen: &Perceived,
        mission: MissionKind,
        (task, row): (Option<&TaskOutput>, Option<Nearest>),
        x: Vec2,
    ) -> Vec2 {
        let (side, nearest, kappa) = match mission {
            MissionKind::Motion => return task.map_or(x, |t| t.null_space_projection(x)),
            MissionKind::Avoidance => (
                &mut slot.avoid_side,
                seen.nearest[i].as_ref(),
                self.avoidance.sidestep,
            ),
            MissionKind::Separation => (
                &mut slot.separate_side,
                seen.nearest_agent[i].as_ref(),
                self.separation.map_or(0.0, |r| r.sidestep),
            ),
        };
        // A single row is the obstacle the side belongs to; with `max_active`
        // ≥ 2 it need not be the nearest (the nearest may be off).
        avoidance::release_side(side, row.as_ref().or(nearest), x);
        match (task, row) {
            (Some(_), Some(row)) => avoidance::sidestep(side, &row, x, kappa),
            (Some(t), None) => t.null_space_projection(x),
            (None, _) => x,
        }
    }

    /// The avoidance task of agent `i`, switched with hysteresis; `None` when
    /// off. With one row, also the obstacle it avoids (for the sidestep).
    fn avoidance_task(
        &self,
        slot: &mut Slot,
        i: usize,
        v: Vec2,
        seen: &Perceived,
        tracking: &Tracking,
    ) -> Option<(TaskOutput, Option<Nearest>)> {
        if self.max_active > 1 {
            return self.stacked_avoidance_task(slot, v, &seen.around[i], tracking);
        }
        let rule = self.avoidance;
        let on = single_row(&rule, &mut slot.avoid_on, seen.nearest[i], v)?;
        Some((along(&rule, &on, v, tracking), Some(on)))
    }

    /// `max_active` ≥ 2: each obstacle in reach keeps its own state; the up to
    /// `max_active` nearest that are on give the rows.
    fn stacked_avoidance_task(
        &self,
        slot: &mut Slot,
        v: Vec2,
        around: &[Nearest],
        tracking: &Tracking,
    ) -> Option<(TaskOutput, Option<Nearest>)> {
        let rule = self.avoidance;
        let first = slot.avoid_on.is_none();
        let was_on = std::mem::take(&mut slot.active);
        let mut on = Vec::new();
        for n in around {
            let previous = (!first).then(|| was_on.contains(&n.obstacle));
            let margin = rule.braking_margin(n.away, v - n.velocity);
            if rule.switch(previous, n.clearance, margin) {
                on.push(*n);
            }
        }
        slot.active = on.iter().map(|n| n.obstacle).collect();
        slot.avoid_on = Some(!on.is_empty());
        on.truncate(self.max_active);
        match on.as_slice() {
            [] => None,
            [one] => Some((along(&rule, one, v, tracking), Some(*one))),
            many => {
                let e = tracking;
                let rows: Vec<(Vec2, f64)> = many.iter().map(|n| rule.row(n, v, e)).collect();
                // Two rows or more: no single tangent, so no sidestep.
                Some((missions::stacked_rows(&rows), None))
            }
        }
    }

    /// The separation task of agent `i` against its nearest other live agent.
    fn separation_task(
        &self,
        slot: &mut Slot,
        i: usize,
        v: Vec2,
        seen: &Perceived,
        tracking: &Tracking,
    ) -> Option<(TaskOutput, Option<Nearest>)> {
        let rule = self.separation?;
        let on = single_row(&rule, &mut slot.separate_on, seen.nearest_agent[i], v)?;
        Some((along(&rule, &on, v, tracking), Some(on)))
    }
}

/// Step 4's switch for one row: updates `state` and returns the obstacle while on.
fn single_row(
    rule: &Repulsion,
    state: &mut Option<bool>,
    near: Option<Nearest>,
    v: Vec2,
) -> Option<Nearest> {
    let Some(n) = near else {
        *state = Some(false);
        return None;
    };
    let margin = rule.braking_margin(n.away, v - n.velocity);
    let on = rule.switch(*state, n.clearance, margin);
    *state = Some(on);
    on.then_some(n)
}

/// One row as a task: `(u + ϱρ̃ + r̂ᵀv_o) r̂` along `r̂`.
fn along(rule: &Repulsion, n: &Nearest, v: Vec2, e: &Tracking) -> TaskOutput {
    let (away, speed) = rule.row(n, v, e);
    TaskOutput::Along {
        velocity: speed * away,
        direction: away,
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

    /// One agent whose formation point is the origin, at t = 0.
    fn input<'a>(
        q: &'a [Vec2],
        v: &'a [Vec2],
        velocity: Vec2,
        seen: Perceived<'a>,
    ) -> ControlInput<'a> {
        ControlInput {
            t: 0.0,
            dt: 0.005,
            q,
            v,
            formation: super::super::FormationRef {
                desired: &[Vec2::ZERO],
                offsets: &[Vec2::ZERO],
                barycenter: Vec2::ZERO,
                velocity,
            },
            seen,
            max_force: &[20.0],
            radius: &[0.5],
        }
    }

    fn one_tick(c: &mut Controller, q: Vec2, v: Vec2, near: Option<Nearest>) -> Tracked {
        let mut out = [Tracked::default()];
        let seen = Perceived {
            nearest: &[near],
            around: &[Vec::new()],
            nearest_agent: &[None],
            live: &[true],
            graph: None,
        };
        c.commands(&input(&[q], &[v], Vec2::ZERO, seen), &mut out);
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

    #[test]
    fn with_two_rows_allowed_the_side_belongs_to_the_row_not_to_the_nearest_obstacle() {
        let text = "name = \"t\"\n[simulation]\nduration = 1.0\n\
                    [controller]\naccel_limit = inf\n\
                    [missions.avoidance]\nmax_active = 2\n\
                    [formation]\npoints = [[0.0, 0.0]]\nvelocity = [2.0, 0.0]\n\
                    [[agents]]\nstart = [0.0, 0.0]\n";
        let w = World::parse(text, "t.toml").unwrap_or_else(|e| panic!("{e}"));
        let mut c = Controller::new(&w, &[Vec2::ZERO], &[Vec2::ZERO]);
        let obstacle = |id, clearance| Nearest {
            obstacle: id,
            clearance,
            away: Vec2::new(-1.0, 0.0),
            velocity: Vec2::ZERO,
        };
        let mut tick = |q: Vec2, around: Vec<Nearest>| {
            let mut out = [Tracked::default()];
            let seen = Perceived {
                nearest: &[around.first().copied()],
                around: &[around],
                nearest_agent: &[None],
                live: &[true],
                graph: None,
            };
            c.commands(
                &input(&[q], &[Vec2::ZERO], Vec2::new(2.0, 0.0), seen),
                &mut out,
            );
            out[0]
        };
        // Head-on into obstacle 1: the side +1 is chosen, sliding along −ŷ.
        let first = tick(Vec2::ZERO, vec![obstacle(1, 7.9)]);
        assert!(first.v_r.y < -0.39, "{:?}", first.v_r);
        // Obstacle 0 is now the nearest but off (in the band, never on); 1 is
        // still on and the only row. The motion leans to +ŷ (q 0.2 m below its
        // point), which a fresh choice would follow; the kept side does not.
        let second = tick(
            Vec2::new(0.0, -0.2),
            vec![obstacle(0, 8.6), obstacle(1, 8.7)],
        );
        assert!(second.avoiding);
        assert!(second.v_r.y < -0.39, "{:?}", second.v_r);
    }
}
