//! `nsbsim layout WORLD.toml|LOG.mcap [-o FILE] [--agents N]`: a Foxglove
//! layout that fits the world (the library builds it: `log::layout`).

use std::io::Write;
use std::path::{Path, PathBuf};

use super::paths::{refuse_overwrite, Input};
use super::{CliError, CliResult, Outcome};
use crate::log::layout::{layout, plan_for, LAYOUT_AGENTS_MAX};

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
        crate::log::layout::LayoutError::World(w) => CliError::World(w),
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
    write_replacing(output, text.as_bytes())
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

/// Writes through a new temporary file beside `path` and a rename, so a full
/// disk leaves no half file and a symlink at `path` is replaced, not followed.
fn write_replacing(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let name = path
        .file_name()
        .ok_or_else(|| std::io::Error::other("not a file name"))?;
    let tmp = path.with_file_name(format!(
        ".{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id()
    ));
    let written = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp)
        .and_then(|mut f| {
            f.write_all(bytes)?;
            f.sync_all()
        })
        .and_then(|()| std::fs::rename(&tmp, path));
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}
