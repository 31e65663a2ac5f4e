//! `nsbsim dt-study WORLD [--dts …] [--reference DT] [--tolerance M]`: the
//! world at each step beside a fine reference run (`run::dt_study`).

use std::path::PathBuf;

use clap::Args;
use nsbsim::run::dt_study::{dt_study, verdict, DtStudy};

use super::{load_world, CliError, CliResult, Outcome};

#[derive(Args, Debug)]
pub(super) struct DtStudyArgs {
    world: PathBuf,
    /// The steps studied, s; each must divide 0.04 s (the comparison period).
    #[arg(long, value_delimiter = ',', default_values_t = [0.0025, 0.005, 0.01, 0.02, 0.04])]
    dts: Vec<f64>,
    /// The reference run's step, s.
    #[arg(long, default_value_t = 0.001)]
    reference: f64,
    /// How far from the reference run a step may stray and still keep the world, m.
    #[arg(long, default_value_t = 0.1)]
    tolerance: f64,
}

pub(super) fn dt_study_command(args: &DtStudyArgs) -> CliResult {
    let world = load_world(Some(&args.world))?;
    let dir = tempfile::tempdir().map_err(|e| {
        CliError::Input(format!("cannot make a temporary folder for the runs: {e}"))
    })?;
    let study = dt_study(&world, &args.dts, args.reference, dir.path()).map_err(CliError::input)?;
    outln!("{}", table(&study, args.tolerance))?;
    outln!("{}", verdict(&study, args.tolerance))?;
    Ok(Outcome::Success)
}

/// The study as a table, one row per step (the reference first).
fn table(study: &DtStudy, tolerance: f64) -> comfy_table::Table {
    let mut t = comfy_table::Table::new();
    t.load_preset(comfy_table::presets::ASCII_MARKDOWN);
    t.set_header([
        "dt (s)",
        "checks",
        "max dev. from ref. (m)",
        "settled from (s)",
        "min clearance (m)",
        "peak |τ|∞ (N)",
        "contacts",
        "wall s / sim s",
        "keeps",
    ]);
    let opt = |x: Option<f64>, digits: usize| x.map_or("-".into(), |x| format!("{x:.digits$}"));
    for (row, is_ref) in
        std::iter::once((&study.reference, true)).chain(study.rows.iter().map(|r| (r, false)))
    {
        let checks = match (&row.stopped, row.failed_checks.as_slice()) {
            (Some(why), _) => format!("stopped: {why}"),
            (None, []) => "pass".into(),
            (None, failed) => format!("fail: {}", failed.join(", ")),
        };
        t.add_row([
            format!("{}{}", row.dt, if is_ref { " (ref.)" } else { "" }),
            checks,
            format!("{:.4}", row.max_deviation),
            opt(row.settled_from, 2),
            opt(row.min_clearance, 3),
            opt(row.peak_force, 2),
            row.contacts.to_string(),
            format!("{:.3}", row.wall_per_sim_second),
            if is_ref || row.keeps(tolerance) {
                "yes"
            } else {
                "no"
            }
            .into(),
        ]);
    }
    t
}
