//! Step 2 of the spec: the obstacle nearest to an agent by clearance, from
//! parry, on a BVH that holds only the obstacles (so adding agents never slows
//! the query). Fixed obstacles are in one BVH built once; moving ones
//! (`velocity` or `path`) in a second, small BVH rebuilt by
//! [`ObstacleMap::move_to`] each tick. This file holds the cold search; the
//! warm start from what an agent saw last tick ([`ObstacleMap::nearest_warm`],
//! [`ObstacleMap::nearest_from`]), which returns exactly what the cold search
//! would, is in `warm.rs`.

use rapier2d_f64::math::Pose;
use rapier2d_f64::parry::bounding_volume::Aabb;
use rapier2d_f64::parry::partitioning::{Bvh, BvhBuildStrategy, BvhLeafCost};

use super::bounds::signed_box_distance;
use super::{Obstacle, PlacedShape, Trajectory};
use crate::math::Vec2;

/// What an agent perceives of its nearest obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nearest {
    /// Index of the obstacle in the world file.
    pub obstacle: usize,
    /// Surface-to-surface distance, negative when overlapping (`c_i`).
    pub clearance: f64,
    /// Unit vector from the obstacle's nearest point towards the agent's centre (`r̂_i`).
    pub away: Vec2,
    /// The obstacle's velocity (`v_o,i`): zero for a fixed one.
    pub velocity: Vec2,
}

/// All obstacles of a world: a BVH over the fixed ones' bounding boxes, and
/// one over the moving ones' at the time of the last [`ObstacleMap::move_to`].
pub struct ObstacleMap {
    /// Every obstacle's shape; a moving one's pose is where it is now.
    pub(super) shapes: Vec<PlacedShape>,
    /// The world-file index of each leaf of `bvh`.
    pub(super) fixed: Vec<usize>,
    /// The box of each leaf of `bvh`.
    pub(super) leaves: Vec<Aabb>,
    pub(super) bvh: Bvh,
    pub(super) moving: Vec<Moving>,
    /// Over `moving`, in its order.
    moving_bvh: Bvh,
    /// The largest coordinate magnitude of any fixed leaf's box: the scale of
    /// the rounding errors in its box and in its obstacle's projection.
    pub(super) scale: f64,
}

/// A moving obstacle: its index, its pose as written, its motion and velocity now.
pub(super) struct Moving {
    pub(super) index: usize,
    written: Pose,
    trajectory: Trajectory,
    velocity: Vec2,
}

/// A candidate during the best-first search: its signed centre distance.
pub(super) struct Candidate {
    pub(super) signed_distance: f64,
    point: Vec2,
    inside: bool,
}

impl BvhLeafCost for Candidate {
    fn cost(&self) -> f64 {
        self.signed_distance
    }
}

impl ObstacleMap {
    /// A map of fixed obstacles.
    pub fn new(obstacles: &[Obstacle]) -> ObstacleMap {
        ObstacleMap::with_motion(obstacles, &vec![None; obstacles.len()])
    }

    /// A map where obstacle `j` moves along `trajectories[j]` (fixed when
    /// `None`), placed at t = 0.
    pub fn with_motion(obstacles: &[Obstacle], trajectories: &[Option<Trajectory>]) -> ObstacleMap {
        let shapes: Vec<PlacedShape> = obstacles.iter().map(PlacedShape::from_obstacle).collect();
        let fixed: Vec<usize> = (0..shapes.len())
            .filter(|&j| trajectories.get(j).is_none_or(Option::is_none))
            .collect();
        let leaves: Vec<Aabb> = fixed
            .iter()
            .map(|&j| shapes[j].shape.compute_aabb(&shapes[j].pose))
            .collect();
        let moving = trajectories
            .iter()
            .enumerate()
            .filter_map(|(index, tr)| {
                Some(Moving {
                    index,
                    written: shapes[index].pose,
                    trajectory: tr.clone()?,
                    velocity: Vec2::ZERO,
                })
            })
            .collect();
        let scale = super::bounds::coordinate_scale(&leaves);
        let mut map = ObstacleMap {
            bvh: Bvh::from_leaves(BvhBuildStrategy::Binned, &leaves),
            leaves,
            scale,
            fixed,
            shapes,
            moving,
            moving_bvh: Bvh::new(),
        };
        map.move_to(0.0);
        map
    }

    /// Places the moving obstacles where they are at time `t` (the fixed BVH is untouched).
    pub fn move_to(&mut self, t: f64) {
        if self.moving.is_empty() {
            return;
        }
        for m in &mut self.moving {
            let mut pose = m.written;
            pose.translation += m.trajectory.offset(t);
            self.shapes[m.index].pose = pose;
            m.velocity = m.trajectory.velocity(t);
        }
        let leaves: Vec<Aabb> = self
            .moving
            .iter()
            .map(|m| {
                let s = &self.shapes[m.index];
                s.shape.compute_aabb(&s.pose)
            })
            .collect();
        self.moving_bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, &leaves);
    }

    /// The fastest moving obstacle's speed now, m/s (0 without moving obstacles).
    pub fn max_speed(&self) -> f64 {
        self.moving
            .iter()
            .map(|m| m.velocity.length())
            .fold(0.0, f64::max)
    }

    /// The obstacle nearest to a disc of `radius` centred at `centre`, by clearance.
    /// (The cold search: [`ObstacleMap::nearest_from`] without a hint.)
    pub fn nearest(&self, centre: Vec2, radius: f64) -> Option<Nearest> {
        self.nearest_from(centre, radius, None)
    }

    /// The nearest of `fixed` and the moving obstacles (ties to the lower
    /// index), as the disc of `radius` at `centre` perceives it.
    pub(super) fn with_moving(
        &self,
        fixed: Option<(usize, Candidate)>,
        centre: Vec2,
        radius: f64,
    ) -> Option<Nearest> {
        let moving = if self.moving.is_empty() {
            None
        } else {
            self.cold(
                &self.moving_bvh,
                &|leaf| self.moving[leaf as usize].index,
                centre,
            )
        };
        let (index, best) = match (fixed, moving) {
            (Some(f), Some(m)) => {
                let m_first = (m.1.signed_distance, m.0) < (f.1.signed_distance, f.0);
                if m_first {
                    m
                } else {
                    f
                }
            }
            (f, m) => f.or(m)?,
        };
        Some(self.seen(&best, index, centre, radius))
    }

    /// The cold search: the leaf of least signed distance in `bvh` (ties to
    /// the first in parry's traversal order), as its obstacle's index.
    pub(super) fn cold(
        &self,
        bvh: &Bvh,
        index: &dyn Fn(u32) -> usize,
        centre: Vec2,
    ) -> Option<(usize, Candidate)> {
        let (leaf, c) = bvh.find_best(
            f64::MAX,
            |node, _| signed_box_distance(&node.aabb(), centre),
            |leaf, _| self.measure(index(leaf), centre),
        )?;
        Some((index(leaf), c))
    }

    /// Every obstacle whose clearance to the disc is below `reach`, nearest
    /// first (ties by index), into `out`: the candidates of `max_active` ≥ 2.
    pub fn within(&self, centre: Vec2, radius: f64, reach: f64, out: &mut Vec<Nearest>) {
        out.clear();
        let r = radius + reach.max(0.0);
        let query = Aabb::new(centre - Vec2::splat(r), centre + Vec2::splat(r));
        let fixed = self
            .bvh
            .intersect_aabb(&query)
            .map(|leaf| self.fixed[leaf as usize]);
        let moving = self
            .moving_bvh
            .intersect_aabb(&query)
            .map(|leaf| self.moving[leaf as usize].index);
        for index in fixed.chain(moving) {
            let Some(c) = self.measure(index, centre) else {
                continue;
            };
            let near = self.seen(&c, index, centre, radius);
            if near.clearance < reach {
                out.push(near);
            }
        }
        out.sort_by(|a, b| {
            a.clearance
                .total_cmp(&b.clearance)
                .then(a.obstacle.cmp(&b.obstacle))
        });
    }

    /// What the disc perceives of obstacle `index`, with its velocity now.
    fn seen(&self, c: &Candidate, index: usize, centre: Vec2, radius: f64) -> Nearest {
        let mut near = c.seen_from(index, centre, radius);
        if !self.moving.is_empty() {
            if let Ok(k) = self.moving.binary_search_by_key(&index, |m| m.index) {
                near.velocity = self.moving[k].velocity;
            }
        }
        near
    }

    /// The signed distance from `centre` to obstacle `index` and its nearest point.
    pub(super) fn measure(&self, index: usize, centre: Vec2) -> Option<Candidate> {
        let s = &self.shapes[index];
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
    }
}

impl Candidate {
    /// What an agent (a disc of `radius` at `centre`) perceives of this obstacle.
    fn seen_from(&self, obstacle: usize, centre: Vec2, radius: f64) -> Nearest {
        let offset = if self.inside {
            self.point - centre
        } else {
            centre - self.point
        };
        // On the surface itself (or a point obstacle at the centre) any direction is
        // as good; pick +x so the mission still pushes somewhere definite.
        let away = offset.try_normalize().unwrap_or(Vec2::X);
        Nearest {
            obstacle,
            clearance: self.signed_distance - radius,
            away,
            velocity: Vec2::ZERO,
        }
    }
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
    fn within_lists_every_obstacle_in_reach_nearest_first() {
        let m = map();
        let mut out = Vec::new();
        m.within(Vec2::new(0.0, 0.0), 0.5, 9.0, &mut out);
        let ids: Vec<usize> = out.iter().map(|n| n.obstacle).collect();
        // Rectangle at 9 − 0.5, circle 8 − 0.5, polygon 10 − 0.5 (not < 9), point 9.5.
        assert_eq!(ids, vec![1, 2], "{out:?}");
        for n in &out {
            let alone = m.nearest(Vec2::ZERO, 0.5).unwrap();
            assert!(n.clearance >= alone.clearance);
        }
    }

    #[test]
    fn moving_obstacles_are_followed_and_report_their_velocity() {
        use crate::geometry::Motion;
        let obstacles = [
            Obstacle::Point { at: [10.0, 0.0] },
            Obstacle::Circle {
                at: [0.0, -20.0],
                radius: 1.0,
            },
        ];
        let moving = Motion {
            velocity: Some([0.0, 2.0]),
            ..Motion::default()
        };
        let mut m = ObstacleMap::with_motion(&obstacles, &[None, moving.trajectory()]);
        // At t = 0 the fixed point is nearest to the origin; the circle is 19 m away.
        let near = m.nearest(Vec2::ZERO, 0.0).unwrap();
        assert_eq!((near.obstacle, near.velocity), (0, Vec2::ZERO));
        m.move_to(9.0);
        // The circle's centre is at (0, −2): clearance 1 m, seen with its velocity.
        let near = m.nearest(Vec2::ZERO, 0.0).unwrap();
        assert_eq!(near.obstacle, 1);
        assert!((near.clearance - 1.0).abs() < 1e-12, "{}", near.clearance);
        assert_eq!(near.velocity, Vec2::new(0.0, 2.0));
        assert!((near.away - Vec2::Y).length() < 1e-12);
        assert_eq!(m.max_speed(), 2.0);
        let mut out = Vec::new();
        m.within(Vec2::ZERO, 0.0, 20.0, &mut out);
        let seen: Vec<(usize, Vec2)> = out.iter().map(|n| (n.obstacle, n.velocity)).collect();
        assert_eq!(seen, vec![(1, Vec2::new(0.0, 2.0)), (0, Vec2::ZERO)]);
        // The fixed map is untouched: the point is where it always was.
        let near = m.nearest(Vec2::new(10.0, 1.0), 0.0).unwrap();
        assert_eq!(near.obstacle, 0);
        assert!((near.clearance - 1.0).abs() < 1e-12);
    }

    #[test]
    fn empty_map_sees_nothing() {
        assert!(ObstacleMap::new(&[]).nearest(Vec2::ZERO, 0.5).is_none());
    }
}
