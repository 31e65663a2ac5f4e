//! The agents as rapier rigid bodies: one pipeline, stepped once per tick.

use std::sync::mpsc::{channel, Receiver};

use rapier2d_f64::prelude::{
    ActiveEvents, ChannelEventCollector, ColliderBuilder, ColliderHandle, CollisionEvent,
    PhysicsWorld, RigidBodyBuilder, RigidBodyHandle,
};

use crate::geometry::{PlacedShape, Trajectory};
use crate::math::Vec2;
use crate::world::World;

/// What a collider belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Body {
    Agent(usize),
    Obstacle(usize),
}

/// The bit of a collider's `user_data` that marks an obstacle's (the rest is its index).
const OBSTACLE_TAG: u128 = 1 << 64;

impl Body {
    /// What a collider carries in rapier's `user_data` to say whose it is.
    fn user_data(self) -> u128 {
        match self {
            Body::Agent(i) => i as u128,
            Body::Obstacle(j) => OBSTACLE_TAG | j as u128,
        }
    }

    fn of(collider: &rapier2d_f64::prelude::Collider) -> Body {
        let d = collider.user_data;
        if d & OBSTACLE_TAG != 0 {
            Body::Obstacle((d & !OBSTACLE_TAG) as usize)
        } else {
            Body::Agent(d as usize)
        }
    }
}

/// A contact rapier reported during the last step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Contact {
    pub first: Body,
    pub second: Body,
    /// `true` when the two started touching, `false` when they separated.
    pub started: bool,
}

pub(crate) struct Physics {
    world: PhysicsWorld,
    agents: Vec<RigidBodyHandle>,
    /// Moving obstacles: their body, translation as written and motion.
    moving: Vec<(RigidBodyHandle, Vec2, Trajectory)>,
    events: ChannelEventCollector,
    collisions: Receiver<CollisionEvent>,
    // Kept so the collector's other channels stay open.
    _forces: Receiver<rapier2d_f64::prelude::ContactForceEvent>,
    _tears: Receiver<rapier2d_f64::prelude::SoftBodyTearEvent>,
}

impl Physics {
    /// Agents become dynamic balls (no gravity, friction, rotation, sleep or
    /// damping of rapier's own);
    /// obstacles become fixed colliders in their true shapes, on kinematic
    /// (velocity-based) bodies when they move, so contacts with agents see
    /// their velocity.
    pub(crate) fn new(world: &World) -> Physics {
        let mut pw = PhysicsWorld::new();
        pw.gravity = Vec2::ZERO;
        pw.integration_parameters.dt = world.simulation.dt;
        let mut agents = Vec::with_capacity(world.agents.len());
        for (i, a) in world.agents.iter().enumerate() {
            let body = RigidBodyBuilder::dynamic()
                .translation(Vec2::from(a.start))
                .lock_rotations()
                .can_sleep(false)
                .additional_mass(a.mass)
                // No rapier damping: it scales the velocity inside the step, so the
                // velocity read at step 1 would lag the one that moved the body.
                // The damping force −d·v is applied by the simulation (step 10).
                .build();
            let handle = pw.bodies.insert(body);
            let collider = ColliderBuilder::ball(a.radius)
                .user_data(Body::Agent(i).user_data())
                .density(0.0)
                .friction(0.0)
                .restitution(0.0)
                .active_events(ActiveEvents::COLLISION_EVENTS)
                .build();
            pw.colliders
                .insert_with_parent(collider, handle, &mut pw.bodies);
            agents.push(handle);
        }
        let mut moving = Vec::new();
        for ((j, o), trajectory) in world.obstacles.iter().enumerate().zip(world.trajectories()) {
            let placed = PlacedShape::from_obstacle(o);
            let builder = match trajectory {
                Some(_) => RigidBodyBuilder::kinematic_velocity_based().can_sleep(false),
                None => RigidBodyBuilder::fixed(),
            };
            let body = pw.bodies.insert(builder.pose(placed.pose).build());
            if let Some(tr) = trajectory {
                moving.push((body, placed.pose.translation, tr));
            }
            let collider = ColliderBuilder::new(placed.shape)
                .user_data(Body::Obstacle(j).user_data())
                .friction(0.0)
                .restitution(0.0)
                .build();
            pw.colliders
                .insert_with_parent(collider, body, &mut pw.bodies);
        }
        let (tx, collisions) = channel();
        let (ftx, forces) = channel();
        let (ttx, tears) = channel();
        Physics {
            world: pw,
            agents,
            moving,
            events: ChannelEventCollector::new(tx, ftx, ttx),
            collisions,
            _forces: forces,
            _tears: tears,
        }
    }

    /// Positions and velocities of every agent, in agent order.
    pub(crate) fn read(&self, q: &mut [Vec2], v: &mut [Vec2]) {
        for (i, h) in self.agents.iter().enumerate() {
            let b = &self.world.bodies[*h];
            q[i] = b.translation();
            v[i] = b.linvel();
        }
    }

    /// Places each moving obstacle where its trajectory has it at time `t`
    /// and gives it that instant's velocity for the coming step.
    pub(crate) fn move_obstacles(&mut self, t: f64) {
        for (h, written, tr) in &self.moving {
            let b = &mut self.world.bodies[*h];
            b.set_translation(*written + tr.offset(t), true);
            b.set_linvel(tr.velocity(t), true);
        }
    }

    /// Replaces every agent's force (rapier keeps user forces across steps) and
    /// advances by one tick; returns the contacts that started or stopped.
    pub(crate) fn step(&mut self, forces: &[Vec2], contacts: &mut Vec<Contact>) {
        for (h, f) in self.agents.iter().zip(forces) {
            let b = &mut self.world.bodies[*h];
            b.reset_forces(true);
            b.add_force(*f, true);
        }
        self.world.step_with_events(&(), &self.events);
        contacts.clear();
        while let Ok(ev) = self.collisions.try_recv() {
            let owner = |h: ColliderHandle| self.world.colliders.get(h).map(Body::of);
            let (Some(a), Some(b)) = (owner(ev.collider1()), owner(ev.collider2())) else {
                continue;
            };
            let (first, second) = if a <= b { (a, b) } else { (b, a) };
            contacts.push(Contact {
                first,
                second,
                started: ev.started(),
            });
        }
        contacts.sort_by_key(|c| (c.first, c.second, c.started));
    }

    /// The force rapier will apply to an agent in the next step.
    #[cfg(test)]
    pub(crate) fn applied_force(&self, agent: usize) -> Vec2 {
        self.world.bodies[self.agents[agent]].user_force()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn world(extra: &str) -> World {
        let text = format!(
            r#"
name = "one"
[simulation]
dt = 0.01
duration = 1.0
[formation]
points = [[0.0, 0.0]]
[[agents]]
start = [0.0, 0.0]
{extra}
"#
        );
        World::parse(&text, "test.toml").unwrap()
    }

    #[test]
    fn forces_do_not_accumulate_across_steps() {
        // Regression: rapier keeps user forces; a constant 1 N must give a = 1 m/s², not k m/s².
        let w = world("mass = 2.0");
        let mut p = Physics::new(&w);
        let mut contacts = Vec::new();
        for _ in 0..100 {
            p.step(&[Vec2::new(2.0, 0.0)], &mut contacts);
            assert_eq!(p.applied_force(0), Vec2::new(2.0, 0.0));
        }
        let (mut q, mut v) = ([Vec2::ZERO], [Vec2::ZERO]);
        p.read(&mut q, &mut v);
        assert!(
            (v[0].x - 1.0).abs() < 1e-9,
            "v = {} after 1 s of 1 m/s²",
            v[0].x
        );
        // rapier substeps each tick (symplectic Euler on dt/4): x = ½at²(1 + 1/(4N)).
        assert!(
            (q[0].x - 0.5 * (1.0 + 1.0 / 400.0)).abs() < 1e-9,
            "x = {}",
            q[0].x
        );
    }

    #[test]
    fn rapier_adds_no_damping_of_its_own() {
        // The damping force is the simulation's (step 10): with no force, a body keeps its speed.
        let w = world("mass = 2.0\ndamping = 4.0");
        let mut p = Physics::new(&w);
        let mut contacts = Vec::new();
        p.step(&[Vec2::new(2.0, 0.0)], &mut contacts);
        for _ in 0..100 {
            p.step(&[Vec2::ZERO], &mut contacts);
        }
        let (mut q, mut v) = ([Vec2::ZERO], [Vec2::ZERO]);
        p.read(&mut q, &mut v);
        assert!((v[0].x - 0.01).abs() < 1e-15, "v = {}", v[0].x);
    }

    #[test]
    fn moving_obstacles_are_kinematic_and_push_agents_physically() {
        // A wall-like box sweeping at 2 m/s into a resting agent, no control force.
        let w = world(
            "[[obstacles]]\nshape = \"rectangle\"\nat = [-3.0, 0.0]\nsize = [1.0, 4.0]\nvelocity = [2.0, 0.0]\n[checks]\nmin_clearance = 0.0",
        );
        let mut p = Physics::new(&w);
        let mut contacts = Vec::new();
        let (mut q, mut v) = ([Vec2::ZERO], [Vec2::ZERO]);
        for k in 0..200 {
            p.move_obstacles(k as f64 * 0.01);
            p.step(&[Vec2::ZERO], &mut contacts);
        }
        p.read(&mut q, &mut v);
        // After 2 s the box's front face is at −2.5 + 4 = 1.5: the agent was pushed
        // ahead of it at about the box's speed, not tunnelled through.
        assert!(q[0].x > 1.5 + 0.5 - 0.05, "x = {}", q[0].x);
        assert!((v[0].x - 2.0).abs() < 0.1, "v = {}", v[0].x);
        let box_at = p.world.bodies[p.moving[0].0].translation();
        assert!((box_at - Vec2::new(1.0, 0.0)).length() < 1e-9, "{box_at:?}");
    }

    #[test]
    fn contacts_with_obstacles_are_reported() {
        let w = world("[[obstacles]]\nshape = \"circle\"\nat = [3.0, 0.0]\nradius = 1.0\n[checks]\nmin_clearance = 0.0");
        let mut p = Physics::new(&w);
        let mut contacts = Vec::new();
        let mut seen = Vec::new();
        for _ in 0..100 {
            p.step(&[Vec2::new(10.0, 0.0)], &mut contacts);
            seen.extend(contacts.iter().copied());
        }
        assert!(seen
            .iter()
            .any(|c| c.started && c.first == Body::Agent(0) && c.second == Body::Obstacle(0)));
    }
}
