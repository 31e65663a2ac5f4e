//! Read-only views of a simulation between ticks, for programs that embed
//! it (the Python package's `Simulation`): the bodies' state now, the
//! formation's desired points at any time, and the last tick's records.

use super::{AgentTick, Simulation};
use crate::math::Vec2;
use crate::world::reference::Reference;

impl Simulation {
    /// Ticks stepped so far (`k` of the next tick).
    pub fn ticks_done(&self) -> u64 {
        self.k
    }

    /// Every agent's true position and velocity now, at [`Simulation::time`]:
    /// what the next tick reads at step 1 (before any sensor noise).
    /// `q` and `v` must have one slot per agent.
    pub fn state(&self, q: &mut [Vec2], v: &mut [Vec2]) {
        self.physics.read(q, v);
    }

    /// Each agent's desired point `P_i(t)` at time `t`, into `out` (one slot
    /// per agent). Builds the formation's reference from the world each call
    /// (a few allocations of n points): a view, not the controller's state.
    pub fn desired_points(&self, t: f64, out: &mut [Vec2]) {
        let reference = Reference::new(&self.world);
        for (i, p) in out.iter_mut().enumerate() {
            *p = reference.desired_point(i, t);
        }
    }

    /// The records of the last tick stepped (what the log holds for it);
    /// defaults (zeros, no obstacle) before the first.
    pub fn last_tick(&self) -> &[AgentTick] {
        &self.ticks
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::World;

    #[test]
    fn the_state_now_is_what_the_next_tick_reads() {
        let mut sim = Simulation::new(World::default_world());
        let n = sim.world.agents.len();
        let (mut q, mut v) = (vec![Vec2::ZERO; n], vec![Vec2::ZERO; n]);
        for _ in 0..10 {
            sim.step().unwrap();
        }
        sim.state(&mut q, &mut v);
        assert_eq!(sim.ticks_done(), 10);
        let tick = sim.step().unwrap();
        for (i, a) in tick.agents.iter().enumerate() {
            assert_eq!((a.q, a.v), (q[i], v[i]), "agent {i}");
        }
        // And the last tick's records are the tick just returned.
        let recorded: Vec<AgentTick> = sim.last_tick().to_vec();
        let tick = recorded[0];
        let mut desired = vec![Vec2::ZERO; n];
        sim.desired_points(10.0 * sim.world.simulation.dt, &mut desired);
        assert_eq!(desired[0], tick.desired);
        assert!(
            sim.last_tick()[0].near.is_some(),
            "the default world has obstacles"
        );
    }
}
