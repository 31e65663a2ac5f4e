//! The avoidance mission's switching and rows (step 4, and "Missions beyond
//! the paper"): hysteresis, the braking margin, the task velocity of one
//! obstacle (18) with its velocity, and the sidestep with the side it keeps.
//! Separation uses the same rules with agents as moving obstacles.
//! The model, step by step: `docs/model.md`.

use crate::geometry::Nearest;
use crate::math::Vec2;
use crate::world::{RepulsionDefaults, RepulsionParams};

/// The avoidance mission error `ρ̃_o,i = max(d − c_i, 0) + ‖v_i − v_o,i‖` (section 3.2).
pub fn avoidance_error(safe_distance: f64, clearance: f64, relative_speed: f64) -> f64 {
    (safe_distance - clearance).max(0.0) + relative_speed
}

/// `Δ*_i` of (18), as the paper writes it. Undefined (0/0) when `ρ̃_o,i = 0`;
/// the controller uses [`avoidance_speed`] instead, which this is tested against.
#[cfg(test)]
fn delta_star(rho: f64, speed: f64, q_tilde_norm: f64, beta_norm: f64, c1: f64, c2: f64) -> f64 {
    let x = rho * rho;
    let y = -2.0 * rho * (speed + c1 * q_tilde_norm + c2 * beta_norm);
    let z = -speed * speed
        + c1 * c1 * q_tilde_norm * q_tilde_norm
        + c2 * c2 * beta_norm * beta_norm
        + 2.0 * c1 * speed * q_tilde_norm
        + 2.0 * c2 * speed * beta_norm
        + 2.0 * c1 * c2 * q_tilde_norm * beta_norm;
    // The discriminant is exactly 0 when b = 0; keep rounding from making it negative.
    (-y + (y * y + 4.0 * x * z).max(0.0).sqrt()) / (2.0 * x)
}

/// `u_i = ρ̃_o,i Δ*_i` from (18) in closed form: `a + b + sqrt(2b² + 4ab)` with
/// `a = ‖v_i‖`, `b = c1‖q̃_i‖ + c2‖β(q̃_i)‖`. Finite where (18) divides 0 by 0.
pub fn avoidance_speed(speed: f64, q_tilde_norm: f64, beta_norm: f64, c1: f64, c2: f64) -> f64 {
    let a = speed;
    let b = c1 * q_tilde_norm + c2 * beta_norm;
    a + b + (2.0 * b * b + 4.0 * a * b).sqrt()
}

/// The parameters of one avoidance-like mission (obstacles or other agents).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Repulsion {
    /// `d`, m.
    pub safe: f64,
    /// `d_act`, m.
    pub activation: f64,
    /// `d_rel`, m.
    pub release: f64,
    /// `ϱ`.
    pub robustness: f64,
    /// The reference's `accel_limit` when braking is on (`None`: no margin).
    pub braking_accel: Option<f64>,
    /// κ of the sidestep (0 = off).
    pub sidestep: f64,
}

impl Repulsion {
    /// The rule of a world's `[missions.avoidance]` or `[missions.separation]`;
    /// braking decelerates at the reference's `accel_limit` (none when it is inf).
    pub fn from_params<D: RepulsionDefaults>(
        p: &RepulsionParams<D>,
        accel_limit: f64,
    ) -> Repulsion {
        Repulsion {
            safe: p.safe_distance,
            activation: p.activation_distance,
            release: p.release(),
            robustness: p.robustness,
            braking_accel: (p.braking && accel_limit.is_finite()).then_some(accel_limit),
            sidestep: p.sidestep,
        }
    }

    /// The braking margin `b_i = max(0, −r̂ᵀ(v − v_o))² / (2·accel_limit)`: the
    /// distance the agent needs to stop its approach.
    pub fn braking_margin(&self, away: Vec2, v_rel: Vec2) -> f64 {
        match self.braking_accel {
            Some(a) => {
                let closing = (-away.dot(v_rel)).max(0.0);
                closing * closing / (2.0 * a)
            }
            None => 0.0,
        }
    }

    /// The hysteresis of step 4: on when `c < d_act + b`, off when
    /// `c > d_rel + b`, else as before; `previous = None` at tick 0 (on iff
    /// `c < d_act`). The margin raises both thresholds, so the band keeps its
    /// width at any closing speed.
    pub fn switch(&self, previous: Option<bool>, clearance: f64, margin: f64) -> bool {
        let Some(was_on) = previous else {
            return clearance < self.activation;
        };
        if clearance < self.activation + margin {
            true
        } else if clearance > self.release + margin {
            false
        } else {
            was_on
        }
    }

    /// The task of one obstacle: its row `r̂` and speed
    /// `s = u + ϱ ρ̃_o + r̂ᵀ v_o` with `u = ρ̃_o Δ*` of (18) in closed form, on
    /// the relative velocity. The clearance then grows at `u + ϱ ρ̃_o`
    /// whatever the obstacle does.
    pub fn row(&self, near: &Nearest, v: Vec2, e: &Tracking) -> (Vec2, f64) {
        let v_rel = v - near.velocity;
        let relative_speed = v_rel.length();
        let rho = avoidance_error(self.safe, near.clearance, relative_speed);
        let u = avoidance_speed(relative_speed, e.q_tilde_norm, e.beta_norm, e.c1, e.c2);
        (
            near.away,
            u + self.robustness * rho + near.away.dot(near.velocity),
        )
    }
}

/// The inner-loop error terms of `b = c1‖q̃‖ + c2‖β(q̃)‖` in (18).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Tracking {
    pub q_tilde_norm: f64,
    pub beta_norm: f64,
    pub c1: f64,
    pub c2: f64,
}

/// The side a sidestep keeps (step 4): `sign` is `h_i`, `+1` along `r̂` turned
/// +90°, `−1` the other way, chosen once for `obstacle`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct KeptSide {
    pub obstacle: usize,
    pub sign: f64,
}

/// Drops the kept side on any tick, mission on or off, once the lower-priority
/// velocity `x` no longer points into the nearest obstacle, or the nearest
/// obstacle is another one. Kept across activations, it stops an agent whose
/// goal lies behind a wall from being pulled back to the middle between them.
pub(crate) fn release_side(side: &mut Option<KeptSide>, nearest: Option<&Nearest>, x: Vec2) {
    let Some(kept) = *side else { return };
    let still = nearest.is_some_and(|n| n.obstacle == kept.obstacle && n.away.dot(x) < 0.0);
    if !still {
        *side = None;
    }
}

/// The sidestep of step 4: what of the lower-priority velocity `x` survives
/// the row `r̂` of `near`, `t = (I − r̂r̂ᵀ)x`. When `x` points into the obstacle
/// and `‖t‖ < κ‖x‖` a side is chosen once (from `t`'s sign, `+1` on a tie) and
/// kept; while kept, `t` is at least `κ‖x‖` along that side and never back.
pub(crate) fn sidestep(side: &mut Option<KeptSide>, near: &Nearest, x: Vec2, kappa: f64) -> Vec2 {
    let away = near.away;
    let t = x - away * away.dot(x);
    if kappa <= 0.0 || away.dot(x) >= 0.0 {
        return t;
    }
    let min = kappa * x.length();
    let perp = Vec2::new(-away.y, away.x);
    let along = t.dot(perp);
    if side.is_none() && t.length() < min {
        // The tie tolerance keeps rounding in `t` from choosing the side.
        let sign = if along < -1e-6 * min { -1.0 } else { 1.0 };
        *side = Some(KeptSide {
            obstacle: near.obstacle,
            sign,
        });
    }
    match side {
        Some(kept) => perp * (kept.sign * min.max(kept.sign * along)),
        None => t,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_avoidance_speed_equals_equation_18() {
        let (c1, c2) = (1.0, 0.5);
        let mut checked = 0;
        for &rho in &[1e-3, 0.2, 1.0, 3.7, 12.0] {
            for &speed in &[0.0, 0.4, 2.0, 8.0] {
                for &qt in &[0.0, 1e-4, 0.05, 1.5] {
                    for &beta in &[0.0, 0.01, 0.3, 2.0] {
                        let closed = avoidance_speed(speed, qt, beta, c1, c2);
                        let paper = rho * delta_star(rho, speed, qt, beta, c1, c2);
                        assert!(
                            (closed - paper).abs() <= 1e-9 * closed.abs().max(1.0),
                            "ρ̃={rho} a={speed} q̃={qt} β={beta}: {closed} vs {paper}"
                        );
                        checked += 1;
                    }
                }
            }
        }
        assert_eq!(checked, 5 * 4 * 4 * 4);
        // Where (18) is 0/0 the closed form is still finite.
        assert!(delta_star(0.0, 1.0, 0.1, 0.1, c1, c2).is_nan());
        assert!(avoidance_speed(1.0, 0.1, 0.1, c1, c2).is_finite());
    }

    fn rule(release: f64, braking: bool) -> Repulsion {
        Repulsion {
            safe: 5.0,
            activation: 8.0,
            release,
            robustness: 0.5,
            braking_accel: braking.then_some(10.0),
            sidestep: 0.2,
        }
    }

    #[test]
    fn hysteresis_keeps_its_state_inside_the_band() {
        let r = rule(9.0, false);
        assert!(!r.switch(None, 8.5, 0.0));
        assert!(r.switch(None, 7.9, 0.0));
        assert!(r.switch(Some(true), 8.5, 0.0), "stays on in the band");
        assert!(!r.switch(Some(false), 8.5, 0.0), "stays off in the band");
        assert!(!r.switch(Some(true), 9.1, 0.0));
        // release = activation is the single threshold.
        let single = rule(8.0, false);
        assert!(!single.switch(Some(true), 8.01, 0.0));
        assert!(single.switch(Some(false), 7.99, 0.0));
    }

    #[test]
    fn braking_raises_both_thresholds_by_the_stopping_distance() {
        let r = rule(9.0, true);
        let away = Vec2::new(-1.0, 0.0);
        // Closing at 8 m/s with 10 m/s²: 3.2 m to stop.
        let b = r.braking_margin(away, Vec2::new(8.0, 0.0));
        assert!((b - 3.2).abs() < 1e-12);
        assert_eq!(
            r.braking_margin(away, Vec2::new(-8.0, 0.0)),
            0.0,
            "moving away"
        );
        assert!(r.switch(Some(false), 11.0, b), "11 < 8 + 3.2");
        assert!(
            r.switch(Some(true), 12.1, b),
            "the band keeps its width: on up to 9 + 3.2"
        );
        assert!(!r.switch(Some(false), 12.1, b), "and stays off in it");
        assert!(!r.switch(Some(true), 12.3, b));
        assert_eq!(
            rule(9.0, false).braking_margin(away, Vec2::new(8.0, 0.0)),
            0.0
        );
    }

    #[test]
    fn the_row_cancels_the_obstacles_own_motion() {
        let r = rule(9.0, false);
        let near = |velocity| Nearest {
            obstacle: 0,
            clearance: 6.0,
            away: Vec2::new(0.0, 1.0),
            velocity,
        };
        let v = Vec2::new(1.0, 0.0);
        let e = Tracking {
            q_tilde_norm: 0.1,
            beta_norm: 0.2,
            c1: 1.0,
            c2: 0.5,
        };
        let (_, still) = r.row(&near(Vec2::ZERO), v, &e);
        // Obstacle and agent moving together: same relative state, plus its speed along r̂.
        let (_, moving) = r.row(&near(Vec2::new(0.0, 2.0)), v + Vec2::new(0.0, 2.0), &e);
        assert!((moving - still - 2.0).abs() < 1e-12, "{still} {moving}");
    }

    fn obstacle(id: usize, away: Vec2) -> Nearest {
        Nearest {
            obstacle: id,
            clearance: 4.0,
            away,
            velocity: Vec2::ZERO,
        }
    }

    #[test]
    fn sidestep_breaks_the_head_on_tie_on_the_plus_90_side_and_leaves_the_rest() {
        let n = obstacle(0, Vec2::new(-1.0, 0.0));
        // Head-on: r̂ turned +90° is −ŷ here, and the side is kept.
        let mut side = None;
        let t = sidestep(&mut side, &n, Vec2::new(2.0, 0.0), 0.2);
        assert!((t - Vec2::new(0.0, -0.4)).length() < 1e-12, "{t:?}");
        assert_eq!(side.map(|s| s.sign), Some(1.0));
        // A small tangential part chooses its own side, lengthened to κ‖x‖.
        let mut side = None;
        let x = Vec2::new(2.0, 0.1);
        let t = sidestep(&mut side, &n, x, 0.2);
        assert!((t.y - 0.2 * x.length()).abs() < 1e-12 && t.x.abs() < 1e-12);
        assert_eq!(side.map(|s| s.sign), Some(-1.0));
        // Moving away, or κ = 0: the plain projection and no side.
        let mut side = None;
        assert_eq!(
            sidestep(&mut side, &n, Vec2::new(-2.0, 0.1), 0.2),
            Vec2::new(0.0, 0.1)
        );
        assert_eq!(
            sidestep(&mut side, &n, Vec2::new(2.0, 0.0), 0.0),
            Vec2::ZERO
        );
        assert_eq!(side, None);
        // A large tangential part is kept as it is, with no side chosen.
        let t = sidestep(&mut side, &n, Vec2::new(2.0, 1.0), 0.2);
        assert_eq!((t, side), (Vec2::new(0.0, 1.0), None));
    }

    #[test]
    fn a_kept_side_never_turns_back_when_the_motion_crosses_the_axis() {
        let n = obstacle(3, Vec2::new(-1.0, 0.0));
        let mut side = None;
        // Chosen on the −ŷ side (+90° of r̂) at the tie ...
        sidestep(&mut side, &n, Vec2::new(2.0, 0.0), 0.2);
        // ... the motion then pulls back across the axis (+ŷ): still −ŷ, at κ‖x‖.
        let x = Vec2::new(2.0, 0.3);
        release_side(&mut side, Some(&n), x);
        let t = sidestep(&mut side, &n, x, 0.2);
        assert!(
            (t - Vec2::new(0.0, -0.2 * x.length())).length() < 1e-12,
            "{t:?}"
        );
        // Faster along the kept side than κ‖x‖: that speed is kept.
        let x = Vec2::new(2.0, -1.0);
        let t = sidestep(&mut side, &n, x, 0.2);
        assert!((t - Vec2::new(0.0, -1.0)).length() < 1e-12, "{t:?}");
    }

    #[test]
    fn the_side_is_kept_while_off_and_dropped_when_the_motion_clears_or_the_obstacle_changes() {
        let n = obstacle(3, Vec2::new(-1.0, 0.0));
        let keep = |side: &mut Option<KeptSide>| {
            *side = Some(KeptSide {
                obstacle: 3,
                sign: -1.0,
            })
        };
        let mut side = None;
        keep(&mut side);
        release_side(&mut side, Some(&n), Vec2::new(1.0, 0.5));
        assert!(side.is_some(), "still heading into obstacle 3");
        release_side(&mut side, Some(&n), Vec2::new(0.0, 1.0));
        assert_eq!(side, None, "no longer points into it (r̂ᵀx = 0)");
        keep(&mut side);
        release_side(&mut side, Some(&obstacle(4, n.away)), Vec2::new(1.0, 0.0));
        assert_eq!(side, None, "another obstacle is the nearest");
        keep(&mut side);
        release_side(&mut side, None, Vec2::new(1.0, 0.0));
        assert_eq!(side, None, "no obstacle perceived");
    }
}
