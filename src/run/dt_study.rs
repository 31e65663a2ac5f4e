//! How coarse a step a world's claims survive (`nsbsim dt-study`): the world
//! run at each step of a list beside a fine reference run, each judged by the
//! world's own checks and by how far its trajectories stray from the reference.
//!
//! The paper gives no sampling time; the shipped worlds' `dt` is ours, so it
//! is measured here rather than assumed (docs/performance.md holds the table).

use std::path::Path;

use super::checks::{evaluate, tick_time};
use super::{run, Ending, RunOptions};
use crate::log::{read_log, LogError, LogReadError};
use crate::world::{OverrideError, Overrides, World, STABLE_DT_SHARE};

/// Trajectories are compared at this rate, Hz: every study step must divide
/// its period (0.04 s), so the compared samples are the same instants.
pub const SAMPLE_RATE: f64 = 25.0;

/// One step of the study.
#[derive(Debug, Clone, PartialEq)]
pub struct DtRow {
    pub dt: f64,
    /// The checks that failed (empty: the world's claims hold at this step).
    pub failed_checks: Vec<&'static str>,
    /// Largest distance between an agent here and the same agent in the
    /// reference run at the same instant, m (over every sample and agent).
    pub max_deviation: f64,
    /// When the last live agent settled for good, s (`None`: one never did).
    pub settled_from: Option<f64>,
    /// Smallest clearance of any agent to any obstacle, m.
    pub min_clearance: Option<f64>,
    /// Largest |τ|∞ of any agent, N.
    pub peak_force: Option<f64>,
    pub contacts: usize,
    /// How the run ended: `None` when it completed.
    pub stopped: Option<String>,
    /// Wall time per simulated second, s.
    pub wall_per_sim_second: f64,
}

impl DtRow {
    /// Whether this step keeps the world's claims: it completed, its checks
    /// pass and it stays within `tolerance` m of the reference.
    pub fn keeps(&self, tolerance: f64) -> bool {
        self.stopped.is_none() && self.failed_checks.is_empty() && self.max_deviation <= tolerance
    }
}

/// A world's study: the reference step, every studied step, and the bound of
/// the discrete law from the world's gains and lightest agent.
#[derive(Debug, Clone, PartialEq)]
pub struct DtStudy {
    pub world: String,
    pub reference_dt: f64,
    /// The reference run itself (its deviation is 0 by definition).
    pub reference: DtRow,
    pub rows: Vec<DtRow>,
    /// The smallest step bound `2m/(c_σ + d + m·(c1 + c2·ζ1 + k))` over the
    /// agents, s (infinite without agents).
    pub step_bound: f64,
}

impl DtStudy {
    /// The largest studied step that keeps the world's claims within `tolerance` m.
    pub fn largest_keeping(&self, tolerance: f64) -> Option<f64> {
        self.rows
            .iter()
            .filter(|r| r.keeps(tolerance))
            .map(|r| r.dt)
            .max_by(f64::total_cmp)
    }
}

#[derive(Debug, thiserror::Error)]
pub enum DtStudyError {
    #[error("dt = {dt} s: {source}")]
    Invalid { dt: f64, source: OverrideError },
    #[error("dt = {dt} s does not divide the comparison period {period} s (1/{SAMPLE_RATE} Hz); expected a step such as 0.001, 0.0025, 0.005, 0.01, 0.02 or 0.04 s")]
    NotDividing { dt: f64, period: f64 },
    #[error(transparent)]
    Log(#[from] LogError),
    #[error(transparent)]
    Read(#[from] LogReadError),
}

/// Every agent's true position at each sample instant, in sample order.
type Samples = Vec<Vec<[f64; 2]>>;

/// Runs `world` at `reference_dt` and at each of `dts`, writing the logs into `dir`.
pub fn dt_study(
    world: &World,
    dts: &[f64],
    reference_dt: f64,
    dir: &Path,
) -> Result<DtStudy, DtStudyError> {
    let (reference, reference_samples) = run_at(world, reference_dt, dir)?;
    let mut rows = Vec::with_capacity(dts.len());
    for &dt in dts {
        let (mut row, samples) = run_at(world, dt, dir)?;
        row.max_deviation = max_deviation(&samples, &reference_samples);
        rows.push(row);
    }
    Ok(DtStudy {
        world: world.name.clone(),
        reference_dt,
        reference,
        rows,
        step_bound: world
            .agents
            .iter()
            .map(|a| crate::world::step_bound(world, a.mass, a.damping))
            .fold(f64::INFINITY, f64::min),
    })
}

/// The largest distance between matching samples of two runs, m. Samples past
/// the shorter run's end (one stopped early) are not compared.
fn max_deviation(a: &Samples, b: &Samples) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| x.iter().zip(y))
        .map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1]))
        .fold(0.0, f64::max)
}

/// One run of `world` at step `dt`, logged at [`SAMPLE_RATE`]: its row (no
/// deviation yet) and its position samples.
fn run_at(world: &World, dt: f64, dir: &Path) -> Result<(DtRow, Samples), DtStudyError> {
    let period = 1.0 / SAMPLE_RATE;
    let ratio = period / dt;
    if (ratio - ratio.round()).abs() > 1e-9 * ratio {
        return Err(DtStudyError::NotDividing { dt, period });
    }
    let mut at = world.clone();
    at.simulation.dt = dt;
    at.simulation.log_rate = Some(SAMPLE_RATE);
    // No override: this only validates the world at its new step.
    let at = at
        .with_overrides(&Overrides::default())
        .map_err(|source| DtStudyError::Invalid { dt, source })?;
    let output = dir.join(format!("{}-dt{dt}.mcap", world.name));
    let started = std::time::Instant::now();
    let outcome = run(
        at,
        &RunOptions {
            output: output.clone(),
            ..RunOptions::default()
        },
    )?;
    let wall = started.elapsed().as_secs_f64();
    let s = &outcome.summary;
    let failed_checks = evaluate(&outcome.world, s)
        .into_iter()
        .filter(|c| !c.pass)
        .map(|c| c.name)
        .collect();
    let live = || s.agents.iter().filter(|a| a.failed_at.is_none());
    let settled_from = live()
        .map(|a| a.settled_since)
        .try_fold(0.0f64, |latest, t| t.map(|t| latest.max(t)))
        .map(|t| tick_time(t, dt));
    let row = DtRow {
        dt,
        failed_checks,
        max_deviation: 0.0,
        settled_from,
        min_clearance: s
            .agents
            .iter()
            .filter_map(|a| a.min_clearance.map(|e| e.value))
            .reduce(f64::min),
        peak_force: s
            .agents
            .iter()
            .filter_map(|a| a.peak_force.map(|e| e.value))
            .reduce(f64::max),
        contacts: s.collisions.len(),
        stopped: match &outcome.ending {
            Ending::Completed => None,
            Ending::Stopped(why) => Some(why.clone()),
            Ending::NonFinite(e) => Some(e.to_string()),
        },
        wall_per_sim_second: if s.t_end > 0.0 { wall / s.t_end } else { 0.0 },
    };
    let samples = read_log(&output)?
        .agents
        .iter()
        .map(|m| m.agents.iter().map(|a| a.q()).collect())
        .collect();
    // The logs are large for swarms and only their samples are needed.
    std::fs::remove_file(&output).ok();
    Ok((row, samples))
}

/// The study's closing line: the largest step kept and the law's bound.
pub fn verdict(study: &DtStudy, tolerance: f64) -> String {
    let kept = study
        .largest_keeping(tolerance)
        .map_or("none of the studied steps".into(), |dt| {
            format!("dt = {dt} s")
        });
    format!(
        "{}: largest step keeping the checks and within {tolerance} m of dt = {} s: {kept}; step bound of the discrete law {:.4} s (warned above {STABLE_DT_SHARE} × it, {:.4} s)",
        study.world,
        study.reference_dt,
        study.step_bound,
        STABLE_DT_SHARE * study.step_bound
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_that_does_not_divide_the_sample_period_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let e = dt_study(&World::default_for(0.2), &[0.003], 0.001, dir.path()).unwrap_err();
        assert!(matches!(e, DtStudyError::NotDividing { .. }), "{e}");
    }

    #[test]
    fn deviations_shrink_as_the_step_approaches_the_reference() {
        let dir = tempfile::tempdir().unwrap();
        let study = dt_study(&World::default_for(4.0), &[0.0025, 0.04], 0.001, dir.path()).unwrap();
        let (fine, coarse) = (&study.rows[0], &study.rows[1]);
        assert_eq!(study.reference.max_deviation, 0.0);
        // Explicit Euler is first order: 16× the step strays further; both
        // runs move the agents metres, so neither deviation is trivially 0.
        assert!(fine.max_deviation > 0.0, "{fine:?}");
        assert!(
            coarse.max_deviation > 4.0 * fine.max_deviation,
            "{fine:?} {coarse:?}"
        );
        // The paper world's gains bound the step well above 0.04 s.
        assert!(study.step_bound > 0.04, "{}", study.step_bound);
        assert!(
            dir.path().read_dir().unwrap().next().is_none(),
            "logs removed"
        );
    }

    #[test]
    fn the_deviation_is_the_largest_distance_between_matching_samples() {
        let a = vec![vec![[0.0, 0.0], [1.0, 1.0]], vec![[3.0, 4.0], [1.0, 1.0]]];
        let b = vec![vec![[0.0, 0.0], [1.0, 1.0]], vec![[0.0, 0.0], [1.0, 2.0]]];
        assert_eq!(max_deviation(&a, &b), 5.0);
        // A run that stopped early is compared over what it has.
        assert_eq!(max_deviation(&a[..1].to_vec(), &b), 0.0);
    }
}
