//! The regressor of Property 3 and the adaptive law (7).

use crate::math::Vec2;

/// `Θ = [mass, damping, g_x, g_y]`: the parameters the controller estimates.
pub type Theta = [f64; 4];

/// The 2×4 regressor `Y = [a | v | e_x | e_y]` (Property 3) of a body with mass m,
/// linear damping force `−d·v` and a constant force `−g`, evaluated at `(a, v)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Regressor {
    pub a: Vec2,
    pub v: Vec2,
}

impl Regressor {
    /// `Y Θ = m·a + d·v + g`.
    pub fn apply(&self, theta: &Theta) -> Vec2 {
        theta[0] * self.a + theta[1] * self.v + Vec2::new(theta[2], theta[3])
    }

    /// `Yᵀ x`.
    pub fn transpose_apply(&self, x: Vec2) -> Theta {
        [self.a.dot(x), self.v.dot(x), x.x, x.y]
    }
}

/// The adaptive law's tuning: `Γ⁻¹ = adapt_gain·I`, leakage γ, and the bounds of Property 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveLaw {
    pub gain: f64,
    pub leakage: f64,
    pub min: Theta,
    pub max: Theta,
}

impl AdaptiveLaw {
    /// One explicit Euler step of (7), `Θ̂ ← Θ̂ + dt(−Γ⁻¹ Yᵀσ − γΘ̂)`, skipped when
    /// `frozen` (the force saturated this tick), then projected onto `[min, max]`.
    pub fn update(&self, theta: &mut Theta, y: &Regressor, sigma: Vec2, dt: f64, frozen: bool) {
        if !frozen {
            let grad = y.transpose_apply(sigma);
            for (th, g) in theta.iter_mut().zip(grad) {
                *th += dt * (-self.gain * g - self.leakage * *th);
            }
        }
        for (th, (lo, hi)) in theta.iter_mut().zip(self.min.iter().zip(&self.max)) {
            *th = th.clamp(*lo, *hi);
        }
    }
}

/// The true parameter vector of a body: `g = −bias`, since the bias is a force on it.
#[cfg(any(test, feature = "report"))] // drawn by the report only
pub fn true_theta(mass: f64, damping: f64, bias: [f64; 2]) -> Theta {
    [mass, damping, -bias[0], -bias[1]]
}

/// The true `Θ` of a world's agent, the value its estimate should approach.
#[cfg(any(test, feature = "report"))] // drawn by the report only
pub fn agent_true_theta(agent: &crate::world::Agent) -> Theta {
    true_theta(agent.mass, agent.damping, agent.bias)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regressor_reproduces_the_model() {
        let (m, d, bias) = (1.5, 0.3, [0.5, -0.5]);
        let y = Regressor {
            a: Vec2::new(0.7, -1.2),
            v: Vec2::new(2.0, 0.25),
        };
        let expected = m * y.a + d * y.v - Vec2::new(bias[0], bias[1]);
        assert!((y.apply(&true_theta(m, d, bias)) - expected).length() < 1e-12);
        // Yᵀ is the adjoint of Y: ⟨YΘ, x⟩ = ⟨Θ, Yᵀx⟩.
        let theta = [0.3, -2.0, 1.0, 4.0];
        let x = Vec2::new(-0.4, 0.9);
        let lhs = y.apply(&theta).dot(x);
        let yt = y.transpose_apply(x);
        let rhs: f64 = (0..4).map(|k| theta[k] * yt[k]).sum();
        assert!((lhs - rhs).abs() < 1e-12);
    }

    fn law() -> AdaptiveLaw {
        AdaptiveLaw {
            gain: 0.5,
            leakage: 0.001,
            min: [0.2, 0.0, -5.0, -5.0],
            max: [5.0, 5.0, 5.0, 5.0],
        }
    }

    #[test]
    fn update_descends_and_respects_bounds() {
        let y = Regressor {
            a: Vec2::new(1.0, 0.0),
            v: Vec2::ZERO,
        };
        let mut theta = [1.0, 0.0, 0.0, 0.0];
        // σ > 0 along a means the estimate of m was too large for this motion.
        law().update(&mut theta, &y, Vec2::new(1.0, 0.0), 0.01, false);
        assert!(theta[0] < 1.0);
        let mut big = [1.0, 0.0, 0.0, 0.0];
        law().update(&mut big, &y, Vec2::new(1e6, 0.0), 1.0, false);
        assert_eq!(big[0], 0.2, "projected onto theta_min");
    }

    #[test]
    fn frozen_update_only_projects() {
        let y = Regressor {
            a: Vec2::new(1.0, 1.0),
            v: Vec2::new(1.0, 1.0),
        };
        let mut theta = [1.0, 0.5, 0.1, 9.0];
        law().update(&mut theta, &y, Vec2::new(3.0, 3.0), 0.01, true);
        assert_eq!(theta, [1.0, 0.5, 0.1, 5.0]);
    }
}
