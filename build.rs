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
    prost_build::Config::new()
        .out_dir(&out)
        .compile_fds(set.clone())?;
    // The logs' schema records carry the messages only: the comments and
    // spans would add kilobytes to every log and no viewer reads them.
    for file in &mut set.file {
        file.source_code_info = None;
    }
    std::fs::write(out.join("nsbsim.fds"), prost::Message::encode_to_vec(&set))?;
    Ok(())
}
