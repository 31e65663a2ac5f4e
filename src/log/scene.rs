//! The `/scene` channel: the run as a Foxglove 3D scene in frame `world`.
//!
//! Fixed obstacles and their `safe_distance` / `activation_distance` rings are
//! sent in the first update and never expire; moving ones are sent in every
//! update where they are then; agents, their trails and the desired
//! formation points are replaced under stable ids on every update.

use foxglove::messages::{
    line_primitive, Color, CylinderPrimitive, LinePrimitive, Point3, Pose, Quaternion, SceneEntity,
    SceneUpdate, SpherePrimitive, TextPrimitive, Timestamp, TriangleListPrimitive, Vector3,
};

use super::TickRecord;
use crate::geometry::{offset_ring, segment_rings, PlacedShape};
use crate::math::Vec2;
use crate::world::{Obstacle, Trajectory, World};

pub(crate) const FRAME: &str = "world";
/// A trail point is kept every this many simulated seconds.
const TRAIL_SPACING: f64 = 0.25;
/// Trail points per finished (static) trail segment entity.
const TRAIL_SEGMENT: usize = 40;

/// Agent colours by what the agent is doing.
pub(crate) const MOTION_COLOR: Color = Color {
    r: 0.12,
    g: 0.47,
    b: 0.71,
    a: 1.0,
};
pub(crate) const AVOIDING_COLOR: Color = Color {
    r: 1.0,
    g: 0.5,
    b: 0.05,
    a: 1.0,
};
pub(crate) const SATURATED_COLOR: Color = Color {
    r: 0.84,
    g: 0.15,
    b: 0.16,
    a: 1.0,
};
/// A failed agent (`fail_at`): grey.
pub(crate) const FAILED_COLOR: Color = Color {
    r: 0.55,
    g: 0.55,
    b: 0.55,
    a: 1.0,
};
const OBSTACLE_COLOR: Color = Color {
    r: 0.35,
    g: 0.35,
    b: 0.35,
    a: 1.0,
};
const SAFE_COLOR: Color = Color {
    r: 0.84,
    g: 0.15,
    b: 0.16,
    a: 0.9,
};
const ACTIVATION_COLOR: Color = Color {
    r: 1.0,
    g: 0.5,
    b: 0.05,
    a: 0.6,
};
const GHOST_COLOR: Color = Color {
    r: 0.17,
    g: 0.63,
    b: 0.17,
    a: 0.45,
};
const TRAIL_COLOR: Color = Color {
    r: 0.12,
    g: 0.47,
    b: 0.71,
    a: 0.6,
};

pub(crate) fn agent_id(i: usize) -> String {
    format!("agent/{i}")
}
pub(crate) fn obstacle_id(j: usize) -> String {
    format!("obstacle/{j}")
}
pub(crate) fn ghost_id(i: usize) -> String {
    format!("formation/{i}")
}
fn trail_id(i: usize, segment: usize) -> String {
    format!("agent/{i}/trail/{segment}")
}

fn stamp(t: f64) -> Timestamp {
    super::timestamp(t)
}

fn point(p: Vec2, z: f64) -> Point3 {
    Point3 { x: p.x, y: p.y, z }
}

fn pose(p: Vec2, z: f64, angle: f64) -> Pose {
    let h = angle / 2.0;
    Pose {
        position: Some(Vector3 { x: p.x, y: p.y, z }),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: libm::sin(h),
            w: libm::cos(h),
        }),
    }
}

fn entity(id: String, t: f64) -> SceneEntity {
    SceneEntity {
        timestamp: Some(stamp(t)),
        frame_id: FRAME.to_string(),
        id,
        ..SceneEntity::default()
    }
}

fn line(
    kind: line_primitive::Type,
    points: Vec<Point3>,
    color: Color,
    thickness: f64,
) -> LinePrimitive {
    LinePrimitive {
        r#type: kind as i32,
        pose: Some(pose(Vec2::ZERO, 0.0, 0.0)),
        thickness,
        scale_invariant: true,
        points,
        color: Some(color),
        ..LinePrimitive::default()
    }
}

fn text(at: Vec2, label: String) -> TextPrimitive {
    TextPrimitive {
        pose: Some(pose(at, 0.5, 0.0)),
        billboard: true,
        font_size: 14.0,
        scale_invariant: true,
        color: Some(Color {
            r: 0.1,
            g: 0.1,
            b: 0.1,
            a: 1.0,
        }),
        text: label,
    }
}

fn obstacle_entity(j: usize, o: &Obstacle, safe: f64, activation: f64, t: f64) -> SceneEntity {
    let s = PlacedShape::from_obstacle(o);
    let mut e = entity(obstacle_id(j), t);
    let centre = s.pose.translation;
    match o {
        Obstacle::Point { .. } => e.spheres.push(SpherePrimitive {
            pose: Some(pose(centre, 0.0, 0.0)),
            size: Some(Vector3 {
                x: 0.6,
                y: 0.6,
                z: 0.6,
            }),
            color: Some(OBSTACLE_COLOR),
        }),
        Obstacle::Circle { radius, .. } => e.cylinders.push(CylinderPrimitive {
            pose: Some(pose(centre, 0.0, 0.0)),
            size: Some(Vector3 {
                x: 2.0 * radius,
                y: 2.0 * radius,
                z: 0.2,
            }),
            bottom_scale: 1.0,
            top_scale: 1.0,
            color: Some(OBSTACLE_COLOR),
        }),
        Obstacle::Rectangle { .. } | Obstacle::Polygon { .. } => {
            let outline = offset_ring(&s, 0.0);
            let mut tri = TriangleListPrimitive {
                pose: Some(pose(Vec2::ZERO, 0.0, 0.0)),
                color: Some(OBSTACLE_COLOR),
                ..TriangleListPrimitive::default()
            };
            for w in 1..outline.len() - 1 {
                tri.points.extend([
                    point(outline[0], 0.0),
                    point(outline[w], 0.0),
                    point(outline[w + 1], 0.0),
                ]);
            }
            e.triangles.push(tri);
        }
        Obstacle::Polyline { points } => {
            let pts = points.iter().map(|p| point(Vec2::from(*p), 0.0)).collect();
            e.lines.push(line(
                line_primitive::Type::LineStrip,
                pts,
                OBSTACLE_COLOR,
                4.0,
            ));
        }
    }
    for (distance, color) in [(safe, SAFE_COLOR), (activation, ACTIVATION_COLOR)] {
        let rings = match o {
            Obstacle::Polyline { points } => segment_rings(points, distance),
            _ => vec![offset_ring(&s, distance)],
        };
        for ring in rings {
            let pts = ring.into_iter().map(|p| point(p, 0.05)).collect();
            e.lines
                .push(line(line_primitive::Type::LineLoop, pts, color, 1.5));
        }
    }
    e.texts.push(text(centre, format!("obstacle {j}")));
    e
}

/// Builds `/scene` updates for one run.
pub(crate) struct SceneBuilder {
    statics: Vec<SceneEntity>,
    /// Moving obstacles: index, shape as written, motion.
    moving: Vec<(usize, Obstacle, Trajectory)>,
    /// `safe_distance`, `activation_distance`: the rings drawn round obstacles.
    rings: (f64, f64),
    radii: Vec<f64>,
    /// Trail points of the current (unfinished) segment, per agent.
    trails: Vec<Vec<Point3>>,
    /// Finished segments not yet sent.
    finished: Vec<SceneEntity>,
    segments: Vec<usize>,
    trail_clock: TrailClock,
}

/// When the trails take their next point: every `TRAIL_SPACING` s of
/// simulated time. A value type, so whoever needs to know which ticks the
/// scene reads (the background log) can run a copy.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct TrailClock {
    next: f64,
}

impl TrailClock {
    /// Whether the tick at `t` takes a trail point (and if so, schedules the next).
    pub(crate) fn due(&mut self, t: f64) -> bool {
        if t + 1e-9 < self.next {
            return false;
        }
        self.next = t + TRAIL_SPACING;
        true
    }
}

impl SceneBuilder {
    pub(crate) fn new(world: &World) -> SceneBuilder {
        let a = &world.missions.avoidance;
        let n = world.agents.len();
        let trajectories = world.trajectories();
        let mut moving = Vec::new();
        let mut statics = Vec::new();
        for ((j, o), tr) in world.obstacles.iter().enumerate().zip(trajectories) {
            match tr {
                Some(tr) => moving.push((j, o.clone(), tr)),
                None => statics.push(obstacle_entity(
                    j,
                    o,
                    a.safe_distance,
                    a.activation_distance,
                    0.0,
                )),
            }
        }
        SceneBuilder {
            statics,
            moving,
            rings: (a.safe_distance, a.activation_distance),
            radii: world.agents.iter().map(|a| a.radius).collect(),
            trails: vec![Vec::new(); n],
            finished: Vec::new(),
            segments: vec![0; n],
            trail_clock: TrailClock::default(),
        }
    }

    /// Called every tick: extends the trails at their spacing.
    pub(crate) fn observe(&mut self, tick: &impl TickRecord) {
        let t = tick.t();
        if !self.trail_clock.due(t) {
            return;
        }
        for i in 0..tick.agent_count() {
            let a = tick.agent(i);
            let trail = &mut self.trails[i];
            trail.push(point(Vec2::from(a.q), 0.02));
            if trail.len() > TRAIL_SEGMENT {
                let mut e = entity(trail_id(i, self.segments[i]), t);
                e.lines.push(line(
                    line_primitive::Type::LineStrip,
                    trail.clone(),
                    TRAIL_COLOR,
                    2.0,
                ));
                self.finished.push(e);
                self.segments[i] += 1;
                // The next segment starts where this one ended, so the strip stays connected.
                let last = *trail.last().expect("non-empty");
                trail.clear();
                trail.push(last);
            }
        }
    }

    /// One scene update: the statics the first time, then every moving entity.
    pub(crate) fn update(&mut self, tick: &impl TickRecord) -> SceneUpdate {
        let t = tick.t();
        let mut entities = std::mem::take(&mut self.statics);
        entities.append(&mut self.finished);
        let (safe, activation) = self.rings;
        for (j, o, tr) in &self.moving {
            let d = tr.offset(t);
            let here = o.translated([d.x, d.y]);
            entities.push(obstacle_entity(*j, &here, safe, activation, t));
        }
        for i in 0..tick.agent_count() {
            let a = tick.agent(i);
            let (q, desired) = (Vec2::from(a.q), Vec2::from(a.desired));
            let color = if a.failed {
                FAILED_COLOR
            } else if a.saturated {
                SATURATED_COLOR
            } else if a.avoiding {
                AVOIDING_COLOR
            } else {
                MOTION_COLOR
            };
            let r = self.radii[i];
            let mut e = entity(agent_id(i), t);
            e.cylinders.push(CylinderPrimitive {
                pose: Some(pose(q, 0.1, 0.0)),
                size: Some(Vector3 {
                    x: 2.0 * r,
                    y: 2.0 * r,
                    z: 0.2,
                }),
                bottom_scale: 1.0,
                top_scale: 1.0,
                color: Some(color),
            });
            e.texts
                .push(text(q + Vec2::new(0.0, r + 0.8), format!("agent {i}")));
            entities.push(e);
            let mut trail = entity(trail_id(i, self.segments[i]), t);
            let mut pts = self.trails[i].clone();
            pts.push(point(q, 0.02));
            trail
                .lines
                .push(line(line_primitive::Type::LineStrip, pts, TRAIL_COLOR, 2.0));
            entities.push(trail);
            let mut ghost = entity(ghost_id(i), t);
            ghost.spheres.push(SpherePrimitive {
                pose: Some(pose(desired, 0.0, 0.0)),
                size: Some(Vector3 {
                    x: 2.0 * r,
                    y: 2.0 * r,
                    z: 2.0 * r,
                }),
                color: Some(GHOST_COLOR),
            });
            entities.push(ghost);
        }
        SceneUpdate {
            deletions: Vec::new(),
            entities,
        }
    }
}
