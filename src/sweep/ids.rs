//! Stable run ids: the first 12 hex digits of the SHA-256 of the resolved
//! world (`World::to_toml()`, every default and override written out), so the
//! same sweep plans the same ids on every machine, and a run's id changes
//! exactly when the world it runs does.

use sha2::{Digest, Sha256};

use crate::world::World;

/// Hex digits kept of the hash.
pub const ID_LEN: usize = 12;

fn short_hash(bytes: &[u8]) -> String {
    let digest = Sha256::digest(bytes);
    digest
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect::<String>()[..ID_LEN]
        .to_string()
}

/// The id of a run of `world`.
pub fn run_id(world: &World) -> String {
    short_hash(world.to_toml().as_bytes())
}

/// The id of a run whose world is invalid: a hash of the base world's text
/// and the overrides (there is no resolved world to hash).
pub fn invalid_run_id(base_text: &str, params: &[(String, toml::Value)]) -> String {
    let mut text = format!("invalid\n{base_text}\n");
    for (k, v) in params {
        text.push_str(&format!("{k} = {v}\n"));
    }
    short_hash(text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_follow_the_resolved_world_only() {
        let w = World::default_world();
        let id = run_id(&w);
        assert_eq!(id.len(), ID_LEN);
        // The same world from another file (the resolved text) has the same id.
        let again = World::parse(&w.to_toml(), "elsewhere/resolved.toml").unwrap();
        assert_eq!(run_id(&again), id);
        let mut other = w.clone();
        other.controller.c_sigma = 8.0;
        assert_ne!(run_id(&other), id);
    }
}
