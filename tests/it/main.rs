//! The integration tests, one binary (one link of the library) with a module
//! per area. `tests/memory.rs` and `tests/sweep_memory.rs` stay binaries of
//! their own: each measures its process's (or its child's) peak memory.

mod avoidance;
mod checks;
mod common;
mod custom_controller;
mod foxglove_compat;
mod fuzz;
mod generators;
mod guarantees;
mod live;
mod log;
mod metrics;
mod moving;
mod network;
mod paper;
mod phases;
mod pinned_logs;
mod plant;
mod reliability;
mod report;
mod scenarios;
mod scene_labels;
mod sweep;
mod sweep_security;
mod threads;
mod world_errors;
