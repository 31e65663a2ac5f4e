//! Stable run ids: the first 12 hex digits of a SHA-256 of what makes the
//! run's world: the base world (its TOML table, which the overrides are set
//! in, and its resolved form `World::to_toml()`, every default written out)
//! and the run's overrides. The same sweep plans the same ids on every
//! machine, a run's id changes when its base world, a default or one of its
//! values does, and no run's world has to be built to know its id (a shard
//! of a large sweep builds only its own runs' worlds).

use std::fmt::Write;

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
    // Planned once per run of a sweep, 10⁶ times for the largest: one buffer,
    // and only the digits kept are written.
    let mut line = String::new();
    for (k, v) in params {
        // One override per line, as a TOML value (a string is quoted, so no
        // value can pass for another key's).
        line.clear();
        let _ = writeln!(line, "{k} = {v}");
        h.update(line.as_bytes());
    }
    hex(&h.finalize()[..ID_LEN / 2])
}

/// Lower-case hex, two digits a byte.
pub(crate) fn hex(bytes: &[u8]) -> String {
    bytes
        .iter()
        .fold(String::with_capacity(2 * bytes.len()), |mut s, b| {
            let _ = write!(s, "{b:02x}");
            s
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_id_is_the_sha256_of_the_base_digest_and_one_line_per_override() {
        // Python: hashlib.sha256(bytes(32) + b'controller.c_sigma = 4.0\n'
        //   + b'name = "x y"\n').hexdigest()[:12]
        let params = [
            ("controller.c_sigma".to_string(), toml::Value::Float(4.0)),
            ("name".to_string(), toml::Value::String("x y".into())),
        ];
        assert_eq!(
            run_id(&[0; 32], params.iter().map(|(k, v)| (k, v))),
            "62e2281420ac"
        );
        assert_eq!(hex(&[0x00, 0x0f, 0xa0, 0xff]), "000fa0ff");
    }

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
