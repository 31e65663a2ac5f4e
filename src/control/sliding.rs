//! The nonsingular fast terminal sliding surface (5), step 6 of the spec.

use crate::math::{sig, Vec2};

/// The exponents and gains of the sliding surface `σ = q̃̇ + c1 q̃ + c2 β(q̃)` (5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    pub c1: f64,
    pub c2: f64,
    /// `r = r1/r2`, 1/2 < r < 1.
    pub r: f64,
    /// `ε`, where β switches from `sig^r` to its quadratic continuation.
    pub eps: f64,
    /// `ζ1 = (2−r) ε^{r−1}` and `ζ2 = (r−1) ε^{r−2}` of β's inner branch (5).
    zeta1: f64,
    zeta2: f64,
}

/// What the surface gives the control law for one agent in one tick (step 6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceState {
    pub beta: Vec2,
    /// `q̇_ν = q̇_r − c1 q̃ − c2 β`.
    pub v_nu: Vec2,
    /// `q̈_ν = q̈_r − c1 q̃̇ − c2 β̇`.
    pub a_nu: Vec2,
    /// `σ = q̇ − q̇_ν`.
    pub sigma: Vec2,
}

impl Surface {
    pub fn new(c1: f64, c2: f64, r: f64, eps: f64) -> Surface {
        Surface {
            c1,
            c2,
            r,
            eps,
            zeta1: (2.0 - r) * crate::math::pow(eps, r - 1.0),
            zeta2: (r - 1.0) * crate::math::pow(eps, r - 2.0),
        }
    }

    /// β of one coordinate (5): `sig^r(x)` outside ε, `ζ1 x + ζ2 sig²(x)` inside.
    pub fn beta(&self, x: f64) -> f64 {
        if x.abs() > self.eps {
            sig(x, self.r)
        } else {
            self.zeta1 * x + self.zeta2 * x * x.abs()
        }
    }

    /// β̇ of one coordinate (the time derivative below (5)), given `ẋ` and
    /// `beta = β(x)`. Outside ε, `r |x|^{r−1} ẋ` is computed as `r (β/x) ẋ`:
    /// `β/x = |x|^r / |x|` reuses β's power instead of a second one (the law's
    /// largest cost), and `|x| > ε` keeps the divisor away from zero.
    pub fn beta_dot(&self, x: f64, beta: f64, x_dot: f64) -> f64 {
        if x.abs() > self.eps {
            self.r * (beta / x) * x_dot
        } else {
            self.zeta1 * x_dot + 2.0 * self.zeta2 * x.abs() * x_dot
        }
    }

    /// β applied to each coordinate of `q̃`.
    pub fn beta2(&self, q_tilde: Vec2) -> Vec2 {
        Vec2::new(self.beta(q_tilde.x), self.beta(q_tilde.y))
    }

    /// Step 6: `β`, `q̇_ν`, `q̈_ν` and `σ` from the tracking error and the shaped reference.
    #[cfg(test)]
    pub fn evaluate(&self, q_tilde: Vec2, v: Vec2, v_r: Vec2, a_r: Vec2) -> SurfaceState {
        self.evaluate_with_beta(q_tilde, self.beta2(q_tilde), v, v_r, a_r)
    }

    /// Step 6 (`β`, `q̇_ν`, `q̈_ν`, `σ`) with `β = beta2(q̃)` already computed.
    pub fn evaluate_with_beta(
        &self,
        q_tilde: Vec2,
        beta: Vec2,
        v: Vec2,
        v_r: Vec2,
        a_r: Vec2,
    ) -> SurfaceState {
        let q_tilde_dot = v - v_r;
        let beta_dot = Vec2::new(
            self.beta_dot(q_tilde.x, beta.x, q_tilde_dot.x),
            self.beta_dot(q_tilde.y, beta.y, q_tilde_dot.y),
        );
        let v_nu = v_r - self.c1 * q_tilde - self.c2 * beta;
        let a_nu = a_r - self.c1 * q_tilde_dot - self.c2 * beta_dot;
        SurfaceState {
            beta,
            v_nu,
            a_nu,
            sigma: v - v_nu,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn surface() -> Surface {
        Surface::new(1.0, 0.5, 5.0 / 7.0, 0.01)
    }

    #[test]
    fn beta_is_continuous_at_eps() {
        let s = surface();
        for side in [1.0, -1.0] {
            let at = side * s.eps;
            let inside = s.beta(at);
            let outside = s.beta(at * (1.0 + 1e-12));
            assert!((inside - sig(at, s.r)).abs() < 1e-12, "β(±ε) = sig^r(±ε)");
            assert!((inside - outside).abs() < 1e-9);
        }
    }

    #[test]
    fn beta_is_c1_at_eps() {
        let s = surface();
        let h = 1e-9;
        for side in [1.0, -1.0] {
            let at = side * s.eps;
            // One-sided difference quotients from inside and from outside agree
            // with each other and with r ε^{r−1}, the slope of sig^r at ε.
            let left = (s.beta(at) - s.beta(at - side * h)) / h * side;
            let right = (s.beta(at + side * h) - s.beta(at)) / h * side;
            let slope = s.r * crate::math::pow(s.eps, s.r - 1.0);
            assert!((left - slope).abs() / slope < 1e-5, "{left} vs {slope}");
            assert!((right - slope).abs() / slope < 1e-5, "{right} vs {slope}");
            // β̇ matches the slope on both branches.
            assert!((s.beta_dot(at, s.beta(at), 1.0) - slope).abs() / slope < 1e-12);
            let out = at * (1.0 + 1e-12);
            assert!((s.beta_dot(out, s.beta(out), 1.0) - slope).abs() / slope < 1e-9);
        }
    }

    #[test]
    fn beta_dot_is_the_derivative_of_beta() {
        let s = surface();
        for x in [-0.5, -0.02, -0.004, 0.0, 0.003, 0.009, 0.2, 3.0] {
            let h = 1e-7;
            let numeric = (s.beta(x + h) - s.beta(x - h)) / (2.0 * h);
            let analytic = s.beta_dot(x, s.beta(x), 1.0);
            // …and the power computed anew, outside ε.
            if x.abs() > s.eps {
                let power = s.r * crate::math::pow(x.abs(), s.r - 1.0);
                assert!(
                    (analytic - power).abs() <= 4.0 * f64::EPSILON * power,
                    "{x}"
                );
            }
            assert!(
                (numeric - analytic).abs() < 1e-5 * analytic.abs().max(1.0),
                "{x}"
            );
        }
    }

    #[test]
    fn beta_has_no_singularity_at_zero() {
        // sig^r has infinite slope at 0; the inner branch keeps β̇ finite (nonsingular).
        let s = surface();
        assert!(s.beta_dot(0.0, 0.0, 1.0).is_finite());
        assert!(
            (s.beta_dot(0.0, 0.0, 1.0) - (2.0 - s.r) * crate::math::pow(s.eps, s.r - 1.0)).abs()
                < 1e-12
        );
    }

    #[test]
    fn sigma_vanishes_on_the_reference() {
        let s = surface();
        let vr = Vec2::new(2.0, -1.0);
        let st = s.evaluate(Vec2::ZERO, vr, vr, Vec2::ZERO);
        assert_eq!(st.sigma, Vec2::ZERO);
        assert_eq!(st.v_nu, vr);
    }
}
