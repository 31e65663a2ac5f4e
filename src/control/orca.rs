//! The `orca` kind: ORCA (van den Berg, Guy, Lin, Manocha, "Reciprocal n-body
//! collision avoidance", ISRR 2011) picks each live agent's reference velocity
//! `v_r`, and the paper's NFTSM inner loop (surface (5), law (6), adaptive
//! law (7), with `[controller]`'s gains) tracks it.
//!
//! Per tick and live agent `i`: the preferred velocity `V(t) + gain·(P_i − q_i)`
//! (at most `max_speed`), then `dodgy_2d`'s `Agent::compute_avoiding_velocity`
//! with the other agents near `i` (a BVH over the agents' discs, rebuilt each
//! tick) and the static obstacles near it (a BVH built once) as closed
//! polygons; moving obstacles are non-reciprocal discs. dodgy_2d is f32: every
//! position is taken relative to agent `i` before the cast, so precision is
//! f32's at the distances involved, not at the world's coordinates.

use std::borrow::Cow;

use dodgy_2d::{Agent as OrcaAgent, AvoidanceOptions, Obstacle as OrcaObstacle, Vec2 as V32};
use rapier2d_f64::parry::bounding_volume::Aabb;
use rapier2d_f64::parry::partitioning::{Bvh, BvhBuildStrategy};

use super::controller::NSB_LOGGED;
use super::inner_loop::{AgentState, InnerLoop, Tracked};
use super::seam::{ControlInput, ControlOutput, FormationController};
use crate::geometry::{Obstacle, Trajectory};
use crate::math::{clamp_length, each_agent_pair, Vec2};
use crate::world::{OrcaParams, World};

/// A circle becomes the regular polygon of this many sides around it.
pub(crate) const CIRCLE_SIDES: usize = 16;
/// m: a point obstacle becomes the polygon around a circle of this radius.
pub(crate) const POINT_RADIUS: f64 = 0.01;
/// m: a polyline's segment becomes a rectangle this far either side of it
/// (and past its ends, so consecutive segments overlap at their joint).
pub(crate) const WALL_HALF_WIDTH: f64 = 0.005;

/// What `orca` logs beyond the NSB law's values: the preferred velocity.
const PREFERRED: [&str; 2] = ["v_pref.x", "v_pref.y"];

/// What `orca` logs: the NSB law's values (its inner loop), then [`PREFERRED`].
pub(crate) fn logged_names() -> Vec<&'static str> {
    NSB_LOGGED.iter().chain(&PREFERRED).copied().collect()
}

/// A moving obstacle as ORCA sees it: its shape's bounding disc, carried along its trajectory.
#[derive(Debug, Clone)]
struct MovingDisc {
    centre: Vec2,
    radius: f64,
    trajectory: Trajectory,
}

/// One disc of the tick's neighbour search: an agent or a moving obstacle.
#[derive(Debug, Clone, Copy)]
struct Body {
    at: Vec2,
    velocity: Vec2,
    /// ORCA's radius: with the margins in.
    radius: f64,
    /// A live agent (reciprocal, counted against `max_neighbours`).
    live_agent: bool,
}

/// What one agent's ORCA call needs that every agent shares this tick.
struct Scene<'a> {
    p: &'a OrcaParams,
    bodies: &'a [Body],
    body_bvh: &'a Bvh,
    polygons: &'a [Vec<Vec2>],
    polygon_bvh: &'a Bvh,
    /// m: what lies farther is not perceived (`network.sensing_range`).
    sensing: f64,
    dt: f64,
}

/// Per agent: the inner loop's state and its force bound.
#[derive(Debug, Clone)]
struct Slot {
    state: AgentState,
    max_force: f64,
}

pub(crate) struct Orca {
    p: OrcaParams,
    inner: InnerLoop,
    slots: Vec<Slot>,
    /// The NSB law's logged names, then [`PREFERRED`].
    logged_names: Vec<&'static str>,
    polygons: Vec<Vec<Vec2>>,
    polygon_bvh: Bvh,
    moving: Vec<MovingDisc>,
    sensing: f64,
    /// This tick's commands and preferred velocities.
    commands: Vec<(Tracked, Vec2)>,
}

impl Orca {
    pub(crate) fn new(world: &World, q0: &[Vec2], v0: &[Vec2]) -> Orca {
        let mut polygons = Vec::new();
        let mut moving = Vec::new();
        for (o, t) in world.obstacles.iter().zip(world.trajectories()) {
            match t {
                None => polygons.extend(polygons_of(o)),
                Some(trajectory) => {
                    let (centre, radius) = bounding_disc(o);
                    moving.push(MovingDisc {
                        centre,
                        radius,
                        trajectory,
                    });
                }
            }
        }
        let boxes: Vec<Aabb> = polygons.iter().map(|p| aabb_of(p)).collect();
        Orca {
            p: world.controller.orca.clone(),
            inner: InnerLoop::of(world, true),
            slots: AgentState::initial(world, q0, v0)
                .into_iter()
                .zip(&world.agents)
                .map(|(state, a)| Slot {
                    state,
                    max_force: a.max_force,
                })
                .collect(),
            logged_names: logged_names(),
            polygon_bvh: Bvh::from_leaves(BvhBuildStrategy::Binned, &boxes),
            polygons,
            moving,
            sensing: world.network.sensing_range,
            commands: vec![(Tracked::default(), Vec2::ZERO); world.agents.len()],
        }
    }

    /// The agents and the moving obstacles at this tick, as discs.
    fn bodies(&self, input: &ControlInput) -> Vec<Body> {
        let half = 0.5 * self.p.agent_margin;
        let agents = (0..input.q.len()).map(|j| Body {
            at: input.q[j],
            velocity: input.v[j],
            radius: input.radius[j] + half,
            live_agent: input.seen.live[j],
        });
        // An agent keeps its own half of the agent margin: the disc brings the rest
        // of the obstacle margin, so the two add to radius + obstacle_margin.
        let discs = self.moving.iter().map(|m| Body {
            at: m.centre + m.trajectory.offset(input.t),
            velocity: m.trajectory.velocity(input.t),
            radius: (m.radius + self.p.obstacle_margin - half).max(0.0),
            live_agent: false,
        });
        agents.chain(discs).collect()
    }
}

impl FormationController for Orca {
    fn name(&self) -> &str {
        "orca"
    }

    fn logged_names(&self) -> &[&'static str] {
        &self.logged_names
    }

    fn compute(&mut self, input: &ControlInput, out: &mut [ControlOutput], logged: &mut [f64]) {
        let bodies = self.bodies(input);
        let boxes: Vec<Aabb> = bodies
            .iter()
            .map(|b| Aabb::new(b.at - Vec2::splat(b.radius), b.at + Vec2::splat(b.radius)))
            .collect();
        let body_bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, &boxes);
        let scene = Scene {
            p: &self.p,
            bodies: &bodies,
            body_bvh: &body_bvh,
            polygons: &self.polygons,
            polygon_bvh: &self.polygon_bvh,
            sensing: self.sensing,
            dt: input.dt,
        };
        let (inner, f) = (&self.inner, &input.formation);
        let mut commands = std::mem::take(&mut self.commands);
        each_agent_pair(&mut commands, &mut self.slots, |i, c, slot| {
            let (q, v) = (input.q[i], input.v[i]);
            *c = if input.seen.live[i] {
                let pref =
                    preferred_velocity(f.desired[i], f.velocity, q, self.p.gain, self.p.max_speed);
                let vr = scene.avoiding_velocity(i, pref);
                // Step 1, then the NSB law's steps 5-9 on ORCA's velocity.
                let q_tilde = q - slot.state.q_r;
                let beta = inner.surface.beta2(q_tilde);
                let mut cmd = inner.track(&mut slot.state, slot.max_force, (q_tilde, beta), v, vr);
                cmd.avoiding = (vr - pref).length() > AVOIDING_TOLERANCE;
                (cmd, pref)
            } else {
                (slot.failed(q, v), Vec2::ZERO)
            };
        });
        let chunks = logged.chunks_exact_mut(self.logged_names.len());
        for (((c, pref), o), values) in commands.iter().zip(out.iter_mut()).zip(chunks) {
            *o = ControlOutput {
                force: c.force,
                avoiding: c.avoiding,
                saturated: c.saturated,
            };
            values[..NSB_LOGGED.len()].copy_from_slice(&c.logged());
            values[NSB_LOGGED.len()..].copy_from_slice(&[pref.x, pref.y]);
        }
        self.commands = commands;
    }

    /// Step 10's reference update, as the NSB law's: `q_r,i ← q_r,i + dt·vr_i`.
    fn after_step(&mut self) {
        let dt = self.inner.dt;
        for s in &mut self.slots {
            s.state.q_r += dt * s.state.vr_prev;
        }
    }
}

/// m/s: ORCA "acted" on an agent when it moved the preferred velocity by more
/// than this (f32's rounding of a few m/s is ~1e-6).
const AVOIDING_TOLERANCE: f64 = 1e-4;

impl Slot {
    /// A failed agent: no force, its reference follows it (as the NSB law's).
    fn failed(&mut self, q: Vec2, v: Vec2) -> Tracked {
        self.state.q_r = q;
        self.state.vr_prev = v;
        Tracked {
            q_r: q,
            v_r: v,
            theta: self.state.theta,
            ..Tracked::default()
        }
    }
}

/// The velocity ORCA would keep without anyone around: toward `P_i` with the
/// formation's own velocity `V` as feed-forward, at most `max_speed`.
pub(crate) fn preferred_velocity(
    p: Vec2,
    formation_velocity: Vec2,
    q: Vec2,
    gain: f64,
    max_speed: f64,
) -> Vec2 {
    clamp_length(formation_velocity + gain * (p - q), max_speed)
}

impl Scene<'_> {
    /// ORCA's velocity for agent `i` preferring `pref`.
    fn avoiding_velocity(&self, i: usize, pref: Vec2) -> Vec2 {
        let me = &self.bodies[i];
        let agent = OrcaAgent {
            position: V32::ZERO,
            velocity: to32(me.velocity),
            radius: me.radius as f32,
            avoidance_responsibility: 1.0,
        };
        let neighbours = self.orca_neighbours(i, &agent);
        let obstacle_margin = me.radius - 0.5 * self.p.agent_margin + self.p.obstacle_margin;
        let obstacles: Vec<Cow<OrcaObstacle>> = self
            .obstacles_near(me.at, obstacle_margin)
            .into_iter()
            .map(|k| {
                let vertices = self.polygons[k].iter().map(|&x| local(x, me.at)).collect();
                Cow::Owned(OrcaObstacle::Closed { vertices })
            })
            .collect();
        let options = AvoidanceOptions {
            obstacle_margin: obstacle_margin as f32,
            time_horizon: self.p.time_horizon as f32,
            obstacle_time_horizon: self.p.obstacle_time_horizon as f32,
        };
        let v = agent.compute_avoiding_velocity(
            &neighbours,
            &obstacles,
            to32(pref),
            self.p.max_speed as f32,
            self.dt as f32,
            &options,
        );
        Vec2::new(v.x as f64, v.y as f64)
    }

    /// Agent `i`'s neighbours as dodgy_2d agents, about `agent` (`i` at the origin).
    fn orca_neighbours(&self, i: usize, agent: &OrcaAgent) -> Vec<Cow<'static, OrcaAgent>> {
        let at = self.bodies[i].at;
        let neighbour = |j: usize| {
            let b = &self.bodies[j];
            let mut n = OrcaAgent {
                position: local(b.at, at),
                velocity: to32(b.velocity),
                radius: b.radius as f32,
                // A failed agent or a moving obstacle does not give way.
                avoidance_responsibility: if b.live_agent { 1.0 } else { 0.0 },
            };
            keep_deterministic(agent, &mut n, self.dt as f32);
            Cow::Owned(n)
        };
        self.neighbours(i).into_iter().map(neighbour).collect()
    }

    /// The bodies whose surface is within `neighbour_distance` (and sensing
    /// range) of agent `i`'s: the nearest `max_neighbours` live agents, every
    /// failed agent and moving obstacle; by distance, then index.
    fn neighbours(&self, i: usize) -> Vec<usize> {
        let me = &self.bodies[i];
        let reach = self.p.neighbour_distance.min(self.sensing);
        let query = Aabb::new(
            me.at - Vec2::splat(me.radius + reach),
            me.at + Vec2::splat(me.radius + reach),
        );
        let mut near: Vec<(f64, usize)> = self
            .body_bvh
            .intersect_aabb(&query)
            .map(|j| j as usize)
            .filter(|&j| j != i)
            .map(|j| {
                let b = &self.bodies[j];
                ((b.at - me.at).length() - b.radius - me.radius, j)
            })
            .filter(|&(d, _)| d < reach)
            .collect();
        near.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut live = 0;
        near.retain(|&(_, j)| {
            let keep = !self.bodies[j].live_agent || live < self.p.max_neighbours;
            live += usize::from(self.bodies[j].live_agent);
            keep
        });
        near.into_iter().map(|(_, j)| j).collect()
    }

    /// The static polygons whose boxes lie within ORCA's obstacle range of `at`:
    /// what `max_speed` covers in `obstacle_time_horizon`, plus the margin.
    fn obstacles_near(&self, at: Vec2, margin: f64) -> Vec<usize> {
        let range = (self.p.obstacle_time_horizon * self.p.max_speed).min(self.sensing) + margin;
        let query = Aabb::new(at - Vec2::splat(range), at + Vec2::splat(range));
        self.polygon_bvh
            .intersect_aabb(&query)
            .map(|k| k as usize)
            .collect()
    }
}

/// `x` relative to `origin`, in f32: the cast after the subtraction keeps f32's
/// precision at the distance between them, not at the world's coordinates.
fn local(x: Vec2, origin: Vec2) -> V32 {
    to32(x - origin)
}

fn to32(v: Vec2) -> V32 {
    V32::new(v.x as f32, v.y as f32)
}

/// dodgy_2d picks a random direction (`rand::random`) when two overlapping
/// discs' relative velocity is exactly that which would bring their centres
/// together in one step; a run must not depend on it, so such a neighbour's
/// velocity is moved by a hair (deterministically) off that value.
fn keep_deterministic(me: &OrcaAgent, n: &mut OrcaAgent, dt: f32) {
    let sum = me.radius + n.radius;
    let overlapping = n.position.length_squared() <= sum * sum;
    if overlapping && me.velocity - n.velocity == n.position / dt {
        n.velocity.x += 1e-3;
    }
}

/// The closed, counter-clockwise polygons (dodgy_2d's `Obstacle::Closed`
/// keeps agents out of a counter-clockwise loop) that stand for a static obstacle.
pub(crate) fn polygons_of(o: &Obstacle) -> Vec<Vec<Vec2>> {
    let v = |p: &[f64; 2]| Vec2::new(p[0], p[1]);
    match o {
        Obstacle::Point { at } => vec![around_circle(v(at), POINT_RADIUS)],
        Obstacle::Circle { at, radius } => vec![around_circle(v(at), *radius)],
        Obstacle::Rectangle { at, size, angle } => {
            let (s, c) = angle.sin_cos();
            let (hw, hh) = (0.5 * size[0], 0.5 * size[1]);
            let corners = [(-hw, -hh), (hw, -hh), (hw, hh), (-hw, hh)];
            let turned = corners.map(|(x, y)| v(at) + Vec2::new(c * x - s * y, s * x + c * y));
            vec![turned.to_vec()]
        }
        Obstacle::Polygon { points } => {
            let mut ps: Vec<Vec2> = points.iter().map(v).collect();
            if signed_area(&ps) < 0.0 {
                ps.reverse();
            }
            vec![ps]
        }
        Obstacle::Polyline { points } => points
            .windows(2)
            .map(|s| thin_wall(v(&s[0]), v(&s[1])))
            .collect(),
    }
}

/// The regular `CIRCLE_SIDES`-gon whose edges touch the circle from outside.
fn around_circle(centre: Vec2, radius: f64) -> Vec<Vec2> {
    let n = CIRCLE_SIDES as f64;
    let r = radius / (std::f64::consts::PI / n).cos();
    (0..CIRCLE_SIDES)
        .map(|k| {
            let a = 2.0 * std::f64::consts::PI * k as f64 / n;
            centre + r * Vec2::new(a.cos(), a.sin())
        })
        .collect()
}

/// Segment `a`–`b` as a rectangle `WALL_HALF_WIDTH` either side and past each end.
fn thin_wall(a: Vec2, b: Vec2) -> Vec<Vec2> {
    let d = (b - a).normalize() * WALL_HALF_WIDTH;
    let n = Vec2::new(-d.y, d.x);
    let (a, b) = (a - d, b + d);
    vec![a - n, b - n, b + n, a + n]
}

fn signed_area(ps: &[Vec2]) -> f64 {
    let n = ps.len();
    (0..n).map(|k| ps[k].perp_dot(ps[(k + 1) % n])).sum::<f64>() / 2.0
}

/// A moving obstacle's disc: its reference point as written and the farthest
/// point of its shape from there.
fn bounding_disc(o: &Obstacle) -> (Vec2, f64) {
    let v = |p: &[f64; 2]| Vec2::new(p[0], p[1]);
    let farthest =
        |c: Vec2, ps: &[[f64; 2]]| ps.iter().map(|p| (v(p) - c).length()).fold(0.0, f64::max);
    match o {
        Obstacle::Point { at } => (v(at), 0.0),
        Obstacle::Circle { at, radius } => (v(at), *radius),
        Obstacle::Rectangle { at, size, .. } => (v(at), 0.5 * Vec2::new(size[0], size[1]).length()),
        Obstacle::Polygon { points } | Obstacle::Polyline { points } => {
            let c = points.iter().map(v).sum::<Vec2>() / points.len() as f64;
            (c, farthest(c, points))
        }
    }
}

fn aabb_of(ps: &[Vec2]) -> Aabb {
    let lo = ps.iter().fold(Vec2::splat(f64::INFINITY), |m, p| m.min(*p));
    let hi = ps
        .iter()
        .fold(Vec2::splat(f64::NEG_INFINITY), |m, p| m.max(*p));
    Aabb::new(lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_preferred_velocity_heads_for_the_point_with_the_formations_velocity() {
        let (p, v) = (Vec2::new(3.0, 4.0), Vec2::new(0.5, 0.0));
        // V + gain·(P − q) = (0.5, 0) + 0.2·(3, 4).
        let near = preferred_velocity(p, v, Vec2::ZERO, 0.2, 5.0);
        assert!((near - Vec2::new(1.1, 0.8)).length() < 1e-12, "{near:?}");
        // On the point it is the formation's velocity alone.
        assert_eq!(preferred_velocity(p, v, p, 0.2, 5.0), v);
        // Far off, at most max_speed, along the sum.
        let far = preferred_velocity(p, v, Vec2::new(-300.0, -400.0), 1.0, 2.0);
        assert!((far.length() - 2.0).abs() < 1e-12);
        assert!(far.angle_to(Vec2::new(303.5, 404.0)).abs() < 1e-12);
    }

    /// The distance from `c` to the nearest edge line of `ps`, and whether
    /// `ps` turns counter-clockwise.
    fn inradius_ccw(ps: &[Vec2], c: Vec2) -> (f64, bool) {
        let n = ps.len();
        let d = (0..n)
            .map(|k| {
                let (a, b) = (ps[k], ps[(k + 1) % n]);
                (b - a).normalize().perp_dot(c - a)
            })
            .fold(f64::INFINITY, f64::min);
        (d, signed_area(ps) > 0.0)
    }

    #[test]
    fn every_shape_becomes_counter_clockwise_polygons_containing_it() {
        let circle = polygons_of(&Obstacle::Circle {
            at: [1.0, 2.0],
            radius: 3.0,
        });
        assert_eq!(circle[0].len(), CIRCLE_SIDES);
        let (r, ccw) = inradius_ccw(&circle[0], Vec2::new(1.0, 2.0));
        assert!(
            ccw && (r - 3.0).abs() < 1e-12,
            "edges touch the circle: {r}"
        );
        let point = polygons_of(&Obstacle::Point { at: [0.0, 0.0] });
        assert!((inradius_ccw(&point[0], Vec2::ZERO).0 - POINT_RADIUS).abs() < 1e-12);
        // A clockwise polygon is turned round.
        let cw = polygons_of(&Obstacle::Polygon {
            points: vec![[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]],
        });
        assert!(inradius_ccw(&cw[0], Vec2::splat(0.5)).1);
        let rect = polygons_of(&Obstacle::Rectangle {
            at: [0.0, 0.0],
            size: [4.0, 2.0],
            angle: 0.5,
        });
        let (r, ccw) = inradius_ccw(&rect[0], Vec2::ZERO);
        assert!(ccw && (r - 1.0).abs() < 1e-12, "{r}");
        // A polyline: one thin rectangle per segment, overlapping at the joint.
        let wall = polygons_of(&Obstacle::Polyline {
            points: vec![[0.0, 0.0], [2.0, 0.0], [2.0, 3.0]],
        });
        assert_eq!(wall.len(), 2);
        for (w, mid) in wall.iter().zip([Vec2::new(1.0, 0.0), Vec2::new(2.0, 1.5)]) {
            let (r, ccw) = inradius_ccw(w, mid);
            assert!(ccw && (r - WALL_HALF_WIDTH).abs() < 1e-12, "{r}");
        }
        assert_eq!(aabb_of(&wall[0]).maxs.x, 2.0 + WALL_HALF_WIDTH);
    }

    #[test]
    fn a_head_on_pair_turns_aside_and_a_failed_one_is_not_relied_on() {
        // Two agents 4 m apart closing at 1 m/s each: ORCA turns the preferred
        // head-on velocity aside, each taking half the turn; against a neighbour
        // that does not give way (responsibility 0) the agent takes all of it.
        let me = OrcaAgent {
            position: V32::ZERO,
            velocity: V32::new(1.0, 0.0),
            radius: 0.6,
            avoidance_responsibility: 1.0,
        };
        let other = |responsibility| OrcaAgent {
            position: V32::new(4.0, 0.0),
            velocity: V32::new(-1.0, 0.0),
            radius: 0.6,
            avoidance_responsibility: responsibility,
        };
        let options = AvoidanceOptions {
            obstacle_margin: 0.0,
            time_horizon: 4.0,
            obstacle_time_horizon: 1.0,
        };
        let turn = |n: OrcaAgent| {
            me.compute_avoiding_velocity(
                &[Cow::Owned(n)],
                &[],
                V32::new(1.0, 0.0),
                2.0,
                0.005,
                &options,
            )
        };
        let (shared, alone) = (turn(other(1.0)), turn(other(0.0)));
        assert!(shared.y.abs() > 0.05, "{shared:?}");
        assert!(
            alone.y.abs() > 1.5 * shared.y.abs(),
            "{alone:?} vs {shared:?}"
        );
    }

    #[test]
    fn the_random_branch_of_dodgy_is_never_taken() {
        let me = OrcaAgent {
            position: V32::ZERO,
            velocity: V32::new(1.0, 0.0),
            radius: 0.5,
            avoidance_responsibility: 1.0,
        };
        // Overlapping, with relative velocity exactly position / dt.
        let mut n = OrcaAgent {
            position: V32::new(0.005, 0.0),
            velocity: V32::new(0.0, 0.0),
            radius: 0.5,
            avoidance_responsibility: 1.0,
        };
        keep_deterministic(&me, &mut n, 0.005);
        assert_ne!(me.velocity - n.velocity, n.position / 0.005);
        let far = OrcaAgent {
            position: V32::new(5.0, 0.0),
            ..n.clone()
        };
        let mut untouched = far.clone();
        keep_deterministic(&me, &mut untouched, 0.005);
        assert_eq!(untouched, far);
    }
}
