//! A checked sweep file planned into runs: the grid's Cartesian product times the random samples,
//! each an ordinary world with its stable id.
//!
//! Order: grid keys in file order, the first one outermost and the last one
//! varying fastest; then, for each grid point, the random samples 0..samples.
//! The samples are drawn once (the same samples at every grid point, common
//! random numbers) from one ChaCha8 generator seeded with `[random] seed`:
//! sample after sample, key after key in file order, each `uniform` taking one
//! 64-bit draw, each `normal` two (Box-Muller), each `choice` one.

use rand_chacha::ChaCha8Rng;
use rand_core::{RngCore, SeedableRng};

use super::file::{show_value, At, Dist, SweepFile};
use super::ids::{invalid_run_id, run_id};
use crate::world::{World, WorldError, WorldErrors};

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

impl SweepFile {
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
