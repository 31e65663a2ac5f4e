//! The seam between the simulation and a control law: steps 3-9 of the spec.
//!
//! The simulation reads the agents (step 1), perceives (step 2), hands both to
//! a [`FormationController`] and applies the forces it returns (step 10). What
//! lies between is the law's own business: the NSB/NFTSM controller, its
//! asymptotic variant, the baselines and a user's law are all implementations.

use crate::geometry::Nearest;
use crate::math::Vec2;

/// What step 2 perceived, per agent.
#[derive(Debug, Clone, Copy)]
pub struct Perceived<'a> {
    /// The nearest obstacle by clearance.
    pub nearest: &'a [Option<Nearest>],
    /// With `max_active` ≥ 2: every obstacle within [`FormationController::reach`], nearest first.
    pub around: &'a [Vec<Nearest>],
    /// With separation: the nearest other live agent, as a moving obstacle.
    pub nearest_agent: &'a [Option<Nearest>],
    /// Which agents are alive (not failed, "Failed agents" of the spec).
    pub live: &'a [bool],
    /// With `[network]`: who hears whom this tick (`None`: the centralised mission).
    pub graph: Option<&'a crate::geometry::Graph>,
}

/// The formation's reference at one tick (`world::reference`).
#[derive(Debug, Clone, Copy)]
pub struct FormationRef<'a> {
    /// Each agent's desired point `P_i(t)`.
    pub desired: &'a [Vec2],
    /// `p_i − mean p` at `t`: the formation in the barycenter frame (all agents).
    pub offsets: &'a [Vec2],
    /// The desired barycenter `b_d(t)` (of all agents).
    pub barycenter: Vec2,
    /// Its velocity `V(t)`.
    pub velocity: Vec2,
}

/// Everything a law is given at one tick.
#[derive(Debug, Clone, Copy)]
pub struct ControlInput<'a> {
    /// The tick's time `k·dt`, s, and the tick `dt`, s.
    pub t: f64,
    pub dt: f64,
    /// The read positions and velocities (through the sensor, with `[noise]`).
    pub q: &'a [Vec2],
    pub v: &'a [Vec2],
    pub formation: FormationRef<'a>,
    /// What perception found, and which agents are alive.
    pub seen: Perceived<'a>,
    /// Each agent's force bound `max_force` (per component, N) and radius, m.
    pub max_force: &'a [f64],
    pub radius: &'a [f64],
}

/// What a law decided for one agent.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlOutput {
    /// The control force `τ_i`, N.
    pub force: Vec2,
    /// Some avoidance acted on this agent this tick.
    pub avoiding: bool,
    /// The force was clipped to the agent's bound.
    pub saturated: bool,
}

/// A formation control law at the spec's steps 3-9 boundary.
///
/// `Send + Sync` because perception asks [`FormationController::reach`] from
/// rayon's threads.
pub trait FormationController: Send + Sync {
    /// The law's name, as the log's metadata and the summary name it.
    fn name(&self) -> &str;

    /// The per-agent values the law logs each tick, in order (e.g. `"sigma.x"`):
    /// the log's `/controller` fields, so each is `field` or `group.field`
    /// (ASCII identifiers `[a-z_][a-z0-9_]*`, a group's members next to each
    /// other; [`check_logged_names`]).
    fn logged_names(&self) -> &[&'static str] {
        &[]
    }

    /// Steps 3-9 for every agent: one output per agent into `out`, and
    /// `logged_names().len()` values per agent into `logged`, agent after
    /// agent. A failed agent (`!input.seen.live[i]`) gets no force whatever
    /// is written for it.
    fn compute(&mut self, input: &ControlInput, out: &mut [ControlOutput], logged: &mut [f64]);

    /// Called after the physics step of a tick this law computed (step 10's
    /// reference update for the NSB law).
    fn after_step(&mut self) {}

    /// How far from an agent moving at `v` perception should list obstacles
    /// (`max_active` ≥ 2; `seen.around`), with obstacles moving at up to
    /// `max_obstacle_speed`.
    fn reach(&self, v: Vec2, max_obstacle_speed: f64) -> f64 {
        let _ = (v, max_obstacle_speed);
        0.0
    }
}

/// Why a law's [`FormationController::logged_names`] cannot name fields of
/// the log's `/controller` message (names are the law's code, not input).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LoggedNameError {
    #[error("logged name `{0}` is not `field` or `group.field` with ASCII identifiers `[a-z_][a-z0-9_]*`")]
    NotIdentifier(String),
    #[error("logged name `{0}` is listed twice")]
    Twice(String),
    #[error(
        "logged name `{name}`: the members of group `{group}` must be listed next to each other"
    )]
    GroupSplit { name: String, group: String },
    #[error("logged name `{0}` is both a value and a group")]
    ValueAndGroup(String),
}

/// Whether `names` can be a law's logged names: each `field` or
/// `group.field`, both ASCII identifiers `[a-z_][a-z0-9_]*`, none twice,
/// a group's members contiguous and no name both a value and a group. The
/// log turns a group into a nested message, so these are what protobuf
/// field names and one message per group allow.
pub fn check_logged_names(names: &[&str]) -> Result<(), LoggedNameError> {
    fn identifier(s: &str) -> bool {
        let mut chars = s.chars();
        chars
            .next()
            .is_some_and(|c| c.is_ascii_lowercase() || c == '_')
            && chars.all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
    }
    let mut closed: Vec<&str> = Vec::new();
    let mut tops: Vec<&str> = Vec::new();
    let mut current: Option<&str> = None;
    for (k, &name) in names.iter().enumerate() {
        let (group, field) = match name.split_once('.') {
            Some((g, f)) => (Some(g), f),
            None => (None, name),
        };
        if !(identifier(field) && group.is_none_or(identifier)) {
            return Err(LoggedNameError::NotIdentifier(name.into()));
        }
        if names[..k].contains(&name) {
            return Err(LoggedNameError::Twice(name.into()));
        }
        let top = group.unwrap_or(field);
        // A value, or the first member of a group: a new field of the message.
        let starts = group.is_none() || current != group;
        if current != group {
            if let Some(g) = current {
                closed.push(g);
            }
            current = group;
            if group.is_some_and(|g| closed.contains(&g)) {
                return Err(LoggedNameError::GroupSplit {
                    name: name.into(),
                    group: top.into(),
                });
            }
        }
        if starts {
            if tops.contains(&top) {
                return Err(LoggedNameError::ValueAndGroup(top.into()));
            }
            tops.push(top);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn logged_names_are_identifiers_with_contiguous_groups() {
        assert_eq!(check_logged_names(&[]), Ok(()));
        assert_eq!(
            check_logged_names(&["gain", "sigma.x", "sigma.y", "_b2", "theta.mass"]),
            Ok(())
        );
        for bad in [
            "Sigma.x", "sigma.", ".x", "a.b.c", "2x", "q-r", "θ", "", "a b",
        ] {
            assert_eq!(
                check_logged_names(&[bad]),
                Err(LoggedNameError::NotIdentifier(bad.into())),
                "{bad:?}"
            );
        }
        assert_eq!(
            check_logged_names(&["sigma.x", "gain", "sigma.y"]),
            Err(LoggedNameError::GroupSplit {
                name: "sigma.y".into(),
                group: "sigma".into()
            })
        );
        assert_eq!(
            check_logged_names(&["gain", "gain"]),
            Err(LoggedNameError::Twice("gain".into()))
        );
        assert_eq!(
            check_logged_names(&["sigma", "sigma.x"]),
            Err(LoggedNameError::ValueAndGroup("sigma".into()))
        );
        assert_eq!(
            check_logged_names(&["sigma.x", "sigma"]),
            Err(LoggedNameError::ValueAndGroup("sigma".into()))
        );
    }
}
