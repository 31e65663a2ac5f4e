//! Agents near each other: a BVH over the agents' discs answering each
//! agent's nearest other agent by surface distance `‖q_i − q_j‖ − r_i − r_j`.
//! Used by the separation mission and the `min_separation` check; never a
//! pass over all pairs. A one-off map builds its tree (O(n log n)); the
//! simulation keeps one [`AgentTree`] and refits it each tick (O(n)).

use std::borrow::Cow;
use std::cell::Cell;

use rapier2d_f64::parry::bounding_volume::Aabb;
use rapier2d_f64::parry::partitioning::{Bvh, BvhBuildStrategy, BvhWorkspace};
use rapier2d_f64::parry::query::PointQuery;

use super::bounds::{coordinate_scale, WARM_SLACK};
use super::Nearest;
use crate::math::Vec2;

/// The agents' discs at one tick.
pub(crate) struct AgentMap<'a> {
    positions: &'a [Vec2],
    radii: &'a [f64],
    bvh: Cow<'a, Bvh>,
    /// The largest coordinate magnitude of an included disc's box.
    scale: f64,
    /// The largest radius of an included disc.
    max_radius: f64,
}

/// Each agent's disc box, in agent order; an agent not `included` gets a box
/// far outside anything (never a candidate), so leaf `i` is always agent `i`.
/// Written into `out` (emptied first), so a kept tree reuses one buffer.
fn disc_boxes(positions: &[Vec2], radii: &[f64], included: Option<&[bool]>, out: &mut Vec<Aabb>) {
    out.clear();
    out.extend(
        positions
            .iter()
            .zip(radii)
            .enumerate()
            .map(|(i, (&q, &r))| {
                if included.is_none_or(|inc| inc[i]) {
                    Aabb::new(q - Vec2::splat(r), q + Vec2::splat(r))
                } else {
                    Aabb::new(Vec2::splat(f64::MAX / 4.0), Vec2::splat(f64::MAX / 4.0))
                }
            }),
    );
}

/// The largest radius of the included discs (0 when none is).
fn included_max_radius(radii: &[f64], included: Option<&[bool]>) -> f64 {
    radii
        .iter()
        .enumerate()
        .filter(|&(i, _)| included.is_none_or(|inc| inc[i]))
        .fold(0.0, |m, (_, &r)| m.max(r))
}

/// The largest coordinate magnitude of the included discs' boxes.
fn included_scale(leaves: &[Aabb], included: Option<&[bool]>) -> f64 {
    coordinate_scale(
        leaves
            .iter()
            .enumerate()
            .filter(|&(i, _)| included.is_none_or(|inc| inc[i]))
            .map(|(_, b)| b),
    )
}

/// Refits a kept tree takes before it is built afresh: a tree only refitted
/// keeps the grouping of the agents where it was built, and its boxes grow
/// loose as agents move apart (slower searches, never other answers).
const REFITS_PER_BUILD: u32 = 50;

/// The agents' BVH kept from one tick to the next. Agents move little in a
/// tick, so moving its leaves and refitting the boxes above them (O(n)) costs
/// a fraction of a new build (O(n log n)); it is built afresh when the agents
/// or the included set change, and after [`REFITS_PER_BUILD`] refits. The
/// searches give the same answers in either tree, but for exact ties
/// between neighbours, which each tree breaks in its own (deterministic) way.
#[derive(Default)]
pub(crate) struct AgentTree {
    bvh: Bvh,
    workspace: BvhWorkspace,
    /// The agent count and included set the tree was built for.
    built_for: Option<(usize, Option<Vec<bool>>)>,
    refits: u32,
    /// This tick's disc boxes (kept: no allocation per tick).
    leaves: Vec<Aabb>,
}

impl AgentTree {
    /// This tick's map of the agents with `included[i]` (all when `None`).
    pub fn map<'a>(
        &'a mut self,
        positions: &'a [Vec2],
        radii: &'a [f64],
        included: Option<&[bool]>,
    ) -> AgentMap<'a> {
        disc_boxes(positions, radii, included, &mut self.leaves);
        let leaves = &self.leaves;
        let same_agents = self
            .built_for
            .as_ref()
            .is_some_and(|(n, inc)| *n == leaves.len() && inc.as_deref() == included);
        if same_agents && self.refits < REFITS_PER_BUILD && !leaves.is_empty() {
            for (i, b) in leaves.iter().enumerate() {
                self.bvh.insert_or_update_partially(*b, i as u32, 0.0);
            }
            self.bvh.refit(&mut self.workspace);
            self.refits += 1;
        } else {
            self.bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, leaves);
            self.built_for = Some((leaves.len(), included.map(<[bool]>::to_vec)));
            self.refits = 0;
        }
        AgentMap {
            positions,
            radii,
            bvh: Cow::Borrowed(&self.bvh),
            scale: included_scale(leaves, included),
            max_radius: included_max_radius(radii, included),
        }
    }
}

impl<'a> AgentMap<'a> {
    /// A map of the agents with `included[i]` (all when `None`), on a tree of its own.
    pub fn new(positions: &'a [Vec2], radii: &'a [f64], included: Option<&[bool]>) -> Self {
        let mut leaves = Vec::with_capacity(positions.len());
        disc_boxes(positions, radii, included, &mut leaves);
        AgentMap {
            positions,
            radii,
            bvh: Cow::Owned(Bvh::from_leaves(BvhBuildStrategy::Binned, &leaves)),
            scale: included_scale(&leaves, included),
            max_radius: included_max_radius(radii, included),
        }
    }

    /// Agent `i`'s nearest other agent in the map: the surface distance and
    /// its index, by the cold search (what the tests compare the warm one with).
    #[cfg(test)]
    pub fn nearest(&self, i: usize, included: Option<&[bool]>) -> Option<(f64, usize)> {
        self.nearest_from(i, included, None)
    }

    /// The cold search's answer, bit for bit, searched from `hint` (the agent
    /// `i` found last tick, if any; any index is accepted, a wrong one only
    /// costs time).
    ///
    /// The search is bounded a little above the hint's cost d0 (B = d0 +
    /// 4 slack), as the obstacles' warm search is (the argument is at
    /// `ObstacleMap::warm_fixed`): a box cost in [B, B + slack) makes it
    /// fall back to the cold search. A disc's box distance is a lower bound
    /// of its surface distance except inside the disc, where the box says 0
    /// and the disc less: so only a bound above the slack is used.
    pub fn nearest_from(
        &self,
        i: usize,
        included: Option<&[bool]>,
        hint: Option<usize>,
    ) -> Option<(f64, usize)> {
        let (j, d) = hint.and_then(|h| self.warm(i, included, h)).or_else(|| {
            let q = self.positions[i];
            self.bvh.find_best(
                f64::MAX,
                |node, _| self.node_cost(node.aabb(), q),
                |leaf, _| self.leaf_cost(i, included, leaf as usize),
            )
        })?;
        Some((d - self.radii[i], j as usize))
    }

    /// A lower bound of the surface distance from `q` of any disc in `aabb`:
    /// the box's distance from `q`, except for a box holding `q`, where a
    /// disc may hold `q` too and be nearer than 0 (overlapping agents): there
    /// the bound is minus the largest radius, so the search never prunes
    /// the most overlapping disc.
    fn node_cost(&self, aabb: Aabb, q: Vec2) -> f64 {
        let d = aabb.distance_to_local_point(q, true);
        if d > 0.0 {
            d
        } else {
            -self.max_radius
        }
    }

    /// Agent `j`'s surface distance from agent `i`'s centre, when `j` counts.
    fn leaf_cost(&self, i: usize, included: Option<&[bool]>, j: usize) -> Option<f64> {
        let ok = j != i && included.is_none_or(|inc| inc[j]);
        ok.then(|| (self.positions[i] - self.positions[j]).length() - self.radii[j])
    }

    /// The search bounded from hint `h`: `Some` only when it is the cold one's answer.
    fn warm(&self, i: usize, included: Option<&[bool]>, h: usize) -> Option<(u32, f64)> {
        if h >= self.positions.len() {
            return None;
        }
        let q = self.positions[i];
        let d0 = self.leaf_cost(i, included, h)?;
        let slack = WARM_SLACK * (1.0 + self.scale + q.abs().max_element() + d0.abs());
        let bound = (d0 + 4.0 * slack).next_up();
        if bound <= slack {
            return None;
        }
        let near_miss = Cell::new(false);
        let found = self.bvh.find_best(
            bound,
            |node, _| {
                let cost = self.node_cost(node.aabb(), q);
                if cost >= bound && cost < bound + slack {
                    near_miss.set(true);
                }
                cost
            },
            |leaf, _| self.leaf_cost(i, included, leaf as usize),
        );
        found.filter(|_| !near_miss.get())
    }

    /// Agent `i`'s nearest other agent as a moving obstacle (`r̂` from it to
    /// `i`, its velocity from `velocities`).
    pub fn nearest_as_obstacle(
        &self,
        i: usize,
        included: Option<&[bool]>,
        velocities: &[Vec2],
        hint: Option<usize>,
    ) -> Option<Nearest> {
        let (clearance, j) = self.nearest_from(i, included, hint)?;
        let away = (self.positions[i] - self.positions[j])
            .try_normalize()
            .unwrap_or(Vec2::X);
        Some(Nearest {
            obstacle: j,
            clearance,
            away,
            velocity: velocities[j],
        })
    }
}

/// For each agent, the surface distance to its nearest other agent and that
/// agent's index (`None` alone). What `out` holds is the search's hint (the
/// answers are the same whatever it holds).
pub(crate) fn nearest_agents(positions: &[Vec2], radii: &[f64], out: &mut [Option<(f64, usize)>]) {
    let map = AgentMap::new(positions, radii, None);
    crate::math::each_agent(out, |i, o| {
        *o = map.nearest_from(i, None, o.map(|(_, j)| j))
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_agent_names_its_nearest_neighbour() {
        let q = [
            Vec2::new(0.0, 0.0),
            Vec2::new(3.0, 0.0),
            Vec2::new(10.0, 0.0),
        ];
        let mut out = [None; 3];
        nearest_agents(&q, &[0.5, 0.5, 1.0], &mut out);
        assert_eq!(out[0], Some((2.0, 1)));
        assert_eq!(out[1], Some((2.0, 0)));
        assert_eq!(out[2], Some((5.5, 1)));
        let mut alone = [Some((1.0, 7))];
        nearest_agents(&q[..1], &[0.5], &mut alone);
        assert_eq!(alone, [None]);
    }

    #[test]
    fn the_bvh_agrees_with_all_pairs_on_a_random_swarm() {
        // A deterministic scatter (no RNG needed): 400 agents of mixed radii.
        let n = 400;
        let q: Vec<Vec2> = (0..n)
            .map(|i| {
                let a = i as f64 * 2.399_963;
                Vec2::new(a.cos(), a.sin()) * (i as f64).sqrt() * 3.0
            })
            .collect();
        let r: Vec<f64> = (0..n).map(|i| 0.3 + (i % 5) as f64 * 0.1).collect();
        let mut out = vec![None; n];
        nearest_agents(&q, &r, &mut out);
        for i in 0..n {
            let brute = (0..n)
                .filter(|&j| j != i)
                .map(|j| ((q[i] - q[j]).length() - r[i] - r[j], j))
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .unwrap();
            let (d, _) = out[i].unwrap();
            assert!((d - brute.0).abs() < 1e-12, "agent {i}: {d} vs {brute:?}");
        }
    }

    #[test]
    fn a_warm_search_returns_the_cold_searchs_answer_bit_for_bit() {
        // A grid (exact ties between neighbours, overlapping discs at the
        // corners of some cells) and a scatter of mixed radii; some excluded.
        let mut q: Vec<Vec2> = (0..400)
            .map(|k| Vec2::new((k % 20) as f64 * 1.5, (k / 20) as f64 * 1.5))
            .collect();
        // A lattice of near ties (a few ulps apart), as a formation moving in step makes.
        q.extend((0..400).map(|k| {
            let wobble = ((k * 7) % 5) as f64 * 1e-14;
            Vec2::new(
                (k % 20) as f64 * 1.5 + 300.0 + wobble,
                (k / 20) as f64 * 1.5 - wobble,
            )
        }));
        q.extend((0..600).map(|i| {
            let a = i as f64 * 2.399_963;
            Vec2::new(a.cos(), a.sin()) * (i as f64).sqrt() * 1.7 + Vec2::new(75.0, 10.0)
        }));
        let n = q.len();
        let r: Vec<f64> = (0..n)
            .map(|i| {
                if i < 800 {
                    0.5
                } else {
                    0.2 + (i % 7) as f64 * 0.15
                }
            })
            .collect();
        let included: Vec<bool> = (0..n).map(|i| i % 13 != 5).collect();
        let (mut warm, mut ties, mut compared) = (0, 0, 0);
        for inc in [None, Some(&included[..])] {
            let map = AgentMap::new(&q, &r, inc);
            for i in 0..n {
                let cold = map.nearest(i, inc);
                let right = cold.map(|c| c.1);
                let tied = (0..n).filter(|&j| {
                    j != i
                        && Some(j) != right
                        && inc.is_none_or(|v| v[j])
                        && Some((q[i] - q[j]).length() - r[j] - r[i]) == cold.map(|c| c.0)
                });
                let hints: Vec<Option<usize>> = [
                    right,
                    Some((i * 7919) % n),
                    Some((i + 1) % n),
                    Some(i),
                    Some(n + 2),
                    None,
                ]
                .into_iter()
                .chain(tied.map(Some))
                .collect();
                for (k, &h) in hints.iter().enumerate() {
                    let got = map.nearest_from(i, inc, h);
                    assert_eq!(
                        got.map(|g| (g.0.to_bits(), g.1)),
                        cold.map(|c| (c.0.to_bits(), c.1)),
                        "agent {i}, hint {h:?}"
                    );
                    compared += 1;
                    ties += usize::from(k >= 6);
                }
                // How often the bounded search answers by itself (the right hint).
                if let (Some(j), Some(c)) = (right, cold) {
                    if let Some((l, d)) = map.warm(i, inc, j) {
                        assert_eq!((l as usize, (d - r[i]).to_bits()), (c.1, c.0.to_bits()));
                        warm += 1;
                    }
                }
            }
        }
        assert!(compared > 12 * n, "{compared}");
        assert!(ties > 1000, "only {ties} hints tied with the answer");
        assert!(
            warm * 10 > 2 * n * 9,
            "the bounded search found the answer {warm} times of {}",
            2 * n
        );
    }

    #[test]
    fn excluded_agents_are_never_nearest() {
        let q = [
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(5.0, 0.0),
        ];
        let r = [0.1; 3];
        let live = [true, false, true];
        let map = AgentMap::new(&q, &r, Some(&live));
        assert_eq!(map.nearest(0, Some(&live)).map(|n| n.1), Some(2));
        let v = [Vec2::ZERO, Vec2::ZERO, Vec2::new(-1.0, 0.0)];
        let n = map.nearest_as_obstacle(0, Some(&live), &v, None).unwrap();
        assert_eq!(n.away, Vec2::new(-1.0, 0.0));
        assert_eq!(n.velocity, Vec2::new(-1.0, 0.0));
    }

    #[test]
    fn a_kept_tree_answers_as_a_fresh_one_while_the_agents_move() {
        // A scatter whose agents drift apart, swirl and cross (some discs
        // overlapping) over 120 ticks, past a rebuild, with one agent
        // excluded from tick 40 on; both trees give the all-pairs distance.
        let n = 300;
        let start: Vec<Vec2> = (0..n)
            .map(|i| {
                let a = i as f64 * 2.399_963;
                Vec2::new(a.cos(), a.sin()) * (i as f64).sqrt() * 2.0
            })
            .collect();
        let r: Vec<f64> = (0..n).map(|i| 0.2 + (i % 4) as f64 * 0.1).collect();
        let mut tree = AgentTree::default();
        let (mut compared, mut refits, mut overlaps) = (0, 0, 0);
        for k in 0..120 {
            let t = k as f64 * 0.1;
            let q: Vec<Vec2> = start
                .iter()
                .enumerate()
                .map(|(i, &p)| {
                    let swirl = Vec2::new(-p.y, p.x) * (0.02 * t);
                    p * (1.0 + 0.01 * t) + swirl + Vec2::new((i % 3) as f64 - 1.0, 0.0) * t
                })
                .collect();
            let included: Vec<bool> = (0..n).map(|i| k < 40 || i != 17).collect();
            let inc = (k >= 40).then_some(&included[..]);
            let kept = tree.map(&q, &r, inc);
            let fresh = AgentMap::new(&q, &r, inc);
            for i in 0..n {
                let (a, b) = (kept.nearest(i, inc), fresh.nearest(i, inc));
                let (a, b) = (a.unwrap(), b.unwrap());
                let brute = (0..n)
                    .filter(|&j| j != i && inc.is_none_or(|v| v[j]))
                    .map(|j| (q[i] - q[j]).length() - r[j] - r[i])
                    .fold(f64::INFINITY, f64::min);
                overlaps += usize::from(brute < 0.0);
                assert_eq!(b.0.to_bits(), brute.to_bits(), "tick {k}, agent {i}");
                assert_eq!(a.0.to_bits(), b.0.to_bits(), "tick {k}, agent {i}");
                if a.1 != b.1 {
                    // Only an exact tie may name another agent.
                    let d = (q[i] - q[a.1]).length() - r[a.1] - r[i];
                    assert_eq!(d.to_bits(), b.0.to_bits(), "tick {k}, agent {i}");
                }
                assert!(
                    inc.is_none() || a.1 != 17,
                    "tick {k}: excluded agent 17 named"
                );
                compared += 1;
            }
            refits += usize::from(tree.refits > 0);
        }
        assert_eq!(compared, 120 * n);
        // Overlapping discs are where a box's distance is no bound of its disc's.
        assert!(overlaps > 100, "only {overlaps} overlapping agents");
        // Built at ticks 0, 40 (the included set changed) and 91 (after
        // REFITS_PER_BUILD refits); refitted at every other tick.
        assert_eq!(refits, 117);
    }
}
