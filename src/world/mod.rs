//! World files: parse, fill in defaults, validate, and print back fully resolved.

mod dotted;
mod error;
mod file;
mod generate;
mod load;
mod overrides;
pub(crate) mod reference;
mod schema;
mod strict;
mod validate;
mod warnings;

pub use crate::geometry::{Motion, Obstacle, Trajectory};
#[cfg(feature = "sweep")]
pub(crate) use dotted::check_dotted_key;
pub use dotted::DottedProblem;
pub use error::{WorldError, WorldErrors};
pub(crate) use file::not_regular;
#[cfg(feature = "sweep")]
pub(crate) use file::read_regular_file;
pub(crate) use file::read_world_text;
pub use file::MAX_WORLD_BYTES;
pub use overrides::{OverrideError, Overrides};
pub use schema::*;
pub(crate) use warnings::step_bound;
pub(crate) use warnings::STABLE_DT_SHARE;

use std::path::Path;

use error::SourceMap;

/// The paper's obstacle example, shipped inside the binary so `nsbsim` runs from any folder.
pub(crate) const DEFAULT_WORLD: &str = include_str!("../../worlds/paper-obstacles.toml");
/// The name under which [`DEFAULT_WORLD`] reports its errors and is logged.
pub(crate) const DEFAULT_WORLD_FILE: &str = "worlds/paper-obstacles.toml";

/// One agent with every parameter resolved (read through [`World::agents`]).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive] // a world's agents are its file's, validated
pub struct Agent {
    /// m: the position at t = 0.
    pub start: [f64; 2],
    /// m: the disc's radius.
    pub radius: f64,
    /// kg.
    pub mass: f64,
    /// N·s/m: the viscous friction of the plant.
    pub damping: f64,
    /// N: the constant force on the body, unknown to the law.
    pub bias: [f64; 2],
    /// N: the bound on each component of the force (‖τ‖∞).
    pub max_force: f64,
    /// The adaptive law's initial estimate `[mass, damping, g_x, g_y]`.
    pub estimate: [f64; 4],
    /// s: the agent fails (τ = 0, uncontrolled) from the first tick at or after this.
    pub fail_at: Option<f64>,
}

impl Agent {
    const DEFAULT: AgentSpec = AgentSpec {
        start: None,
        radius: Some(0.5),
        mass: Some(1.0),
        damping: Some(0.0),
        bias: Some([0.0, 0.0]),
        max_force: Some(20.0),
        estimate: Some([1.0, 0.0, 0.0, 0.0]),
        fail_at: None,
    };

    fn resolve(own: &AgentSpec, defaults: &AgentSpec) -> Option<Agent> {
        let d = &Agent::DEFAULT;
        Some(Agent {
            start: own.start.or(defaults.start)?,
            radius: own.radius.or(defaults.radius).or(d.radius)?,
            mass: own.mass.or(defaults.mass).or(d.mass)?,
            damping: own.damping.or(defaults.damping).or(d.damping)?,
            bias: own.bias.or(defaults.bias).or(d.bias)?,
            max_force: own.max_force.or(defaults.max_force).or(d.max_force)?,
            estimate: own.estimate.or(defaults.estimate).or(d.estimate)?,
            fail_at: own.fail_at.or(defaults.fail_at),
        })
    }

    fn spec(&self) -> AgentSpec {
        AgentSpec {
            start: Some(self.start),
            radius: Some(self.radius),
            mass: Some(self.mass),
            damping: Some(self.damping),
            bias: Some(self.bias),
            max_force: Some(self.max_force),
            estimate: Some(self.estimate),
            fail_at: self.fail_at,
        }
    }
}

/// Missions with every default filled in (the release distances).
fn resolve_missions(mut m: Missions) -> Missions {
    m.avoidance = m.avoidance.resolved();
    m.separation = m.separation.resolved();
    m
}

/// `[checks]` with every default filled in (read through [`World::checks`]).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive] // a world's checks are its file's, validated
pub struct Checks {
    /// m: the smallest clearance to an obstacle (default: the avoidance's `safe_distance`).
    pub min_clearance: f64,
    /// m: the smallest gap between two agents.
    pub min_separation: Option<f64>,
    /// N: the largest force component (default: the largest agent's `max_force`).
    pub max_force: f64,
    /// m: the position error below which an agent is in formation.
    pub formation_tolerance: f64,
    /// s: every agent is in formation by this time.
    pub settle_by: Option<f64>,
    /// Whether no agent may touch an obstacle or another agent.
    pub no_collisions: bool,
    /// s: a settle time is reported only when the error then stayed below the
    /// tolerance for at least this long (default `DEFAULT_SETTLE_WINDOW`).
    pub settle_window: f64,
    /// s: an agent above the tolerance whose error reaches no new minimum for
    /// this long is stalled (default `DEFAULT_MAX_STALL`; off when `None`, written 0).
    pub max_stall: Option<f64>,
    /// Largest share (0–1) of an agent's live ticks at the force bound.
    pub max_saturated_share: Option<f64>,
    /// Most avoidance switches per simulated second of an agent.
    pub max_switch_rate: Option<f64>,
    /// m/s: the largest speed of a live agent.
    pub max_speed: Option<f64>,
    /// s: after each formation phase starts, every error is below the tolerance within this long.
    pub settle_within: Option<f64>,
    /// The λ₂ floor of the communication graph.
    pub min_connectivity: Option<f64>,
    /// s: the longest stretch the communication graph may stay disconnected.
    pub max_disconnected: Option<f64>,
}

/// The default `[checks] settle_window`, s.
pub(crate) const DEFAULT_SETTLE_WINDOW: f64 = 1.0;

/// The default `[checks] max_stall`, s. Agents of the shipped worlds go up to
/// 25.5 s without a new minimum (crossing: pushed 26 m off its point by a
/// moving obstacle, then back), so 40 s leaves a margin of 14.5 s.
pub(crate) const DEFAULT_MAX_STALL: f64 = 40.0;

/// A world ready to run: every key resolved and validated.
///
/// A `World` is built only by loading a world file ([`World::load`],
/// [`World::parse`], [`World::default_world`]) and changed only through
/// paths that validate again ([`World::with_overrides`],
/// [`World::with_dotted`]), so every `World` a program holds is one that
/// `nsbsim validate` accepts. Its parts are read through accessors that hand
/// out shared references; nothing hands out a `&mut` of a world or its parts.
///
/// ```
/// use nsbsim::world::{Overrides, World};
///
/// let world = World::default_world();
/// assert_eq!((world.dt(), world.agents().len()), (0.005, 5));
/// // Any key of the world file by its dotted name, validated like the file:
/// // a new world, or the problems.
/// let set = [("simulation.dt".to_string(), toml::Value::from(0.01))];
/// let coarse = World::with_dotted(world.source(), world.file(), &set).unwrap();
/// assert_eq!(coarse.dt(), 0.01);
/// let set = [("simulation.dt".to_string(), toml::Value::from(-1.0))];
/// assert!(World::with_dotted(world.source(), world.file(), &set).is_err());
/// // `--controller` and `--duration`, validated again.
/// let short = world
///     .with_overrides(&Overrides { duration: Some(2.0), ..Overrides::default() })
///     .unwrap();
/// assert_eq!(short.ticks(), 400);
/// ```
///
/// Its fields cannot be set from outside the crate, so a loaded world cannot
/// be made invalid:
///
/// ```compile_fail
/// let mut world = nsbsim::world::World::default_world();
/// world.simulation.dt = 0.1;
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive] // built only by loading (validated) or `with_overrides`
pub struct World {
    pub(crate) name: String,
    pub(crate) description: String,
    pub(crate) simulation: Simulation,
    pub(crate) controller: ControllerParams,
    pub(crate) missions: Missions,
    pub(crate) formation: Formation,
    pub(crate) agents: Vec<Agent>,
    pub(crate) obstacles: Vec<Obstacle>,
    /// How each obstacle moves, in `obstacles`' order (fixed: [`Motion::is_fixed`]).
    pub(crate) motions: Vec<Motion>,
    pub(crate) disturbance: Option<Disturbance>,
    /// Sensor noise on the state the controller reads.
    pub(crate) noise: Option<Noise>,
    /// `[network]`: the communication graph, leaders and sensing range.
    pub(crate) network: Network,
    pub(crate) checks: Checks,
    /// Where the world came from (a path, or the embedded default's name).
    pub(crate) file: String,
    /// The world file's text as written.
    pub(crate) source: String,
    /// The generators the agents, obstacles and formation points came from.
    pub(crate) generators: Generators,
    /// What is valid but cannot work as written (a phase after the end of
    /// the run, a `dt` too coarse for the gains), located like errors:
    /// `validate` and `run` print them and the run logs them to `/events`.
    pub(crate) warnings: Vec<WorldError>,
}

/// What `[[agent_groups]]`, `[[obstacle_fields]]` and `[formation] shape`
/// generated, kept so the resolved world prints them compactly (every default
/// filled in) and errors about a generated entity point at its generator.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Generators {
    /// The groups with every agent key and the seed filled in, and the agents each made.
    pub(crate) agent_groups: Vec<(AgentGroup, std::ops::Range<usize>)>,
    /// The fields with their seeds filled in, and the obstacles each made.
    pub(crate) obstacle_fields: Vec<(ObstacleField, std::ops::Range<usize>)>,
    /// The formation's shape with its origin filled in.
    pub(crate) formation_shape: Option<FormationShape>,
}

impl Generators {
    pub(crate) fn is_empty(&self) -> bool {
        self.agent_groups.is_empty()
            && self.obstacle_fields.is_empty()
            && self.formation_shape.is_none()
    }

    /// A validation problem about `agents[k]…`/`obstacles[k]…` of a generated
    /// entity, moved to the generator's key.
    fn relocate(&self, key: String, message: String) -> (String, String) {
        let entries = [
            (
                "agents[",
                "agent_groups",
                "agent",
                self.agent_groups
                    .iter()
                    .map(|(g, r)| (g.grid.is_some(), r.clone()))
                    .collect::<Vec<_>>(),
            ),
            (
                "obstacles[",
                "obstacle_fields",
                "obstacle",
                self.obstacle_fields
                    .iter()
                    .map(|(f, r)| (f.grid.is_some(), r.clone()))
                    .collect(),
            ),
        ];
        for (prefix, section, what, ranges) in entries {
            let Some(rest) = key.strip_prefix(prefix) else {
                continue;
            };
            let Some((index, field)) = rest.split_once(']') else {
                continue;
            };
            let Ok(k) = index.parse::<usize>() else {
                continue;
            };
            let Some(g) = ranges.iter().position(|(_, r)| r.contains(&k)) else {
                continue;
            };
            let field = field.strip_prefix('.').unwrap_or(field);
            let placement = if ranges[g].0 { "grid" } else { "random" };
            return match field {
                "start" | "at" | "" => (
                    format!("{section}[{g}].{placement}"),
                    format!("generated {what} {k}: {message}"),
                ),
                _ => (format!("{section}[{g}].{field}"), message),
            };
        }
        (key, message)
    }
}

impl World {
    /// Reads and resolves a world file.
    pub fn load(path: &Path) -> Result<World, WorldErrors> {
        let file = path.display().to_string();
        let text = read_world_text(path).map_err(|e| {
            WorldErrors(vec![WorldError {
                file: file.clone(),
                line: 0,
                column: 0,
                key: None,
                message: format!("cannot read the world file: {e}"),
            }])
        })?;
        World::parse(&text, &file)
    }

    /// The shipped default world (the paper's obstacle example).
    pub fn default_world() -> World {
        World::parse(DEFAULT_WORLD, DEFAULT_WORLD_FILE)
            .expect("the embedded default world is valid")
    }

    /// Parses and resolves world-file text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<World, WorldErrors> {
        let map = SourceMap::new(file, text);
        let raw = match load::world_file(&map) {
            Ok(raw) => raw,
            Err(partial) => {
                return Err(match partial.rest {
                    Some(rest) => {
                        let (raw, bad) = *rest;
                        World::also_the_rest(partial.errors, raw, &bad, file, text, &map)
                    }
                    None => partial.errors,
                })
            }
        };
        let world = World::resolve(raw, file, text, &map)?;
        let problems = validate::validate(&world);
        if problems.is_empty() {
            let mut world = world;
            world.warnings = world.locate(warnings::warnings(&world), &map);
            Ok(world)
        } else {
            Err(WorldErrors(world.locate(problems, &map)))
        }
    }

    /// The errors of the obstacle entries that did not load, and those of the
    /// rest of the world (validated with those entries left out).
    fn also_the_rest(
        errors: WorldErrors,
        raw: WorldFile,
        bad: &[usize],
        file: &str,
        text: &str,
        map: &SourceMap,
    ) -> WorldErrors {
        let about_bad = |key: &str| {
            bad.iter().any(|i| {
                let entry = format!("obstacles[{i}]");
                key.strip_prefix(&entry)
                    .is_some_and(|rest| rest.is_empty() || rest.starts_with(['.', '[']))
            })
        };
        let more = match World::resolve(raw, file, text, map) {
            Ok(world) => {
                let problems = validate::validate(&world)
                    .into_iter()
                    .filter(|(key, _)| !about_bad(key))
                    .collect();
                world.locate(problems, map)
            }
            Err(e) => e.0,
        };
        let mut all = errors.0;
        all.extend(
            more.into_iter()
                .filter(|e| !e.key.as_deref().is_some_and(about_bad)),
        );
        all.sort_by_key(|e| (e.line, e.column));
        all.dedup();
        WorldErrors(all)
    }

    fn resolve(
        raw: WorldFile,
        file: &str,
        text: &str,
        map: &SourceMap,
    ) -> Result<World, WorldErrors> {
        let mut missing = Vec::new();
        let agents: Vec<Agent> = raw
            .agents
            .iter()
            .enumerate()
            .filter_map(|(i, a)| {
                let agent = Agent::resolve(a, &raw.agent_defaults);
                if agent.is_none() {
                    missing.push(map.error(
                        &format!("agents[{i}]"),
                        "missing `start`; expected `start = [x, y]` for every agent".into(),
                    ));
                }
                agent
            })
            .collect();
        if !missing.is_empty() {
            return Err(WorldErrors(missing));
        }
        let mut agents = agents;
        let (mut obstacles, mut motions): (Vec<Obstacle>, Vec<Motion>) = raw
            .obstacles
            .into_iter()
            .map(|e| (e.shape, e.motion))
            .unzip();
        let mut formation = raw.formation;
        let mut generators = Generators::default();
        let mut problems = generate::Problems::new();
        // Before anything is generated: the totals the generators ask for.
        let agents_fit = generate::check_total(
            "agent",
            agents.len(),
            raw.agent_groups.iter().enumerate().map(|(i, g)| {
                generate::requested(
                    g.grid.as_ref(),
                    g.random.as_ref(),
                    &format!("agent_groups[{i}]"),
                )
            }),
            &mut problems,
        );
        let obstacles_fit = generate::check_total(
            "obstacle",
            obstacles.len(),
            raw.obstacle_fields.iter().enumerate().map(|(i, f)| {
                generate::requested(
                    f.grid.as_ref(),
                    f.random.as_ref(),
                    &format!("obstacle_fields[{i}]"),
                )
            }),
            &mut problems,
        );
        if !(agents_fit && obstacles_fit) {
            return Err(WorldErrors(
                problems
                    .into_iter()
                    .map(|(key, msg)| map.error(&key, msg))
                    .collect(),
            ));
        }
        for (i, group) in raw.agent_groups.iter().enumerate() {
            let path = format!("agent_groups[{i}]");
            let mut spec = group.spec();
            spec.start = Some([0.0, 0.0]);
            let template = Agent::resolve(&spec, &raw.agent_defaults).expect("the start is given");
            let seed = raw.simulation.seed.wrapping_add(i as u64);
            let Some(starts) = generate::centres(
                group.grid.as_ref(),
                group.random.as_ref(),
                &path,
                seed,
                template.radius,
                &mut problems,
            ) else {
                continue;
            };
            let first = agents.len();
            agents.extend(starts.into_iter().map(|start| Agent {
                start,
                ..template.clone()
            }));
            let mut resolved = AgentGroup {
                grid: group.grid.clone(),
                random: group.random.clone(),
                ..AgentGroup::from_spec(&template.spec())
            };
            if let Some(r) = &mut resolved.random {
                r.seed = Some(r.seed.unwrap_or(seed));
            }
            generators
                .agent_groups
                .push((resolved, first..agents.len()));
        }
        for (i, field) in raw.obstacle_fields.iter().enumerate() {
            let path = format!("obstacle_fields[{i}]");
            let template = generate::field_template(field, &path, &mut problems);
            let seed = raw.simulation.seed.wrapping_add(i as u64);
            // Placement is checked even with a bad shape (as a point), so both are reported.
            let centres = generate::centres(
                field.grid.as_ref(),
                field.random.as_ref(),
                &path,
                seed,
                template.as_ref().map_or(0.0, |t| t.1),
                &mut problems,
            );
            let (Some((template, _)), Some(centres)) = (template, centres) else {
                continue;
            };
            let first = obstacles.len();
            obstacles.extend(
                centres
                    .into_iter()
                    .map(|at| generate::placed(&template, at)),
            );
            let mut resolved = field.clone();
            if let Some(r) = &mut resolved.random {
                r.seed = Some(r.seed.unwrap_or(seed));
            }
            if resolved.shape == FieldShape::Rectangle {
                resolved.angle = Some(resolved.angle.unwrap_or(0.0));
            }
            motions.resize(obstacles.len(), Motion::default());
            generators
                .obstacle_fields
                .push((resolved, first..obstacles.len()));
        }
        match (&formation.shape, formation.points.is_empty()) {
            (Some(_), false) => problems.push((
                "formation.shape".into(),
                "is given with `points`; expected one of `points = [[x, y], …]` or `shape = {kind, spacing}`".into(),
            )),
            (None, true) => problems.push((
                "formation".into(),
                "has no `points`; expected `points = [[x, y], …]`, one per agent, or `shape = {kind = \"grid\", spacing = …}`".into(),
            )),
            (Some(shape), true) => {
                let starts: Vec<[f64; 2]> = agents.iter().map(|a| a.start).collect();
                let origin = shape.origin.unwrap_or_else(|| generate::mean(&starts));
                if let Some(points) =
                    generate::formation(shape, agents.len(), origin, &mut problems)
                {
                    formation.points = points;
                }
                generators.formation_shape = Some(FormationShape {
                    origin: Some(origin),
                    ..shape.clone()
                });
            }
            (None, false) => {}
        }
        formation.shape = None;
        if !problems.is_empty() {
            let mut errors: Vec<WorldError> = problems
                .into_iter()
                .map(|(key, msg)| map.error(&key, msg))
                .collect();
            errors.sort_by_key(|e| (e.line, e.column));
            return Err(WorldErrors(errors));
        }
        let largest_force_bound = agents.iter().map(|a| a.max_force).fold(0.0, f64::max);
        let c = &raw.checks;
        let checks = Checks {
            min_clearance: c
                .min_clearance
                .unwrap_or(raw.missions.avoidance.safe_distance),
            min_separation: c.min_separation,
            max_force: c.max_force.unwrap_or(largest_force_bound),
            formation_tolerance: c.formation_tolerance.unwrap_or(0.05),
            settle_by: c.settle_by,
            no_collisions: c.no_collisions.unwrap_or(true),
            settle_window: c.settle_window.unwrap_or(DEFAULT_SETTLE_WINDOW),
            max_stall: match c.max_stall {
                None => Some(DEFAULT_MAX_STALL),
                Some(0.0) => None,
                s => s,
            },
            max_saturated_share: c.max_saturated_share,
            max_switch_rate: c.max_switch_rate,
            max_speed: c.max_speed,
            settle_within: c.settle_within,
            min_connectivity: c.min_connectivity,
            max_disconnected: c.max_disconnected,
        };
        Ok(World {
            name: raw.name,
            description: raw.description,
            simulation: raw.simulation,
            controller: raw.controller,
            missions: resolve_missions(raw.missions),
            formation,
            agents,
            obstacles,
            motions,
            disturbance: raw.disturbance,
            noise: raw.noise,
            network: raw.network,
            checks,
            file: file.to_string(),
            source: text.to_string(),
            generators,
            warnings: Vec::new(),
        })
    }

    /// Problems (or warnings) as located errors: each generated entity's at
    /// its generator, each once, in file order.
    fn locate(&self, problems: validate::Problems, map: &SourceMap) -> Vec<WorldError> {
        let mut seen = std::collections::HashSet::new();
        let mut errors: Vec<WorldError> = problems
            .into_iter()
            .map(|(key, msg)| self.generators.relocate(key, msg))
            .filter(|p| seen.insert(p.clone()))
            .map(|(key, msg)| map.error(&key, msg))
            .collect();
        errors.sort_by_key(|e| (e.line, e.column));
        errors
    }

    /// The warnings again, after a change of the world's values (an override).
    pub(crate) fn refresh_warnings(&mut self) {
        let map = SourceMap::new(&self.file, &self.source);
        self.warnings = self.locate(warnings::warnings(self), &map);
    }

    /// The world as a file again, every default written out: what `nsbsim
    /// validate` prints (and the log's `resolved.toml`). Generated agents,
    /// obstacles and formation points stay generators, with their defaults and
    /// seeds filled in; [`World::to_toml_expanded`] writes them out.
    pub fn to_toml(&self) -> String {
        self.toml(false)
    }

    /// The world as a file of plain `[[agents]]`, `[[obstacles]]` and
    /// `[formation] points`: what `nsbsim validate --expand` prints.
    pub fn to_toml_expanded(&self) -> String {
        self.toml(true)
    }

    fn toml(&self, expand: bool) -> String {
        let c = &self.checks;
        let g = &self.generators;
        let compact = !expand && !g.is_empty();
        let explicit_agents = match g.agent_groups.first() {
            Some((_, r)) if compact => r.start,
            _ => self.agents.len(),
        };
        let explicit_obstacles = match g.obstacle_fields.first() {
            Some((_, r)) if compact => r.start,
            _ => self.obstacles.len(),
        };
        let mut formation = self.formation.clone();
        if compact && g.formation_shape.is_some() {
            formation.points.clear();
            formation.shape = g.formation_shape.clone();
        }
        let file = WorldFile {
            name: self.name.clone(),
            description: self.description.clone(),
            simulation: self.simulation.clone(),
            controller: self.controller.clone(),
            missions: self.missions.clone(),
            formation,
            agent_defaults: AgentSpec::default(),
            agents: self.agents[..explicit_agents]
                .iter()
                .map(Agent::spec)
                .collect(),
            agent_groups: if compact {
                g.agent_groups.iter().map(|(a, _)| a.clone()).collect()
            } else {
                Vec::new()
            },
            disturbance: self.disturbance.clone(),
            noise: self.noise.clone(),
            network: self.network.clone(),
            checks: ChecksSpec {
                min_clearance: Some(c.min_clearance),
                min_separation: c.min_separation,
                max_force: Some(c.max_force),
                formation_tolerance: Some(c.formation_tolerance),
                settle_by: c.settle_by,
                no_collisions: Some(c.no_collisions),
                settle_window: Some(c.settle_window),
                // Off is written 0: absent would read back as the default.
                max_stall: Some(c.max_stall.unwrap_or(0.0)),
                max_saturated_share: c.max_saturated_share,
                max_switch_rate: c.max_switch_rate,
                max_speed: c.max_speed,
                settle_within: c.settle_within,
                min_connectivity: c.min_connectivity,
                max_disconnected: c.max_disconnected,
            },
            obstacles: self.obstacles[..explicit_obstacles]
                .iter()
                .zip(&self.motions)
                .map(|(shape, motion)| ObstacleEntry {
                    shape: shape.clone(),
                    motion: motion.clone(),
                })
                .collect(),
            obstacle_fields: if compact {
                g.obstacle_fields.iter().map(|(f, _)| f.clone()).collect()
            } else {
                Vec::new()
            },
        };
        // Inline arrays, so a vector reads `[x, y]` on one line; lists of points
        // (`[formation] points`, polygons, polylines) one point per line.
        let text = toml::to_string(&file).expect("a resolved world always serialises");
        let mut out = String::with_capacity(text.len());
        for line in text.lines() {
            let list = ["points", "waypoints", "path"].into_iter().find_map(|key| {
                line.strip_prefix(key)
                    .and_then(|l| l.strip_prefix(" = [["))
                    .and_then(|l| l.strip_suffix("]]"))
                    .map(|inner| (key, inner))
            });
            match list {
                Some((key, inner)) if inner.contains("], [") => {
                    out.push_str(&format!("{key} = [\n"));
                    for point in inner.split("], [") {
                        out.push_str(&format!("    [{point}],\n"));
                    }
                    out.push_str("]\n");
                }
                _ => {
                    out.push_str(line);
                    out.push('\n');
                }
            }
        }
        out
    }

    /// The world's `name`.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The world's `description` (empty when none is given).
    pub fn description(&self) -> &str {
        &self.description
    }

    /// Where the world came from: its path, or the embedded default's name.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// The world file's text as written (before defaults and overrides).
    pub fn source(&self) -> &str {
        &self.source
    }

    /// `[simulation]` with every default filled in.
    pub fn simulation(&self) -> &Simulation {
        &self.simulation
    }

    /// The physics step, s (`[simulation] dt`).
    pub fn dt(&self) -> f64 {
        self.simulation.dt
    }

    /// The simulated time, s (`[simulation] duration`).
    pub fn duration(&self) -> f64 {
        self.simulation.duration
    }

    /// The seed of every random draw of the run (`[simulation] seed`).
    pub fn seed(&self) -> u64 {
        self.simulation.seed
    }

    /// `[controller]` with every default filled in.
    pub fn controller(&self) -> &ControllerParams {
        &self.controller
    }

    /// The control law that runs (`[controller] kind`).
    pub fn controller_kind(&self) -> ControllerKind {
        self.controller.kind
    }

    /// `[missions]` with every default filled in (the release distances too).
    pub fn missions(&self) -> &Missions {
        &self.missions
    }

    /// `[formation]`, its points generated when a `shape` gave them.
    pub fn formation(&self) -> &Formation {
        &self.formation
    }

    /// Every agent, generated ones included, each parameter resolved.
    pub fn agents(&self) -> &[Agent] {
        &self.agents
    }

    /// Every obstacle's shape at t = 0, generated ones included.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// How each obstacle moves, in [`World::obstacles`]' order.
    pub fn motions(&self) -> &[Motion] {
        &self.motions
    }

    /// `[disturbance]`: the force added to every agent, when there is one.
    pub fn disturbance(&self) -> Option<&Disturbance> {
        self.disturbance.as_ref()
    }

    /// `[noise]`: the sensor noise on the state the controller reads, when there is one.
    pub fn noise(&self) -> Option<&Noise> {
        self.noise.as_ref()
    }

    /// `[network]`: the communication graph, leaders and sensing range.
    pub fn network(&self) -> &Network {
        &self.network
    }

    /// `[checks]` with every default filled in.
    pub fn checks(&self) -> &Checks {
        &self.checks
    }

    /// What is valid but cannot work as written (a phase after the end of
    /// the run, a `dt` too coarse for the gains), located like errors.
    pub fn warnings(&self) -> &[WorldError] {
        &self.warnings
    }

    /// The default world run for `seconds` only: what unit tests run.
    #[cfg(test)]
    pub(crate) fn default_for(seconds: f64) -> World {
        World::default_world()
            .with_overrides(&Overrides {
                duration: Some(seconds),
                ..Overrides::default()
            })
            .expect("a valid duration")
    }

    /// Each obstacle's motion resolved (`None`: fixed), in `obstacles`' order.
    pub fn trajectories(&self) -> Vec<Option<Trajectory>> {
        self.motions.iter().map(Motion::trajectory).collect()
    }

    /// Number of ticks the run takes: `round(duration / dt)`.
    pub fn ticks(&self) -> u64 {
        (self.simulation.duration / self.simulation.dt).round() as u64
    }

    /// Physics ticks per control tick: `1/(dt·control_rate)` (validated to
    /// be whole), 1 without a `control_rate`.
    pub fn control_every(&self) -> u64 {
        self.simulation.control_rate.map_or(1, |rate| {
            control_ratio(self.simulation.dt, rate).round() as u64
        })
    }

    /// The controller's step, s: `dt` times [`World::control_every`].
    pub fn control_period(&self) -> f64 {
        self.control_every() as f64 * self.simulation.dt
    }
}

/// Physics ticks per control tick as a real number, `1/(dt·rate)`; a
/// `control_rate` is valid when this is a whole number ≥ 1.
pub(crate) fn control_ratio(dt: f64, rate: f64) -> f64 {
    1.0 / (dt * rate)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_world_resolves_and_round_trips() {
        let w = World::default_world();
        assert_eq!(w.agents.len(), 5);
        assert_eq!(w.obstacles.len(), 4);
        let again = World::parse(&w.to_toml(), "resolved.toml").unwrap();
        assert_eq!(again.to_toml(), w.to_toml());
        assert_eq!(again.agents, w.agents);
        assert_eq!(again.checks, w.checks);
    }

    #[test]
    fn resolved_worlds_print_one_point_per_line() {
        let w = World::default_world();
        let text = w.to_toml();
        // 222 lines with every number on its own line before.
        assert!(text.lines().count() < 140, "{text}");
        assert!(text.contains("start = [-50.0, -40.0]\n"), "{text}");
        assert!(
            text.contains("points = [\n    [-14.0, 28.0],\n    [14.0, 14.0],\n"),
            "{text}"
        );
        assert!(
            text.contains("theta_min = [0.2, 0.0, -5.0, -5.0]\n"),
            "{text}"
        );
        let polygon = "name = \"p\"\n[simulation]\nduration = 1.0\n[formation]\npoints = [[0.0, 0.0]]\n[[agents]]\nstart = [0.0, 0.0]\n[[obstacles]]\nshape = \"polygon\"\npoints = [[20.0, 10.0], [22.0, 10.0], [21.0, 12.0]]\n";
        let w = World::parse(polygon, "p.toml").unwrap();
        let text = w.to_toml();
        assert!(
            text.contains(
                "points = [\n    [20.0, 10.0],\n    [22.0, 10.0],\n    [21.0, 12.0],\n]\n"
            ),
            "{text}"
        );
        assert!(text.contains("points = [[0.0, 0.0]]\n"), "{text}");
        assert_eq!(World::parse(&text, "again.toml").unwrap().to_toml(), text);
    }
}
