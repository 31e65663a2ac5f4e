//! Dotted-key overrides of a world file (`controller.c_sigma = 8.0`,
//! `agent_defaults.bias[0] = 0.5`, `agents[2].mass = 2.0`), as a sweep writes
//! them: each is applied to the world file's TOML table before anything is
//! resolved, and the result is loaded and validated like any world file. A
//! problem is reported against the override that caused it, so the caller
//! (the sweep file) can say where that override was written.

use super::error::{join_path, parse_path, Seg, WorldError};
use super::World;

/// One problem of a world with overrides: which override it is about (its
/// index in the list given), and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct DottedProblem {
    /// Index of the override at fault; `None` when no single one is (the
    /// combination is invalid, e.g. agents that now overlap).
    pub override_index: Option<usize>,
    /// The world key the problem is about (`controller.c_sigma`, `agents[1].start`).
    pub key: Option<String>,
    /// What is wrong and what was expected.
    pub message: String,
}

/// Checks the syntax of a dotted key: `a.b`, `a[0].b`, `a.b[1]`.
pub(crate) fn check_dotted_key(key: &str) -> Result<(), String> {
    let ok_part = |p: &str| {
        let name = p.split('[').next().unwrap_or("");
        !name.is_empty()
            && name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            && p[name.len()..].split_inclusive(']').all(|idx| {
                idx.strip_prefix('[')
                    .and_then(|i| i.strip_suffix(']'))
                    .is_some_and(|i| !i.is_empty() && i.chars().all(|c| c.is_ascii_digit()))
            })
    };
    if key.split('.').all(ok_part) {
        Ok(())
    } else {
        Err(format!(
            "`{key}` is not a dotted world key; expected e.g. `controller.c_sigma`, `agents[2].mass` or `agent_defaults.bias[0]`"
        ))
    }
}

/// Sets `key` in a world file's table, creating tables on the way.
fn apply(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), String> {
    check_dotted_key(key)?;
    let segs = parse_path(key);
    let mut root = toml::Value::Table(std::mem::take(table));
    let result = set(&mut root, &segs, value);
    if let toml::Value::Table(t) = root {
        *table = t;
    }
    result
}

fn set(root: &mut toml::Value, segs: &[Seg], value: toml::Value) -> Result<(), String> {
    let mut here = root;
    for (i, seg) in segs.iter().enumerate() {
        let last = i + 1 == segs.len();
        let so_far = join_path(&segs[..i]);
        here = match (seg, here) {
            (Seg::Key(k), toml::Value::Table(t)) => {
                if last {
                    t.insert(k.clone(), value);
                    return Ok(());
                }
                if matches!(segs[i + 1], Seg::Index(_)) && !t.contains_key(k) {
                    let whole = join_path(&segs[..=i]);
                    return Err(format!(
                        "`{whole}` is not in the world file, so it has no entries to set; set the whole `{whole}` instead, or use a base world that sets it"
                    ));
                }
                t.entry(k.clone())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            }
            (Seg::Index(n), toml::Value::Array(a)) => {
                let len = a.len();
                let Some(item) = a.get_mut(*n) else {
                    return Err(format!(
                        "`{so_far}` has {len} entries, so there is no `{so_far}[{n}]`"
                    ));
                };
                if last {
                    *item = value;
                    return Ok(());
                }
                item
            }
            (Seg::Key(k), other) => {
                let hint = if other.is_array() {
                    format!("; index it first, e.g. `{so_far}[0].{k}`")
                } else {
                    String::new()
                };
                return Err(format!(
                    "`{so_far}` is a {}, not a table, so it has no key `{k}`{hint}",
                    other.type_str()
                ));
            }
            (Seg::Index(n), other) => {
                return Err(format!(
                    "`{so_far}` is a {}, not an array, so it has no entry [{n}]",
                    other.type_str()
                ));
            }
        };
    }
    Ok(())
}

/// Whether a problem at world key `problem` is about the override `key`:
/// the same key, one inside the other, or an `[agent_defaults]` key showing
/// up in an agent it was merged into (`agent_defaults.mass` ~ `agents[3].mass`).
fn concerns(key: &str, problem: &str) -> bool {
    let within = |a: &str, b: &str| {
        a == b || a.starts_with(&format!("{b}.")) || a.starts_with(&format!("{b}["))
    };
    if within(problem, key) || within(key, problem) {
        return true;
    }
    if let Some(rest) = key.strip_prefix("agent_defaults.") {
        if let Some(after) = problem.strip_prefix("agents[") {
            if let Some(close) = after.find("].") {
                let field = &after[close + 2..];
                return within(field, rest) || within(rest, field);
            }
        }
    }
    false
}

impl World {
    /// The world of file text `text` (named `file` in messages) with each
    /// `(dotted key, value)` applied to its TOML table, then loaded and
    /// validated like a world file. Every problem names the override it is
    /// about when one can be found.
    pub fn with_dotted(
        text: &str,
        file: &str,
        overrides: &[(String, toml::Value)],
    ) -> Result<World, Vec<DottedProblem>> {
        let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            vec![DottedProblem {
                override_index: None,
                key: None,
                message: format!("{file}: invalid TOML: {}", e.message()),
            }]
        })?;
        let mut problems = Vec::new();
        for (i, (key, value)) in overrides.iter().enumerate() {
            if let Err(message) = apply(&mut table, key, value.clone()) {
                problems.push(DottedProblem {
                    override_index: Some(i),
                    key: Some(key.clone()),
                    message,
                });
            }
        }
        if !problems.is_empty() {
            return Err(problems);
        }
        let changed = toml::to_string(&table).map_err(|e| {
            vec![DottedProblem {
                override_index: None,
                key: None,
                message: format!("cannot write the world with its overrides: {e}"),
            }]
        })?;
        World::parse(&changed, file).map_err(|errors| {
            errors
                .0
                .into_iter()
                .map(|e: WorldError| {
                    let index = e.key.as_deref().and_then(|problem| {
                        overrides.iter().position(|(k, _)| concerns(k, problem))
                    });
                    DottedProblem {
                        override_index: index,
                        key: e.key,
                        message: e.message,
                    }
                })
                .collect()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{ControllerKind, DEFAULT_WORLD, DEFAULT_WORLD_FILE};

    fn with(overrides: &[(&str, toml::Value)]) -> Result<World, Vec<DottedProblem>> {
        let o: Vec<(String, toml::Value)> = overrides
            .iter()
            .map(|(k, v)| (k.to_string(), v.clone()))
            .collect();
        World::with_dotted(DEFAULT_WORLD, DEFAULT_WORLD_FILE, &o)
    }

    #[test]
    fn dotted_keys_set_sections_defaults_agents_and_vector_entries() {
        let w = with(&[
            ("controller.kind", "asymptotic".into()),
            ("controller.c_sigma", 8.0.into()),
            ("agent_defaults.mass", 1.5.into()),
            ("agents[2].damping", 0.25.into()),
            ("agent_defaults.estimate[0]", 1.2.into()),
            ("simulation.seed", 7.into()),
        ])
        .unwrap();
        assert_eq!(w.controller.kind, ControllerKind::Asymptotic);
        assert_eq!(w.controller.c_sigma, 8.0);
        assert!(w.agents.iter().all(|a| a.mass == 1.5));
        assert_eq!(w.agents[2].damping, 0.25);
        assert_eq!(w.agents[1].damping, 0.0);
        assert!(w.agents.iter().all(|a| a.estimate[0] == 1.2));
        assert_eq!(w.simulation.seed, 7);
    }

    #[test]
    fn problems_name_the_override_at_fault() {
        let e = with(&[
            ("simulation.seed", 1.into()),
            ("controller.c_sigma", (-1.0).into()),
        ])
        .unwrap_err();
        assert_eq!(e.len(), 1, "{e:?}");
        assert_eq!(e[0].override_index, Some(1));
        assert!(e[0].message.contains("> 0"), "{e:?}");
        let e = with(&[("controller.c_sigmaa", 1.0.into())]).unwrap_err();
        assert_eq!(e[0].override_index, Some(0));
        assert!(e[0].message.contains("did you mean `c_sigma`"), "{e:?}");
        let e = with(&[("agent_defaults.mass", 0.0.into())]).unwrap_err();
        assert!(e.iter().all(|p| p.override_index == Some(0)), "{e:?}");
        let e = with(&[("agents[9].mass", 2.0.into())]).unwrap_err();
        assert_eq!(
            e[0].message,
            "`agents` has 5 entries, so there is no `agents[9]`"
        );
        let e = with(&[("agent_defaults.bias[0]", 2.0.into())]).unwrap_err();
        assert!(
            e[0].message
                .starts_with("`agent_defaults.bias` is not in the world file"),
            "{e:?}"
        );
        let e = with(&[("agents.mass", 2.0.into())]).unwrap_err();
        assert!(e[0].message.contains("index it first"), "{e:?}");
        let e = with(&[("controller.kind", 3.into())]).unwrap_err();
        assert_eq!(e[0].override_index, Some(0), "{e:?}");
        assert!(check_dotted_key("a..b").is_err());
        assert!(check_dotted_key("a[x]").is_err());
        assert!(check_dotted_key("agents[2].bias[1]").is_ok());
    }
}
