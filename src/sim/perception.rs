//! Step 2 of the spec: what each agent perceives. The nearest obstacle (and,
//! with `max_active` ≥ 2, every obstacle in reach) from parry; failed agents
//! as moving obstacles; with separation, the nearest other live agent (on
//! the agents' tree the simulation keeps and refits, O(n)). All through
//! BVHs, never a pass over all pairs.

use super::Simulation;
use crate::geometry::{AgentMap, Nearest};
use crate::math::{each_agent, each_agent_pair};
use crate::world::MissionKind;

/// Slack on comparing a tick's time with `fail_at` (k·dt carries rounding).
const TIME_SLACK: f64 = 1e-9;

impl Simulation {
    /// Marks the agents whose `fail_at` has come; returns the ones failing now.
    pub(super) fn update_live(&mut self, t: f64) -> Vec<usize> {
        let mut failing = Vec::new();
        for (i, a) in self.world.agents.iter().enumerate() {
            let failed = a.fail_at.is_some_and(|f| t + TIME_SLACK >= f);
            if failed && self.live[i] {
                failing.push(i);
            }
            self.live[i] = !failed;
        }
        failing
    }

    /// Fills `near`, `around` and `near_agent` from the positions just read.
    pub(super) fn perceive(&mut self) {
        let stacked = self.world.missions.avoidance.max_active() > 1;
        let obstacle_speed = self.obstacles.max_speed();
        let (obstacles, controller) = (&self.obstacles, &*self.controller);
        let (q, v, radii) = (&self.q_true, &self.v_true, &self.radii);
        // Per agent, into its own slots (on rayon's threads for many agents).
        each_agent_pair(&mut self.near, &mut self.warm, |i, near, warm| {
            *near = obstacles.nearest_warm(q[i], radii[i], warm);
        });
        if stacked {
            each_agent(&mut self.around, |i, around| {
                let reach = controller.reach(v[i], obstacle_speed);
                obstacles.within(q[i], radii[i], reach, around);
            });
        }
        if self.live.iter().any(|&l| !l) {
            self.perceive_failed();
        }
        if self
            .world
            .missions
            .priority
            .contains(&MissionKind::Separation)
        {
            let map = self
                .agent_tree
                .map(&self.q_true, &self.radii, Some(&self.live));
            let (live, v) = (&self.live, &self.v_true);
            each_agent(&mut self.near_agent, |i, near_agent| {
                // Last tick's neighbour (still in the slot) starts the search.
                let hint = near_agent.map(|n| n.obstacle);
                *near_agent = if live[i] {
                    map.nearest_as_obstacle(i, Some(live), v, hint)
                } else {
                    None
                };
            });
        }
    }

    /// `[network] sensing_range`: what the controller is handed has nothing
    /// farther than the range (the record keeps the true nearest obstacle, so
    /// clearances and contacts are still measured). Returns whether it applies.
    pub(super) fn limit_sensing(&mut self) -> bool {
        let range = self.world.network.sensing_range;
        if !range.is_finite() {
            return false;
        }
        let seen = |n: &Option<Nearest>| n.filter(|n| n.clearance <= range);
        self.sensed.clear();
        self.sensed.extend(self.near.iter().map(seen));
        for around in &mut self.around {
            around.retain(|n| n.clearance <= range);
        }
        for n in &mut self.near_agent {
            *n = seen(n);
        }
        true
    }

    /// Failed agents are moving obstacles (circles of their radius) to the
    /// live ones; failed agent `j` is named obstacle `obstacles.len() + j`.
    fn perceive_failed(&mut self) {
        let failed = &mut self.failed;
        failed.clear();
        failed.extend(self.live.iter().map(|&l| !l));
        let map = AgentMap::new(&self.q_true, &self.radii, Some(failed));
        let first_id = self.world.obstacles.len();
        let stacked = self.world.missions.avoidance.max_active() > 1;
        let (live, failed, v, controller) =
            (&self.live, &self.failed, &self.v_true, &*self.controller);
        // Per live agent, into its own slots (on rayon's threads for many agents).
        each_agent_pair(&mut self.near, &mut self.around, |i, near, around| {
            if !live[i] {
                return;
            }
            let Some(mut n) = map.nearest_as_obstacle(i, Some(failed), v, None) else {
                return;
            };
            n.obstacle += first_id;
            if near.is_none_or(|o: Nearest| n.clearance < o.clearance) {
                *near = Some(n);
            }
            if stacked {
                let reach = controller.reach(v[i], v[n.obstacle - first_id].length());
                if n.clearance < reach {
                    // `around` is sorted by (clearance, index): insert in place.
                    let at = around.partition_point(|a| {
                        a.clearance
                            .total_cmp(&n.clearance)
                            .then(a.obstacle.cmp(&n.obstacle))
                            .is_lt()
                    });
                    around.insert(at, n);
                }
            }
        });
    }
}
