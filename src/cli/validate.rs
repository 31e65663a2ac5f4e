//! `nsbsim validate WORLD [--expand]`: the world fully resolved, or its errors.

use std::path::Path;

use super::{load_world, CliResult, Outcome};

pub(super) fn validate(path: &Path, expand: bool) -> CliResult {
    let world = load_world(Some(path))?;
    for w in world.warnings() {
        eprintln!("warning: {w}");
    }
    if expand {
        out!("{}", world.to_toml_expanded())?;
    } else {
        out!("{}", world.to_toml())?;
    }
    Ok(Outcome::Success)
}
