//! Step 2 of the spec: the obstacle nearest to an agent by clearance, from
//! parry, on a BVH that holds only the obstacles (so adding agents never slows
//! the query). Fixed obstacles are in one BVH built once; moving ones
//! (`velocity` or `path`) in a second, small BVH rebuilt by
//! [`ObstacleMap::move_to`] each tick. [`ObstacleMap::nearest_from`] starts
//! the fixed BVH's search from the obstacle an agent saw last tick and returns
//! exactly what the cold search would (the argument is at `warm_fixed`).

use std::cell::Cell;

use rapier2d_f64::math::Pose;
use rapier2d_f64::parry::bounding_volume::Aabb;
use rapier2d_f64::parry::partitioning::{Bvh, BvhBuildStrategy, BvhLeafCost};
use rapier2d_f64::parry::query::PointQuery;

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
    shapes: Vec<PlacedShape>,
    /// The world-file index of each leaf of `bvh`.
    fixed: Vec<usize>,
    /// The box of each leaf of `bvh`.
    leaves: Vec<Aabb>,
    bvh: Bvh,
    moving: Vec<Moving>,
    /// Over `moving`, in its order.
    moving_bvh: Bvh,
    /// The largest coordinate magnitude of any fixed leaf's box: the scale of
    /// the rounding errors in its box and in its obstacle's projection.
    scale: f64,
}

/// The near-miss band of a warm search, relative to the coordinates' scale:
/// about 4.5·10⁶ ulps, far above the few ulps by which a rounded box distance
/// can exceed the rounded distance to the obstacle inside it.
const WARM_SLACK: f64 = 1e-9;

/// A moving obstacle: its index, its pose as written, its motion and velocity now.
struct Moving {
    index: usize,
    written: Pose,
    trajectory: Trajectory,
    velocity: Vec2,
}

/// What an agent's last search of the fixed obstacles leaves for its next
/// one ([`ObstacleMap::nearest_warm`]): the obstacle found, where, and the
/// least box cost of every other fixed obstacle from there.
#[derive(Debug, Clone, Copy)]
pub struct WarmStart {
    /// The fixed obstacle found (`usize::MAX`: none yet).
    obstacle: usize,
    at: Vec2,
    others: f64,
}

impl Default for WarmStart {
    fn default() -> WarmStart {
        WarmStart {
            obstacle: usize::MAX,
            at: Vec2::ZERO,
            others: f64::NEG_INFINITY,
        }
    }
}

/// A leaf's box cost, as a leaf cost of a search over boxes.
struct BoxCost(f64);

impl BvhLeafCost for BoxCost {
    fn cost(&self) -> f64 {
        self.0
    }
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
        let scale = leaves
            .iter()
            .map(|b| b.mins.abs().max(b.maxs.abs()).max_element())
            .fold(0.0, f64::max);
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
    pub fn nearest(&self, centre: Vec2, radius: f64) -> Option<Nearest> {
        self.nearest_from(centre, radius, None)
    }

    /// [`ObstacleMap::nearest`], searched from `hint` (the obstacle this disc
    /// saw last tick, if any): the same answer, bit for bit, whatever the hint
    /// (an index that is not a fixed obstacle is ignored), usually faster.
    pub fn nearest_from(&self, centre: Vec2, radius: f64, hint: Option<usize>) -> Option<Nearest> {
        let fixed = self.fixed_from(centre, hint);
        self.with_moving(fixed, centre, radius)
    }

    /// [`ObstacleMap::nearest`], bit for bit, skipping the search of the fixed
    /// obstacles while `warm` proves its obstacle is still the only nearest
    /// one, and refreshing `warm` otherwise. One `warm` per agent, kept from
    /// tick to tick (what it holds changes the speed, never the answer).
    ///
    /// The proof: a box's signed distance is 1-Lipschitz in the point and a
    /// lower bound of the signed distance to the obstacle inside it, so from
    /// `centre` every other fixed obstacle is at least `others − |centre − at|`
    /// away. When `warm`'s obstacle is nearer than that by more than the
    /// rounding slack, it is the unique least cost, nothing else comes within
    /// rounding of it, and the cold search (which prunes a box only at a cost
    /// at or above a cost it has found) reaches and returns it.
    pub fn nearest_warm(&self, centre: Vec2, radius: f64, warm: &mut WarmStart) -> Option<Nearest> {
        let fixed = self.fixed_warm(centre, warm);
        self.with_moving(fixed, centre, radius)
    }

    /// The fixed search of [`ObstacleMap::nearest_warm`].
    fn fixed_warm(&self, centre: Vec2, warm: &mut WarmStart) -> Option<(usize, Candidate)> {
        if warm.obstacle < self.shapes.len() {
            if let Some(c) = self.measure(warm.obstacle, centre) {
                let moved = (centre - warm.at).length();
                let finite = |x: f64| if x.is_finite() { x.abs() } else { 0.0 };
                let slack = WARM_SLACK
                    * (1.0
                        + self.scale
                        + centre.abs().max_element()
                        + warm.at.abs().max_element()
                        + finite(c.signed_distance)
                        + finite(warm.others));
                if c.signed_distance + 8.0 * slack < warm.others - moved {
                    return Some((warm.obstacle, c));
                }
            }
        }
        let hint = (warm.obstacle < self.shapes.len()).then_some(warm.obstacle);
        let found = self.fixed_from(centre, hint);
        *warm = match &found {
            Some((j, _)) => WarmStart {
                obstacle: *j,
                at: centre,
                others: self.others_from(centre, *j),
            },
            None => WarmStart::default(),
        };
        found
    }

    /// The least box cost from `centre` of the fixed obstacles other than
    /// `except` (+∞ when there are none): exact, as a child's box never costs
    /// less than its parent's.
    fn others_from(&self, centre: Vec2, except: usize) -> f64 {
        self.bvh
            .find_best(
                f64::MAX,
                |node, _| signed_box_distance(&node.aabb(), centre),
                |leaf, _| {
                    (self.fixed[leaf as usize] != except)
                        .then(|| BoxCost(signed_box_distance(&self.leaves[leaf as usize], centre)))
                },
            )
            .map_or(f64::INFINITY, |(_, b)| b.0)
    }

    /// The fixed obstacle nearest to `centre`: the cold search's, warm from `hint` when it can.
    fn fixed_from(&self, centre: Vec2, hint: Option<usize>) -> Option<(usize, Candidate)> {
        hint.and_then(|h| self.warm_fixed(centre, h))
            .or_else(|| self.cold(&self.bvh, &|leaf| self.fixed[leaf as usize], centre))
    }

    /// The nearest of `fixed` and the moving obstacles (ties to the lower
    /// index), as the disc of `radius` at `centre` perceives it.
    fn with_moving(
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
    fn cold(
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

    /// The cold search of the fixed BVH bounded by fixed obstacle `hint`'s
    /// cost: `Some(answer)` only when it is the cold search's answer; `None`
    /// when the hint is not a fixed obstacle or the bounded search cannot
    /// vouch for its answer (the caller then searches cold).
    ///
    /// Why equal: parry's `find_best` visits nodes in an order fixed by the
    /// node costs alone (the bound only prunes), accepts a leaf only when its
    /// cost is strictly below the best so far and never re-checks a popped
    /// node's own cost. A child's box lies inside its parent's, so its
    /// (rounded) [`signed_box_distance`] is never smaller. With any bound
    /// B > d0 (d0 the hint's cost), let l* be the first leaf the cold search
    /// accepts below B (if there is none, neither search finds one).
    /// Until then the bounded search has accepted nothing and holds best = B;
    /// if it reaches l* it accepts it and from there both searches hold the
    /// same best and visit the same nodes (whatever the bounded one pruned
    /// has box costs ≥ B > best, as do all its descendants). It misses l* only
    /// if a box above l* costs ≥ B, while l*'s own box costs at most
    /// cost(l*) + rounding < B + slack: a box cost in [B, B + slack), which is
    /// flagged, and then the answer is not trusted. Mathematically the box
    /// cost is a lower bound (outside: the distance to the box is at most the
    /// distance to anything in it; inside: the depth in the box is at least
    /// the depth in a shape inside it; polylines are never "inside" here, as
    /// parry only says so for oriented ones), so the slack needs to cover
    /// rounding only. B is d0 + 4 slack, not the float after d0: then the
    /// hint, its exact ties and the near ties of a lattice (a box cost a few
    /// ulps above d0) all lie below B, clear of the band.
    fn warm_fixed(&self, centre: Vec2, hint: usize) -> Option<(usize, Candidate)> {
        if hint >= self.shapes.len()
            || (!self.moving.is_empty()
                && self.moving.binary_search_by_key(&hint, |m| m.index).is_ok())
        {
            return None;
        }
        let d0 = self.measure(hint, centre)?.signed_distance;
        let slack = WARM_SLACK * (1.0 + self.scale + centre.abs().max_element() + d0.abs());
        let bound = (d0 + 4.0 * slack).next_up();
        let near_miss = Cell::new(false);
        let found = self.bvh.find_best(
            bound,
            |node, _| {
                let cost = signed_box_distance(&node.aabb(), centre);
                if cost >= bound && cost < bound + slack {
                    near_miss.set(true);
                }
                cost
            },
            |leaf, _| self.measure(self.fixed[leaf as usize], centre),
        );
        match found {
            Some((leaf, c)) if !near_miss.get() => Some((self.fixed[leaf as usize], c)),
            _ => None,
        }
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
    fn measure(&self, index: usize, centre: Vec2) -> Option<Candidate> {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A box cost inside the near-miss band above the warm bound makes the
    /// warm search decline (the caller then searches cold); just below or
    /// above the band it answers.
    #[test]
    fn a_box_cost_in_the_near_miss_band_sends_the_search_back_cold() {
        let centre = Vec2::new(0.0, 0.0);
        let at = |x: f64| Obstacle::Point { at: [x, 0.0] };
        let probe = |other: f64| {
            let map = ObstacleMap::new(&[at(10.0), at(other), at(-500.0), at(700.0)]);
            let d0 = map.measure(0, centre).unwrap().signed_distance;
            let slack = WARM_SLACK * (1.0 + map.scale + d0.abs());
            (map.warm_fixed(centre, 0).map(|(j, _)| j), d0, slack)
        };
        let (_, d0, slack) = probe(20.0);
        // A point's box is the point: its box cost is its distance.
        let (inside, ..) = probe(d0 + 4.5 * slack);
        assert_eq!(inside, None, "a box cost in the band");
        assert_eq!(probe(d0 + 6.0 * slack).0, Some(0), "above the band");
        assert_eq!(
            probe(d0 + 2.0 * slack).0,
            Some(0),
            "below the bound: a near tie"
        );
        assert_eq!(probe(20.0).0, Some(0));
    }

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

    /// A reproducible stream of numbers in [0, 1) (splitmix64).
    struct Stream(u64);

    impl Stream {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        }
        fn range(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * self.next()
        }
        fn index(&mut self, n: usize) -> usize {
            ((self.next() * n as f64) as usize).min(n - 1)
        }
    }

    /// A grid of points and one of equal circles (exact ties between
    /// neighbours), then random circles, rotated rectangles, convex polygons
    /// and polylines over the same area.
    fn field(s: &mut Stream) -> Vec<Obstacle> {
        let mut out = Vec::new();
        for i in 0..12 {
            for j in 0..12 {
                out.push(Obstacle::Point {
                    at: [2.0 * i as f64, 2.0 * j as f64],
                });
                out.push(Obstacle::Circle {
                    at: [30.0 + 3.0 * i as f64, 3.0 * j as f64],
                    radius: 0.5,
                });
            }
        }
        for _ in 0..150 {
            let at = [s.range(-10.0, 70.0), s.range(-10.0, 45.0)];
            out.push(match s.index(4) {
                0 => Obstacle::Circle {
                    at,
                    radius: s.range(0.0, 2.0),
                },
                1 => Obstacle::Rectangle {
                    at,
                    size: [s.range(0.1, 4.0), s.range(0.1, 4.0)],
                    angle: s.range(-3.2, 3.2),
                },
                2 => {
                    let (r, a0, count) = (s.range(0.3, 2.0), s.range(0.0, 6.0), 3 + s.index(4));
                    let points = (0..count)
                        .map(|k| {
                            let a = a0 + k as f64 * std::f64::consts::TAU / count as f64;
                            [at[0] + r * libm::cos(a), at[1] + r * libm::sin(a)]
                        })
                        .collect::<Vec<_>>();
                    Obstacle::Polygon { points }
                }
                _ => Obstacle::Polyline {
                    points: (0..2 + s.index(4))
                        .map(|k| {
                            [
                                at[0] + k as f64 * s.range(0.2, 2.0),
                                at[1] + s.range(-1.5, 1.5),
                            ]
                        })
                        .collect(),
                },
            });
        }
        out
    }

    /// Where agents stand: on the grids' ties (cell centres, edge midpoints,
    /// on the points themselves, circle centres), inside and near shapes, anywhere.
    fn positions(s: &mut Stream, obstacles: &[Obstacle]) -> Vec<Vec2> {
        let mut out = Vec::new();
        for i in 0..11 {
            for j in 0..11 {
                let (x, y) = (2.0 * i as f64, 2.0 * j as f64);
                out.extend([
                    Vec2::new(x + 1.0, y + 1.0),
                    Vec2::new(x + 1.0, y),
                    Vec2::new(x, y),
                    Vec2::new(30.0 + 1.5 * i as f64 * 2.0 + 1.5, 3.0 * j as f64 + 1.5),
                    Vec2::new(30.0 + 3.0 * i as f64, 3.0 * j as f64),
                ]);
            }
        }
        for o in obstacles {
            let c = match o {
                Obstacle::Point { at }
                | Obstacle::Circle { at, .. }
                | Obstacle::Rectangle { at, .. } => Vec2::from(*at),
                Obstacle::Polygon { points } | Obstacle::Polyline { points } => {
                    Vec2::from(points[0])
                }
            };
            out.push(c);
            out.push(c + Vec2::new(s.range(-2.0, 2.0), s.range(-2.0, 2.0)));
        }
        for _ in 0..2000 {
            out.push(Vec2::new(s.range(-30.0, 90.0), s.range(-30.0, 65.0)));
        }
        out
    }

    fn bits(n: Option<Nearest>) -> Option<(usize, u64, [u64; 2], [u64; 2])> {
        n.map(|n| {
            (
                n.obstacle,
                n.clearance.to_bits(),
                [n.away.x.to_bits(), n.away.y.to_bits()],
                [n.velocity.x.to_bits(), n.velocity.y.to_bits()],
            )
        })
    }

    #[test]
    fn a_warm_search_returns_the_cold_searchs_answer_bit_for_bit() {
        use crate::geometry::Motion;
        let mut s = Stream(12);
        let obstacles = field(&mut s);
        let n = obstacles.len();
        let mut trajectories = vec![None; n];
        // One moving obstacle: a hint naming it is ignored by the fixed search.
        trajectories[7] = Motion {
            velocity: Some([0.5, 0.25]),
            ..Motion::default()
        }
        .trajectory();
        let mut moving_map = ObstacleMap::with_motion(&obstacles, &trajectories);
        moving_map.move_to(3.0);
        let (mut warm, mut ties, mut compared) = (0, 0, 0);
        for m in [ObstacleMap::new(&obstacles), moving_map] {
            for q in positions(&mut s, &obstacles) {
                let radius = [0.0, 0.25, 0.5][s.index(3)];
                let cold = m.nearest(q, radius);
                let far = q + Vec2::new(s.range(-40.0, 40.0), s.range(-40.0, 40.0));
                let stale = m.nearest(far, radius).map(|f| f.obstacle);
                let right = cold.map(|c| c.obstacle);
                // Every obstacle tied with the answer (same clearance, another index).
                let tied = (0..n).filter(|&j| {
                    Some(j) != right
                        && m.measure(j, q).map(|c| c.signed_distance - radius)
                            == cold.map(|c| c.clearance)
                });
                let hints: Vec<Option<usize>> =
                    [right, stale, Some(s.index(n + 10)), Some(n + 3), None]
                        .into_iter()
                        .chain(tied.map(Some))
                        .collect();
                for (k, &hint) in hints.iter().enumerate() {
                    assert_eq!(
                        bits(m.nearest_from(q, radius, hint)),
                        bits(cold),
                        "at {q:?}, hint {hint:?}"
                    );
                    compared += 1;
                    ties += usize::from(k >= 5);
                }
                // The warm path itself answers (not only the cold fallback).
                if let (Some(h), Some(c)) = (right, cold) {
                    if let Some((j, w)) = m.warm_fixed(q, h) {
                        assert_eq!(j, c.obstacle);
                        assert_eq!(
                            (w.signed_distance - radius).to_bits(),
                            c.clearance.to_bits()
                        );
                        warm += 1;
                    }
                }
            }
        }
        let queries = 2 * (5 * 121 + 2 * n + 2000);
        assert!(compared > 5 * queries, "{compared}");
        assert!(ties > 500, "only {ties} hints tied with the answer");
        assert!(
            warm * 10 > queries * 9,
            "the warm search answered {warm} of {queries}"
        );
    }

    #[test]
    fn a_kept_warm_start_follows_moving_agents_with_the_cold_answers() {
        use crate::geometry::Motion;
        let mut s = Stream(5);
        let obstacles = field(&mut s);
        let mut trajectories = vec![None; obstacles.len()];
        trajectories[3] = Motion {
            velocity: Some([-0.5, 0.0]),
            ..Motion::default()
        }
        .trajectory();
        let mut moving_map = ObstacleMap::with_motion(&obstacles, &trajectories);
        let (mut skipped, mut steps) = (0, 0);
        for (pass, m) in [
            ObstacleMap::new(&obstacles),
            ObstacleMap::new(&obstacles[..1]),
        ]
        .into_iter()
        .enumerate()
        {
            let mut starts = positions(&mut s, &obstacles);
            starts.truncate(starts.len() / 3);
            for (k, start) in starts.into_iter().enumerate() {
                // Random headings, and along the point grid's lines of exact ties
                // (y = 1 is equidistant from its rows 0 and 1 all the way).
                let step = match k % 3 {
                    0 => Vec2::new(0.25, 0.0),
                    _ => Vec2::new(s.range(-1.0, 1.0), s.range(-1.0, 1.0)) * 0.05,
                };
                let start = if k % 3 == 0 {
                    Vec2::new(-3.0, 1.0 + 2.0 * (k % 11) as f64)
                } else {
                    start
                };
                let radius = [0.0, 0.5][k % 2];
                let (mut warm, mut q) = (WarmStart::default(), start);
                for t in 0..120 {
                    // Now and then a jump, far or back.
                    q += if t % 40 == 39 { step * -300.0 } else { step };
                    let before = warm;
                    let got = m.nearest_warm(q, radius, &mut warm);
                    assert_eq!(
                        bits(got),
                        bits(m.nearest(q, radius)),
                        "at {q:?} from {before:?}"
                    );
                    if pass == 0 {
                        skipped +=
                            usize::from(before.obstacle != usize::MAX && warm.at == before.at);
                        steps += 1;
                    }
                }
            }
        }
        assert!(
            skipped * 10 > steps * 6,
            "the search was skipped {skipped} times of {steps}"
        );
        // With moving obstacles the fixed part is skipped and the moving one still searched.
        let mut warm = WarmStart::default();
        for t in 0..200 {
            moving_map.move_to(t as f64 * 0.1);
            let q = Vec2::new(4.1 + 0.01 * t as f64, 5.3);
            let got = moving_map.nearest_warm(q, 0.1, &mut warm);
            assert_eq!(bits(got), bits(moving_map.nearest(q, 0.1)), "at {q:?}");
        }
    }

    #[test]
    fn empty_map_sees_nothing() {
        assert!(ObstacleMap::new(&[]).nearest(Vec2::ZERO, 0.5).is_none());
    }
}
