//! Step 2 of the spec: each agent's nearest obstacle, from parry, on a BVH that
//! holds only the obstacles (so adding agents never slows the query).

use rapier2d_f64::math::{Pose, Rotation};
use rapier2d_f64::parry::bounding_volume::Aabb;
use rapier2d_f64::parry::partitioning::{Bvh, BvhBuildStrategy, BvhLeafCost};
use rapier2d_f64::parry::query::PointQuery;
use rapier2d_f64::parry::shape::SharedShape;

use crate::math::Vec2;
use crate::world::Obstacle;

/// What an agent perceives of its nearest obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nearest {
    /// Index of the obstacle in the world file.
    pub obstacle: usize,
    /// Surface-to-surface distance, negative when overlapping (`c_i`).
    pub clearance: f64,
    /// Unit vector from the obstacle's nearest point towards the agent's centre (`r̂_i`).
    pub away: Vec2,
    /// The obstacle's velocity (`v_o,i`); obstacles are fixed for now.
    pub velocity: Vec2,
}

/// A parry shape and its placement, built from a world-file obstacle.
#[derive(Clone)]
pub struct PlacedShape {
    pub shape: SharedShape,
    pub pose: Pose,
}

impl PlacedShape {
    pub fn from_obstacle(o: &Obstacle) -> PlacedShape {
        let at = |p: &[f64; 2]| Pose::from_translation(Vec2::from(*p));
        match o {
            Obstacle::Point { at: p } => PlacedShape {
                shape: SharedShape::ball(0.0),
                pose: at(p),
            },
            Obstacle::Circle { at: p, radius } => PlacedShape {
                shape: SharedShape::ball(*radius),
                pose: at(p),
            },
            Obstacle::Rectangle { at: p, size, angle } => PlacedShape {
                shape: SharedShape::cuboid(size[0] / 2.0, size[1] / 2.0),
                // libm, not the platform's sin/cos, so every machine places the box identically.
                pose: Pose::from_parts(
                    Vec2::from(*p),
                    Rotation::from_cos_sin_unchecked(libm::cos(*angle), libm::sin(*angle)),
                ),
            },
            Obstacle::Polygon { points } => {
                let mut vertices: Vec<Vec2> = points.iter().map(|p| Vec2::from(*p)).collect();
                if signed_area(points) < 0.0 {
                    vertices.reverse();
                }
                PlacedShape {
                    shape: SharedShape::convex_polyline_unmodified(vertices)
                        .expect("polygons are checked convex when the world is loaded"),
                    pose: Pose::IDENTITY,
                }
            }
            Obstacle::Polyline { points } => PlacedShape {
                shape: SharedShape::polyline(points.iter().map(|p| Vec2::from(*p)).collect(), None),
                pose: Pose::IDENTITY,
            },
        }
    }
}

/// All obstacles of a world and a BVH over their bounding boxes.
pub struct ObstacleMap {
    shapes: Vec<PlacedShape>,
    bvh: Bvh,
}

/// A candidate during the best-first search: its signed centre distance.
struct Candidate {
    signed_distance: f64,
    point: Vec2,
    inside: bool,
}

impl BvhLeafCost for Candidate {
    fn cost(&self) -> f64 {
        self.signed_distance
    }
}

impl ObstacleMap {
    pub fn new(obstacles: &[Obstacle]) -> ObstacleMap {
        let shapes: Vec<PlacedShape> = obstacles.iter().map(PlacedShape::from_obstacle).collect();
        let leaves: Vec<Aabb> = shapes
            .iter()
            .map(|s| s.shape.compute_aabb(&s.pose))
            .collect();
        ObstacleMap {
            bvh: Bvh::from_leaves(BvhBuildStrategy::Binned, &leaves),
            shapes,
        }
    }

    /// The obstacle nearest to a disc of `radius` centred at `centre`, by clearance.
    pub fn nearest(&self, centre: Vec2, radius: f64) -> Option<Nearest> {
        let (index, best) = self.bvh.find_best(
            f64::MAX,
            |node, _| signed_box_distance(&node.aabb(), centre),
            |leaf, _| {
                let s = &self.shapes[leaf as usize];
                let mut proj = s.shape.project_point(&s.pose, centre, false);
                if !proj.point.is_finite() {
                    // parry divides 0 by 0 for a point at a ball's centre: every
                    // surface point is nearest, so take the one towards +x.
                    let ball = s.shape.as_ball()?;
                    proj.point = s.pose.translation + Vec2::X * ball.radius;
                    proj.is_inside = ball.radius > 0.0;
                }
                let d = (proj.point - centre).length();
                Some(Candidate {
                    signed_distance: if proj.is_inside { -d } else { d },
                    point: proj.point,
                    inside: proj.is_inside,
                })
            },
        )?;
        let offset = if best.inside {
            best.point - centre
        } else {
            centre - best.point
        };
        // On the surface itself (or a point obstacle at the centre) any direction is
        // as good; pick +x so the mission still pushes somewhere definite.
        let away = offset.try_normalize().unwrap_or(Vec2::X);
        Some(Nearest {
            obstacle: index as usize,
            clearance: best.signed_distance - radius,
            away,
            velocity: Vec2::ZERO,
        })
    }
}

/// A lower bound on the signed distance from `p` to anything inside `aabb`:
/// the distance outside, minus the depth inside (so overlapping obstacles are
/// ranked by how deep the centre is, not pruned at the first one found).
fn signed_box_distance(aabb: &Aabb, p: Vec2) -> f64 {
    let outside = aabb.distance_to_local_point(p, true);
    if outside > 0.0 {
        return outside;
    }
    let depth = (p - aabb.mins).min(aabb.maxs - p);
    -depth.x.min(depth.y)
}

/// Twice-signed area / 2 of a polygon (positive for counter-clockwise vertices).
fn signed_area(points: &[[f64; 2]]) -> f64 {
    let n = points.len();
    (0..n)
        .map(|i| {
            let (a, b) = (points[i], points[(i + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
        / 2.0
}

/// Accepts a convex polygon of at least three vertices and positive area, in either order.
pub fn check_convex_polygon(points: &[[f64; 2]]) -> Result<(), String> {
    if points.len() < 3 {
        return Err(format!(
            "has {} point(s), expected at least 3 vertices of a convex polygon",
            points.len()
        ));
    }
    if let Some(i) = (0..points.len()).find(|&i| points[i] == points[(i + 1) % points.len()]) {
        return Err(format!(
            "repeats vertex {i} as vertex {}, expected distinct vertices of a convex polygon",
            (i + 1) % points.len()
        ));
    }
    let area = signed_area(points);
    if area.abs() < 1e-12 {
        return Err(
            "encloses zero area, expected the vertices of a convex polygon with area > 0".into(),
        );
    }
    let n = points.len();
    for i in 0..n {
        let (a, b, c) = (points[i], points[(i + 1) % n], points[(i + 2) % n]);
        let cross = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]);
        if cross * area.signum() < -1e-12 {
            return Err(format!(
                "is not convex (it turns the other way at vertex {}), expected a convex polygon with vertices in order",
                (i + 1) % n
            ));
        }
    }
    let mut vertices: Vec<Vec2> = points.iter().map(|p| Vec2::from(*p)).collect();
    if area < 0.0 {
        vertices.reverse();
    }
    if SharedShape::convex_polyline_unmodified(vertices).is_none() {
        return Err("is too degenerate for a convex polygon (edges too short), expected distinct, well-separated vertices".into());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map() -> ObstacleMap {
        ObstacleMap::new(&[
            Obstacle::Point { at: [10.0, 0.0] },
            Obstacle::Circle {
                at: [0.0, 10.0],
                radius: 2.0,
            },
            Obstacle::Rectangle {
                at: [-10.0, 0.0],
                size: [2.0, 4.0],
                angle: 0.0,
            },
            Obstacle::Polygon {
                points: vec![[0.0, -10.0], [2.0, -12.0], [-2.0, -12.0]],
            },
        ])
    }

    #[test]
    fn point_obstacle_gives_the_papers_distance_less_the_agent_radius() {
        let near = map().nearest(Vec2::new(10.0, 3.0), 0.5).unwrap();
        assert_eq!(near.obstacle, 0);
        assert!((near.clearance - 2.5).abs() < 1e-12);
        assert!((near.away - Vec2::new(0.0, 1.0)).length() < 1e-12);
    }

    #[test]
    fn nearest_is_by_clearance_to_the_true_shape() {
        let m = map();
        let near = m.nearest(Vec2::new(0.0, 5.0), 0.5).unwrap();
        assert_eq!(near.obstacle, 1);
        assert!((near.clearance - 2.5).abs() < 1e-12, "{}", near.clearance);
        let near = m.nearest(Vec2::new(-7.0, 1.0), 0.0).unwrap();
        assert_eq!(near.obstacle, 2);
        assert!((near.clearance - 2.0).abs() < 1e-12);
        assert!((near.away - Vec2::X).length() < 1e-12);
        let near = m.nearest(Vec2::new(0.0, -8.0), 0.0).unwrap();
        assert_eq!(near.obstacle, 3);
        assert!((near.clearance - 2.0).abs() < 1e-12);
    }

    #[test]
    fn overlap_is_negative_and_points_out() {
        let near = map().nearest(Vec2::new(0.0, 9.0), 0.5).unwrap();
        assert!((near.clearance + 1.5).abs() < 1e-12, "{}", near.clearance);
        assert!((near.away - Vec2::new(0.0, -1.0)).length() < 1e-12);
    }

    #[test]
    fn overlapping_obstacles_rank_by_depth() {
        for order in [[0, 1], [1, 0]] {
            let circles = [
                Obstacle::Circle {
                    at: [0.0, 0.0],
                    radius: 2.0,
                },
                Obstacle::Circle {
                    at: [1.0, 0.0],
                    radius: 3.0,
                },
            ];
            let m = ObstacleMap::new(&[circles[order[0]].clone(), circles[order[1]].clone()]);
            let near = m.nearest(Vec2::new(0.5, 0.0), 0.0).unwrap();
            assert!((near.clearance + 2.5).abs() < 1e-12, "{}", near.clearance);
            assert_eq!(near.obstacle, order[1]);
        }
    }

    #[test]
    fn empty_map_sees_nothing() {
        assert!(ObstacleMap::new(&[]).nearest(Vec2::ZERO, 0.5).is_none());
    }

    #[test]
    fn polygon_checks() {
        assert!(check_convex_polygon(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]).is_ok());
        assert!(check_convex_polygon(&[[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]]).is_ok());
        assert!(check_convex_polygon(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
            .unwrap_err()
            .contains("zero area"));
        assert!(check_convex_polygon(&[
            [0.0, 0.0],
            [2.0, 0.0],
            [1.0, 0.5],
            [2.0, 2.0],
            [0.0, 2.0]
        ])
        .unwrap_err()
        .contains("not convex"));
        assert!(check_convex_polygon(&[[0.0, 0.0], [1.0, 0.0]])
            .unwrap_err()
            .contains("at least 3"));
    }
}
