//! nsbsim: formation control of many Euler-Lagrange agents among obstacles.
//!
//! Null-space-based behavioral (NSB) control composes a formation mission and
//! an obstacle-avoidance mission by priority; a nonsingular fast terminal
//! sliding mode with an adaptive law turns the reference velocity into forces.
//! rapier integrates the agents, parry measures clearances, and every run is
//! logged to one MCAP file that Foxglove plays back.
//!
//! The layers, each importing only those before it:
//! [`math`] → [`geometry`] → [`world`] → [`control`] → [`sim`] → [`log`] →
//! [`run`] → [`report`] → [`cli`].
//!
//! One tick ([`sim::Simulation::step`]): read the agents from rapier → the
//! nearest obstacles ([`geometry`]) → the controller ([`control`]) → the
//! physics step; the run ([`run`]) then folds the tick into the summary and
//! events and hands it to the log ([`log`]).

pub mod cli;
pub mod control;
pub mod geometry;
pub mod log;
pub mod math;
pub mod report;
pub mod run;
pub mod sim;
pub mod world;
