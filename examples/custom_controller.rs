//! A plain PD formation law with repulsion, run by nsbsim in place of its own:
//! `cargo run --release --example custom_controller -- WORLD.toml OUT.mcap`.
use nsbsim::run::{run_simulation, RunOptions};
use nsbsim::sim::{ControlInput, ControlOutput, FormationController, Simulation, Vec2};
use nsbsim::world::World;

/// `τ = kp (P_i − q_i) + kd (V − v_i) + kr (1/c − 1/d0) r̂` while the nearest
/// obstacle's clearance `c < d0`, clamped per component to the agent's bound.
pub struct Pd {
    pub kp: f64,
    pub kd: f64,
    pub kr: f64,
    pub d0: f64,
}

impl FormationController for Pd {
    fn name(&self) -> &str {
        "pd-repulsion"
    }

    fn logged_names(&self) -> &[&'static str] {
        &["repulsion"]
    }

    fn compute(&mut self, input: &ControlInput, out: &mut [ControlOutput], logged: &mut [f64]) {
        let f = &input.formation;
        for (i, o) in out.iter_mut().enumerate() {
            let track = self.kp * (f.desired[i] - input.q[i]) + self.kd * (f.velocity - input.v[i]);
            // Beyond d0 no push; the clearance floored at 0.1 m keeps an overlap's push finite.
            let near = input.seen.nearest[i].filter(|n| n.clearance < self.d0);
            let (c, away) = near.map_or((self.d0, Vec2::ZERO), |n| (n.clearance.max(0.1), n.away));
            let push = self.kr * (1.0 / c - 1.0 / self.d0);
            let raw = track + push * away;
            let bound = Vec2::splat(input.max_force[i]);
            o.force = raw.clamp(-bound, bound);
            (o.avoiding, o.saturated) = (push > 0.0, o.force != raw);
            logged[i] = push;
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let [_, world, output] = &std::env::args().collect::<Vec<_>>()[..] else {
        return Err("usage: custom_controller WORLD.toml OUT.mcap".into());
    };
    let law = Pd {
        kp: 0.5,
        kd: 2.0,
        kr: 40.0,
        d0: 6.0,
    };
    let sim = Simulation::with_controller(World::load(world.as_ref())?, Box::new(law));
    let opts = RunOptions {
        output: output.into(),
        ..RunOptions::default()
    };
    println!("{:?}: {output}", run_simulation(sim, &opts)?.ending);
    Ok(())
}
