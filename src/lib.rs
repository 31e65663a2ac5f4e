//! nsbsim: formation control of many Euler-Lagrange agents among obstacles.
//!
//! Null-space-based behavioral (NSB) control composes a formation mission and
//! an obstacle-avoidance mission by priority; a nonsingular fast terminal
//! sliding mode with an adaptive law turns the reference velocity into forces.
//! rapier integrates the agents, parry measures clearances, and every run is
//! logged to one MCAP file that Foxglove plays back.
//!
//! One tick ([`sim::Simulation::step`]): [`physics`] read → [`perception`] →
//! [`missions`] → [`sliding`] + [`adaptation`] (in [`controller`]) → [`physics`]
//! step → [`log`].

pub mod adaptation;
pub mod bench;
pub mod checks;
pub mod cli;
pub mod controller;
pub mod events;
pub mod log;
pub mod math;
pub mod missions;
pub mod perception;
pub mod physics;
pub mod replay;
pub mod report;
pub mod run;
pub mod sim;
pub mod sliding;
pub mod summary;
pub mod world;
