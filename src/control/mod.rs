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
pub use controller::Controller;
#[cfg(test)]
pub(crate) use controller::NSB_LOGGED;
pub use seam::{
    check_logged_names, ControlInput, ControlOutput, FormationController, FormationRef,
    LoggedNameError, Perceived,
};

use crate::math::Vec2;
use crate::world::{ControllerKind, World};

/// The values the law of `kind` logs per agent (its
/// [`FormationController::logged_names`]), without building it.
pub(crate) fn logged_names(kind: ControllerKind) -> Vec<&'static str> {
    match kind {
        ControllerKind::Nftsm | ControllerKind::Asymptotic => controller::NSB_LOGGED.to_vec(),
        ControllerKind::Apf => apf::LOGGED.to_vec(),
        ControllerKind::Orca => orca::logged_names(),
        ControllerKind::Cbf => cbf::LOGGED.to_vec(),
    }
}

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_kinds_names_are_what_its_law_logs_and_can_be_logged() {
        for kind in ["nftsm", "asymptotic", "apf", "orca", "cbf"] {
            let mut world = World::default_world();
            world.controller.kind = kind.parse().unwrap();
            let q0: Vec<Vec2> = world.agents.iter().map(|a| Vec2::from(a.start)).collect();
            let v0 = vec![Vec2::ZERO; q0.len()];
            let law = for_world(&world, &q0, &v0);
            assert_eq!(
                logged_names(world.controller.kind),
                law.logged_names(),
                "{kind}"
            );
            assert_eq!(check_logged_names(law.logged_names()), Ok(()), "{kind}");
        }
    }
}
