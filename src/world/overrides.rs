//! Command-line overrides of a world: the only place they are applied, and
//! validated like the world file itself.

use super::validate::validate;
use super::{ControllerKind, World};

/// What `nsbsim run` may change of a world from the command line.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Overrides {
    /// `--controller`: replaces `[controller] kind`.
    pub controller: Option<ControllerKind>,
    /// `--duration`: replaces `[simulation] duration`, s.
    pub duration: Option<f64>,
}

/// An override that makes the world invalid: each problem with its key.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}", self.lines().join("\n"))]
pub struct OverrideError {
    /// The flag at fault, as typed (`--duration 1e12`), when one is.
    pub flag: Option<String>,
    /// `(key, what is wrong)`.
    pub problems: Vec<(String, String)>,
}

impl OverrideError {
    fn lines(&self) -> Vec<String> {
        let flag = self
            .flag
            .as_ref()
            .map_or(String::new(), |f| format!("{f}: "));
        self.problems
            .iter()
            .map(|(key, message)| format!("{flag}`{key}` {message}"))
            .collect()
    }
}

impl World {
    /// The world with the overrides applied, validated again: an override that
    /// makes the world invalid (a duration of 1e12 s, say) is an error naming
    /// the flag, not a run that cannot be checked afterwards.
    pub fn with_overrides(mut self, overrides: &Overrides) -> Result<World, OverrideError> {
        if let Some(kind) = overrides.controller {
            self.controller.kind = kind;
        }
        if let Some(d) = overrides.duration {
            self.simulation.duration = d;
        }
        let problems = validate(&self);
        if problems.is_empty() {
            // The duration and the controller both change what is warned about.
            if overrides != &Overrides::default() {
                self.refresh_warnings();
            }
            return Ok(self);
        }
        Err(OverrideError {
            flag: overrides
                .duration
                .map(|d| format!("--duration {}", crate::math::show(d))),
            problems,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_apply_and_an_impossible_duration_names_the_flag() {
        let w = World::default_world();
        let short = w
            .clone()
            .with_overrides(&Overrides {
                controller: Some(ControllerKind::Asymptotic),
                duration: Some(2.0),
            })
            .unwrap();
        assert_eq!(short.controller.kind, ControllerKind::Asymptotic);
        assert_eq!(short.simulation.duration, 2.0);
        let e = w
            .with_overrides(&Overrides {
                controller: None,
                duration: Some(1e12),
            })
            .unwrap_err();
        assert!(
            e.to_string()
                .starts_with("--duration 1000000000000: `simulation"),
            "{e}"
        );
    }
}
