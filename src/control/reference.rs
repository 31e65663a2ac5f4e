//! The formation's reference trajectory: the desired points `P_i(t)` and the
//! desired barycenter `b_d(t)` of step 3.

use super::missions::mean;
use crate::math::Vec2;
use crate::world::World;

/// The desired formation moving at its constant velocity.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// `p_i`, the desired points at t = 0.
    points: Vec<Vec2>,
    /// `mean_i p_i`.
    mean_point: Vec2,
    /// `V`.
    velocity: Vec2,
}

impl Reference {
    pub fn new(world: &World) -> Reference {
        let points: Vec<Vec2> = world
            .formation
            .points
            .iter()
            .map(|&p| Vec2::from(p))
            .collect();
        Reference {
            mean_point: mean(&points),
            points,
            velocity: Vec2::from(world.formation.velocity),
        }
    }

    /// `V`.
    pub fn velocity(&self) -> Vec2 {
        self.velocity
    }

    /// `p_i − mean p`: the formation in the barycenter frame.
    pub fn offsets(&self) -> Vec<Vec2> {
        self.points.iter().map(|&p| p - self.mean_point).collect()
    }

    /// Desired point `P_i(t) = p_i + V·t` (the paper's `ρ_fd,i`).
    pub fn desired_point(&self, agent: usize, t: f64) -> Vec2 {
        self.points[agent] + self.velocity * t
    }

    /// Desired barycenter `b_d(t) = mean_i p_i + V·t`.
    pub fn desired_barycenter(&self, t: f64) -> Vec2 {
        self.mean_point + self.velocity * t
    }
}
