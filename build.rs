//! Generates the log's protobuf messages from `proto/nsbsim.proto`: the Rust
//! types (`OUT_DIR/nsbsim.rs`, included by `src/log/proto.rs`) and the
//! encoded `FileDescriptorSet` every nsbsim schema record carries
//! (`OUT_DIR/nsbsim.fds`). `protox` compiles the file in pure Rust, so
//! building needs no `protoc`.

use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("cargo:rerun-if-changed=proto/nsbsim.proto");
    let out = PathBuf::from(std::env::var_os("OUT_DIR").ok_or("cargo sets OUT_DIR")?);
    // With source info: prost-build turns the file's comments into doc comments.
    let mut set = protox::compile(["nsbsim.proto"], ["proto"])?;
    let mut config = prost_build::Config::new();
    config.out_dir(&out);
    summary_serde(&mut config);
    config.compile_fds(set.clone())?;
    // The logs' schema records carry the messages only: the comments and
    // spans would add kilobytes to every log and no viewer reads them.
    for file in &mut set.file {
        file.source_code_info = None;
    }
    std::fs::write(out.join("nsbsim.fds"), prost::Message::encode_to_vec(&set))?;
    Ok(())
}

/// The run's summary is these messages themselves (`src/log/summary.rs`):
/// the checks and reports read them, the Python package hands them to users
/// as JSON (`result.summary`). Absent fields read as their defaults, as
/// proto3 reads them; the optional ones that are usually absent are left out
/// of the JSON.
fn summary_serde(config: &mut prost_build::Config) {
    for message in [
        "Summary",
        "AgentSummary",
        "Extreme",
        "Collision",
        "Phase",
        "NetworkSummary",
    ] {
        config.type_attribute(
            format!(".nsbsim.{message}"),
            "#[derive(serde::Serialize, serde::Deserialize)] #[serde(default)]",
        );
    }
    for field in ["Extreme.other", "AgentSummary.failed_at", "Summary.network"] {
        config.field_attribute(
            format!(".nsbsim.{field}"),
            r#"#[serde(skip_serializing_if = "Option::is_none")]"#,
        );
    }
    config.field_attribute(
        ".nsbsim.Summary.phases",
        r#"#[serde(skip_serializing_if = "Vec::is_empty")]"#,
    );
}
