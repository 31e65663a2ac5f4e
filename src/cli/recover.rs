//! `nsbsim recover IN OUT`: a killed run's log rewritten as a finished file.

use std::path::Path;

use super::paths::{refuse_overwrite, Input};
use super::{CliError, CliResult, Outcome};

pub(super) fn recover(input: &Path, output: &Path) -> CliResult {
    let inputs = [Input {
        what: "the log to recover",
        path: input,
    }];
    refuse_overwrite("", output, &inputs)?;
    let r = nsbsim::run::recover(input, output).map_err(CliError::input)?;
    for d in &r.damaged {
        eprintln!("warning: {}: skipped {d}", input.display());
    }
    let mut why: Vec<String> = r.truncated.iter().cloned().collect();
    if !r.damaged.is_empty() {
        why.push(format!(
            "{} damaged part{} skipped",
            r.damaged.len(),
            if r.damaged.len() == 1 { "" } else { "s" }
        ));
    }
    match r.was_complete() {
        false => outln!(
            "recovered {} messages up to t = {:.3} s into {} ({}: {})",
            r.messages,
            r.t,
            output.display(),
            input.display(),
            why.join("; ")
        )?,
        true => outln!(
            "{} was already complete; copied {} messages into {}",
            input.display(),
            r.messages,
            output.display()
        )?,
    }
    Ok(Outcome::Success)
}
