//! The integration tests, one binary (one link of the library) with a module
//! per area. `tests/memory.rs` and `tests/sweep_memory.rs` stay binaries of
//! their own: each measures its process's (or its child's) peak memory.
//! Modules that run the `nsbsim` binary need the `cli` feature (the binary's).

mod avoidance;
mod baselines;
#[cfg(feature = "report")]
mod benchmark;
mod cbf;
#[cfg(feature = "cli")] // runs the binary
mod checks;
mod common;
mod control_rate;
mod custom_controller;
#[cfg(feature = "cli")] // runs the binary
mod foxglove_compat;
#[cfg(feature = "cli")] // runs the binary
mod fuzz;
#[cfg(feature = "cli")] // runs the binary
mod generators;
#[cfg(feature = "cli")] // runs the binary
mod guarantees;
#[cfg(feature = "cli")] // runs the binary
mod live;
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
#[cfg(feature = "cli")] // runs the binary
mod reliability;
#[cfg(feature = "cli")] // runs the binary
mod report;
mod scenarios;
mod scene_labels;
#[cfg(feature = "cli")] // runs the binary
mod sweep;
#[cfg(feature = "cli")] // runs the binary
mod sweep_security;
mod threads;
#[cfg(feature = "cli")] // runs the binary
mod world_errors;
