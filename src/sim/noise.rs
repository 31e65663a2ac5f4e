//! Sensor noise (`[noise]`): what the controller reads is the true state plus
//! Gaussian noise, drawn from one ChaCha8 generator seeded by the world's
//! `seed`. The normal deviates come from the Box-Muller transform through
//! `libm`, so the same seed gives the same bytes on every machine.

use rand_chacha::ChaCha8Rng;
use rand_core::{RngCore, SeedableRng};

use crate::math::Vec2;
use crate::world::Noise;

/// The generator and the standard deviations.
pub(crate) struct Sensor {
    rng: ChaCha8Rng,
    position: f64,
    velocity: f64,
}

impl Sensor {
    pub fn new(noise: &Noise, seed: u64) -> Sensor {
        Sensor {
            rng: ChaCha8Rng::seed_from_u64(seed),
            position: noise.position,
            velocity: noise.velocity,
        }
    }

    /// A uniform deviate in (0, 1]: 53 random bits.
    fn uniform(&mut self) -> f64 {
        crate::math::unit_interval_above_zero(self.rng.next_u64())
    }

    /// A standard normal deviate (Box-Muller, one per two uniforms).
    fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        crate::math::box_muller(u1, u2)
    }

    /// Measured positions and velocities, agent by agent in order, each
    /// drawing `[q_x, q_y, v_x, v_y]`.
    pub fn measure(&mut self, q: &[Vec2], v: &[Vec2], q_out: &mut [Vec2], v_out: &mut [Vec2]) {
        for i in 0..q.len() {
            let dq = Vec2::new(self.normal(), self.normal()) * self.position;
            let dv = Vec2::new(self.normal(), self.normal()) * self.velocity;
            q_out[i] = q[i] + dq;
            v_out[i] = v[i] + dv;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deviates_have_the_stated_spread_and_repeat_with_the_seed() {
        let noise = Noise {
            position: 0.5,
            velocity: 2.0,
        };
        let (mut a, mut b, mut c) = (
            Sensor::new(&noise, 7),
            Sensor::new(&noise, 7),
            Sensor::new(&noise, 8),
        );
        let n = 20_000;
        let (mut sum, mut sq) = (0.0, 0.0);
        for _ in 0..n {
            let x = a.normal();
            assert_eq!(x, b.normal());
            sum += x;
            sq += x * x;
        }
        let (mean, var) = (sum / n as f64, sq / n as f64 - (sum / n as f64).powi(2));
        assert!(
            mean.abs() < 0.03 && (var - 1.0).abs() < 0.04,
            "{mean} {var}"
        );
        assert_ne!(a.normal(), c.normal());
        let (mut qm, mut vm) = ([Vec2::ZERO], [Vec2::ZERO]);
        a.measure(&[Vec2::ZERO], &[Vec2::ZERO], &mut qm, &mut vm);
        assert!(qm[0].length() < 5.0 && vm[0].length() < 20.0);
    }
}
