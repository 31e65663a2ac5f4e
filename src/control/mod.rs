//! The control law, and nothing else: steps 1 and 3-9 of the spec.
//!
//! [`missions`] (formation (3), barycenter, avoidance (18), composition (13)),
//! `avoidance` (hysteresis, braking margin, rows with obstacle velocity, sidestep),
//! the reference `P_i(t)`, `b_d(t)` (in `world::reference`: a property of the world), [`sliding`] (the surface (5)),
//! [`law`] (control law (6) and its saturation), [`adaptation`] (regressor of
//! Property 3 and adaptive law (7)); [`controller`] runs them in the spec's
//! order for every agent.

pub(crate) mod adaptation;
mod avoidance;
mod controller;
pub(crate) mod law;
pub(crate) mod missions;
pub(crate) mod sliding;

#[cfg(feature = "report")]
pub use adaptation::agent_true_theta;
pub use adaptation::Theta;
pub use controller::{AgentCommand, Controller, Perceived};
