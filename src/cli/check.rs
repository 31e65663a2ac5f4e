//! `nsbsim check LOG`: the world's `[checks]` evaluated from the log alone.

use std::path::{Path, PathBuf};

use super::paths::{refuse_overwrite, Input};
use super::tables::checks_table;
use super::{load_world, CliError, CliResult, Outcome};
use nsbsim::log::{read_log, world_of, LogData};
use nsbsim::output::{check_output, write_bytes};
use nsbsim::run::checks::{all_pass, evaluate, junit_xml};
use nsbsim::run::summary_of;
use nsbsim::world::World;

#[derive(clap::Args, Debug)]
pub(super) struct CheckArgs {
    log: PathBuf,
    /// Use this world's [checks] instead of the one embedded in the log.
    #[arg(long)]
    world: Option<PathBuf>,
    /// Print the results as JSON.
    #[arg(long)]
    json: bool,
    /// Also write JUnit XML, one test case per check.
    #[arg(long, value_name = "FILE")]
    junit: Option<PathBuf>,
}

pub(super) fn check(args: &CheckArgs) -> CliResult {
    if let Some(junit) = &args.junit {
        let mut inputs = vec![Input {
            what: "the log",
            path: &args.log,
        }];
        if let Some(w) = &args.world {
            inputs.push(Input {
                what: "the world file",
                path: w,
            });
        }
        refuse_overwrite("--junit ", junit, &inputs)?;
        check_output(junit, &junit_inputs(args)).map_err(CliError::input)?;
    }
    let data = read_log(&args.log).map_err(CliError::input)?;
    let world = match &args.world {
        Some(p) => load_world(Some(p))?,
        None => embedded_world(&data, &args.log)?,
    };
    same_agents(&data, &world, &args.log)?;
    let results = evaluate(&world, &summary_of(&data, &world));
    if let Some(why) = &data.truncated {
        // Cut before `resolved.toml` and the metadata: the duration the run
        // was given (`--duration`) is not in the file, only world.toml's.
        let of = if data.resolved_text.is_some()
            || data.metadata.contains_key("duration")
            || args.world.is_some()
        {
            format!("{} s", world.duration())
        } else {
            format!(
                "a duration the log does not record (it was cut before resolved.toml; world.toml says {} s)",
                world.duration()
            )
        };
        eprintln!(
            "warning: {} is truncated: {why}; it reaches t = {:.3} s of {of} ({} logged ticks readable); `nsbsim recover` rewrites it as a finished file",
            args.log.display(),
            data.last_time(),
            data.agents.len()
        );
    }
    if args.json {
        outln!(
            "{}",
            serde_json::to_string_pretty(&results).expect("results serialise")
        )?;
    } else {
        outln!("{}", checks_table(&results))?;
    }
    if let Some(path) = &args.junit {
        write_bytes(
            path,
            &junit_inputs(args),
            junit_xml(world.name(), &results).as_bytes(),
        )
        .map_err(CliError::input)?;
    }
    Ok(if all_pass(&results) {
        Outcome::Success
    } else {
        Outcome::Failed
    })
}

/// The files `check` reads, as the output's checks name them.
fn junit_inputs(args: &CheckArgs) -> Vec<nsbsim::output::Input<'_>> {
    let world = args.world.as_deref().map(|path| nsbsim::output::Input {
        what: "the world file",
        path,
    });
    let log = nsbsim::output::Input {
        what: "the log",
        path: &args.log,
    };
    std::iter::once(log).chain(world).collect()
}

fn embedded_world(data: &LogData, log: &Path) -> Result<World, CliError> {
    let (world, note) =
        world_of(data, log).map_err(|e| CliError::Input(format!("{e}; pass --world FILE")))?;
    if let Some(note) = note {
        eprintln!("warning: checking against {note}");
    }
    Ok(world)
}

/// A log is checked against the world it ran, not one of another size.
fn same_agents(data: &LogData, world: &World, log: &Path) -> Result<(), CliError> {
    let logged = data
        .agents
        .first()
        .map_or(world.agents().len(), |m| m.agents.len());
    if logged != world.agents().len() {
        return Err(CliError::Input(format!(
            "{} logged {logged} agents but the world has {}; pass the world the log was run with",
            log.display(),
            world.agents().len()
        )));
    }
    Ok(())
}
