//! The control law (6) and its saturation: step 8 of the spec.

use super::adaptation::{Regressor, Theta};
use crate::math::{sig2, Vec2};

/// The gains of the reaching part of (6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LawGains {
    pub c_sigma: f64,
    pub c_s: f64,
    /// `s = s1/s2`, 0 < s < 1.
    pub s: f64,
}

/// The force of one agent in one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Force {
    /// `τ_i`, after saturation.
    pub tau: Vec2,
    /// Some component of `τ_raw` was clamped to `max_force`.
    pub saturated: bool,
}

/// Control law (6): `τ_raw = −c_σ σ − c_s sig^s(σ) + Y Θ̂`, then clamped per
/// component to `±max_force` (the paper's `‖τ‖∞ ≤ 20 N`).
///
/// A non-finite raw force is passed on as it is, for the run to stop on it:
/// clamping would quietly turn NaN into a bound.
pub(crate) fn control_law(
    sigma: Vec2,
    y: &Regressor,
    theta: &Theta,
    gains: LawGains,
    max_force: f64,
) -> Force {
    let raw = -gains.c_sigma * sigma - gains.c_s * sig2(sigma, gains.s) + y.apply(theta);
    if !raw.is_finite() {
        return Force {
            tau: raw,
            saturated: false,
        };
    }
    let tau = raw.clamp(Vec2::splat(-max_force), Vec2::splat(max_force));
    Force {
        tau,
        saturated: tau != raw,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GAINS: LawGains = LawGains {
        c_sigma: 4.0,
        c_s: 2.0,
        s: 0.6,
    };
    const STILL: Regressor = Regressor {
        a: Vec2::ZERO,
        v: Vec2::ZERO,
    };

    #[test]
    fn reaching_part_opposes_sigma() {
        let f = control_law(
            Vec2::new(0.5, -2.0),
            &STILL,
            &[1.0, 0.0, 0.0, 0.0],
            GAINS,
            20.0,
        );
        assert!(f.tau.x < 0.0 && f.tau.y > 0.0);
        assert!(!f.saturated);
    }

    #[test]
    fn feedforward_cancels_the_estimated_bias_force() {
        let f = control_law(Vec2::ZERO, &STILL, &[1.0, 0.0, 1.5, -3.0], GAINS, 20.0);
        assert_eq!(f.tau, Vec2::new(1.5, -3.0));
    }

    #[test]
    fn saturation_clamps_each_component_and_says_so() {
        let f = control_law(
            Vec2::new(-10.0, 0.1),
            &STILL,
            &[1.0, 0.0, 0.0, 0.0],
            GAINS,
            20.0,
        );
        assert_eq!(f.tau.x, 20.0);
        assert!(f.tau.y.abs() < 20.0);
        assert!(f.saturated);
    }

    #[test]
    fn a_non_finite_force_is_not_clamped_into_a_bound() {
        let f = control_law(
            Vec2::new(f64::NAN, 0.0),
            &STILL,
            &[1.0, 0.0, 0.0, 0.0],
            GAINS,
            20.0,
        );
        assert!(f.tau.x.is_nan());
    }
}
