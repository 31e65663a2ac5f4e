//! A checked sweep file planned into runs: the grid's Cartesian product times the random samples,
//! each a set of overrides of the base world with its stable id.
//!
//! Order: grid keys in file order, the first one outermost and the last one
//! varying fastest; then, for each grid point, the random samples 0..samples.
//! The samples are drawn once (the same samples at every grid point, common
//! random numbers) from one ChaCha8 generator seeded with `[random] seed`:
//! sample after sample, key after key in file order, each `uniform` taking one
//! 64-bit draw, each `normal` two (Box-Muller), each `choice` one. A sample
//! equal to an earlier one is drawn again (two runs of one world are one run),
//! so random keys with finitely many combinations (only `choice`s) can give at
//! most that many samples, which is an error of the file beyond.
//!
//! A plan holds the base world's text once and each run's overrides, never
//! the runs' worlds: a run's world is built when it is checked or run, one at
//! a time (`Plan::world`), and a shard builds only its own.

use std::collections::{BTreeSet, HashMap};

use rand_chacha::ChaCha8Rng;
use rand_core::{RngCore, SeedableRng};

use super::file::{show_value, At, Dist, SweepFile};
use super::ids::{base_digest, run_id};
use super::shard::Shard;
use crate::world::{World, WorldError, WorldErrors};

/// One planned run: its overrides of the base world, not its world.
#[derive(Debug, Clone)]
pub struct PlannedRun {
    /// Position in the plan (0-based).
    pub index: usize,
    /// Its stable id (the name of its record and log).
    pub id: String,
    /// This run's value of every swept key (`SweepFile::keys()`: grid keys,
    /// then random keys); `Plan::params` pairs them with their keys.
    pub values: Vec<toml::Value>,
}

/// A planned sweep.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The sweep file it was planned from.
    pub sweep: SweepFile,
    /// Every run, in index order.
    pub runs: Vec<PlannedRun>,
    /// The base world file's text and name, read once.
    base_text: String,
    base_file: String,
}

/// Why a run's world cannot be built: the located lines, and which of them are
/// the sweep file's fault (a grid value) rather than a random sample's.
#[derive(Debug, Clone)]
pub(crate) struct InvalidRun {
    pub(crate) message: String,
    pub(crate) file_errors: Vec<WorldError>,
    pub(crate) all_errors: Vec<WorldError>,
}

/// The most runs one sweep may plan.
pub(crate) const MAX_RUNS: usize = 1_000_000;

/// The most draws spent finding distinct samples, per sample asked for.
const DRAWS_PER_SAMPLE: usize = 1000;

fn file_error(file: &str, at: At, key: Option<&str>, message: String) -> WorldErrors {
    WorldErrors(vec![WorldError {
        file: file.to_string(),
        line: at.line,
        column: at.column,
        key: key.map(str::to_string),
        message,
    }])
}

impl Dist {
    /// How many distinct values it takes, when finitely many (`choice`, or a
    /// distribution of width 0); `None` for a continuous one.
    fn distinct_values(&self) -> Option<usize> {
        match self {
            Dist::Uniform(lo, hi) => (lo == hi).then_some(1),
            Dist::Normal(_, sd) => (*sd == 0.0).then_some(1),
            Dist::Choice(values) => {
                let shown: BTreeSet<String> = values.iter().map(|v| v.to_string()).collect();
                Some(shown.len())
            }
        }
    }
}

impl SweepFile {
    /// The samples: `samples` distinct rows of one value per random key (see the module doc).
    fn draw(&self) -> Result<Vec<Vec<toml::Value>>, WorldErrors> {
        let Some(random) = &self.random else {
            return Ok(vec![Vec::new()]);
        };
        // The number of distinct rows, when the keys allow finitely many.
        let space = random.keys.iter().try_fold(1usize, |n, k| {
            k.dist.distinct_values().map(|d| n.saturating_mul(d))
        });
        if let Some(k) = space.filter(|&k| k < random.samples) {
            return Err(file_error(
                &self.file,
                random.samples_at,
                Some("random.samples"),
                format!(
                    "asks for {} samples, but the random keys (only `choice`s) have {k} distinct combinations, so at most {k} distinct worlds: ask for at most {k}, or sweep these keys in [grid]",
                    random.samples
                ),
            ));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(random.seed);
        let mut unit = move || crate::math::unit_interval(rng.next_u64());
        let mut rows = Vec::with_capacity(random.samples);
        let mut seen = BTreeSet::new();
        let mut draws = 0usize;
        let budget = random.samples.saturating_mul(DRAWS_PER_SAMPLE);
        while rows.len() < random.samples {
            if draws == budget {
                return Err(file_error(
                    &self.file,
                    random.samples_at,
                    Some("random.samples"),
                    format!(
                        "found only {} distinct samples of the {} asked for in {draws} draws: the distributions are too narrow; ask for fewer",
                        rows.len(),
                        random.samples
                    ),
                ));
            }
            draws += 1;
            let row: Vec<toml::Value> = random
                .keys
                .iter()
                .map(|k| match &k.dist {
                    Dist::Uniform(lo, hi) => toml::Value::Float(lo + (hi - lo) * unit()),
                    Dist::Normal(mean, sd) => {
                        let (u1, u2) = (unit(), unit());
                        let z = crate::math::box_muller(1.0 - u1, u2);
                        toml::Value::Float(mean + sd * z)
                    }
                    Dist::Choice(values) => {
                        let i = ((unit() * values.len() as f64) as usize).min(values.len() - 1);
                        values[i].clone()
                    }
                })
                .collect();
            let key: Vec<String> = row.iter().map(|v| v.to_string()).collect();
            if seen.insert(key) {
                rows.push(row);
            }
        }
        Ok(rows)
    }

    /// Which value of each grid axis run `run` takes: mixed radix over the
    /// grid points, the last grid key fastest, each point `samples` runs long.
    fn grid_choice(&self, run: usize) -> Vec<usize> {
        let samples = self.random.as_ref().map_or(1, |r| r.samples);
        let mut rest = run / samples;
        let mut choice = vec![0; self.grid.len()];
        for (i, a) in self.grid.iter().enumerate().rev() {
            choice[i] = rest % a.values.len();
            rest /= a.values.len();
        }
        choice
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

    /// Plans the sweep and checks every run's world (one at a time): a grid
    /// value that makes a world invalid is an error of the sweep file (exit 2);
    /// a random sample that does is a planned run marked invalid, recorded
    /// with its error when the sweep runs.
    pub fn plan(self) -> Result<Plan, WorldErrors> {
        let plan = self.plan_overrides()?;
        plan.check(Shard::ALL)?;
        Ok(plan)
    }

    /// Plans the sweep, checking only the worlds of `shard`'s runs.
    pub fn plan_shard(self, shard: Shard) -> Result<Plan, WorldErrors> {
        let plan = self.plan_overrides()?;
        plan.check(shard)?;
        Ok(plan)
    }

    /// Every run's overrides and id, no world built: the base world is read
    /// and checked once, the samples drawn.
    pub fn plan_overrides(self) -> Result<Plan, WorldErrors> {
        let base_file = self.base.display().to_string();
        let base_text = crate::world::read_world_text(&self.base).map_err(|e| {
            file_error(
                &self.file,
                At { line: 1, column: 1 },
                Some("base"),
                format!("cannot read the base world {base_file}: {e}"),
            )
        })?;
        // The base must be a valid world on its own; its errors point into it.
        let base = World::parse(&base_text, &base_file)?;
        let digest = base_digest(&base_text, &base);
        drop(base);
        let grid_points = self
            .grid
            .iter()
            .try_fold(1usize, |n, a| n.checked_mul(a.values.len()));
        let random_runs = self.random.as_ref().map_or(1, |r| r.samples);
        let total = grid_points.and_then(|g| g.checked_mul(random_runs));
        if total.is_none_or(|t| t > MAX_RUNS) {
            return Err(file_error(
                &self.file,
                At { line: 1, column: 1 },
                Some("grid"),
                format!("plans more than {MAX_RUNS} runs; sweep fewer values"),
            ));
        }
        let samples = self.draw()?;
        let grid_points = grid_points.unwrap_or(0);
        let keys = self.keys();
        let mut runs = Vec::with_capacity(grid_points * samples.len());
        for g in 0..grid_points {
            let choice = self.grid_choice(g * samples.len());
            for sample in &samples {
                let mut values: Vec<toml::Value> = self
                    .grid
                    .iter()
                    .zip(&choice)
                    .map(|(a, &c)| a.values[c].0.clone())
                    .collect();
                values.extend(sample.iter().cloned());
                runs.push(PlannedRun {
                    index: runs.len(),
                    id: run_id(&digest, keys.iter().zip(&values)),
                    values,
                });
            }
        }
        // Distinct values and samples make distinct runs; two equal ids are
        // then a collision of the 48-bit hash, which would share one record.
        let mut first_of = HashMap::with_capacity(runs.len());
        for run in &runs {
            if let Some(first) = first_of.insert(run.id.as_str(), run.index) {
                return Err(file_error(
                    &self.file,
                    At { line: 1, column: 1 },
                    None,
                    format!(
                        "runs {first} and {} have the same id {}: change `[random] seed` or a value",
                        run.index, run.id
                    ),
                ));
            }
        }
        drop(first_of);
        Ok(Plan {
            sweep: self,
            runs,
            base_text,
            base_file,
        })
    }
}

impl Plan {
    /// `run`'s overrides: each swept key with its value.
    pub(crate) fn params(&self, run: &PlannedRun) -> Vec<(String, toml::Value)> {
        self.sweep
            .keys()
            .into_iter()
            .zip(run.values.iter().cloned())
            .collect()
    }

    /// The world of `run`, built now from the base world and its overrides.
    pub(crate) fn world(&self, run: &PlannedRun) -> Result<World, InvalidRun> {
        let params = &self.params(run);
        let problems = match World::with_dotted(&self.base_text, &self.base_file, params) {
            Ok(w) => return Ok(w),
            Err(problems) => problems,
        };
        let s = &self.sweep;
        let grid_choice = s.grid_choice(run.index);
        let (mut lines, mut file_errors, mut all_errors) = (Vec::new(), Vec::new(), Vec::new());
        for p in problems {
            let i = p.override_index.unwrap_or(0);
            let (at, random) = s.located(i, &grid_choice);
            let value = show_value(&params[i].1);
            let message = match (&p.key, p.override_index) {
                (Some(k), Some(_))
                    if *k == params[i].0
                        || (k.starts_with("agents[")
                            && params[i].0.starts_with("agent_defaults.")) =>
                {
                    format!("= {value}: {}", p.message)
                }
                (Some(k), _) => format!("= {value} makes `{k}` invalid: {}", p.message),
                (None, _) => format!("= {value}: {}", p.message),
            };
            let e = WorldError {
                file: s.file.clone(),
                line: at.line,
                column: at.column,
                key: Some(params[i].0.clone()),
                message: format!("{message} (run {})", run.index),
            };
            let line = format!("{e}");
            if lines.contains(&line) {
                continue;
            }
            lines.push(line);
            all_errors.push(e.clone());
            if !random {
                file_errors.push(e);
            }
        }
        Err(InvalidRun {
            message: lines.join("\n"),
            file_errors,
            all_errors,
        })
    }

    /// Builds the world of each run of `shard`, one at a time: the runs whose
    /// random sample makes the world invalid, `(index, why)`, or the sweep
    /// file's errors (a grid value that makes a world invalid, or a random
    /// key that makes every run of the whole plan invalid).
    pub fn check(&self, shard: Shard) -> Result<Vec<(usize, String)>, WorldErrors> {
        let mut invalid = Vec::new();
        let mut errors: Vec<WorldError> = Vec::new();
        let mut first_errors: Vec<WorldError> = Vec::new();
        let mut seen = BTreeSet::new();
        for run in self.runs.iter().filter(|r| shard.contains(r.index)) {
            let Err(bad) = self.world(run) else {
                continue;
            };
            if invalid.is_empty() {
                first_errors = bad.all_errors;
            }
            for e in bad.file_errors {
                // One line per distinct problem (the same bad value recurs in many runs).
                let m = e
                    .message
                    .rsplit_once(" (run ")
                    .map_or(e.message.clone(), |(m, _)| m.to_string());
                if seen.insert((e.line, e.column, m)) {
                    errors.push(e);
                }
            }
            invalid.push((run.index, bad.message));
        }
        if !errors.is_empty() {
            errors.sort_by_key(|e| (e.line, e.column));
            return Err(WorldErrors(errors));
        }
        // A random key that breaks every sample is a mistake of the file, not bad luck.
        if shard == Shard::ALL && !self.runs.is_empty() && invalid.len() == self.runs.len() {
            for e in &mut first_errors {
                e.message.push_str("; every run of the sweep is invalid");
            }
            return Err(WorldErrors(first_errors));
        }
        Ok(invalid)
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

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
                r.values
                    .iter()
                    .map(show_value)
                    .collect::<Vec<_>>()
                    .join(" ")
            })
            .collect();
        assert_eq!(shown[0], "nftsm 2");
        assert_eq!(shown[1], "nftsm 4");
        assert_eq!(shown[3], "asymptotic 2");
        assert!(plan.check(Shard::ALL).unwrap().is_empty());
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
            let m = r.values[0].as_float().unwrap();
            assert!((1.0..2.0).contains(&m));
        }
        let kinds: std::collections::BTreeSet<String> =
            a.runs.iter().map(|r| show_value(&r.values[2])).collect();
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
        assert!(lines[1].starts_with("s.toml:5:1: `grid.\"a..b\"`"), "{e}");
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
        // A value listed twice (also as 2 and 2.0) is located where it is listed again.
        let e = sweep("name = \"g\"\nbase = \"../worlds/paper-formation.toml\"\n[grid]\n\"simulation.seed\" = [1, 1]\n\"controller.c_sigma\" = [2, 4.0, 2.0]\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("s.toml:4:25: `simulation.seed`: = 1 is listed twice (first at 4:22)"),
            "{e}"
        );
        assert!(
            e.contains("s.toml:5:33: `controller.c_sigma`: = 2 is listed twice (first at 5:25)"),
            "{e}"
        );
    }

    #[test]
    fn an_invalid_random_sample_is_a_planned_invalid_run() {
        let p = sweep("name = \"r\"\nbase = \"../worlds/paper-formation.toml\"\n[random]\nsamples = 30\nseed = 1\n\"agent_defaults.mass\" = {normal = [0.1, 0.5]}\n")
            .unwrap()
            .plan()
            .unwrap();
        let bad = p.check(Shard::ALL).unwrap();
        assert!(!bad.is_empty() && bad.len() < 30);
        let e = &bad[0].1;
        assert!(
            e.starts_with("s.toml:6:25: `agent_defaults.mass`: = -"),
            "{e}"
        );
    }

    #[test]
    fn grid_ranges_are_computed_in_decimal_and_print_as_written() {
        let s = sweep("name = \"g\"\nbase = \"../worlds/paper-formation.toml\"\n[grid]\n\"controller.c_sigma\" = {from = 0.1, to = 1.0, step = 0.1}\n\"controller.c_s\" = {from = 17.0, to = 17.6, step = 0.2}\n\"simulation.seed\" = {from = 0, to = 4, step = 2}\n")
            .unwrap();
        let shown = |a: usize| -> Vec<String> {
            s.grid[a]
                .values
                .iter()
                .map(|(v, _)| show_value(v))
                .collect()
        };
        assert_eq!(
            shown(0),
            ["0.1", "0.2", "0.3", "0.4", "0.5", "0.6", "0.7", "0.8", "0.9", "1"]
        );
        assert_eq!(shown(1), ["17", "17.2", "17.4", "17.6"]);
        assert_eq!(shown(2), ["0", "2", "4"]);
        assert!(s.grid[2].values.iter().all(|(v, _)| v.is_integer()));
        assert_eq!(
            (s.grid[1].values[2].1.line, s.grid[1].values[2].1.column),
            (5, 20)
        );
        let plan = s.plan().unwrap();
        assert_eq!(plan.runs.len(), 10 * 4 * 3);
        // Bad ranges are located errors.
        let e = sweep("name = \"g\"\nbase = \"../worlds/paper-formation.toml\"\n[grid]\n\"controller.c_sigma\" = {from = 1.0, to = 2.0, step = 0.0}\n\"controller.c_s\" = {from = 1.0, stp = 0.5}\n\"simulation.seed\" = {from = 0, to = 10000000, step = 1}\n")
            .unwrap_err()
            .to_string();
        let lines: Vec<&str> = e.lines().collect();
        assert!(
            lines[0].starts_with(
                "s.toml:4:24: `controller.c_sigma`: expected `{from = A, to = B, step = S}`"
            ),
            "{e}"
        );
        assert!(e.contains("`controller.c_s.stp`: unknown key `stp`"), "{e}");
        assert!(e.contains("`controller.c_s`: `to` is missing"), "{e}");
        assert!(
            e.contains("`simulation.seed`: has 10000001 points, more than the 1000000 runs"),
            "{e}"
        );
    }

    #[test]
    fn a_plan_holds_no_world_and_a_shard_checks_only_its_own() {
        // Run 1's value is out of range: the whole plan is refused, shard 0/2 is not.
        let text = "name = \"g\"\nbase = \"../worlds/paper-formation.toml\"\n[grid]\n\"controller.c_sigma\" = [2.0, -1.0]\n";
        assert!(sweep(text).unwrap().plan().is_err());
        let shard = Shard { index: 0, count: 2 };
        let plan = sweep(text).unwrap().plan_shard(shard).unwrap();
        assert_eq!(plan.runs.len(), 2);
        assert!(plan.world(&plan.runs[0]).is_ok());
        let bad = plan.world(&plan.runs[1]).unwrap_err();
        assert!(
            bad.message
                .starts_with("s.toml:4:30: `controller.c_sigma`: = -1: "),
            "{}",
            bad.message
        );
        assert_eq!(bad.file_errors.len(), 1);
    }
}
