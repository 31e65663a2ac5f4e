//! `nsbsim validate WORLD`: the world fully resolved, or its errors.

use std::path::Path;

use super::{load_world, CliResult, Outcome};

pub(super) fn validate(path: &Path) -> CliResult {
    let world = load_world(Some(path))?;
    out!("{}", world.to_toml())?;
    Ok(Outcome::Success)
}
