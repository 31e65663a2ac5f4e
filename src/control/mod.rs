//! The control law, and nothing else: steps 1 and 3-9 of the spec.
//!
//! [`missions`] (formation (3), barycenter, avoidance (18), composition (13)),
//! `avoidance` (hysteresis, braking margin, rows with obstacle velocity, sidestep),
//! the reference `P_i(t)`, `b_d(t)` (in `world::reference`: a property of the world), [`sliding`] (the surface (5)),
//! [`law`] (control law (6) and its saturation), [`adaptation`] (regressor of
//! Property 3 and adaptive law (7)); [`controller`] runs them in the spec's
//! order for every agent; [`apf`] is the potential-field baseline, [`cbf`] the barrier-function one;
//! `orca` tracks ORCA's velocities with the same inner loop. [`seam`] is the boundary every law implements
//! ([`FormationController`]); [`for_world`] picks the world's.

pub(crate) mod adaptation;
mod apf;
mod avoidance;
mod cbf;
mod controller;
mod distributed;
mod inner_loop;
pub(crate) mod law;
pub(crate) mod missions;
mod orca;
mod seam;
pub(crate) mod sliding;

#[cfg(feature = "report")]
pub use adaptation::agent_true_theta;
pub use adaptation::Theta;
pub use controller::{Controller, NSB_LOGGED};
pub use inner_loop::AgentCommand;
pub use seam::{ControlInput, ControlOutput, FormationController, FormationRef, Perceived};

use crate::math::Vec2;
use crate::world::{ControllerKind, World};

/// The controller of `world`'s `[controller] kind`, for agents starting at `q0` with velocities `v0`.
pub fn for_world(world: &World, q0: &[Vec2], v0: &[Vec2]) -> Box<dyn FormationController> {
    match world.controller.kind {
        ControllerKind::Nftsm | ControllerKind::Asymptotic => {
            Box::new(Controller::new(world, q0, v0))
        }
        ControllerKind::Apf => Box::new(apf::Apf::new(&world.controller.apf)),
        ControllerKind::Orca => Box::new(orca::Orca::new(world, q0, v0)),
        ControllerKind::Cbf => Box::new(cbf::Cbf::new(world)),
    }
}
