//! The warm start of step 2's search of the fixed obstacles: each agent
//! keeps what it found last tick ([`WarmStart`]), and the search is skipped
//! while that proves the same obstacle is still the only nearest one
//! ([`ObstacleMap::nearest_warm`]), or bounded by that obstacle's cost
//! ([`ObstacleMap::nearest_from`]). Either way the answer is the cold
//! search's of `nearest.rs`, bit for bit (the argument is at `warm_fixed`).

use std::cell::Cell;

use rapier2d_f64::parry::partitioning::BvhLeafCost;

use super::bounds::{signed_box_distance, WARM_SLACK};
use super::nearest::Candidate;
use super::{Nearest, ObstacleMap};
use crate::math::Vec2;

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

impl ObstacleMap {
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Obstacle;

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

    /// A reproducible stream of numbers in [0, 1) (splitmix64).
    struct Stream(u64);

    impl Stream {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            crate::math::unit_interval(z ^ (z >> 31))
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
}
