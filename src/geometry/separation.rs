//! Agents near each other: a BVH over the agents' discs, rebuilt each tick
//! (O(n log n)), answering each agent's nearest other agent by surface
//! distance `‖q_i − q_j‖ − r_i − r_j`. Used by the separation mission and the
//! `min_separation` check; never a pass over all pairs.

use rapier2d_f64::parry::bounding_volume::Aabb;
use rapier2d_f64::parry::partitioning::{Bvh, BvhBuildStrategy};
use rapier2d_f64::parry::query::PointQuery;

use super::Nearest;
use crate::math::Vec2;

/// The agents' discs at one tick.
pub(crate) struct AgentMap<'a> {
    positions: &'a [Vec2],
    radii: &'a [f64],
    bvh: Bvh,
}

impl<'a> AgentMap<'a> {
    /// A map of the agents with `included[i]` (all when `None`).
    pub fn new(positions: &'a [Vec2], radii: &'a [f64], included: Option<&[bool]>) -> Self {
        let leaves: Vec<Aabb> = positions
            .iter()
            .zip(radii)
            .enumerate()
            .map(|(i, (&q, &r))| {
                if included.is_none_or(|inc| inc[i]) {
                    Aabb::new(q - Vec2::splat(r), q + Vec2::splat(r))
                } else {
                    // Far outside anything: never a candidate.
                    Aabb::new(Vec2::splat(f64::MAX / 4.0), Vec2::splat(f64::MAX / 4.0))
                }
            })
            .collect();
        AgentMap {
            positions,
            radii,
            bvh: Bvh::from_leaves(BvhBuildStrategy::Binned, &leaves),
        }
    }

    /// Agent `i`'s nearest other agent in the map: the surface distance and its index.
    pub fn nearest(&self, i: usize, included: Option<&[bool]>) -> Option<(f64, usize)> {
        let q = self.positions[i];
        let (j, d) = self.bvh.find_best(
            f64::MAX,
            |node, _| node.aabb().distance_to_local_point(q, true),
            |leaf, _| {
                let j = leaf as usize;
                let ok = j != i && included.is_none_or(|inc| inc[j]);
                ok.then(|| (q - self.positions[j]).length() - self.radii[j])
            },
        )?;
        Some((d - self.radii[i], j as usize))
    }

    /// Agent `i`'s nearest other agent as a moving obstacle (`r̂` from it to
    /// `i`, its velocity from `velocities`).
    pub fn nearest_as_obstacle(
        &self,
        i: usize,
        included: Option<&[bool]>,
        velocities: &[Vec2],
    ) -> Option<Nearest> {
        let (clearance, j) = self.nearest(i, included)?;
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
/// agent's index (`None` alone).
pub(crate) fn nearest_agents(positions: &[Vec2], radii: &[f64], out: &mut [Option<(f64, usize)>]) {
    let map = AgentMap::new(positions, radii, None);
    crate::math::each_agent(out, |i, o| *o = map.nearest(i, None));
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
        let n = map.nearest_as_obstacle(0, Some(&live), &v).unwrap();
        assert_eq!(n.away, Vec2::new(-1.0, 0.0));
        assert_eq!(n.velocity, Vec2::new(-1.0, 0.0));
    }
}
