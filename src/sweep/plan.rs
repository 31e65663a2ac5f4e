//! A sweep file, read with every problem located at its line and key, and
//! planned into runs: the grid's Cartesian product times the random samples,
//! each an ordinary world with its stable id.
//!
//! Order: grid keys in file order, the first one outermost and the last one
//! varying fastest; then, for each grid point, the random samples 0..samples.
//! The samples are drawn once (the same samples at every grid point, common
//! random numbers) from one ChaCha8 generator seeded with `[random] seed`:
//! sample after sample, key after key in file order, each `uniform` taking one
//! 64-bit draw, each `normal` two (Box-Muller), each `choice` one.

use std::path::{Path, PathBuf};

use rand_chacha::ChaCha8Rng;
use rand_core::{RngCore, SeedableRng};
use serde::de::IntoDeserializer;
use serde::{Deserialize, Serialize};
use toml::de::{DeTable, DeValue};
use toml::Spanned;

use super::ids::{invalid_run_id, run_id};
use crate::world::{check_dotted_key, World, WorldError, WorldErrors};

/// A figure of merit of one run: a column of `results.csv`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    /// s: the latest settle time over the agents (empty: an agent never settled).
    SettleTime,
    /// m: the largest final position error.
    FinalError,
    /// m: RMS of every agent's position error over the logged ticks of the second half of the run.
    RmsError,
    /// m: the smallest clearance of any agent to any obstacle.
    MinClearance,
    /// m: the smallest surface distance between agents (when `[checks] min_separation` is set).
    MinSeparation,
    /// N: the peak `|τ|∞`.
    PeakForce,
    /// s: the longest time any one agent spent saturated (ticks × dt).
    SaturationTime,
    /// Contacts reported by rapier.
    Collisions,
    /// Whether every `[checks]` entry passed.
    ChecksPassed,
    /// s of wall time for the run (the last column; it is the only one that
    /// differs between machines).
    WallTime,
}

pub const ALL_METRICS: &[Metric] = &[
    Metric::SettleTime,
    Metric::FinalError,
    Metric::RmsError,
    Metric::MinClearance,
    Metric::MinSeparation,
    Metric::PeakForce,
    Metric::SaturationTime,
    Metric::Collisions,
    Metric::ChecksPassed,
    Metric::WallTime,
];

impl Metric {
    pub fn name(self) -> &'static str {
        match self {
            Metric::SettleTime => "settle_time",
            Metric::FinalError => "final_error",
            Metric::RmsError => "rms_error",
            Metric::MinClearance => "min_clearance",
            Metric::MinSeparation => "min_separation",
            Metric::PeakForce => "peak_force",
            Metric::SaturationTime => "saturation_time",
            Metric::Collisions => "collisions",
            Metric::ChecksPassed => "checks_passed",
            Metric::WallTime => "wall_time",
        }
    }

    /// Axis label with the unit.
    pub fn label(self) -> &'static str {
        match self {
            Metric::SettleTime => "settle time [s]",
            Metric::FinalError => "final error [m]",
            Metric::RmsError => "RMS error, second half [m]",
            Metric::MinClearance => "min clearance [m]",
            Metric::MinSeparation => "min separation [m]",
            Metric::PeakForce => "peak |τ|∞ [N]",
            Metric::SaturationTime => "saturation time [s]",
            Metric::Collisions => "collisions",
            Metric::ChecksPassed => "checks passed (1 = yes)",
            Metric::WallTime => "wall time [s]",
        }
    }

    fn parse(name: &str) -> Option<Metric> {
        ALL_METRICS.iter().copied().find(|m| m.name() == name)
    }
}

/// Which runs keep their MCAP log in `DIR/logs/<id>.mcap`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KeepLogs {
    All,
    /// Runs that failed a check, blew up or errored.
    Failed,
    None,
}

/// A random distribution of one dotted key.
#[derive(Debug, Clone, PartialEq)]
pub enum Dist {
    Uniform(f64, f64),
    Normal(f64, f64),
    Choice(Vec<toml::Value>),
}

/// A place in the sweep file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct At {
    pub line: usize,
    pub column: usize,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub key: String,
    /// Each value with where it is written.
    pub values: Vec<(toml::Value, At)>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct RandomKey {
    pub key: String,
    pub dist: Dist,
    pub at: At,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Random {
    pub samples: usize,
    pub seed: u64,
    pub keys: Vec<RandomKey>,
}

/// A sweep file, read and checked (but not yet planned).
#[derive(Debug, Clone)]
pub struct SweepFile {
    /// As given on the command line (names it in messages).
    pub file: String,
    pub name: String,
    /// The base world, relative to the sweep file's folder.
    pub base: PathBuf,
    pub grid: Vec<Axis>,
    pub random: Option<Random>,
    pub metrics: Vec<Metric>,
    pub keep_logs: KeepLogs,
}

/// One planned run.
#[derive(Debug, Clone)]
pub struct PlannedRun {
    /// Position in the plan (0-based).
    pub index: usize,
    pub id: String,
    /// Every swept key with this run's value, grid keys then random keys.
    pub params: Vec<(String, toml::Value)>,
    /// The world to run, or why this run's world is invalid (located in the sweep file).
    pub world: Result<World, String>,
}

/// A planned sweep.
#[derive(Debug, Clone)]
pub struct Plan {
    pub sweep: SweepFile,
    pub runs: Vec<PlannedRun>,
}

/// The most runs one sweep may plan.
pub const MAX_RUNS: usize = 1_000_000;

struct Reader<'a> {
    file: &'a str,
    text: &'a str,
    errors: Vec<WorldError>,
}

impl Reader<'_> {
    fn at(&self, offset: usize) -> At {
        let offset = offset.min(self.text.len());
        let mut o = offset;
        while o > 0 && !self.text.is_char_boundary(o) {
            o -= 1;
        }
        let before = &self.text[..o];
        At {
            line: before.matches('\n').count() + 1,
            column: before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1,
        }
    }

    fn error(&self, at: At, key: Option<&str>, message: String) -> WorldError {
        WorldError {
            file: self.file.to_string(),
            line: at.line,
            column: at.column,
            key: key.map(str::to_string),
            message,
        }
    }

    fn fail(&mut self, offset: usize, key: &str, message: String) {
        let e = self.error(self.at(offset), Some(key), message);
        self.errors.push(e);
    }

    /// Entries of a table in file order (the parsed map is sorted by key).
    fn entries<'t, 'i>(
        t: &'t DeTable<'i>,
    ) -> Vec<(
        &'t Spanned<std::borrow::Cow<'i, str>>,
        &'t Spanned<DeValue<'i>>,
    )> {
        let mut v: Vec<_> = t.iter().collect();
        v.sort_by_key(|(k, _)| k.span().start);
        v
    }

    fn unknown(&mut self, t: &DeTable<'_>, prefix: &str, allowed: &[&str]) {
        for (k, _) in Self::entries(t) {
            let name = k.get_ref().as_ref();
            if !allowed.contains(&name) {
                let key = if prefix.is_empty() {
                    name.to_string()
                } else {
                    format!("{prefix}.{name}")
                };
                let quoted: Vec<String> = allowed.iter().map(|a| format!("`{a}`")).collect();
                self.fail(
                    k.span().start,
                    &key,
                    format!("unknown key `{name}`, expected {}", quoted.join(", ")),
                );
            }
        }
    }

    fn number(&mut self, v: &Spanned<DeValue<'_>>, key: &str) -> Option<f64> {
        let x = match v.get_ref() {
            DeValue::Float(f) => f.as_str().replace('_', "").parse::<f64>().ok(),
            DeValue::Integer(i) => i.as_str().replace('_', "").parse::<f64>().ok(),
            _ => None,
        };
        match x {
            Some(x) if x.is_finite() => Some(x),
            _ => {
                self.fail(v.span().start, key, "expected a finite number".into());
                None
            }
        }
    }

    fn toml_value(&mut self, v: &Spanned<DeValue<'_>>, key: &str) -> Option<toml::Value> {
        match toml::Value::deserialize(v.clone().into_deserializer()) {
            Ok(x) => Some(x),
            Err(e) => {
                self.fail(v.span().start, key, e.message().to_string());
                None
            }
        }
    }

    fn dotted(&mut self, k: &Spanned<std::borrow::Cow<'_, str>>, section: &str) -> Option<String> {
        let key = k.get_ref().to_string();
        match check_dotted_key(&key) {
            Ok(()) => Some(key),
            Err(message) => {
                self.fail(k.span().start, &format!("{section}.\"{key}\""), message);
                None
            }
        }
    }

    fn grid(&mut self, v: &Spanned<DeValue<'_>>) -> Vec<Axis> {
        let Some(t) = v.get_ref().as_table() else {
            self.fail(
                v.span().start,
                "grid",
                "expected a [grid] table of `\"dotted.key\" = [values…]`".into(),
            );
            return Vec::new();
        };
        let mut axes = Vec::new();
        for (k, v) in Self::entries(t) {
            let Some(key) = self.dotted(k, "grid") else {
                continue;
            };
            let Some(items) = v.get_ref().as_array() else {
                self.fail(
                    v.span().start,
                    &key,
                    format!("is a {}, expected an array of the values to sweep, e.g. `\"{key}\" = [1.0, 2.0]`", v.get_ref().type_str()),
                );
                continue;
            };
            if items.as_ref().is_empty() {
                self.fail(
                    v.span().start,
                    &key,
                    "is empty; expected at least one value".into(),
                );
                continue;
            }
            let mut values = Vec::new();
            for item in items.iter() {
                if let Some(x) = self.toml_value(item, &key) {
                    values.push((x, self.at(item.span().start)));
                }
            }
            axes.push(Axis { key, values });
        }
        axes
    }

    fn random(&mut self, v: &Spanned<DeValue<'_>>) -> Option<Random> {
        let Some(t) = v.get_ref().as_table() else {
            self.fail(v.span().start, "random", "expected a [random] table".into());
            return None;
        };
        let mut samples = None;
        let mut seed = 0u64;
        let mut keys = Vec::new();
        for (k, v) in Self::entries(t) {
            match k.get_ref().as_ref() {
                "samples" => match v
                    .get_ref()
                    .as_integer()
                    .and_then(|i| i.as_str().parse::<usize>().ok())
                {
                    Some(n) if (1..=MAX_RUNS).contains(&n) => samples = Some(n),
                    _ => self.fail(
                        v.span().start,
                        "random.samples",
                        format!("expected a whole number of samples from 1 to {MAX_RUNS}"),
                    ),
                },
                "seed" => match v
                    .get_ref()
                    .as_integer()
                    .and_then(|i| i.as_str().parse::<u64>().ok())
                {
                    Some(s) => seed = s,
                    None => self.fail(
                        v.span().start,
                        "random.seed",
                        "expected a whole number ≥ 0".into(),
                    ),
                },
                _ => {
                    let Some(key) = self.dotted(k, "random") else {
                        continue;
                    };
                    if let Some(dist) = self.dist(v, &key) {
                        keys.push(RandomKey {
                            key,
                            dist,
                            at: self.at(v.span().start),
                        });
                    }
                }
            }
        }
        match samples {
            Some(samples) => Some(Random {
                samples,
                seed,
                keys,
            }),
            None => {
                self.fail(
                    v.span().start,
                    "random.samples",
                    "is missing; expected `samples = N`, the number of random samples".into(),
                );
                None
            }
        }
    }

    fn dist(&mut self, v: &Spanned<DeValue<'_>>, key: &str) -> Option<Dist> {
        const EXPECTED: &str =
            "expected `{uniform = [lo, hi]}`, `{normal = [mean, sd]}` or `{choice = [a, b, …]}`";
        let entries: Vec<_> = v
            .get_ref()
            .as_table()
            .map(Self::entries)
            .unwrap_or_default();
        let [(kind, args)] = entries.as_slice() else {
            self.fail(v.span().start, key, EXPECTED.into());
            return None;
        };
        let kind_name = kind.get_ref().as_ref();
        let Some(items) = args.get_ref().as_array() else {
            self.fail(args.span().start, key, EXPECTED.into());
            return None;
        };
        let items = items.as_ref();
        match kind_name {
            "uniform" | "normal" => {
                if items.len() != 2 {
                    self.fail(
                        args.span().start,
                        key,
                        format!("`{kind_name}` takes two numbers; {EXPECTED}"),
                    );
                    return None;
                }
                let a = self.number(&items[0], key)?;
                let b = self.number(&items[1], key)?;
                if kind_name == "uniform" {
                    if a > b {
                        self.fail(
                            args.span().start,
                            key,
                            format!("`uniform = [{a}, {b}]`: expected lo ≤ hi"),
                        );
                        return None;
                    }
                    Some(Dist::Uniform(a, b))
                } else {
                    if b < 0.0 {
                        self.fail(
                            args.span().start,
                            key,
                            format!("`normal = [{a}, {b}]`: expected sd ≥ 0"),
                        );
                        return None;
                    }
                    Some(Dist::Normal(a, b))
                }
            }
            "choice" => {
                if items.is_empty() {
                    self.fail(
                        args.span().start,
                        key,
                        "`choice` is empty; expected at least one value".into(),
                    );
                    return None;
                }
                let values: Option<Vec<_>> =
                    items.iter().map(|i| self.toml_value(i, key)).collect();
                values.map(Dist::Choice)
            }
            other => {
                self.fail(
                    kind.span().start,
                    key,
                    format!("unknown distribution `{other}`; {EXPECTED}"),
                );
                None
            }
        }
    }

    fn outputs(&mut self, v: &Spanned<DeValue<'_>>) -> (Vec<Metric>, KeepLogs) {
        let mut metrics = ALL_METRICS.to_vec();
        let mut keep = KeepLogs::Failed;
        let Some(t) = v.get_ref().as_table() else {
            self.fail(
                v.span().start,
                "outputs",
                "expected an [outputs] table".into(),
            );
            return (metrics, keep);
        };
        self.unknown(t, "outputs", &["metrics", "keep_logs"]);
        for (k, v) in Self::entries(t) {
            match k.get_ref().as_ref() {
                "metrics" => {
                    let names: Vec<&str> = ALL_METRICS.iter().map(|m| m.name()).collect();
                    let expected = names
                        .iter()
                        .map(|n| format!("`{n}`"))
                        .collect::<Vec<_>>()
                        .join(", ");
                    let Some(items) = v.get_ref().as_array() else {
                        self.fail(
                            v.span().start,
                            "outputs.metrics",
                            format!("expected an array of {expected}"),
                        );
                        continue;
                    };
                    let mut chosen = Vec::new();
                    for item in items.iter() {
                        match item.get_ref().as_str().and_then(Metric::parse) {
                            Some(m) if !chosen.contains(&m) => chosen.push(m),
                            Some(m) => self.fail(
                                item.span().start,
                                "outputs.metrics",
                                format!("`{}` is listed twice", m.name()),
                            ),
                            None => self.fail(
                                item.span().start,
                                "outputs.metrics",
                                format!("unknown figure of merit; expected one of {expected}"),
                            ),
                        }
                    }
                    // wall time, when asked for, is always the last column.
                    chosen.sort_by_key(|m| *m == Metric::WallTime);
                    metrics = chosen;
                }
                "keep_logs" => match v.get_ref().as_str() {
                    Some("all") => keep = KeepLogs::All,
                    Some("failed") => keep = KeepLogs::Failed,
                    Some("none") => keep = KeepLogs::None,
                    _ => self.fail(
                        v.span().start,
                        "outputs.keep_logs",
                        "expected \"all\", \"failed\" or \"none\"".into(),
                    ),
                },
                _ => {}
            }
        }
        (metrics, keep)
    }
}

impl SweepFile {
    /// Reads a sweep file; every problem is one located error.
    pub fn load(path: &Path) -> Result<SweepFile, WorldErrors> {
        let file = path.display().to_string();
        let text = crate::world::read_world_text(path).map_err(|e| {
            WorldErrors(vec![WorldError {
                file: file.clone(),
                line: 0,
                column: 0,
                key: None,
                message: format!("cannot read the sweep file: {e}"),
            }])
        })?;
        let folder = path.parent().unwrap_or(Path::new(""));
        SweepFile::parse(&text, &file, folder)
    }

    /// Parses sweep-file text; `base` is taken relative to `folder`.
    pub fn parse(text: &str, file: &str, folder: &Path) -> Result<SweepFile, WorldErrors> {
        let mut r = Reader {
            file,
            text,
            errors: Vec::new(),
        };
        let doc = match DeTable::parse(text) {
            Ok(doc) => doc,
            Err(e) => {
                let at = r.at(e.span().map_or(0, |s| s.start));
                return Err(WorldErrors(vec![r.error(
                    at,
                    None,
                    format!("invalid TOML: {}", e.message().trim()),
                )]));
            }
        };
        let t = doc.get_ref();
        r.unknown(
            t,
            "",
            &["name", "description", "base", "grid", "random", "outputs"],
        );
        let get = |key: &str| {
            t.iter()
                .find(|(k, _)| k.get_ref().as_ref() == key)
                .map(|(_, v)| v)
        };
        let name = match get("name").map(|v| (v, v.get_ref().as_str())) {
            Some((_, Some(n))) if !n.is_empty() && !n.contains(['/', '\\']) => n.to_string(),
            Some((v, _)) => {
                r.fail(
                    v.span().start,
                    "name",
                    "expected a non-empty string without slashes".into(),
                );
                String::new()
            }
            None => {
                r.fail(
                    0,
                    "name",
                    "is missing; expected `name = \"…\"`, the sweep's name".into(),
                );
                String::new()
            }
        };
        let base = match get("base").map(|v| (v, v.get_ref().as_str())) {
            Some((_, Some(b))) => folder.join(b),
            Some((v, None)) => {
                r.fail(
                    v.span().start,
                    "base",
                    "expected a string: the world file, relative to the sweep file".into(),
                );
                PathBuf::new()
            }
            None => {
                r.fail(0, "base", "is missing; expected `base = \"../worlds/….toml\"`, relative to the sweep file".into());
                PathBuf::new()
            }
        };
        let grid = get("grid").map(|v| r.grid(v)).unwrap_or_default();
        let random = get("random").and_then(|v| r.random(v));
        let (metrics, keep_logs) = match get("outputs") {
            Some(v) => r.outputs(v),
            None => (ALL_METRICS.to_vec(), KeepLogs::Failed),
        };
        if let Some(random) = &random {
            for k in &random.keys {
                if grid.iter().any(|a| a.key == k.key) {
                    let e = r.error(
                        k.at,
                        Some(&k.key),
                        "is both in [grid] and in [random]; sweep each key in one of them".into(),
                    );
                    r.errors.push(e);
                }
            }
        }
        if grid.is_empty()
            && random.as_ref().is_none_or(|r| r.keys.is_empty())
            && r.errors.is_empty()
        {
            r.fail(0, "grid", "nothing to sweep: expected a [grid] or a [random] table with at least one dotted world key".into());
        }
        if !r.errors.is_empty() {
            let mut errors = r.errors;
            errors.sort_by_key(|e| (e.line, e.column));
            return Err(WorldErrors(errors));
        }
        Ok(SweepFile {
            file: file.to_string(),
            name,
            base,
            grid,
            random,
            metrics,
            keep_logs,
        })
    }

    /// Every swept key: grid keys, then random keys.
    pub fn keys(&self) -> Vec<String> {
        let mut keys: Vec<String> = self.grid.iter().map(|a| a.key.clone()).collect();
        if let Some(r) = &self.random {
            keys.extend(r.keys.iter().map(|k| k.key.clone()));
        }
        keys
    }

    /// The random keys only.
    pub fn random_keys(&self) -> Vec<String> {
        self.random
            .as_ref()
            .map(|r| r.keys.iter().map(|k| k.key.clone()).collect())
            .unwrap_or_default()
    }

    /// The samples: `samples` rows of one value per random key (see the module doc).
    fn draw(&self) -> Vec<Vec<toml::Value>> {
        let Some(random) = &self.random else {
            return vec![Vec::new()];
        };
        let mut rng = ChaCha8Rng::seed_from_u64(random.seed);
        // 53 random bits as a float in [0, 1).
        let mut unit = move || (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        (0..random.samples)
            .map(|_| {
                random
                    .keys
                    .iter()
                    .map(|k| match &k.dist {
                        Dist::Uniform(lo, hi) => toml::Value::Float(lo + (hi - lo) * unit()),
                        Dist::Normal(mean, sd) => {
                            let (u1, u2) = (unit(), unit());
                            let z = libm::sqrt(-2.0 * libm::log(1.0 - u1))
                                * libm::cos(2.0 * std::f64::consts::PI * u2);
                            toml::Value::Float(mean + sd * z)
                        }
                        Dist::Choice(values) => {
                            let i = ((unit() * values.len() as f64) as usize).min(values.len() - 1);
                            values[i].clone()
                        }
                    })
                    .collect()
            })
            .collect()
    }

    /// Where each swept key's value is written, for the value used at `choice`
    /// (grid) or for the key (random).
    fn located(&self, index: usize, grid_choice: &[usize]) -> (At, bool) {
        if index < self.grid.len() {
            (self.grid[index].values[grid_choice[index]].1, false)
        } else {
            let r = self
                .random
                .as_ref()
                .expect("random keys come from [random]");
            (r.keys[index - self.grid.len()].at, true)
        }
    }

    /// Plans the sweep: loads the base world and builds every run's world.
    /// A grid value that makes a world invalid is an error of the sweep file
    /// (exit 2); a random sample that does is a planned run marked invalid,
    /// recorded with its error when the sweep runs.
    pub fn plan(self) -> Result<Plan, WorldErrors> {
        let base_file = self.base.display().to_string();
        let base_text = crate::world::read_world_text(&self.base).map_err(|e| {
            WorldErrors(vec![WorldError {
                file: self.file.clone(),
                line: 1,
                column: 1,
                key: Some("base".into()),
                message: format!("cannot read the base world {base_file}: {e}"),
            }])
        })?;
        // The base must be a valid world on its own; its errors point into it.
        World::parse(&base_text, &base_file)?;
        let sizes: Vec<usize> = self.grid.iter().map(|a| a.values.len()).collect();
        let grid_points = sizes.iter().try_fold(1usize, |n, &s| n.checked_mul(s));
        let samples = self.draw();
        let total = grid_points.and_then(|g| g.checked_mul(samples.len()));
        if total.is_none_or(|t| t > MAX_RUNS) {
            return Err(WorldErrors(vec![WorldError {
                file: self.file.clone(),
                line: 1,
                column: 1,
                key: Some("grid".into()),
                message: format!("plans more than {MAX_RUNS} runs; sweep fewer values"),
            }]));
        }
        let grid_points = grid_points.unwrap_or(0);
        let keys = self.keys();
        let mut runs = Vec::new();
        let mut errors: Vec<WorldError> = Vec::new();
        let mut first_errors: Vec<WorldError> = Vec::new();
        for g in 0..grid_points {
            // Mixed radix, the last grid key fastest.
            let mut choice = vec![0; sizes.len()];
            let mut rest = g;
            for (i, &s) in sizes.iter().enumerate().rev() {
                choice[i] = rest % s;
                rest /= s;
            }
            for sample in &samples {
                let mut params: Vec<(String, toml::Value)> = self
                    .grid
                    .iter()
                    .zip(&choice)
                    .map(|(a, &c)| (a.key.clone(), a.values[c].0.clone()))
                    .collect();
                params.extend(
                    keys[self.grid.len()..]
                        .iter()
                        .cloned()
                        .zip(sample.iter().cloned()),
                );
                let index = runs.len();
                let world = match World::with_dotted(&base_text, &base_file, &params) {
                    Ok(w) => Ok(w),
                    Err(problems) => {
                        let mut lines = Vec::new();
                        for p in problems {
                            let i = p.override_index.unwrap_or(0);
                            let (at, random) = self.located(i, &choice);
                            let value = show_value(&params[i].1);
                            let message = match (&p.key, p.override_index) {
                                (Some(k), Some(_))
                                    if *k == params[i].0
                                        || (k.starts_with("agents[")
                                            && params[i].0.starts_with("agent_defaults.")) =>
                                {
                                    format!("= {value}: {}", p.message)
                                }
                                (Some(k), _) => {
                                    format!("= {value} makes `{k}` invalid: {}", p.message)
                                }
                                (None, _) => format!("= {value}: {}", p.message),
                            };
                            let e = WorldError {
                                file: self.file.clone(),
                                line: at.line,
                                column: at.column,
                                key: Some(params[i].0.clone()),
                                message: format!("{message} (run {index})"),
                            };
                            let line = format!("{e}");
                            if lines.contains(&line) {
                                continue;
                            }
                            lines.push(line);
                            if index == 0 {
                                first_errors.push(e.clone());
                            }
                            if !random {
                                errors.push(e);
                            }
                        }
                        Err(lines.join("\n"))
                    }
                };
                let id = match &world {
                    Ok(w) => run_id(w),
                    Err(_) => invalid_run_id(&base_text, &params),
                };
                runs.push(PlannedRun {
                    index,
                    id,
                    params,
                    world,
                });
            }
        }
        if !errors.is_empty() {
            // One line per distinct problem (the same bad value recurs in many runs).
            let mut seen = std::collections::BTreeSet::new();
            errors.retain(|e| {
                let m = e
                    .message
                    .rsplit_once(" (run ")
                    .map_or(e.message.as_str(), |(m, _)| m);
                seen.insert((e.line, e.column, m.to_string()))
            });
            errors.sort_by_key(|e| (e.line, e.column));
            return Err(WorldErrors(errors));
        }
        // A random key that breaks every sample is a mistake of the file, not bad luck.
        if !runs.is_empty() && runs.iter().all(|r| r.world.is_err()) {
            for e in &mut first_errors {
                e.message.push_str("; every run of the sweep is invalid");
            }
            return Err(WorldErrors(first_errors));
        }
        let mut first_of = std::collections::HashMap::new();
        for run in &runs {
            if let Some(first) = first_of.insert(run.id.clone(), run.index) {
                return Err(WorldErrors(vec![WorldError {
                    file: self.file.clone(),
                    line: 1,
                    column: 1,
                    key: None,
                    message: format!(
                        "runs {first} and {} are the same world (id {}): list each value once",
                        run.index, run.id
                    ),
                }]));
            }
        }
        Ok(Plan { sweep: self, runs })
    }
}

/// A swept value as the table shows it: strings bare, numbers in Rust's
/// shortest round-trip form.
pub fn show_value(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Float(f) => format!("{f}"),
        toml::Value::Integer(i) => format!("{i}"),
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sweep(text: &str) -> Result<SweepFile, WorldErrors> {
        let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps");
        SweepFile::parse(text, "s.toml", &folder)
    }

    #[test]
    fn a_grid_plans_its_cartesian_product_last_key_fastest() {
        let s = sweep(
            "name = \"g\"\nbase = \"../worlds/paper-formation.toml\"\n[grid]\n\"controller.kind\" = [\"nftsm\", \"asymptotic\"]\n\"controller.c_sigma\" = [2.0, 4.0, 8.0]\n",
        )
        .unwrap();
        let plan = s.plan().unwrap();
        assert_eq!(plan.runs.len(), 6);
        let shown: Vec<String> = plan
            .runs
            .iter()
            .map(|r| {
                r.params
                    .iter()
                    .map(|(_, v)| show_value(v))
                    .collect::<Vec<_>>()
                    .join(" ")
            })
            .collect();
        assert_eq!(shown[0], "nftsm 2");
        assert_eq!(shown[1], "nftsm 4");
        assert_eq!(shown[3], "asymptotic 2");
        assert!(plan.runs.iter().all(|r| r.world.is_ok()));
        assert_eq!(plan.runs[0].id.len(), 12);
    }

    #[test]
    fn random_samples_are_reproducible_and_in_range() {
        let text = "name = \"r\"\nbase = \"../worlds/paper-formation.toml\"\n[random]\nsamples = 20\nseed = 3\n\"agent_defaults.mass\" = {uniform = [1.0, 2.0]}\n\"agent_defaults.damping\" = {normal = [0.3, 0.05]}\n\"controller.kind\" = {choice = [\"nftsm\", \"asymptotic\"]}\n";
        let a = sweep(text).unwrap().plan().unwrap();
        let b = sweep(text).unwrap().plan().unwrap();
        let ids = |p: &Plan| p.runs.iter().map(|r| r.id.clone()).collect::<Vec<_>>();
        assert_eq!(ids(&a), ids(&b));
        for r in &a.runs {
            let m = r.params[0].1.as_float().unwrap();
            assert!((1.0..2.0).contains(&m));
        }
        let kinds: std::collections::BTreeSet<String> =
            a.runs.iter().map(|r| show_value(&r.params[2].1)).collect();
        assert_eq!(kinds.len(), 2);
        let c = sweep(&text.replace("seed = 3", "seed = 4"))
            .unwrap()
            .plan()
            .unwrap();
        assert_ne!(ids(&a), ids(&c));
    }

    #[test]
    fn bad_sweep_files_are_located_errors() {
        let e = sweep("name = \"g\"\nbase = \"../worlds/paper-formation.toml\"\n[grid]\n\"controller.c_sigma\" = [2.0, -1.0]\n")
            .unwrap()
            .plan()
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("s.toml:4:30: `controller.c_sigma`: = -1: "),
            "{e}"
        );
        let e = sweep("name = \"g\"\nbase = \"../worlds/paper-formation.toml\"\n[grid]\n\"controller.c_sigmaa\" = [2.0]\n")
            .unwrap()
            .plan()
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("s.toml:4:26: `controller.c_sigmaa`")
                && e.contains("did you mean `c_sigma`"),
            "{e}"
        );
        let e = sweep("name = \"g\"\nbase = \"../worlds/paper-formation.toml\"\nextra = 1\n[grid]\n\"a..b\" = [1]\n[random]\nseed = 1\n\"x.y\" = {triangle = [1, 2]}\n[outputs]\nmetrics = [\"settle\"]\nkeep_logs = \"some\"\n")
            .unwrap_err()
            .to_string();
        let lines: Vec<&str> = e.lines().collect();
        assert_eq!(lines.len(), 6, "{e}");
        assert!(
            lines[0].starts_with("s.toml:3:1: `extra`: unknown key"),
            "{e}"
        );
        assert!(
            lines[1].starts_with("s.toml:5:1: `grid.\"a..b\"`"),
            "{e}"
        );
        assert!(
            lines[2].starts_with("s.toml:6:1: `random.samples`: is missing"),
            "{e}"
        );
        assert!(lines[3].contains("unknown distribution `triangle`"), "{e}");
        assert!(
            lines[4].contains("`outputs.metrics`: unknown figure of merit"),
            "{e}"
        );
        assert!(lines[5].contains("`outputs.keep_logs`"), "{e}");
        let e = sweep("name = \"g\"\nbase = \"nope.toml\"\n[grid]\n\"simulation.seed\" = [1]\n")
            .unwrap()
            .plan()
            .unwrap_err()
            .to_string();
        assert!(e.contains("`base`: cannot read the base world"), "{e}");
        let e = sweep("name = \"g\"\nbase = \"../worlds/paper-formation.toml\"\n[grid]\n\"simulation.seed\" = [1, 1]\n")
            .unwrap()
            .plan()
            .unwrap_err()
            .to_string();
        assert!(e.contains("runs 0 and 1 are the same world"), "{e}");
    }

    #[test]
    fn an_invalid_random_sample_is_a_planned_invalid_run() {
        let p = sweep("name = \"r\"\nbase = \"../worlds/paper-formation.toml\"\n[random]\nsamples = 30\nseed = 1\n\"agent_defaults.mass\" = {normal = [0.1, 0.5]}\n")
            .unwrap()
            .plan()
            .unwrap();
        let bad: Vec<_> = p.runs.iter().filter(|r| r.world.is_err()).collect();
        assert!(!bad.is_empty() && bad.len() < 30);
        let e = bad[0].world.as_ref().unwrap_err();
        assert!(
            e.starts_with("s.toml:6:25: `agent_defaults.mass`: = -"),
            "{e}"
        );
    }
}
