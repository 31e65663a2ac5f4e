//! Stable run ids: the first 12 hex digits of a SHA-256 of what makes the
//! run's world: the base world (its TOML table, which the overrides are set
//! in, and its resolved form `World::to_toml()`, every default written out)
//! and the run's overrides. The same sweep plans the same ids on every
//! machine, a run's id changes when its base world, a default or one of its
//! values does, and no run's world has to be built to know its id (a shard
//! of a large sweep builds only its own runs' worlds).

use sha2::{Digest, Sha256};

use crate::world::World;

/// Hex digits kept of the hash.
pub(crate) const ID_LEN: usize = 12;

/// The digest of the base world (computed once per plan): its TOML table as
/// data (comments and layout do not count) and its resolved text.
pub(crate) fn base_digest(base_text: &str, base: &World) -> [u8; 32] {
    let table = base_text
        .parse::<toml::Table>()
        .ok()
        .and_then(|t| toml::to_string(&t).ok())
        .unwrap_or_else(|| base_text.to_string());
    let mut h = Sha256::new();
    h.update(b"nsbsim sweep base\n");
    h.update(table.as_bytes());
    h.update(b"\n--- resolved ---\n");
    h.update(base.to_toml().as_bytes());
    h.finalize().into()
}

/// The id of a run: the base world's digest and the run's overrides.
pub(crate) fn run_id<'a>(
    base: &[u8; 32],
    params: impl IntoIterator<Item = (&'a String, &'a toml::Value)>,
) -> String {
    let mut h = Sha256::new();
    h.update(base);
    for (k, v) in params {
        // One override per line, as a TOML value (a string is quoted, so no
        // value can pass for another key's).
        h.update(format!("{k} = {v}\n").as_bytes());
    }
    h.finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect::<String>()[..ID_LEN]
        .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_follow_the_base_world_and_the_overrides() {
        let w = World::default_world();
        let text = w.to_toml();
        let base = base_digest(&text, &w);
        let params = [("controller.c_sigma".to_string(), toml::Value::Float(4.0))];
        let id = run_id(&base, params.iter().map(|(k, v)| (k, v)));
        assert_eq!(id.len(), ID_LEN);
        // The same base world written with a comment and another layout: the same id.
        let again = format!("# a comment\n\n{text}");
        let parsed = World::parse(&again, "elsewhere/resolved.toml").unwrap();
        assert_eq!(
            run_id(
                &base_digest(&again, &parsed),
                params.iter().map(|(k, v)| (k, v))
            ),
            id
        );
        // Another value, another id; another base world, another id.
        let other = [("controller.c_sigma".to_string(), toml::Value::Float(8.0))];
        assert_ne!(run_id(&base, other.iter().map(|(k, v)| (k, v))), id);
        let mut changed = w.clone();
        changed.controller.c_sigma = 8.0;
        let text = changed.to_toml();
        assert_ne!(
            run_id(
                &base_digest(&text, &changed),
                params.iter().map(|(k, v)| (k, v))
            ),
            id
        );
        // A string value is quoted: it cannot pass for another override.
        let a = [("a".to_string(), toml::Value::String("1\nb = 2".into()))];
        let b = [
            ("a".to_string(), toml::Value::Integer(1)),
            ("b".to_string(), toml::Value::Integer(2)),
        ];
        assert_ne!(
            run_id(&base, a.iter().map(|(k, v)| (k, v))),
            run_id(&base, b.iter().map(|(k, v)| (k, v)))
        );
    }
}
