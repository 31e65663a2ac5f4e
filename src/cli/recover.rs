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
    let r = crate::run::recover(input, output).map_err(CliError::input)?;
    match &r.truncated {
        Some(why) => outln!(
            "recovered {} messages up to t = {:.3} s into {} ({}: {why})",
            r.messages,
            r.t,
            output.display(),
            input.display()
        )?,
        None => outln!(
            "{} was already complete; copied {} messages into {}",
            input.display(),
            r.messages,
            output.display()
        )?,
    }
    Ok(Outcome::Success)
}
