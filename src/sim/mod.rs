//! One simulation: physics, perception and controller stepped together, tick by tick.

mod access;
mod network;
mod noise;
mod perception;
mod physics;

pub use crate::control::{
    check_logged_names, ControlInput, ControlOutput, FormationController, FormationRef,
    LoggedNameError, Perceived,
};
pub use crate::geometry::Nearest;
pub use crate::math::Vec2;
pub use network::NetworkTick;
pub use physics::{Body, Contact};

use crate::geometry::{nearest_agents, ObstacleMap, WarmStart};
use crate::math::each_agent;
use crate::world::reference::Reference;
use crate::world::World;
use physics::Physics;

/// What a tick records of the law's decision for one agent: its
/// [`ControlOutput`] (no force for a failed agent). What else a law computes
/// it logs by name ([`Tick::value`]).
pub type AgentCommand = ControlOutput;

/// Everything known about one agent at one tick: what was read and what was computed.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AgentTick {
    pub q: Vec2,
    pub v: Vec2,
    /// `P_i(t)`.
    pub desired: Vec2,
    /// `‖q_i − P_i(t)‖`.
    pub position_error: f64,
    pub near: Option<Nearest>,
    pub command: AgentCommand,
    /// The disturbance force applied this tick (unknown to the controller).
    pub disturbance: Vec2,
    /// Surface distance to the nearest other agent and its index; computed
    /// (on a BVH of the agents) only when the world checks `min_separation`.
    pub nearest_agent: Option<(f64, usize)>,
    /// The agent has failed (`fail_at`): uncontrolled, an obstacle to the others.
    pub failed: bool,
    /// With `[noise]`: the position and velocity the controller read.
    pub measured: Option<(Vec2, Vec2)>,
}

/// Whole-formation numbers of one tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Metrics {
    pub max_position_error: f64,
    pub min_clearance: Option<f64>,
    pub max_force: f64,
    pub barycenter_error: f64,
}

/// One tick, borrowed from the simulation until the next step.
pub struct Tick<'a> {
    pub k: u64,
    pub t: f64,
    pub agents: &'a [AgentTick],
    pub metrics: Metrics,
    /// Contacts that started or stopped during this tick's physics step.
    pub contacts: &'a [Contact],
    /// Agents that failed at this tick.
    pub failing: &'a [usize],
    /// The names of the values the controller logs per agent, and this
    /// tick's values, `logged_names.len()` per agent, agent after agent
    /// (empty after [`Simulation::step_with_forces`]).
    pub logged_names: &'a [&'static str],
    pub logged: &'a [f64],
    /// With `[network]`: the graph in force, its components and (at logged ticks) λ₂.
    pub network: Option<NetworkTick<'a>>,
}

impl Tick<'_> {
    /// The value the law logged as `name` (e.g. `"sigma.x"`) for agent `i`
    /// this tick; `None` when the law logs no such value (or nothing this
    /// tick, after [`Simulation::step_with_forces`]) or there is no agent `i`.
    pub fn value(&self, i: usize, name: &str) -> Option<f64> {
        let width = self.logged_names.len();
        let j = self.logged_names.iter().position(|&n| n == name)?;
        self.logged.get(i * width + j).copied()
    }
}

/// Wall time spent in the parts of [`Simulation::step`], s summed over ticks
/// (`nsbsim bench`; off unless [`Simulation::time_steps`] is called).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepTimes {
    /// Step 1.
    pub read: f64,
    /// Step 2: obstacle (and agent) queries.
    pub perceive: f64,
    /// Steps 3-9 and the finiteness check.
    pub control: f64,
    /// Step 10: forces and rapier's step.
    pub physics: f64,
    /// The tick's record and metrics.
    pub record: f64,
}

/// Seconds since the last split (0 when off).
struct Lap(Option<std::time::Instant>);

impl Lap {
    fn split(&mut self) -> f64 {
        match &mut self.0 {
            Some(last) => {
                let now = std::time::Instant::now();
                let s = (now - *last).as_secs_f64();
                *last = now;
                s
            }
            None => 0.0,
        }
    }
}

/// What [`Simulation::act`] does besides the physics step and the record.
struct Act {
    /// The controller computed this tick's commands: it advances its references.
    advance: bool,
    /// The tick's record carries the controller's logged values (computed
    /// this tick or held since the last control tick).
    logged: bool,
}

/// Rapier alone on a run's own forces (the physics floor of `nsbsim bench`):
/// a fresh [`Physics`] of the same world, stepped tick by tick with the body
/// forces a [`Simulation`] applied ([`Simulation::forces`]) and its moving
/// obstacles placed as the run places them, nothing else. It replays the
/// run's motion bit for bit (failed agents need nothing of their own: they
/// stay dynamic bodies, only their force changes, and that is recorded).
pub(crate) struct Replay {
    physics: Physics,
    dt: f64,
    k: u64,
    contacts: Vec<Contact>,
}

impl Replay {
    /// The world's bodies and colliders at t = 0, as [`Simulation::new`] builds them.
    pub(crate) fn new(world: &World) -> Replay {
        Replay {
            physics: Physics::new(world),
            dt: world.simulation.dt,
            k: 0,
            contacts: Vec::new(),
        }
    }

    /// The physics of step 10 at tick `k` (counted from 0): moving obstacles
    /// where they are at `k·dt`, `forces` on the agents, one rapier step.
    pub(crate) fn step(&mut self, forces: &[Vec2]) {
        self.physics.move_obstacles(self.k as f64 * self.dt);
        self.physics.step(forces, &mut self.contacts);
        self.k += 1;
    }

    /// Every agent's position and velocity now, in agent order.
    pub(crate) fn read(&self, q: &mut [Vec2], v: &mut [Vec2]) {
        self.physics.read(q, v);
    }
}

/// A quantity that stopped being a finite number: the run cannot go on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("agent {agent}: {quantity} is not finite at tick {tick} (t = {t} s)")]
pub struct NonFinite {
    pub agent: usize,
    pub quantity: &'static str,
    pub tick: u64,
    pub t: f64,
}

/// The force on an agent's body during step 10: the control force, the
/// disturbance, and the true model's bias and damping, `τ + w + bias − d·v`,
/// with `v` the velocity read at step 1. The controller knows none but `τ`.
///
/// Damping is applied here, as a force constant over the step, and not by
/// rapier (which scales the velocity inside its step): in steady motion the
/// velocity read at step 1 is then exactly the displacement over the tick / dt.
fn body_force(tau: Vec2, disturbance: Vec2, agent: &crate::world::Agent, v: Vec2) -> Vec2 {
    tau + disturbance + Vec2::from(agent.bias) - agent.damping * v
}

/// A world being simulated: rapier's bodies, the obstacle map and the
/// controller's state, advanced one tick per [`Simulation::step`].
pub struct Simulation {
    /// The validated world; read through [`Simulation::world`], never replaced.
    pub(crate) world: World,
    physics: Physics,
    obstacles: ObstacleMap,
    controller: Box<dyn FormationController>,
    /// The formation's reference, and at this tick its offsets and desired points.
    reference: Reference,
    offsets: Vec<Vec2>,
    desired: Vec<Vec2>,
    /// The controller's outputs and logged values of this tick.
    outputs: Vec<ControlOutput>,
    logged: Vec<f64>,
    logged_names: Vec<&'static str>,
    max_force: Vec<f64>,
    k: u64,
    q: Vec<Vec2>,
    v: Vec<Vec2>,
    near: Vec<Option<Nearest>>,
    /// With a finite `sensing_range`: `near` as the controller sees it.
    sensed: Vec<Option<Nearest>>,
    /// Whether this tick's controller reads `sensed` (a finite `sensing_range`).
    limited: bool,
    /// Each agent's last search of the fixed obstacles, where the next starts.
    warm: Vec<WarmStart>,
    /// With `max_active` ≥ 2: the obstacles within the controller's reach.
    around: Vec<Vec<Nearest>>,
    /// With separation: each agent's nearest other live agent.
    near_agent: Vec<Option<Nearest>>,
    /// The separation mission's tree of the agents, refitted from tick to tick.
    agent_tree: crate::geometry::AgentTree,
    /// Which agents have not failed.
    live: Vec<bool>,
    /// Which agents have failed (the mask perception builds its map of failed agents from).
    failed: Vec<bool>,
    /// The true state; `q`, `v` are what the controller reads (noisy with a sensor).
    q_true: Vec<Vec2>,
    v_true: Vec<Vec2>,
    sensor: Option<noise::Sensor>,
    /// The agents that failed at this tick.
    failing: Vec<usize>,
    commands: Vec<AgentCommand>,
    forces: Vec<Vec2>,
    ticks: Vec<AgentTick>,
    contacts: Vec<Contact>,
    radii: Vec<f64>,
    separations: Vec<Option<(f64, usize)>>,
    times: Option<StepTimes>,
    /// With `[network]`: the communication graph in force.
    network: Option<network::Network>,
    /// Ticks per control tick (`control_rate`): perception and the
    /// controller run on ticks `k` with `k % control_every == 0`.
    control_every: u64,
    /// Whether this tick perceived (a control tick, or every tick without `control_rate`).
    perceived: bool,
}

impl Simulation {
    /// Builds the bodies, colliders and controller of a validated world, at t = 0.
    pub fn new(world: World) -> Simulation {
        Simulation::build(world, crate::control::for_world)
    }

    /// A validated world's bodies and colliders at t = 0, controlled by
    /// `controller` in place of the world's `[controller] kind` (which is
    /// then not used; the world's missions and checks are).
    ///
    /// # Panics
    /// When the law's [`FormationController::logged_names`] break the rule
    /// the log's `/controller` fields need ([`check_logged_names`]): the
    /// names are the law's code, so that is a bug in the law, found at once.
    pub fn with_controller(world: World, controller: Box<dyn FormationController>) -> Simulation {
        Simulation::build(world, |_, _, _| controller)
    }

    /// The world being simulated (read-only: its bodies were built from it).
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The name of the law that computes the forces.
    pub fn controller_name(&self) -> &str {
        self.controller.name()
    }

    /// The names of the values that law logs per agent ([`Tick::value`]).
    pub fn logged_names(&self) -> &[&'static str] {
        &self.logged_names
    }

    fn build(
        world: World,
        controller: impl FnOnce(&World, &[Vec2], &[Vec2]) -> Box<dyn FormationController>,
    ) -> Simulation {
        let n = world.agents.len();
        let physics = Physics::new(&world);
        let (mut q, mut v) = (vec![Vec2::ZERO; n], vec![Vec2::ZERO; n]);
        physics.read(&mut q, &mut v);
        let controller = controller(&world, &q, &v);
        let logged_names = controller.logged_names().to_vec();
        if let Err(e) = check_logged_names(&logged_names) {
            panic!("controller `{}`: {e}", controller.name());
        }
        let reference = Reference::new(&world);
        Simulation {
            obstacles: ObstacleMap::with_motion(&world.obstacles, &world.trajectories()),
            physics,
            controller,
            offsets: reference.offsets(),
            reference,
            desired: vec![Vec2::ZERO; n],
            outputs: vec![ControlOutput::default(); n],
            logged: vec![0.0; n * logged_names.len()],
            logged_names,
            max_force: world.agents.iter().map(|a| a.max_force).collect(),
            k: 0,
            q,
            v,
            near: vec![None; n],
            warm: vec![WarmStart::default(); n],
            around: vec![Vec::new(); n],
            near_agent: vec![None; n],
            agent_tree: crate::geometry::AgentTree::default(),
            live: vec![true; n],
            failed: Vec::with_capacity(n),
            q_true: vec![Vec2::ZERO; n],
            v_true: vec![Vec2::ZERO; n],
            sensor: world
                .noise
                .as_ref()
                .map(|noise| noise::Sensor::new(noise, world.simulation.seed)),
            failing: Vec::new(),
            commands: vec![AgentCommand::default(); n],
            forces: vec![Vec2::ZERO; n],
            ticks: vec![AgentTick::default(); n],
            contacts: Vec::new(),
            radii: world.agents.iter().map(|a| a.radius).collect(),
            separations: vec![None; n],
            times: None,
            network: network::Network::new(&world),
            sensed: Vec::new(),
            limited: false,
            control_every: world.control_every(),
            perceived: false,
            world,
        }
    }

    /// The time of the next tick, `k·dt`, s.
    pub fn time(&self) -> f64 {
        self.k as f64 * self.world.simulation.dt
    }

    /// Whether the world's duration has been simulated.
    pub fn finished(&self) -> bool {
        self.k >= self.world.ticks()
    }

    /// Starts summing the wall time of each part of [`Simulation::step`].
    pub fn time_steps(&mut self) {
        self.times = Some(StepTimes::default());
    }

    /// What [`Simulation::time_steps`] has summed so far.
    pub fn step_times(&self) -> Option<StepTimes> {
        self.times
    }

    /// The body forces of the last tick's step 10 (`τ + w + bias − d·v`), in agent order.
    pub(crate) fn forces(&self) -> &[Vec2] {
        &self.forces
    }

    /// One tick of the spec (steps 1-10); the returned record is step 11's input.
    /// Between control ticks (`control_rate`) only steps 1 and 10 run, on the
    /// held forces.
    pub fn step(&mut self) -> Result<Tick<'_>, NonFinite> {
        let control = self.k.is_multiple_of(self.control_every);
        let (k, t, mut lap, sensed) = self.sense(control);
        if control {
            self.control(t);
        } else {
            self.hold();
        }
        self.check_finite(k, t)?;
        let control_time = lap.split();
        self.act(
            t,
            lap,
            sensed,
            control_time,
            Act {
                advance: control,
                logged: true,
            },
        )
    }

    /// Steps 3-9: the controller's commands from this tick's reading and perception.
    fn control(&mut self, t: f64) {
        let input = ControlInput {
            t,
            dt: self.world.control_period(),
            q: &self.q,
            v: &self.v,
            formation: FormationRef {
                desired: &self.desired,
                offsets: &self.offsets,
                barycenter: self.reference.desired_barycenter(t),
                velocity: self.reference.velocity_at(t),
            },
            seen: Perceived {
                nearest: if self.limited {
                    &self.sensed
                } else {
                    &self.near
                },
                around: &self.around,
                nearest_agent: &self.near_agent,
                live: &self.live,
                graph: self.network.as_ref().map(network::Network::graph),
            },
            max_force: &self.max_force,
            radius: &self.radii,
        };
        self.controller
            .compute(&input, &mut self.outputs, &mut self.logged);
        self.fill_commands();
    }

    /// The zero-order hold between control ticks: the last commands stay,
    /// except that an agent failed since gets no force ("Failed agents").
    fn hold(&mut self) {
        for (c, &live) in self.commands.iter_mut().zip(&self.live) {
            if !live {
                c.force = Vec2::ZERO;
            }
        }
    }

    /// The record's commands from the controller's outputs: no force for a
    /// failed agent whatever the law wrote for it.
    fn fill_commands(&mut self) {
        let (outputs, live) = (&self.outputs, &self.live);
        for ((c, o), &live) in self.commands.iter_mut().zip(outputs).zip(live) {
            *c = AgentCommand {
                force: if live { o.force } else { Vec2::ZERO },
                ..*o
            };
        }
    }

    /// One tick with the control forces `τ_i` given here (one per agent, in
    /// agent order) in place of the controller's: the same read, perception,
    /// physics and record as [`Simulation::step`], so the checks and the log
    /// see these forces. A failed agent gets no force whatever is given (it is
    /// uncontrolled, "Failed agents" of the spec). The forces are not clamped
    /// to `max_force` (the caller's law owns its bound), and the world's
    /// controller is not consulted: its state stays as it was.
    ///
    /// # Panics
    /// When `forces` does not hold one force per agent.
    pub fn step_with_forces(&mut self, forces: &[Vec2]) -> Result<Tick<'_>, NonFinite> {
        assert_eq!(
            forces.len(),
            self.q.len(),
            "step_with_forces takes one force per agent"
        );
        let (k, t, mut lap, sensed) = self.sense(true);
        for ((c, &f), &live) in self.commands.iter_mut().zip(forces).zip(&self.live) {
            *c = AgentCommand {
                force: if live { f } else { Vec2::ZERO },
                ..AgentCommand::default()
            };
        }
        self.check_finite(k, t)?;
        let control = lap.split();
        let act = Act {
            advance: false,
            logged: false,
        };
        self.act(t, lap, sensed, control, act)
    }

    /// Steps 1-2: read (through the noisy sensor, when the world has one) and,
    /// when `perceive`, perceive (else what was perceived last stays).
    /// Returns the tick, its time, the running lap and the wall time of
    /// reading and perceiving.
    fn sense(&mut self, perceive: bool) -> (u64, f64, Lap, [f64; 2]) {
        let k = self.k;
        let t = self.time();
        let mut lap = Lap(self.times.is_some().then(std::time::Instant::now));
        self.physics.read(&mut self.q_true, &mut self.v_true);
        match &mut self.sensor {
            Some(sensor) => sensor.measure(&self.q_true, &self.v_true, &mut self.q, &mut self.v),
            None => {
                self.q.copy_from_slice(&self.q_true);
                self.v.copy_from_slice(&self.v_true);
            }
        }
        let read = lap.split();
        // Step 2: perceive (moving obstacles where they are at t).
        self.failing = self.update_live(t);
        self.perceived = perceive;
        if perceive {
            self.obstacles.move_to(t);
            self.perceive();
            self.limited = self.limit_sensing();
        }
        if let Some(net) = &mut self.network {
            net.update(k, t, &self.q_true, &self.live);
        }
        if self.reference.reshapes() {
            self.reference.offsets_at(t, &mut self.offsets);
        }
        let reference = &self.reference;
        each_agent(&mut self.desired, |i, d| *d = reference.desired_point(i, t));
        let perceive = lap.split();
        (k, t, lap, [read, perceive])
    }

    /// Step 10 with this tick's `commands`, then the record of the tick.
    fn act(
        &mut self,
        t: f64,
        mut lap: Lap,
        [read, perceive]: [f64; 2],
        control: f64,
        Act { advance, logged }: Act,
    ) -> Result<Tick<'_>, NonFinite> {
        let k = self.k;
        for (i, f) in self.forces.iter_mut().enumerate() {
            let d = self
                .world
                .disturbance
                .as_ref()
                .map_or(Vec2::ZERO, |d| Vec2::from(d.force(i, t)));
            self.ticks[i].disturbance = d;
            let agent = &self.world.agents[i];
            *f = body_force(self.commands[i].force, d, agent, self.v_true[i]);
        }
        self.physics.move_obstacles(t);
        self.physics.step(&self.forces, &mut self.contacts);
        let physics = lap.split();
        if advance {
            self.controller.after_step();
        }
        self.k += 1;
        let metrics = self.record(t);
        if let Some(times) = &mut self.times {
            times.read += read;
            times.perceive += perceive;
            times.control += control;
            times.physics += physics;
            times.record += lap.split();
        }
        // What is logged must be numbers: JSON has no NaN or inf, and a log
        // must never show a blown-up value as if it were data.
        self.check_logged(k, t, &metrics)?;
        Ok(Tick {
            k,
            t,
            agents: &self.ticks,
            metrics,
            contacts: &self.contacts,
            failing: &self.failing,
            logged_names: if logged { &self.logged_names } else { &[] },
            logged: if logged { &self.logged } else { &[] },
            network: self.network.as_ref().map(network::Network::tick),
        })
    }

    fn check_logged(&self, tick: u64, t: f64, m: &Metrics) -> Result<(), NonFinite> {
        let fail = |agent, quantity| NonFinite {
            agent,
            quantity,
            tick,
            t,
        };
        for (i, a) in self.ticks.iter().enumerate() {
            let bad = [
                ("desired position", a.desired.is_finite()),
                ("position error", a.position_error.is_finite()),
                ("disturbance", a.disturbance.is_finite()),
                (
                    "obstacle clearance",
                    a.near.is_none_or(|n| n.clearance.is_finite()),
                ),
            ]
            .into_iter()
            .find(|(_, ok)| !ok);
            if let Some((quantity, _)) = bad {
                return Err(fail(i, quantity));
            }
        }
        if !m.barycenter_error.is_finite() {
            // Finite per-agent values whose spread overflows: blame the agent farthest out.
            let worst = self
                .q
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.length().total_cmp(&b.1.length()))
                .map_or(0, |(i, _)| i);
            return Err(fail(
                worst,
                "position (the formation's barycenter overflows)",
            ));
        }
        Ok(())
    }

    /// What was read, the force and the controller's own logged values (by
    /// their names: the sim knows nothing of what a law computes).
    fn check_finite(&self, tick: u64, t: f64) -> Result<(), NonFinite> {
        let width = self.logged_names.len();
        for i in 0..self.q.len() {
            let read = [
                ("position", self.q[i].is_finite()),
                ("velocity", self.v[i].is_finite()),
                ("force", self.commands[i].force.is_finite()),
            ]
            .into_iter()
            .find(|(_, ok)| !ok)
            .map(|(name, _)| name);
            let own = || {
                let values = self.logged.get(i * width..(i + 1) * width)?;
                let j = values.iter().position(|x| !x.is_finite())?;
                Some(self.logged_names[j])
            };
            if let Some(quantity) = read.or_else(own) {
                return Err(NonFinite {
                    agent: i,
                    quantity,
                    tick,
                    t,
                });
            }
        }
        Ok(())
    }

    /// Each agent's nearest other agent for the `min_separation` check. When
    /// this tick's perception found it for the separation mission over every
    /// agent (all live, no `sensing_range` cutting it) it is that answer:
    /// the same positions and radii, and `AgentMap`'s search gives the cold
    /// answer bit for bit whatever the hint, so no second map is built.
    fn separations_now(&mut self) {
        let separating = self
            .world
            .missions
            .priority
            .contains(&crate::world::MissionKind::Separation);
        let all_live = self.live.iter().all(|&l| l);
        if self.perceived && separating && all_live && !self.limited {
            for (s, n) in self.separations.iter_mut().zip(&self.near_agent) {
                *s = n.map(|n| (n.clearance, n.obstacle));
            }
        } else {
            nearest_agents(&self.q_true, &self.radii, &mut self.separations);
        }
    }

    fn record(&mut self, t: f64) -> Metrics {
        let desired = &self.desired;
        let (q_true, v_true, q, v) = (&self.q_true, &self.v_true, &self.q, &self.v);
        let (near, live, commands) = (&self.near, &self.live, &self.commands);
        let noisy = self.sensor.is_some();
        // Per agent, into its own record (on rayon's threads for many agents).
        each_agent(&mut self.ticks, |i, a| {
            let desired = desired[i];
            a.q = q_true[i];
            a.v = v_true[i];
            a.measured = noisy.then(|| (q[i], v[i]));
            a.desired = desired;
            a.position_error = (q_true[i] - desired).length();
            a.near = near[i];
            a.failed = !live[i];
            a.command = commands[i];
        });
        // The reductions across agents: on this thread, in agent order.
        let mut m = Metrics::default();
        for a in &self.ticks {
            m.max_position_error = m.max_position_error.max(a.position_error);
            m.max_force = m.max_force.max(crate::math::inf_norm(a.command.force));
            if let Some(n) = a.near {
                m.min_clearance = Some(
                    m.min_clearance
                        .map_or(n.clearance, |c: f64| c.min(n.clearance)),
                );
            }
        }
        if self.world.checks.min_separation.is_some() {
            self.separations_now();
            for (a, s) in self.ticks.iter_mut().zip(&self.separations) {
                a.nearest_agent = *s;
            }
        }
        m.barycenter_error = (crate::control::missions::mean(&self.q_true)
            - self.reference.desired_barycenter(t))
        .length();
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn world(extra: &str) -> World {
        let text = format!(
            "name = \"t\"\n[simulation]\ndt = 0.01\nduration = 0.5\n[formation]\n\
             points = [[0.0, 0.0], [4.0, 0.0]]\nvelocity = [1.0, 0.0]\n\
             [[agents]]\nstart = [0.0, 0.0]\n{extra}\n[[agents]]\nstart = [4.0, 0.0]\n"
        );
        World::parse(&text, "t.toml").unwrap_or_else(|e| panic!("{e}"))
    }

    /// Two agents moving at 1 m/s past a circle, its controller at 25 Hz (every 4th tick).
    fn held_world(control_rate: &str) -> World {
        let text = format!(
            "name = \"t\"\n[simulation]\ndt = 0.01\nduration = 0.5\n{control_rate}\n\
             [formation]\npoints = [[0.0, 0.0], [4.0, 0.0]]\nvelocity = [1.0, 0.0]\n\
             [[agents]]\nstart = [0.0, 0.5]\n[[agents]]\nstart = [4.0, 0.0]\n\
             [[obstacles]]\nshape = \"circle\"\nat = [10.0, 3.0]\nradius = 1.0\n"
        );
        World::parse(&text, "t.toml").unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn between_control_ticks_the_force_is_held_and_nothing_is_perceived() {
        let mut sim = Simulation::new(held_world("control_rate = 25.0"));
        let mut ticks = Vec::new();
        for _ in 0..9 {
            let tick = sim.step().unwrap();
            ticks.push(tick.agents[0]);
        }
        for k in 0..9 {
            let last_control = ticks[k - k % 4];
            assert_eq!(ticks[k].command, last_control.command, "tick {k}");
            assert_eq!(ticks[k].near, last_control.near, "tick {k}");
        }
        // The control ticks compute anew: the agent moves, so the force and clearance change.
        assert_ne!(ticks[4].command.force, ticks[0].command.force);
        assert_ne!(ticks[4].near, ticks[0].near);
        assert_ne!(ticks[3].q, ticks[0].q);
    }

    #[test]
    fn the_held_controller_integrates_over_the_control_period() {
        let w = held_world("control_rate = 25.0");
        assert_eq!((w.control_every(), w.control_period()), (4, 0.04));
        let mut sim = Simulation::new(w);
        let of = |tick: &Tick, name| tick.value(0, name).unwrap();
        let tick = sim.step().unwrap();
        let first = [
            of(&tick, "q_r.x"),
            of(&tick, "q_r.y"),
            of(&tick, "v_r.x"),
            of(&tick, "v_r.y"),
        ];
        for _ in 0..3 {
            sim.step().unwrap();
        }
        let tick = sim.step().unwrap();
        let second = [of(&tick, "q_r.x"), of(&tick, "q_r.y")];
        // Step 10 moves q_r by one control period: q_r ← q_r + 0.04·v_r.
        for j in 0..2 {
            assert!((second[j] - (first[j] + 0.04 * first[2 + j])).abs() < 1e-12);
        }
    }

    #[test]
    fn ticks_advance_time_until_the_duration() {
        let mut sim = Simulation::new(world(""));
        let mut ks = Vec::new();
        while !sim.finished() {
            let tick = sim.step().unwrap();
            ks.push((tick.k, tick.t));
        }
        assert_eq!(ks.len(), 50);
        assert_eq!(ks[10], (10, 10.0 * 0.01));
        assert!((sim.time() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn each_tick_records_the_desired_point_and_its_error() {
        // No force: agent 1 rests at its start p_1 while P_1(t) = p_1 + V t
        // moves on at 1 m/s, so its error is t.
        let mut sim = Simulation::new(world(""));
        for _ in 0..20 {
            sim.step_with_forces(&[Vec2::ZERO; 2]).unwrap();
        }
        let tick = sim.step_with_forces(&[Vec2::ZERO; 2]).unwrap();
        let a = &tick.agents[1];
        assert!((tick.t - 0.2).abs() < 1e-12);
        assert!((a.desired - Vec2::new(4.2, 0.0)).length() < 1e-12);
        assert!(
            (a.position_error - 0.2).abs() < 1e-12,
            "{}",
            a.position_error
        );
        assert_eq!(tick.metrics.min_clearance, None);
    }

    #[test]
    fn the_body_feels_bias_and_damping_the_controller_does_not_see() {
        // With no control force, m v̇ = b − d v from rest: v(t) = (b/d)(1 − e^(−d t/m)),
        // the speed heading to b/d = (0.25, −0.5) m/s; rapier's step is first
        // order, so the tick's velocity is within O(dt) of the closed form.
        let mut sim = Simulation::new(world("bias = [0.5, -1.0]\ndamping = 2.0\nmass = 1.5"));
        let mut tick = sim.step_with_forces(&[Vec2::ZERO; 2]).unwrap();
        for _ in 0..40 {
            tick = sim.step_with_forces(&[Vec2::ZERO; 2]).unwrap();
        }
        // The velocity read at tick k is the one reached after k steps.
        let t = tick.t;
        let closed = Vec2::new(0.25, -0.5) * (1.0 - (-2.0 * t / 1.5).exp());
        let v = tick.agents[0].v;
        assert!(
            (v - closed).length() < 0.01 * closed.length(),
            "{v:?} against {closed:?}"
        );
        assert_eq!(tick.agents[1].v, Vec2::ZERO, "agent 1 has no bias");
    }

    #[test]
    fn separations_are_only_computed_when_checked() {
        let mut sim = Simulation::new(world(""));
        assert_eq!(sim.step().unwrap().agents[0].nearest_agent, None);
        let mut sim = Simulation::new(world("[checks]\nmin_separation = 1.0"));
        let tick = sim.step().unwrap();
        let (d, j) = tick.agents[0].nearest_agent.unwrap();
        assert_eq!(j, 1);
        assert!((d - 3.0).abs() < 1e-9, "{d}");
    }

    #[test]
    fn given_forces_move_the_bodies_as_the_controllers_own_do() {
        // The controller's forces, replayed through `step_with_forces` on a
        // second simulation, give the same motion bit for bit.
        let w = busy_world();
        let (mut run, mut given) = (Simulation::new(w.clone()), Simulation::new(w));
        for _ in 0..120 {
            let tick = run.step().unwrap();
            let taus: Vec<Vec2> = tick.agents.iter().map(|a| a.command.force).collect();
            let states: Vec<_> = tick.agents.iter().map(|a| (bits(a.q), bits(a.v))).collect();
            let again = given.step_with_forces(&taus).unwrap();
            let replayed: Vec<_> = again
                .agents
                .iter()
                .map(|a| (bits(a.q), bits(a.v)))
                .collect();
            assert_eq!(states, replayed, "tick {}", again.k);
            let logged: Vec<Vec2> = again.agents.iter().map(|a| a.command.force).collect();
            assert_eq!(logged, taus, "the record shows the given forces");
        }
    }

    #[test]
    fn a_given_force_accelerates_a_unit_mass_and_a_failed_agent_gets_none() {
        let w = busy_world();
        let dt = w.simulation.dt;
        let mut sim = Simulation::new(w);
        let push = [Vec2::new(2.0, -1.0), Vec2::ZERO, Vec2::new(5.0, 5.0)];
        for _ in 0..60 {
            sim.step_with_forces(&push).unwrap();
        }
        // Agent 0 (unit mass, no damping, nothing hit yet): v = F·t / m.
        let tick = sim.step_with_forces(&push).unwrap();
        let t = tick.t;
        assert!(
            (tick.agents[0].v - push[0] * t).length() < 1e-9,
            "{:?}",
            tick.agents[0].v
        );
        // Agent 2 failed at 0.5 s: from then its force is 0, whatever was given.
        assert!(tick.agents[2].failed);
        assert_eq!(tick.agents[2].command.force, Vec2::ZERO);
        let v2 = tick.agents[2].v;
        let next = sim.step_with_forces(&push).unwrap();
        // Only its damping (0.5) acts: v ← v − 0.5·v·dt.
        assert!((next.agents[2].v - v2 * (1.0 - 0.5 * dt)).length() < 1e-12);
    }

    #[test]
    fn a_given_force_that_is_not_finite_stops_the_tick() {
        let mut sim = Simulation::new(world(""));
        let err = sim
            .step_with_forces(&[Vec2::ZERO, Vec2::new(f64::NAN, 0.0)])
            .err()
            .unwrap();
        assert_eq!((err.agent, err.quantity, err.tick), (1, "force", 0));
    }

    /// A law for the seam's tests: `gain·(P_i − q_i)`, logging that gain times `scale`.
    struct Toward {
        gain: f64,
        scale: f64,
    }

    impl FormationController for Toward {
        fn name(&self) -> &str {
            "toward"
        }

        fn logged_names(&self) -> &[&'static str] {
            &["gain", "sigma.x"]
        }

        fn compute(&mut self, input: &ControlInput, out: &mut [ControlOutput], logged: &mut [f64]) {
            for (i, o) in out.iter_mut().enumerate() {
                o.force = self.gain * (input.formation.desired[i] - input.q[i]);
                logged[2 * i] = self.gain * self.scale;
                logged[2 * i + 1] = -1.5;
            }
        }
    }

    #[test]
    fn a_law_of_ones_own_drives_the_simulation_and_logs_its_values() {
        let w = world("");
        let law = Toward {
            gain: 3.0,
            scale: 2.0,
        };
        let mut sim = Simulation::with_controller(w, Box::new(law));
        assert_eq!(sim.controller_name(), "toward");
        sim.step().unwrap();
        let tick = sim.step().unwrap();
        // At t = dt: P_0 = (dt, 0) and agent 0 has not moved yet (it had no force at t = 0).
        let a = &tick.agents[0];
        assert_eq!(a.command.force, 3.0 * (a.desired - a.q));
        assert!(a.command.force.x > 0.0);
        assert_eq!(tick.logged_names, ["gain", "sigma.x"]);
        assert_eq!(tick.logged, [6.0, -1.5, 6.0, -1.5]);
        // Read by name: the law's own, and nothing of another law's.
        assert_eq!(tick.value(1, "sigma.x"), Some(-1.5));
        assert_eq!(tick.value(0, "gain"), Some(6.0));
        assert_eq!(tick.value(0, "q_tilde.x"), None);
        assert_eq!(tick.value(2, "gain"), None, "no agent 2");
        let forced = sim.step_with_forces(&[Vec2::ZERO; 2]).unwrap();
        assert_eq!(forced.value(0, "gain"), None, "no law ran");
    }

    #[test]
    fn a_logged_value_that_is_not_finite_is_named_by_the_law() {
        let law = Toward {
            gain: 1.0,
            scale: f64::INFINITY,
        };
        let mut sim = Simulation::with_controller(world(""), Box::new(law));
        let err = sim.step().err().unwrap();
        assert_eq!((err.agent, err.quantity, err.tick), (0, "gain", 0));
    }

    #[test]
    fn the_worlds_kind_is_the_nsb_law_through_the_seam() {
        let mut sim = Simulation::new(world(""));
        assert_eq!(sim.controller_name(), "nftsm");
        let tick = sim.step().unwrap();
        assert_eq!(tick.logged_names, crate::control::NSB_LOGGED);
        // Agent 1 rests on its point P_1(0) = (4, 0) at t = 0: q_r = q, so q̃ = 0.
        assert_eq!(tick.value(1, "q_r.x"), Some(4.0));
        assert_eq!(tick.value(1, "q_tilde.x"), Some(0.0));
        assert!(tick.value(1, "theta.bias_y").is_some());
        assert_eq!(tick.value(1, "theta.g_y"), None, "the law's own names only");
    }

    #[test]
    #[should_panic(expected = "controller `toward`: logged name `Gain` is not")]
    fn a_law_whose_names_cannot_be_logged_is_refused_when_built() {
        struct Bad;
        impl FormationController for Bad {
            fn name(&self) -> &str {
                "toward"
            }
            fn logged_names(&self) -> &[&'static str] {
                &["Gain"]
            }
            fn compute(&mut self, _: &ControlInput, _: &mut [ControlOutput], _: &mut [f64]) {}
        }
        Simulation::with_controller(world(""), Box::new(Bad));
    }

    /// A world whose run has everything rapier sees: a fixed obstacle, two
    /// agents that swap places head-on (no separation mission, so they
    /// touch), one that fails at 0.5 s and coasts, and a moving obstacle that
    /// catches up with it and pushes it (from 4.62 s on).
    fn busy_world() -> World {
        let text = "name = \"busy\"\n[simulation]\ndt = 0.01\nduration = 5.0\n\
             [formation]\npoints = [[0.0, 0.0], [4.0, 0.0], [0.0, 30.0]]\nvelocity = [1.0, 0.0]\n\
             [[agents]]\nstart = [4.0, 0.0]\n\
             [[agents]]\nstart = [0.0, 0.0]\n\
             [[agents]]\nstart = [0.0, 30.0]\nfail_at = 0.5\ndamping = 0.5\n\
             [[obstacles]]\nshape = \"circle\"\nat = [20.0, -10.0]\nradius = 1.0\n\
             [[obstacles]]\nshape = \"circle\"\nat = [-10.0, 30.0]\nradius = 1.0\nvelocity = [4.0, 0.0]\n\
             [checks]\nmin_clearance = 0.0\n";
        World::parse(text, "busy.toml").unwrap_or_else(|e| panic!("{e}"))
    }

    fn bits(p: Vec2) -> (u64, u64) {
        (p.x.to_bits(), p.y.to_bits())
    }

    #[test]
    fn a_replay_of_the_recorded_forces_is_the_runs_motion_bit_for_bit() {
        let w = busy_world();
        assert!(w.trajectories()[1].is_some(), "obstacle 1 moves");
        let n = w.agents.len();
        let mut sim = Simulation::new(w.clone());
        // Every tick's body forces first, as the bench records them; the
        // run's true state at the start of each tick beside them.
        let (mut forces, mut states) = (Vec::new(), Vec::new());
        let (mut agent_contacts, mut obstacle_contacts, mut failed) = (0, 0, Vec::new());
        while !sim.finished() {
            let tick = sim.step().unwrap();
            states.extend(tick.agents.iter().map(|a| (bits(a.q), bits(a.v))));
            for c in tick.contacts.iter().filter(|c| c.started) {
                match (c.first, c.second) {
                    (Body::Agent(_), Body::Agent(_)) => agent_contacts += 1,
                    (Body::Agent(2), Body::Obstacle(1)) => obstacle_contacts += 1,
                    _ => {}
                }
            }
            failed.extend_from_slice(tick.failing);
            forces.extend_from_slice(sim.forces());
        }
        assert_eq!(forces.len(), 500 * n);
        assert!(agent_contacts >= 1, "the swapping agents touch");
        assert!(
            obstacle_contacts >= 1,
            "the moving obstacle hits the failed agent"
        );
        assert_eq!(failed, vec![2]);
        let mut replay = Replay::new(&w);
        let (mut q, mut v) = (vec![Vec2::ZERO; n], vec![Vec2::ZERO; n]);
        for (k, f) in forces.chunks_exact(n).enumerate() {
            replay.read(&mut q, &mut v);
            for i in 0..n {
                assert_eq!(
                    (bits(q[i]), bits(v[i])),
                    states[k * n + i],
                    "tick {k}, agent {i}: replayed q = {:?}, v = {:?}",
                    q[i],
                    v[i]
                );
            }
            replay.step(f);
        }
        // And after the last step: the run's bodies after its 500 ticks.
        replay.read(&mut q, &mut v);
        let mut again = Simulation::new(w);
        for _ in 0..500 {
            again.step().unwrap();
        }
        let (mut q_run, mut v_run) = (vec![Vec2::ZERO; n], vec![Vec2::ZERO; n]);
        again.physics.read(&mut q_run, &mut v_run);
        for i in 0..n {
            assert_eq!((bits(q[i]), bits(v[i])), (bits(q_run[i]), bits(v_run[i])));
        }
    }
}
