//! The `/scene/…` channels: the run as a Foxglove 3D scene in frame `world`,
//! one topic per entity type ([`SceneLayer`]).
//!
//! Each update is one message per entity type, in this order: fixed
//! obstacles and their `safe_distance` / `activation_distance` rings (first
//! update only, never expiring), moving obstacles (where they are then,
//! rings included), agents, trails (finished segments once, then static; the
//! live segment replaced), desired formation points. One topic per type,
//! because a seek in Foxglove clears the scene and backfills the last
//! message of each topic only: with every type on its own topic, that is the
//! fixed obstacles and rings of t = 0 and the latest moving obstacles,
//! agents and formation points, the whole scene. (Trails come back from
//! the seek time on: their finished segments are sent once.) A type whose entities
//! exceed [`SPLIT_BYTES`] goes out in several messages; one entity over
//! [`MAX_MESSAGE_BYTES`] is an error before anything is written. Polylines
//! with more than [`POLYLINE_BUDGET`] vertices are decimated for display
//! only (the entity's metadata says by how much); the simulation keeps them whole.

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
/// Trail points per finished (static) trail segment entity: short, since the
/// live segment is resent at every update.
const TRAIL_SEGMENT: usize = 8;
/// Trails are drawn this high above the ground, under the agents.
const TRAIL_HEIGHT: f64 = 0.02;
/// Messages of one entity type are split at about this many bytes. High,
/// because a seek draws only the last message of each topic: one type is one
/// message up to here (10,000 point obstacles' rings are about 40 MB), and
/// only a type beyond it (some 33,000 point obstacles' rings, 400,000
/// agents' trails) goes out in parts, of which a seek then shows the last.
pub(crate) const SPLIT_BYTES: usize = 128 << 20;
/// No `/scene` message is larger (protobuf's limit is 2 GiB, the reader's
/// chunk cap 1 GiB); an entity that would be is an error.
pub(crate) const MAX_MESSAGE_BYTES: usize = 256 << 20;
/// Agents and obstacles carry a text label ("agent 3") in worlds of at most
/// this many of them; above, thousands of labels would hide the scene (and
/// cost most of its bytes), and the entity id (`agent/3`) still names each.
pub(crate) const LABEL_LIMIT: usize = 100;
/// Vertices drawn of a polyline obstacle (the simulation uses all of them).
pub(crate) const POLYLINE_BUDGET: usize = 1000;

/// The scene's entity types, each on its own topic ([`super::SCENE_TOPICS`], same order).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum SceneLayer {
    Obstacles,
    Rings,
    MovingObstacles,
    Agents,
    Trails,
    Formation,
}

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
/// The communication graph's links: a faint violet, under the agents.
const NETWORK_COLOR: Color = Color {
    r: 0.58,
    g: 0.40,
    b: 0.74,
    a: 0.7,
};
/// Links are drawn this high above the ground (over the trails, under the agents).
const NETWORK_HEIGHT: f64 = 0.04;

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
fn rings_id(j: usize) -> String {
    format!("obstacle/{j}/rings")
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

/// A line whose `points` lie in the plane of `origin`: the height goes in the
/// pose, once, and each point leaves out `z` (protobuf skips a zero), a third
/// of a point's bytes.
fn line(
    kind: line_primitive::Type,
    origin: (Vec2, f64),
    points: Vec<Point3>,
    color: Color,
    thickness: f64,
) -> LinePrimitive {
    LinePrimitive {
        r#type: kind as i32,
        pose: Some(pose(origin.0, origin.1, 0.0)),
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

/// Draws at most `POLYLINE_BUDGET` vertices of a polyline: every k-th, the
/// last kept; returns them and the largest distance of a skipped vertex from
/// the drawn segment it falls on (0 when nothing is skipped).
pub(crate) fn display_polyline(points: &[[f64; 2]]) -> (Vec<[f64; 2]>, f64) {
    let n = points.len();
    if n <= POLYLINE_BUDGET {
        return (points.to_vec(), 0.0);
    }
    let k = (n - 1).div_ceil(POLYLINE_BUDGET - 1);
    let mut kept: Vec<usize> = (0..n).step_by(k).collect();
    if kept.last() != Some(&(n - 1)) {
        kept.push(n - 1);
    }
    let mut deviation: f64 = 0.0;
    for w in kept.windows(2) {
        let (a, b) = (Vec2::from(points[w[0]]), Vec2::from(points[w[1]]));
        let ab = b - a;
        let len2 = ab.dot(ab);
        for p in &points[w[0] + 1..w[1]] {
            let p = Vec2::from(*p);
            let s = if len2 > 0.0 {
                ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            deviation = deviation.max((p - (a + s * ab)).length());
        }
    }
    (kept.into_iter().map(|i| points[i]).collect(), deviation)
}

fn decimated(e: &mut SceneEntity, drawn: usize, of: usize, deviation: f64) {
    if drawn < of {
        e.metadata.push(foxglove::messages::KeyValuePair {
            key: "display".to_string(),
            value: format!(
                "decimated for display: {drawn} of {of} vertices, within {deviation:.3e} m"
            ),
        });
    }
}

/// An obstacle as two entities: its shape (`obstacle/J`, with a label when
/// `labelled`) and its rings (`obstacle/J/rings`).
fn obstacle_entities(
    j: usize,
    o: &Obstacle,
    (safe, activation): (f64, f64),
    labelled: bool,
    t: f64,
) -> (SceneEntity, SceneEntity) {
    let s = PlacedShape::from_obstacle(o);
    let mut e = entity(obstacle_id(j), t);
    let mut r = entity(rings_id(j), t);
    let drawn = match o {
        Obstacle::Polyline { points } => {
            let (drawn, deviation) = display_polyline(points);
            decimated(&mut e, drawn.len(), points.len(), deviation);
            decimated(&mut r, drawn.len(), points.len(), deviation);
            drawn
        }
        _ => Vec::new(),
    };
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
        Obstacle::Polyline { .. } => {
            let pts = drawn.iter().map(|p| point(Vec2::from(*p), 0.0)).collect();
            e.lines.push(line(
                line_primitive::Type::LineStrip,
                (Vec2::ZERO, 0.0),
                pts,
                OBSTACLE_COLOR,
                4.0,
            ));
        }
    }
    // A shape's rings are drawn round its centre, from the shape placed at
    // the origin: points, circles and rectangles of one size and angle then
    // carry the same ring bytes, which zstd stores once per window (10,000
    // point obstacles). Polygons and polylines have their vertices in world
    // coordinates and an identity pose: their rings stay where they are.
    let (origin, at_origin) = match o {
        Obstacle::Polyline { .. } => (Vec2::ZERO, s.clone()),
        _ => (centre, s.at_origin()),
    };
    for (distance, color) in [(safe, SAFE_COLOR), (activation, ACTIVATION_COLOR)] {
        let rings = match o {
            Obstacle::Polyline { .. } => segment_rings(&drawn, distance),
            _ => vec![offset_ring(&at_origin, distance)],
        };
        for ring in rings {
            let pts = ring.into_iter().map(|p| point(p, 0.0)).collect();
            r.lines.push(line(
                line_primitive::Type::LineLoop,
                (origin, 0.05),
                pts,
                color,
                1.5,
            ));
        }
    }
    if labelled {
        // Polygons and polylines sit at the identity pose: label them at their box's centre.
        let at = match o {
            Obstacle::Polygon { .. } | Obstacle::Polyline { .. } => {
                s.shape.compute_aabb(&s.pose).center()
            }
            _ => centre,
        };
        e.texts.push(text(at, format!("obstacle {j}")));
    }
    (e, r)
}

/// One entity type's entities as messages of about `SPLIT_BYTES` at most on its topic.
fn pack(layer: SceneLayer, entities: Vec<SceneEntity>, out: &mut Vec<(SceneLayer, SceneUpdate)>) {
    pack_within(layer, entities, SPLIT_BYTES, out);
}

/// [`pack`] with messages of about `split` bytes at most.
fn pack_within(
    layer: SceneLayer,
    entities: Vec<SceneEntity>,
    split: usize,
    out: &mut Vec<(SceneLayer, SceneUpdate)>,
) {
    let mut bytes = 0;
    let mut current = Vec::new();
    let update = |entities| SceneUpdate {
        deletions: Vec::new(),
        entities,
    };
    for e in entities {
        let len = prost::Message::encoded_len(&e) + 8;
        if !current.is_empty() && bytes + len > split {
            out.push((layer, update(std::mem::take(&mut current))));
            bytes = 0;
        }
        bytes += len;
        current.push(e);
    }
    if !current.is_empty() {
        out.push((layer, update(current)));
    }
}

/// Builds `/scene` updates for one run.
pub(crate) struct SceneBuilder {
    /// Fixed obstacles' shapes and rings, until the first update.
    statics: Option<(Vec<SceneEntity>, Vec<SceneEntity>)>,
    /// Moving obstacles: index, shape as written, motion.
    moving: Vec<(usize, Obstacle, Trajectory)>,
    /// `safe_distance`, `activation_distance`: the rings drawn round obstacles.
    rings: (f64, f64),
    /// Whether agents and obstacles get text labels ([`LABEL_LIMIT`]).
    label_agents: bool,
    label_obstacles: bool,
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
        let (mut shapes, mut rings) = (Vec::new(), Vec::new());
        let distances = (a.safe_distance, a.activation_distance);
        let label_obstacles = world.obstacles.len() <= LABEL_LIMIT;
        for ((j, o), tr) in world.obstacles.iter().enumerate().zip(trajectories) {
            match tr {
                Some(tr) => moving.push((j, o.clone(), tr)),
                None => {
                    let (e, r) = obstacle_entities(j, o, distances, label_obstacles, 0.0);
                    shapes.push(e);
                    rings.push(r);
                }
            }
        }
        SceneBuilder {
            statics: Some((shapes, rings)),
            moving,
            rings: distances,
            label_agents: n <= LABEL_LIMIT,
            label_obstacles,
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
            let q = tick.place(i).q;
            let trail = &mut self.trails[i];
            trail.push(point(Vec2::from(q), 0.0));
            if trail.len() > TRAIL_SEGMENT {
                let mut e = entity(trail_id(i, self.segments[i]), t);
                e.lines.push(line(
                    line_primitive::Type::LineStrip,
                    (Vec2::ZERO, TRAIL_HEIGHT),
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

    /// One scene update as messages, one (or more, past `SPLIT_BYTES`) per
    /// entity type, each with its type: the statics the first time, then
    /// every moving entity.
    pub(crate) fn update(&mut self, tick: &impl TickRecord) -> Vec<(SceneLayer, SceneUpdate)> {
        let t = tick.t();
        let mut out = Vec::new();
        if let Some((shapes, rings)) = self.statics.take() {
            pack(SceneLayer::Obstacles, shapes, &mut out);
            pack(SceneLayer::Rings, rings, &mut out);
        }
        let mut moving = Vec::new();
        for (j, o, tr) in &self.moving {
            let d = tr.offset(t);
            let here = o.translated([d.x, d.y]);
            let (mut e, r) = obstacle_entities(*j, &here, self.rings, self.label_obstacles, t);
            e.lines.extend(r.lines);
            moving.push(e);
        }
        pack(SceneLayer::MovingObstacles, moving, &mut out);
        let n = tick.agent_count();
        let (mut agents, mut ghosts) = (Vec::with_capacity(n), Vec::with_capacity(n));
        let mut trails = std::mem::take(&mut self.finished);
        for i in 0..n {
            let (a, place) = (tick.agent(i), tick.place(i));
            let (q, desired) = (Vec2::from(place.q), Vec2::from(place.desired));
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
            if self.label_agents {
                e.texts
                    .push(text(q + Vec2::new(0.0, r + 0.8), format!("agent {i}")));
            }
            agents.push(e);
            let mut trail = entity(trail_id(i, self.segments[i]), t);
            let mut pts = self.trails[i].clone();
            pts.push(point(q, 0.0));
            trail.lines.push(line(
                line_primitive::Type::LineStrip,
                (Vec2::ZERO, TRAIL_HEIGHT),
                pts,
                TRAIL_COLOR,
                2.0,
            ));
            trails.push(trail);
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
            ghosts.push(ghost);
        }
        pack(SceneLayer::Agents, agents, &mut out);
        pack(SceneLayer::Trails, trails, &mut out);
        pack(SceneLayer::Formation, ghosts, &mut out);
        out
    }
}

/// The unordered links of `msg`'s edges, each once (`(low, high)`, sorted):
/// a link both ways is one line.
pub(crate) fn links(msg: &super::NetworkMsg) -> Vec<(u32, u32)> {
    let mut links: Vec<(u32, u32)> = msg
        .sender
        .iter()
        .zip(&msg.receiver)
        .map(|(&a, &b)| (a.min(b), a.max(b)))
        .collect();
    links.sort_unstable();
    links.dedup();
    links
}

/// `/scene/network`: entity `network`, the graph in force as one LINE_LIST
/// between the agents' positions (a complete graph is not drawn: n² lines
/// would hide the scene; its metadata says so).
pub(crate) fn network_update(tick: &impl TickRecord, msg: &super::NetworkMsg) -> SceneUpdate {
    let t = tick.t();
    let mut e = entity("network".to_string(), t);
    let n = tick.agent_count();
    let at = |i: u32| point(Vec2::from(tick.place(i as usize).q), 0.0);
    let points: Vec<Point3> = links(msg)
        .into_iter()
        .filter(|&(a, b)| (b as usize) < n && (a as usize) < n)
        .flat_map(|(a, b)| [at(a), at(b)])
        .collect();
    let links = points.len() / 2;
    e.lines.push(line(
        line_primitive::Type::LineList,
        (Vec2::ZERO, NETWORK_HEIGHT),
        points,
        NETWORK_COLOR,
        1.5,
    ));
    let note = if msg.complete {
        "complete graph: links not drawn".to_string()
    } else {
        format!("{links} links, {} components", msg.components)
    };
    e.metadata.push(foxglove::messages::KeyValuePair {
        key: "network".to_string(),
        value: note,
    });
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![e],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_polyline_is_drawn_within_the_budget_and_its_deviation_is_measured() {
        let short: Vec<[f64; 2]> = (0..POLYLINE_BUDGET).map(|i| [i as f64, 0.0]).collect();
        assert_eq!(display_polyline(&short), (short.clone(), 0.0));
        // A zigzag of amplitude 0.5 on even/odd vertices: every third kept.
        let zig: Vec<[f64; 2]> = (0..2998)
            .map(|i| [i as f64, (i % 2) as f64 * 0.5])
            .collect();
        let (drawn, deviation) = display_polyline(&zig);
        assert!(drawn.len() <= POLYLINE_BUDGET, "{}", drawn.len());
        assert_eq!(drawn.first(), zig.first());
        assert_eq!(drawn.last(), zig.last());
        assert!(deviation > 0.2 && deviation <= 0.5, "{deviation}");
    }

    #[test]
    fn obstacles_of_one_shape_share_their_ring_points_and_differ_in_pose() {
        let rings = |at: [f64; 2]| {
            let o = Obstacle::Circle { at, radius: 0.7 };
            obstacle_entities(0, &o, (1.0, 3.0), false, 0.0).1
        };
        let (a, b) = (rings([0.3, -2.0]), rings([1234.5, 77.25]));
        assert_eq!(a.lines.len(), 2);
        for (la, lb) in a.lines.iter().zip(&b.lines) {
            assert_eq!(la.points, lb.points, "the same bytes for zstd to find");
            assert!(la.points.iter().all(|p| p.z == 0.0));
            let at = lb.pose.as_ref().and_then(|p| p.position.as_ref()).unwrap();
            assert_eq!((at.x, at.y, at.z), (1234.5, 77.25, 0.05));
        }
        // Drawn where they were: 0.7 + 1 m from the centre, then 0.7 + 3 m.
        for (line, radius) in b.lines.iter().zip([1.7, 3.7]) {
            for p in &line.points {
                assert!((p.x.hypot(p.y) - radius).abs() < 1e-12, "{p:?}");
            }
        }
    }

    #[test]
    fn every_kind_of_obstacle_has_its_rings_where_they_were() {
        let kinds = [
            Obstacle::Point { at: [3.0, -1.0] },
            Obstacle::Circle {
                at: [-4.0, 2.5],
                radius: 1.2,
            },
            Obstacle::Rectangle {
                at: [10.0, 7.0],
                size: [2.0, 0.5],
                angle: 0.7,
            },
            Obstacle::Polygon {
                points: vec![[5.0, 5.0], [8.0, 5.5], [6.0, 9.0]],
            },
            Obstacle::Polyline {
                points: vec![[0.0, 20.0], [4.0, 22.0], [9.0, 21.0]],
            },
        ];
        for o in &kinds {
            let placed = PlacedShape::from_obstacle(o);
            let (e, r) = obstacle_entities(0, o, (1.0, 3.0), true, 0.0);
            let mut expected = Vec::new();
            for d in [1.0, 3.0] {
                match o {
                    Obstacle::Polyline { points } => expected.extend(segment_rings(points, d)),
                    _ => expected.push(offset_ring(&placed, d)),
                }
            }
            assert_eq!(r.lines.len(), expected.len(), "{o:?}");
            for (line, ring) in r.lines.iter().zip(&expected) {
                let pose = line.pose.as_ref().unwrap();
                let (at, turn) = (pose.position.as_ref().unwrap(), pose.orientation.unwrap());
                assert_eq!((turn.z, turn.w, at.z), (0.0, 1.0, 0.05), "{o:?}");
                assert_eq!(line.points.len(), ring.len());
                for (p, want) in line.points.iter().zip(ring) {
                    let got = Vec2::new(at.x + p.x, at.y + p.y);
                    assert!((got - *want).length() < 1e-12, "{o:?}: {got:?} vs {want:?}");
                }
            }
            // The label sits on the obstacle, not at the world's origin.
            let label = e.texts[0].pose.as_ref().unwrap().position.as_ref().unwrap();
            let aabb = placed.shape.compute_aabb(&placed.pose);
            let inside = |x: f64, lo: f64, hi: f64| (lo..=hi).contains(&x);
            assert!(
                inside(label.x, aabb.mins.x, aabb.maxs.x)
                    && inside(label.y, aabb.mins.y, aabb.maxs.y),
                "{o:?}: label at {label:?}"
            );
        }
    }

    #[test]
    fn an_entity_type_is_split_into_messages_near_split_bytes() {
        let big = |k: usize| {
            let mut e = entity(format!("e/{k}"), 0.0);
            let pts = vec![point(Vec2::new(1.0, 1.0), 0.5); 100_000];
            e.lines.push(line(
                line_primitive::Type::LineStrip,
                (Vec2::ZERO, 0.0),
                pts,
                TRAIL_COLOR,
                1.0,
            ));
            e
        };
        let mut out = Vec::new();
        let split = 16 << 20;
        pack_within(
            SceneLayer::Trails,
            (0..10).map(big).collect(),
            split,
            &mut out,
        );
        let sizes: Vec<usize> = out
            .iter()
            .map(|(_, u)| prost::Message::encoded_len(u))
            .collect();
        assert!(sizes.len() > 1, "{sizes:?}");
        assert!(sizes.iter().all(|&s| s <= split), "{sizes:?}");
        assert!(out.iter().all(|(layer, _)| *layer == SceneLayer::Trails));
        assert_eq!(out.iter().map(|(_, u)| u.entities.len()).sum::<usize>(), 10);
    }
}
