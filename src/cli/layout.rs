//! `nsbsim layout WORLD.toml|LOG.mcap [-o FILE] [--agents N]`: a Foxglove
//! layout that fits the world (the library builds it: `log::layout`).

use std::path::PathBuf;

use super::paths::{refuse_overwrite, Input};
use super::{CliError, CliResult, Outcome};
use nsbsim::log::layout::{layout, plan_for, LAYOUT_AGENTS_MAX};

#[derive(clap::Args, Debug)]
pub(super) struct LayoutArgs {
    /// A world file (agents by index) or a log (the worst agents first, by final error).
    input: PathBuf,
    /// Write the layout here (default: stdout).
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Plot at most N agents.
    #[arg(long, value_name = "N", default_value_t = LAYOUT_AGENTS_MAX as u64,
          value_parser = clap::value_parser!(u64).range(1..=LAYOUT_AGENTS_MAX as u64))]
    agents: u64,
}

pub(super) fn layout_command(args: &LayoutArgs) -> CliResult {
    let plan = plan_for(&args.input, args.agents as usize).map_err(|e| match e {
        nsbsim::log::layout::LayoutError::World(w) => CliError::World(w),
        e => CliError::input(e),
    })?;
    let text = serde_json::to_string_pretty(&layout(&plan)).expect("JSON values serialise") + "\n";
    let Some(output) = &args.output else {
        outln!("{}", text.trim_end())?;
        return Ok(Outcome::Success);
    };
    let inputs = [Input {
        what: "the input",
        path: &args.input,
    }];
    refuse_overwrite("-o ", output, &inputs)?;
    nsbsim::output::write_bytes(output, &[], text.as_bytes())
        .map_err(|e| CliError::Input(format!("-o {}: cannot write: {e}", output.display())))?;
    eprintln!(
        "layout: {} ({} of {} agents{}) — Foxglove: Layouts → Import from file…",
        output.display(),
        plan.agents.len(),
        plan.agent_count,
        if plan.worst_first {
            ", worst first"
        } else {
            ""
        }
    );
    Ok(Outcome::Success)
}
