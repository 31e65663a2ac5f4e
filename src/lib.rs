//! nsbsim: formation control of many Euler-Lagrange agents among obstacles.
//!
//! Null-space-based behavioral (NSB) control composes a formation mission and
//! an obstacle-avoidance mission by priority; a nonsingular fast terminal
//! sliding mode with an adaptive law turns the reference velocity into forces.
//! rapier integrates the agents, parry measures clearances, and every run is
//! logged to one MCAP file that Foxglove plays back.
//!
//! The layers, each importing only those before it: `math` → `geometry` →
//! [`world`] → `control` → [`sim`] → [`log`] → [`run`] → `report` → `sweep`;
//! [`output`] writes every file a command writes, for each layer that writes
//! one. The `nsbsim` command line is the crate's binary (`src/main.rs`), built
//! on this library's public items only. The law itself (`control`) and the
//! geometry are internal; what is exported is what an embedding program needs:
//! load a [`world::World`] (validated: it cannot be built field by field),
//! build a [`sim::Simulation`], step it and read each agent's
//! [`sim::AgentTick`], or [`run::run`] a whole world into a log and
//! [`log::read_log`] it back.
//!
//! # Features
//!
//! With `default-features = false` the library simulates, checks and logs and
//! nothing else. `report` adds figures, HTML pages and tables (plotters,
//! fonts); `sweep` parameter studies (with `report`); `live` the Foxglove
//! WebSocket server (tokio); `progress` a terminal progress bar; `cli` (the
//! default) all of them and the binary.
//!
//! # Stepping a simulation
//!
//! ```
//! use nsbsim::sim::Simulation;
//! use nsbsim::world::World;
//!
//! let world = World::default_world(); // the paper's obstacle example
//! let mut sim = Simulation::new(world);
//! for _ in 0..200 {
//!     let tick = sim.step().expect("the state stays finite");
//!     let a = &tick.agents[0];
//!     assert!(a.command.force.x.abs() <= 20.0); // ‖τ‖∞ ≤ max_force
//! }
//! assert!((sim.time() - 1.0).abs() < 1e-9);
//! ```
//!
//! # Running a world into a log
//!
//! ```
//! use nsbsim::run::{run, Ending, RunOptions};
//! use nsbsim::world::{Overrides, World};
//!
//! let dir = tempfile::tempdir().unwrap();
//! let world = World::default_world()
//!     .with_overrides(&Overrides { duration: Some(2.0), ..Overrides::default() })
//!     .unwrap();
//! let opts = RunOptions { output: dir.path().join("run.mcap"), ..RunOptions::default() };
//! let outcome = run(world, &opts).unwrap();
//! assert_eq!(outcome.ending, Ending::Completed);
//! let log = nsbsim::log::read_log(&opts.output).unwrap();
//! assert_eq!(log.summary.unwrap().ticks, 400);
//! ```

pub(crate) mod control;
pub(crate) mod geometry;
pub mod log;
pub(crate) mod math;
#[warn(missing_docs)]
pub mod output;
#[cfg(feature = "report")]
#[warn(missing_docs)]
pub mod report;
pub mod run;
pub mod sim;
#[cfg(feature = "sweep")]
#[warn(missing_docs)]
pub mod sweep;
#[warn(missing_docs)]
pub mod world;

pub use math::check_cpu;
