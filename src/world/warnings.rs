//! Worlds that are valid but cannot do what they say: a time after the end
//! of the run, a formation point no agent can reach, a step too coarse for
//! the gains. Each is a located warning that `validate` and `run` print and
//! the run writes to `/events`; none stops a run (a `--duration` override
//! may make a phase late on purpose, and the log's own world must load).

use super::reference::Reference;
use super::validate::Problems;
use super::{ControllerKind, World};
use crate::geometry::ObstacleMap;
use crate::math::{show, Vec2};

/// Warn when `dt` exceeds this share of `step_bound`. Measured on one
/// agent driven 11 m to rest with the default gains: with m = 0.25, 1 and
/// 4 kg (bounds 0.100, 0.253, 0.409 s) the last settling dt was 0.03, 0.15
/// and 0.4 s and the first failing one 0.05, 0.2 and 0.5 s, so 0.4 of the
/// bound warns before every failure seen.
pub(crate) const STABLE_DT_SHARE: f64 = 0.4;

/// Every warning of a world that passed validation, as `(key, message)`.
pub(crate) fn warnings(w: &World) -> Problems {
    let mut out = Problems::new();
    late_times(w, &mut out);
    resting_points_inside_obstacles(w, &mut out);
    coarse_step(w, &mut out);
    cbf_unused(w, &mut out);
    out
}

/// What the `cbf` law cannot use in a world, said once rather than ignored.
fn cbf_unused(w: &World, out: &mut Problems) {
    if w.controller.kind != ControllerKind::Cbf {
        return;
    }
    if w.network.is_distributed() {
        out.push((
            "network".into(),
            "is not used by `cbf`: it tracks the centralised reference P_i(t), V(t) (only `network.sensing_range` limits what it perceives)".into(),
        ));
    }
}

/// Phases, `settle_by`, `settle_within` and `fail_at` at or after the end of the run.
fn late_times(w: &World, out: &mut Problems) {
    let end = w.simulation.duration;
    let after_end = format!(
        "at or after the end of the run (`simulation.duration` = {} s)",
        show(end)
    );
    for (k, phase) in w.formation.phases.iter().enumerate() {
        if phase.at >= end {
            out.push((
                format!("formation.phases[{k}].at"),
                format!(
                    "is {} s, {}: the phase never starts",
                    show(phase.at),
                    after_end
                ),
            ));
        }
    }
    if let Some(t) = w.checks.settle_by.filter(|&t| t >= end) {
        out.push((
            "checks.settle_by".into(),
            format!(
                "is {} s, {}: it only asks that the agents settle before the run ends",
                show(t),
                after_end
            ),
        ));
    }
    if let Some(limit) = w.checks.settle_within {
        // The last phase that starts within the run (the formation as written starts at 0).
        let start = w
            .formation
            .phases
            .iter()
            .map(|p| p.at)
            .filter(|&at| at < end)
            .fold(0.0, f64::max);
        if start + limit >= end {
            out.push((
                "checks.settle_within".into(),
                format!(
                    "is {} s, but the run ends {} s after the last phase starts (at {} s): that phase is judged on less than its window",
                    show(limit),
                    show(end - start),
                    show(start)
                ),
            ));
        }
    }
    for (i, a) in w.agents.iter().enumerate() {
        if let Some(t) = a.fail_at.filter(|&t| t >= end) {
            out.push((
                format!("agents[{i}].fail_at"),
                format!("is {} s, {}: the agent never fails", show(t), after_end),
            ));
        }
    }
}

/// Where the formation comes to rest (its velocity zero at the end of the
/// run), each agent's point must leave room for the agent outside every
/// fixed obstacle, or that agent can never settle.
fn resting_points_inside_obstacles(w: &World, out: &mut Problems) {
    let fixed: Vec<usize> = (0..w.obstacles.len())
        .filter(|&j| w.motions[j].is_fixed())
        .collect();
    if fixed.is_empty() || w.agents.is_empty() {
        return;
    }
    let reference = Reference::new(w);
    let end = w.simulation.duration;
    if reference.velocity_at(end) != Vec2::ZERO {
        return;
    }
    let shapes: Vec<_> = fixed.iter().map(|&j| w.obstacles[j].clone()).collect();
    let map = ObstacleMap::new(&shapes);
    let mut near = Vec::new();
    for (i, a) in w.agents.iter().enumerate() {
        let p = reference.desired_point(i, end);
        map.within(p, a.radius, 0.0, &mut near);
        near.sort_by_key(|n| n.obstacle);
        if let Some(n) = near.iter().find(|n| n.clearance < 0.0) {
            let j = fixed[n.obstacle];
            out.push((
                format!("formation.points[{i}]"),
                format!(
                    "puts agent {i} at rest at [{}, {}], inside obstacle {j} ({}) with its radius {} m: the agent can never reach it",
                    show(p.x),
                    show(p.y),
                    w.obstacles[j].kind(),
                    show(a.radius)
                ),
            ));
        }
    }
}

/// The largest stable step of agent `a`'s discrete closed loop, s.
///
/// With the estimate exact, the law (steps 5-9) feeds the velocity back with
/// gain `c_σ + d + m·(c1 + c2·ζ1 + k)`: `c_σ` from `σ`, `d` the damping,
/// and through `m·aν` the derivative of the sliding surface's `c1·q̃ +
/// c2·β(q̃)` (slope `ζ1 = (2 − r)ε^(r−1)` at its steepest, inside ε) and of
/// the motion mission's reference `vm = −k·q` (k the larger mission gain).
/// Explicit Euler on `m·v̇ = −g·v` is stable only for `dt < 2m/g`.
pub(crate) fn step_bound(w: &World, mass: f64, damping: f64) -> f64 {
    let k = &w.controller;
    if k.kind == ControllerKind::Apf {
        // A PD law: the velocity is fed back with gain `kd + d`.
        return 2.0 * mass / (k.apf.kd + damping);
    }
    if k.kind == ControllerKind::Cbf {
        // A PD law on the acceleration, the damping cancelled: gain `kd` per unit mass.
        return 2.0 / k.cbf.kd;
    }
    let surface = match k.kind {
        ControllerKind::Nftsm | ControllerKind::Orca => {
            let r = k.r();
            k.c1 + k.c2 * (2.0 - r) * k.eps.powf(r - 1.0)
        }
        // The baseline drops c2 (and c_s).
        ControllerKind::Asymptotic | ControllerKind::Apf | ControllerKind::Cbf => k.c1,
    };
    let motion = match k.kind {
        // The reference velocity feeds back the position with ORCA's preferred-velocity gain.
        ControllerKind::Orca => k.orca.gain,
        _ => w.missions.formation.gain.max(w.missions.barycenter.gain),
    };
    2.0 * mass / (k.c_sigma + damping + mass * (surface + motion))
}

/// A `dt` near or past the step bound of the lightest-bounded agent.
fn coarse_step(w: &World, out: &mut Problems) {
    // The law steps once per control tick: with a `control_rate`, its step is the control period.
    let dt = w.control_period();
    let worst = w
        .agents
        .iter()
        .enumerate()
        .map(|(i, a)| (i, step_bound(w, a.mass, a.damping)))
        .min_by(|a, b| a.1.total_cmp(&b.1));
    let Some((i, bound)) = worst else { return };
    if bound.is_finite() && dt > STABLE_DT_SHARE * bound {
        let a = &w.agents[i];
        let (key, shown) = match w.simulation.control_rate {
            Some(rate) => (
                "simulation.control_rate",
                format!("is {} Hz, a control period of {} s", show(rate), show(dt)),
            ),
            None => ("simulation.dt", format!("is {} s", show(dt))),
        };
        out.push((
            key.into(),
            format!(
                "{shown}, above {STABLE_DT_SHARE} × the step bound {} s of agent {i} (2m/(c_sigma + d + m·(c1 + c2·ζ1 + k)) with m = {} kg, d = {} N·s/m): the discrete law may oscillate or not settle; expected dt ≤ {}",
                digits4(bound),
                show(a.mass),
                show(a.damping),
                digits4(STABLE_DT_SHARE * bound)
            ),
        ));
    }
}

/// `v` to 4 significant digits, shown as a message shows numbers.
fn digits4(v: f64) -> String {
    show(format!("{v:.3e}").parse().unwrap_or(v))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn world(controller: &str) -> World {
        let text = format!(
            "name = \"t\"\n[simulation]\nduration = 1.0\n[controller]\n{controller}\n\
             [formation]\npoints = [[0.0, 0.0]]\nvelocity = [0.0, 0.0]\n\
             [[agents]]\nstart = [0.0, 0.0]\n"
        );
        World::parse(&text, "t.toml").unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn orcas_step_bound_has_the_nftsm_surface_and_its_own_preferred_velocity_gain() {
        let w = world("kind = \"orca\"\n[controller.orca]\ngain = 10.0");
        let k = &w.controller;
        let zeta1 = (2.0 - k.r()) * k.eps.powf(k.r() - 1.0);
        let expected = 2.0 / (k.c_sigma + (k.c1 + k.c2 * zeta1 + 10.0));
        assert!((step_bound(&w, 1.0, 0.0) - expected).abs() < 1e-15);
        // The missions' gains (0.5) do not enter: the NSB law's bound is larger.
        assert!(step_bound(&world("kind = \"nftsm\""), 1.0, 0.0) > 1.1 * expected);
    }
}
