//! The integration tests, one binary (one link of the library) with a module
//! per area. `tests/memory.rs` and `tests/sweep_memory.rs` stay binaries of
//! their own: each measures its process's (or its child's) peak memory.
//! Modules that run the `nsbsim` binary need the `cli` feature (the binary's).

mod avoidance;
mod baselines;
#[cfg(feature = "report")]
mod benchmark;
mod cbf;
mod common;
mod control_rate;
mod custom_controller;
mod log;
#[cfg(feature = "report")]
mod metrics;
mod moving;
mod network;
mod network_log;
mod orca;
mod paper;
mod phases;
mod pinned_logs;
mod plant;
mod scenarios;
mod scene_labels;
mod threads;

/// Modules that run the `nsbsim` binary, so need the `cli` feature (the binary's).
macro_rules! running_the_binary {
    ($($module:ident)*) => { $(#[cfg(feature = "cli")] mod $module;)* };
}

running_the_binary! {
    checks foxglove_compat fuzz generators guarantees live reliability report sweep sweep_security world_errors
}
