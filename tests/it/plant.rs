//! The true model the physics applies (bias and damping as forces):
//! checked against an independent integration of the spec's law for one agent.

#![allow(clippy::needless_range_loop)] // the independent law indexes coordinates as the spec writes them

use nsbsim::world::World;

/// A one-agent world: the agent starts on its desired point; `extra` adds keys
/// to the agent and `velocity` is the formation's.
fn one_agent(velocity: [f64; 2], agent: &str, duration: f64) -> World {
    let text = format!(
        r#"
name = "one-agent"
[simulation]
dt = 0.005
duration = {duration}
log_rate = 200.0
[formation]
points = [[0.0, 0.0]]
velocity = [{}, {}]
[[agents]]
start = [0.0, 0.0]
{agent}
"#,
        velocity[0], velocity[1]
    );
    World::parse(&text, "one-agent.toml").unwrap_or_else(|e| panic!("{e}"))
}

fn sig(x: f64, a: f64) -> f64 {
    if x == 0.0 {
        0.0
    } else {
        x.abs().powf(a).copysign(x)
    }
}

/// The spec's law, tick by tick, for one agent with no obstacles, integrated
/// as rapier does (symplectic Euler on four substeps of dt/4), written apart
/// from the library. Returns per tick `(q, v, τ, Θ̂)` after the tick's update.
struct Independent {
    q: [f64; 2],
    v: [f64; 2],
    q_r: [f64; 2],
    vr_prev: [f64; 2],
    theta: [f64; 4],
}

type Tick = ([f64; 2], [f64; 2], [f64; 2], [f64; 4]);

impl Independent {
    fn run(w: &World, ticks: usize) -> Vec<Tick> {
        let a = &w.agents()[0];
        let c = w.controller();
        let dt = w.dt();
        let vel = w.formation().velocity;
        let p = w.formation().points[0];
        let (r, s) = (c.r(), c.s());
        let (z1, z2) = (
            (2.0 - r) * c.eps.powf(r - 1.0),
            (r - 1.0) * c.eps.powf(r - 2.0),
        );
        let lb = w.missions().barycenter.gain;
        let mut st = Independent {
            q: a.start,
            v: [0.0; 2],
            q_r: a.start,
            vr_prev: [0.0; 2],
            theta: a.estimate,
        };
        let mut out = Vec::new();
        for k in 0..ticks {
            let t = k as f64 * dt;
            // Step 3: one agent, so the centred formation velocity is 0.
            let mut vr = [0.0; 2];
            for j in 0..2 {
                vr[j] = vel[j] + lb * (p[j] + vel[j] * t - st.q[j]);
            }
            let n = vr[0].hypot(vr[1]);
            if n > c.speed_limit {
                vr = [vr[0] * c.speed_limit / n, vr[1] * c.speed_limit / n];
            }
            // Step 5.
            let dv = [vr[0] - st.vr_prev[0], vr[1] - st.vr_prev[1]];
            let dn = dv[0].hypot(dv[1]);
            if dn > c.accel_limit * dt {
                let f = c.accel_limit * dt / dn;
                vr = [st.vr_prev[0] + dv[0] * f, st.vr_prev[1] + dv[1] * f];
            }
            let ar = [(vr[0] - st.vr_prev[0]) / dt, (vr[1] - st.vr_prev[1]) / dt];
            st.vr_prev = vr;
            // Steps 6-8.
            let (mut tau, mut sigma, mut anu, mut vnu) = ([0.0; 2], [0.0; 2], [0.0; 2], [0.0; 2]);
            let mut saturated = false;
            for j in 0..2 {
                let x = st.q[j] - st.q_r[j];
                let xd = st.v[j] - vr[j];
                let (beta, beta_dot) = if x.abs() > c.eps {
                    (sig(x, r), r * x.abs().powf(r - 1.0) * xd)
                } else {
                    (z1 * x + z2 * x * x.abs(), z1 * xd + 2.0 * z2 * x.abs() * xd)
                };
                vnu[j] = vr[j] - c.c1 * x - c.c2 * beta;
                anu[j] = ar[j] - c.c1 * xd - c.c2 * beta_dot;
                sigma[j] = st.v[j] - vnu[j];
                let raw = -c.c_sigma * sigma[j] - c.c_s * sig(sigma[j], s)
                    + st.theta[0] * anu[j]
                    + st.theta[1] * vnu[j]
                    + st.theta[2 + j];
                tau[j] = raw.clamp(-a.max_force, a.max_force);
                saturated |= tau[j] != raw;
            }
            // Step 9.
            if !(c.freeze_on_saturation && saturated) {
                let grad = [
                    anu[0] * sigma[0] + anu[1] * sigma[1],
                    vnu[0] * sigma[0] + vnu[1] * sigma[1],
                    sigma[0],
                    sigma[1],
                ];
                for i in 0..4 {
                    st.theta[i] += dt * (-c.adapt_gain * grad[i] - c.leakage * st.theta[i]);
                }
            }
            for i in 0..4 {
                st.theta[i] = st.theta[i].clamp(c.theta_min[i], c.theta_max[i]);
            }
            // Step 10: τ + bias − d·v, with v read at step 1, on four substeps.
            let f = [
                tau[0] + a.bias[0] - a.damping * st.v[0],
                tau[1] + a.bias[1] - a.damping * st.v[1],
            ];
            out.push((st.q, st.v, tau, st.theta));
            for _ in 0..4 {
                for j in 0..2 {
                    st.v[j] += dt / 4.0 * f[j] / a.mass;
                    st.q[j] += dt / 4.0 * st.v[j];
                }
            }
            for j in 0..2 {
                st.q_r[j] += dt * vr[j];
            }
        }
        out
    }
}

fn run_logged(world: World) -> nsbsim::log::LogData {
    let dir = tempfile::tempdir().unwrap();
    let (_, data) = crate::common::run_and_read(world, None, None, dir.path());
    data
}

#[test]
fn a_resting_agent_counters_its_bias_as_the_independent_law_does() {
    let world = one_agent([0.0, 0.0], "bias = [0.0, -3.0]", 20.0);
    let ticks = world.ticks() as usize;
    let reference = Independent::run(&world, ticks);
    let data = run_logged(world);
    let logged = &data.agents;
    assert_eq!(logged.len(), ticks);
    let last = &logged.last().unwrap().agents[0];
    // τ = −bias within 2 %, and ĝ_y moving towards −bias_y = 3.
    assert!((last.force()[1] - 3.0).abs() < 0.06, "τ = {:?}", last.force);
    assert!(last.force()[0].abs() < 0.06, "τ = {:?}", last.force);
    let g_y = crate::common::logged_values(&data, 0, "theta.bias_y");
    assert_eq!(g_y.len(), ticks);
    let (g0, g_end) = (g_y[0], g_y[ticks - 1]);
    assert!(g_end > g0 + 0.5, "ĝ_y {g0} → {g_end}");
    let (_, _, tau, theta) = reference[ticks - 1];
    assert!(
        (last.force()[1] - tau[1]).abs() < 1e-6,
        "{:?} vs {tau:?}",
        last.force
    );
    assert!((g_end - theta[3]).abs() < 1e-6, "{g_end} vs {theta:?}");
    println!(
        "bias [0, −3] N: final τ = [{:.4}, {:.4}] N, ĝ_y = {:.4} (independent: τ_y = {:.4}, ĝ_y = {:.4})",
        last.force()[0], last.force()[1], g_end, tau[1], theta[3]
    );
}

#[test]
fn under_damping_the_read_velocity_is_the_displacement_over_the_tick() {
    let world = one_agent(
        [2.0, 0.0],
        "damping = 5.0\nestimate = [1.0, 5.0, 0.0, 0.0]",
        30.0,
    );
    let dt = world.dt();
    let ticks = world.ticks() as usize;
    let reference = Independent::run(&world, ticks);
    // The plant in f64, tick by tick (the log keeps f32: Δq over one tick at
    // 50 m is below its resolution).
    let mut sim = nsbsim::sim::Simulation::new(world.clone());
    let mut path = Vec::new();
    while !sim.finished() {
        let tick = sim.step().unwrap();
        let a = &tick.agents[0];
        path.push((tick.t, a.q.x, a.v.x));
    }
    let data = run_logged(world);
    let logged = &data.agents;
    assert_eq!(path.len(), logged.len());
    // Steady cruise over the last 5 s: v read at step 1 = (q_{k+1} − q_k)/dt.
    for w in path[path.len() - 1000..].windows(2) {
        let ((t, qa, va), (_, qb, _)) = (w[0], w[1]);
        let moved = (qb - qa) / dt;
        assert!(
            (va - moved).abs() <= 1e-6 * moved.abs(),
            "t = {t}: v = {va} but moved at {moved}"
        );
    }
    let last = &logged.last().unwrap().agents[0];
    let q_tilde = crate::common::logged_values(&data, 0, "q_tilde.x")[ticks - 1]
        .hypot(crate::common::logged_values(&data, 0, "q_tilde.y")[ticks - 1]);
    let (q, _, _, _) = reference[ticks - 1];
    let q_end = path.last().unwrap().1;
    assert!((q_end - q[0]).abs() < 1e-6, "q = {q_end} vs {q:?}");
    // The log holds it as the nearest f32.
    assert_eq!(last.q()[0], f64::from(q_end as f32));
    assert!(q_tilde < 2e-3, "steady q̃ = {q_tilde} m");
    println!(
        "damping 5 at 2 m/s: v = {:.6} m/s, steady |q̃| = {:.2e} m",
        last.v()[0],
        q_tilde
    );
}
