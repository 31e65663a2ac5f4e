//! Turns world-file text into a [`WorldFile`], section by section, so that
//! independent problems are all reported and each points at its own key.
//!
//! serde stops at the first error of a document, and an internally tagged enum
//! (`[[obstacles]] shape = …`) buffers its table and loses every span. So the
//! document is parsed once into spanned TOML, each section (and each
//! `[[agents]]` entry) is deserialised on its own, and obstacles are read by hand.

use serde::de::{DeserializeOwned, IntoDeserializer};
use toml::de::{DeTable, DeValue};
use toml::Spanned;

use super::error::{polish_serde_message, suggest, SourceMap, WorldError, WorldErrors};
use super::schema::*;
use super::strict::Strict;
use crate::geometry::{Motion, Obstacle};

/// Every top-level key a world file may have.
const TOP_KEYS: &[&str] = &[
    "name",
    "description",
    "simulation",
    "controller",
    "missions",
    "formation",
    "agent_defaults",
    "agents",
    "agent_groups",
    "disturbance",
    "noise",
    "network",
    "checks",
    "obstacles",
    "obstacle_fields",
];

const SHAPES: &[&str] = &["point", "circle", "rectangle", "polygon", "polyline"];

/// The keys that make any obstacle move (see [`Motion`]).
const MOTION_KEYS: &[&str] = &["velocity", "path", "speed", "loop"];

struct Loader<'m, 'a> {
    map: &'m SourceMap<'a>,
    errors: Vec<WorldError>,
}

fn get<'t, 'i>(t: &'t DeTable<'i>, key: &str) -> Option<&'t Spanned<DeValue<'i>>> {
    t.iter()
        .find(|(k, _)| k.get_ref().as_ref() == key)
        .map(|(_, v)| v)
}

fn backticked(names: &[&str]) -> String {
    let quoted: Vec<String> = names.iter().map(|n| format!("`{n}`")).collect();
    match quoted.len() {
        0 => "nothing".into(),
        1 => quoted[0].clone(),
        n => format!("{} or {}", quoted[..n - 1].join(", "), quoted[n - 1]),
    }
}

/// What the entries of the fixed-length vector at `key` are, for its message.
fn vector_form(key: &str) -> (&'static str, &'static str) {
    let name = key.rsplit('.').next().unwrap_or(key);
    let name = name.split('[').next().unwrap_or(name);
    match name {
        "estimate" | "theta_min" | "theta_max" => ("numbers", " [mass, damping, g_x, g_y]"),
        "r" | "s" => ("whole numbers", " [p, q]"),
        "size" => ("numbers", " [width, height]"),
        "region" => ("points", " [[x0, y0], [x1, y1]]"),
        "amplitude" | "frequency" => ("numbers", " [x, y]"),
        "start" | "at" | "velocity" | "origin" | "bias" | "points" | "waypoints" | "path" => {
            ("numbers", " [x, y]")
        }
        _ => ("entries", ""),
    }
}

/// serde's "invalid length 4, expected an array of length 2" (a vector too
/// long or too short) in the world format's words.
fn vector_length_message(message: &str, key: &str) -> Option<String> {
    let rest = message.strip_prefix("invalid length ")?;
    let (found, expected) = rest.split_once(", expected an array of length ")?;
    let found: usize = found.parse().ok()?;
    let expected: usize = expected
        .trim_end_matches(|c: char| !c.is_ascii_digit())
        .parse()
        .ok()?;
    let (what, form) = vector_form(key);
    let entries = if found == 1 { "entry" } else { "entries" };
    Some(format!(
        "expected {expected} {what}{form}, found {found} {entries}"
    ))
}

impl Loader<'_, '_> {
    fn fail(&mut self, span: std::ops::Range<usize>, path: &str, message: String) {
        let e = self.map.error_at(span, Some(path.to_string()), message);
        self.errors.push(e);
    }

    /// Deserialises one value; a serde error keeps its own span and names its key.
    fn value<T: DeserializeOwned>(&mut self, v: &Spanned<DeValue<'_>>, path: &str) -> Option<T> {
        match T::deserialize(Strict(v.clone().into_deserializer())) {
            Ok(x) => Some(x),
            Err(e) => {
                let span = e.span().unwrap_or_else(|| v.span());
                let key = self
                    .map
                    .key_at(span.start)
                    .filter(|k| k.starts_with(path))
                    .unwrap_or_else(|| path.to_string());
                let mut message = polish_serde_message(e.message());
                if let Some(m) = vector_length_message(&message, &key) {
                    message = m;
                }
                if matches!(key.as_str(), "controller.r" | "controller.s") {
                    let k = &key["controller.".len()..];
                    message.push_str(&format!(
                        "; write `{k} = [p, q]`, two positive odd integers with {k} = p/q"
                    ));
                }
                self.errors
                    .push(self.map.error_at(span, Some(key), message));
                None
            }
        }
    }

    /// Keys of `t` outside `allowed`, each reported at the key with the nearest valid one.
    fn unknown_keys(&mut self, t: &DeTable<'_>, prefix: &str, allowed: &[&str], what: &str) {
        for (k, _) in t.iter() {
            let name = k.get_ref().as_ref();
            if allowed.contains(&name) {
                continue;
            }
            let path = if prefix.is_empty() {
                name.to_string()
            } else {
                format!("{prefix}.{name}")
            };
            let mut message = format!(
                "unknown key `{name}`{what}, expected {}",
                backticked(allowed)
            );
            if let Some(best) = suggest(name, allowed) {
                message.push_str(&format!("; did you mean `{best}`?"));
            }
            self.fail(k.span(), &path, message);
        }
    }

    fn required<T: DeserializeOwned>(
        &mut self,
        t: &DeTable<'_>,
        key: &str,
        expected: &str,
    ) -> Option<T> {
        match get(t, key) {
            Some(v) => self.value(v, key),
            None => {
                self.fail(0..0, key, format!("is missing; expected {expected}"));
                None
            }
        }
    }

    fn optional<T: DeserializeOwned + Default>(&mut self, t: &DeTable<'_>, key: &str) -> Option<T> {
        match get(t, key) {
            Some(v) => self.value(v, key),
            None => Some(T::default()),
        }
    }

    /// The `[[key]]` entries, each read as a `T` (every bad one reported),
    /// and whether all of them were good; `None` when `key` is absent.
    fn tables<T: DeserializeOwned>(
        &mut self,
        t: &DeTable<'_>,
        key: &str,
    ) -> Option<(Vec<T>, bool)> {
        get(t, key)?;
        let Some(items) = self.array(t, key, &format!("an array of [[{key}]] tables")) else {
            return Some((Vec::new(), false));
        };
        let mut ok = true;
        let mut out = Vec::with_capacity(items.len());
        for (i, item) in items.iter().enumerate() {
            match self.value::<T>(item, &format!("{key}[{i}]")) {
                Some(x) => out.push(x),
                None => ok = false,
            }
        }
        Some((out, ok))
    }

    fn array<'t, 'i>(
        &mut self,
        t: &'t DeTable<'i>,
        key: &str,
        expected: &str,
    ) -> Option<&'t [Spanned<DeValue<'i>>]> {
        let v = get(t, key)?;
        match v.get_ref().as_array() {
            Some(a) => Some(a.as_ref()),
            None => {
                let found = v.get_ref().type_str();
                self.fail(v.span(), key, format!("is a {found}, expected {expected}"));
                None
            }
        }
    }

    fn obstacle(&mut self, v: &Spanned<DeValue<'_>>, i: usize) -> Option<(Obstacle, Motion)> {
        let path = format!("obstacles[{i}]");
        let Some(t) = v.get_ref().as_table() else {
            let found = v.get_ref().type_str();
            self.fail(
                v.span(),
                &path,
                format!("is a {found}, expected an [[obstacles]] table with a `shape`"),
            );
            return None;
        };
        let Some(shape) = get(t, "shape") else {
            self.fail(
                self.map.span_of(&path),
                &path,
                format!(
                    "has no `shape` key; expected `shape = \"…\"`, one of {}",
                    backticked(SHAPES)
                ),
            );
            return None;
        };
        let shape_path = format!("{path}.shape");
        let Some(name) = shape.get_ref().as_str() else {
            let found = shape.get_ref().type_str();
            self.fail(
                shape.span(),
                &shape_path,
                format!("is a {found}, expected a string: {}", backticked(SHAPES)),
            );
            return None;
        };
        let fields: &[&str] = match name {
            "point" => &["shape", "at"],
            "circle" => &["shape", "at", "radius"],
            "rectangle" => &["shape", "at", "size", "angle"],
            "polygon" | "polyline" => &["shape", "points"],
            other => {
                let mut message =
                    format!("unknown shape \"{other}\", expected {}", backticked(SHAPES));
                if let Some(best) = suggest(other, SHAPES) {
                    message.push_str(&format!("; did you mean `{best}`?"));
                }
                self.fail(shape.span(), &shape_path, message);
                return None;
            }
        };
        let before = self.errors.len();
        let fields = [fields, MOTION_KEYS].concat();
        self.unknown_keys(t, &path, &fields, &format!(" for a {name} obstacle"));
        let mut motion = Motion::default();
        if let Some(v) = get(t, "velocity") {
            motion.velocity = self.value(v, &format!("{path}.velocity"));
        }
        if let Some(v) = get(t, "path") {
            motion.path = self.value(v, &format!("{path}.path"));
        }
        if let Some(v) = get(t, "speed") {
            motion.speed = self.value(v, &format!("{path}.speed"));
        }
        if let Some(v) = get(t, "loop") {
            motion.looped = self.value(v, &format!("{path}.loop"));
        }
        let obstacle = match name {
            "point" => self
                .field(t, &path, name, "at", "[x, y]")
                .map(|at| Obstacle::Point { at }),
            "circle" => {
                let at = self.field(t, &path, name, "at", "[x, y]");
                let radius = self.field(t, &path, name, "radius", "1.0");
                at.zip(radius)
                    .map(|(at, radius)| Obstacle::Circle { at, radius })
            }
            "rectangle" => {
                let at = self.field(t, &path, name, "at", "[x, y]");
                let size = self.field(t, &path, name, "size", "[width, height]");
                let angle = match get(t, "angle") {
                    Some(v) => self.value(v, &format!("{path}.angle")),
                    None => Some(0.0),
                };
                match (at, size, angle) {
                    (Some(at), Some(size), Some(angle)) => {
                        Some(Obstacle::Rectangle { at, size, angle })
                    }
                    _ => None,
                }
            }
            _ => self
                .field(t, &path, name, "points", "[[x, y], …]")
                .map(|points| {
                    if name == "polygon" {
                        Obstacle::Polygon { points }
                    } else {
                        Obstacle::Polyline { points }
                    }
                }),
        };
        (self.errors.len() == before)
            .then_some(obstacle)
            .flatten()
            .map(|o| (o, motion))
    }

    /// A required key of an obstacle table.
    fn field<T: DeserializeOwned>(
        &mut self,
        t: &DeTable<'_>,
        path: &str,
        shape: &str,
        key: &str,
        example: &str,
    ) -> Option<T> {
        match get(t, key) {
            Some(v) => self.value(v, &format!("{path}.{key}")),
            None => {
                self.fail(
                    self.map.span_of(path),
                    &format!("{path}.{key}"),
                    format!("is missing; a {shape} obstacle needs `{key} = {example}`"),
                );
                None
            }
        }
    }
}

/// A world file whose only errors are bad `[[obstacles]]` entries: the errors,
/// and the file with each bad entry replaced by a placeholder (a point at
/// NaN, itself invalid, so nothing is placed against it), so the rest of the
/// world is still validated and a typo in one `shape` hides no other problem.
pub(super) struct Partial {
    pub errors: WorldErrors,
    pub rest: Option<Box<(WorldFile, Vec<usize>)>>,
}

impl From<WorldErrors> for Partial {
    fn from(errors: WorldErrors) -> Partial {
        Partial { errors, rest: None }
    }
}

/// What stands in for an obstacle entry that did not load.
pub(super) fn placeholder() -> ObstacleEntry {
    ObstacleEntry {
        shape: Obstacle::Point {
            at: [f64::NAN, f64::NAN],
        },
        motion: Motion::default(),
    }
}

pub(super) fn world_file(map: &SourceMap) -> Result<WorldFile, Partial> {
    let (doc, syntax) = DeTable::parse_recoverable(map.text);
    if !syntax.is_empty() {
        let errors = syntax
            .iter()
            .map(|e| {
                let span = e.span().unwrap_or(0..0);
                let mut message = format!("invalid TOML: {}", e.message().trim());
                if message.ends_with("duplicate key") {
                    let token = map.text.get(span.clone()).unwrap_or("").trim();
                    if !token.is_empty() {
                        message.push_str(&format!(
                            " `{token}`; expected each key at most once per table"
                        ));
                    }
                }
                map.error_at(span, None, message)
            })
            .collect();
        return Err(WorldErrors(errors).into());
    }
    let mut l = Loader {
        map,
        errors: Vec::new(),
    };
    let t = doc.get_ref();
    l.unknown_keys(t, "", TOP_KEYS, "");
    let name: Option<String> = l.required(t, "name", "`name = \"…\"`, the world's name");
    let description: Option<String> = l.optional(t, "description");
    let simulation: Option<Simulation> = l.required(
        t,
        "simulation",
        "a [simulation] table with at least `duration = …` (seconds)",
    );
    let controller: Option<ControllerParams> = l.optional(t, "controller");
    let missions: Option<Missions> = l.optional(t, "missions");
    let formation: Option<Formation> = l.required(
        t,
        "formation",
        "a [formation] table with `points = [[x, y], …]`, one per agent",
    );
    let agent_defaults: Option<AgentSpec> = l.optional(t, "agent_defaults");
    let (mut agents, mut agents_ok) = (Vec::new(), true);
    match l.tables::<AgentSpec>(t, "agents") {
        Some((items, ok)) => (agents, agents_ok) = (items, ok),
        None if get(t, "agent_groups").is_some() => {}
        None => {
            l.fail(
                0..0,
                "agents",
                "is missing; expected at least one [[agents]] entry with `start = [x, y]` (or an [[agent_groups]] entry)".into(),
            );
            agents_ok = false;
        }
    }
    let (agent_groups, groups_ok) = l
        .tables::<AgentGroup>(t, "agent_groups")
        .unwrap_or((Vec::new(), true));
    agents_ok &= groups_ok;
    let disturbance: Option<Option<Disturbance>> = match get(t, "disturbance") {
        Some(v) => l.value(v, "disturbance").map(Some),
        None => Some(None),
    };
    let noise: Option<Option<Noise>> = match get(t, "noise") {
        Some(v) => l.value(v, "noise").map(Some),
        None => Some(None),
    };
    let network: Option<Network> = l.optional(t, "network");
    let checks: Option<ChecksSpec> = l.optional(t, "checks");
    let mut obstacles = Vec::new();
    let mut bad_obstacles = Vec::new();
    let mut obstacles_ok = true;
    match l.array(t, "obstacles", "an array of [[obstacles]] tables") {
        Some(items) => {
            for (i, item) in items.iter().enumerate() {
                match l.obstacle(item, i) {
                    Some((shape, motion)) => obstacles.push(ObstacleEntry { shape, motion }),
                    None => {
                        bad_obstacles.push(i);
                        obstacles.push(placeholder());
                    }
                }
            }
        }
        None => obstacles_ok = get(t, "obstacles").is_none(),
    }
    let (obstacle_fields, fields_ok) = l
        .tables::<ObstacleField>(t, "obstacle_fields")
        .unwrap_or((Vec::new(), true));
    let mut errors = l.errors;
    errors.sort_by_key(|e| (e.line, e.column));
    // A world file only when every section loaded.
    let whole = || {
        Some(WorldFile {
            name: name?,
            description: description?,
            simulation: simulation?,
            controller: controller?,
            missions: missions?,
            formation: formation?,
            agent_defaults: agent_defaults?,
            agents,
            agent_groups,
            disturbance: disturbance?,
            noise: noise?,
            network: network?,
            checks: checks?,
            obstacles,
            obstacle_fields,
        })
    };
    let loaded = if agents_ok && obstacles_ok && fields_ok {
        whole()
    } else {
        None
    };
    match loaded {
        Some(file) if errors.is_empty() => Ok(file),
        // Only obstacle entries failed (each recorded its errors): the rest is checked too.
        Some(file) if !bad_obstacles.is_empty() => Err(Partial {
            errors: WorldErrors(errors),
            rest: Some(Box::new((file, bad_obstacles))),
        }),
        _ => {
            debug_assert!(!errors.is_empty(), "every failed section recorded an error");
            Err(WorldErrors(errors).into())
        }
    }
}
