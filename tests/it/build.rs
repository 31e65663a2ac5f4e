//! How the crate is built: what keeps one build serving the CLI, the tests
//! and the Python package.

/// The `[profile.release]` table (with its per-package overrides) of a manifest.
fn release_profile(manifest: &str) -> toml::Value {
    let path = format!("{}/{manifest}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let doc: toml::Table = toml::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
    doc["profile"]["release"].clone()
}

#[test]
fn the_python_package_builds_with_the_roots_release_profile() {
    // python/ is its own workspace, so its profile applies to its build; a
    // crate built there at another opt-level than here is compiled twice.
    let (root, python) = (
        release_profile("Cargo.toml"),
        release_profile("python/Cargo.toml"),
    );
    assert_eq!(
        root, python,
        "keep python/Cargo.toml's [profile.release] equal to Cargo.toml's"
    );
    let overrides = root["package"].as_table().expect("per-package overrides");
    assert!(overrides.len() >= 10, "{overrides:?}");
    for (name, p) in overrides {
        assert_eq!(p["opt-level"].as_integer(), Some(1), "{name}");
    }
}
