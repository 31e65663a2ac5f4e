//! Checks a resolved world for values the simulator cannot run, each tied to its key.

use super::{MissionKind, Motion, Obstacle, RepulsionDefaults, RepulsionParams, World};
use crate::geometry::{check_convex_polygon, ObstacleMap};
use crate::math::show;

/// `(key, what is wrong and what was expected)` for every problem found.
pub(crate) type Problems = Vec<(String, String)>;

struct Checker {
    problems: Problems,
}

impl Checker {
    fn fail(&mut self, key: impl Into<String>, message: impl Into<String>) {
        self.problems.push((key.into(), message.into()));
    }

    /// A finite number satisfying `ok`, described by `expected` ("> 0", "≥ 0", …).
    fn number(&mut self, key: &str, value: f64, ok: impl Fn(f64) -> bool, expected: &str) -> bool {
        let shown = show(value);
        if !value.is_finite() {
            self.fail(
                key,
                format!("is {shown}, expected a finite number {expected}"),
            );
            false
        } else if !ok(value) {
            self.fail(key, format!("is {shown}, expected a number {expected}"));
            false
        } else {
            true
        }
    }

    fn positive(&mut self, key: &str, value: f64) -> bool {
        self.number(key, value, |v| v > 0.0, "> 0")
    }

    fn non_negative(&mut self, key: &str, value: f64) -> bool {
        self.number(key, value, |v| v >= 0.0, "≥ 0")
    }

    fn finite(&mut self, key: &str, values: &[f64]) -> bool {
        if let Some(v) = values.iter().find(|v| !v.is_finite()) {
            self.fail(key, format!("holds {}, expected finite numbers", show(*v)));
            false
        } else {
            true
        }
    }

    /// A finite `value` that passed its sign check must also lie in
    /// `[lo, hi]` (`unit` names it): outside, the integrator or the queries
    /// lose it (a mass of 1e-156 kg never moves, a point at 1e155 m has no
    /// finite clearance). Zero passes when `lo` is 0 or the key allows it.
    fn within(&mut self, key: &str, value: f64, (lo, hi): (f64, f64), unit: &str) {
        let magnitude = value.abs();
        if value.is_finite() && magnitude != 0.0 && !(lo..=hi).contains(&magnitude) {
            self.fail(
                key,
                format!(
                    "is {}, outside the range nsbsim simulates: expected |value| in [{lo:e}, {hi:e}] {unit}",
                    show(value)
                ),
            );
        }
    }

    /// Coordinates of finite numbers with |x| ≤ [`MAX_COORDINATE`].
    fn coordinates(&mut self, key: &str, values: &[f64]) {
        if let Some(v) = values
            .iter()
            .find(|v| v.is_finite() && v.abs() > MAX_COORDINATE)
        {
            self.fail(
                key,
                format!(
                    "holds {}, outside the range nsbsim simulates: expected coordinates within ±{MAX_COORDINATE:e} m",
                    show(*v)
                ),
            );
        }
    }

    /// A limit that may be `inf` (off) but otherwise must be positive.
    fn limit(&mut self, key: &str, value: f64) {
        if value.is_nan() || value <= 0.0 {
            self.fail(
                key,
                format!(
                    "is {}, expected a number > 0 (or inf for no limit)",
                    show(value)
                ),
            );
        }
    }

    /// `[p, q]`, positive odd integers with `lo < p/q < hi`.
    fn odd_ratio(&mut self, key: &str, ratio: [i64; 2], lo: f64, hi: f64, range: &str) {
        let [p, q] = ratio;
        if p <= 0 || q <= 0 || p % 2 == 0 || q % 2 == 0 {
            self.fail(
                key,
                format!("is [{p}, {q}], expected two positive odd integers [p, q] with {range}"),
            );
            return;
        }
        let r = p as f64 / q as f64;
        if !(r > lo && r < hi) {
            self.fail(key, format!("is {p}/{q} = {r:.4}, expected {range}"));
        }
    }
}

/// The longest world name, bytes: `NAME.mcap.partial-N` must fit a file name (255 bytes).
pub(crate) const MAX_NAME_BYTES: usize = 200;

/// The most ticks one run may take: beyond this a typo in `dt` would run for days.
pub(crate) const MAX_TICKS: f64 = 1e9;

// What the integrator (rapier, f64) and the obstacle queries handle; beyond
// these a world validates but runs wrong (README "Value ranges").
/// Any coordinate (starts, obstacles, formation points, waypoints), m.
pub(crate) const MAX_COORDINATE: f64 = 1e7;
/// Radii, sizes and distances, m (0 allowed where it means "none").
pub(crate) const LENGTH_RANGE: (f64, f64) = (1e-6, 1e6);
/// An agent's mass, kg.
pub(crate) const MASS_RANGE: (f64, f64) = (1e-6, 1e9);
/// Forces (max_force, bias), N, and damping, N·s/m.
pub(crate) const FORCE_RANGE: (f64, f64) = (1e-9, 1e9);
/// Controller and mission gains (`c1`, `c2`, `eps`, `c_sigma`, `c_s`, mission gains).
pub(crate) const GAIN_RANGE: (f64, f64) = (1e-9, 1e9);
/// The time step, s.
pub(crate) const DT_RANGE: (f64, f64) = (1e-6, 10.0);
/// Speeds (formation velocity and speed), m/s.
pub(crate) const SPEED_RANGE: (f64, f64) = (1e-9, 1e6);

/// The name becomes the default log file `logs/<name>.mcap`, so it must be a file name.
fn name(c: &mut Checker, w: &World) {
    let n = &w.name;
    let bad = n.is_empty()
        || n == "."
        || n == ".."
        || n.chars()
            .any(|ch| ch == '/' || ch == '\\' || ch.is_control());
    if bad {
        c.fail("name", format!("is {n:?}, expected a non-empty name usable as a file name (no '/', '\\' or control characters)"));
    } else if n.len() > MAX_NAME_BYTES {
        // The default log is logs/NAME.mcap (and NAME.mcap.partial while it is
        // written): a file name holds at most 255 bytes.
        c.fail(
            "name",
            format!(
                "is {} bytes long, expected at most {MAX_NAME_BYTES} (it names the log file)",
                n.len()
            ),
        );
    }
}

pub(crate) fn validate(w: &World) -> Problems {
    let mut c = Checker {
        problems: Vec::new(),
    };
    name(&mut c, w);
    simulation(&mut c, w);
    controller(&mut c, w);
    orca_world(&mut c, w);
    missions(&mut c, w);
    formation_changes(&mut c, w);
    let agents_ok = agents(&mut c, w);
    let obstacles_ok = obstacles(&mut c, w);
    // Placement needs valid shapes and radii: it checks every agent and obstacle
    // that is valid on its own, so a bad entry never hides another's problems.
    placement(&mut c, w, &agents_ok, &obstacles_ok);
    network(&mut c, w);
    checks(&mut c, w);
    c.problems
}

fn simulation(c: &mut Checker, w: &World) {
    let s = &w.simulation;
    let dt_ok = c.positive("simulation.dt", s.dt);
    let duration_ok = c.positive("simulation.duration", s.duration);
    if dt_ok && duration_ok && s.dt > s.duration {
        c.fail(
            "simulation.dt",
            format!(
                "is {} s, longer than `simulation.duration` = {} s; expected dt ≤ duration",
                show(s.dt),
                show(s.duration)
            ),
        );
    } else if dt_ok && duration_ok && s.duration / s.dt > MAX_TICKS {
        c.fail(
            "simulation.dt",
            format!(
                "is {} s, which makes {:.3e} ticks of `simulation.duration` = {} s; expected at most {MAX_TICKS:.0e} ticks (a larger dt or a shorter duration)",
                show(s.dt),
                s.duration / s.dt,
                show(s.duration)
            ),
        );
    } else {
        c.within("simulation.dt", s.dt, DT_RANGE, "s");
    }
    if let Some(rate) = s.log_rate {
        c.positive("simulation.log_rate", rate);
    }
    c.positive("simulation.scene_rate", s.scene_rate);
    if let Some(rate) = s.control_rate {
        if c.positive("simulation.control_rate", rate) && dt_ok {
            control_rate(c, s.dt, rate);
        }
    }
}

/// A control rate that divides the physics rate `1/dt` into whole ticks.
fn control_rate(c: &mut Checker, dt: f64, rate: f64) {
    let ratio = super::control_ratio(dt, rate);
    let whole = ratio.round();
    // A relative slack for decimal steps (0.005 · 50 is not exactly 0.25 in binary).
    if whole < 1.0 || (ratio - whole).abs() > 1e-9 * ratio {
        let physics = 1.0 / dt;
        // Rounded for reading: 100/3 Hz is shown as 33.333.
        let short = |x: f64| {
            let s = format!("{x:.3}");
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        };
        let rates: Vec<String> = (1..=4).map(|n| short(physics / n as f64)).collect();
        c.fail(
            "simulation.control_rate",
            format!(
                "is {} Hz, which does not divide the physics rate 1/dt = {} Hz into whole ticks; expected 1/dt divided by a whole number ({}, … Hz)",
                show(rate),
                show(physics),
                rates.join(", ")
            ),
        );
    }
}

fn controller(c: &mut Checker, w: &World) {
    let k = &w.controller;
    c.positive("controller.c1", k.c1);
    c.within("controller.c1", k.c1, GAIN_RANGE, "");
    c.positive("controller.c2", k.c2);
    c.within("controller.c2", k.c2, GAIN_RANGE, "");
    c.odd_ratio("controller.r", k.r, 0.5, 1.0, "1/2 < r < 1");
    c.positive("controller.eps", k.eps);
    c.within("controller.eps", k.eps, GAIN_RANGE, "");
    c.positive("controller.c_sigma", k.c_sigma);
    c.within("controller.c_sigma", k.c_sigma, GAIN_RANGE, "");
    c.positive("controller.c_s", k.c_s);
    c.within("controller.c_s", k.c_s, GAIN_RANGE, "");
    c.odd_ratio("controller.s", k.s, 0.0, 1.0, "0 < s < 1");
    c.non_negative("controller.adapt_gain", k.adapt_gain);
    c.non_negative("controller.leakage", k.leakage);
    let bounds_ok = c.finite("controller.theta_min", &k.theta_min)
        & c.finite("controller.theta_max", &k.theta_max);
    if bounds_ok {
        if let Some(j) = (0..4).find(|&j| k.theta_min[j] > k.theta_max[j]) {
            c.fail(
                "controller.theta_min",
                format!(
                    "component {j} is {} > `theta_max[{j}]` = {}; expected theta_min ≤ theta_max",
                    show(k.theta_min[j]),
                    show(k.theta_max[j])
                ),
            );
        } else if k.theta_min[0] <= 0.0 {
            c.fail(
                "controller.theta_min",
                format!(
                    "bounds the mass estimate below by {}, expected a mass bound > 0",
                    show(k.theta_min[0])
                ),
            );
        }
    }
    c.limit("controller.accel_limit", k.accel_limit);
    c.limit("controller.speed_limit", k.speed_limit);
    apf(c, &k.apf);
    orca(c, &k.orca);
    cbf(c, &k.cbf);
}

/// `[controller.apf]`: checked whatever the kind, like the NSB gains, so a
/// bad value is caught before a sweep switches the kind to `apf`.
fn apf(c: &mut Checker, a: &super::ApfParams) {
    gains(
        c,
        &[
            ("controller.apf.kp", a.kp),
            ("controller.apf.kd", a.kd),
            ("controller.apf.d0", a.d0),
            ("controller.apf.d0_agent", a.d0_agent),
        ],
    );
    non_negative_gains(
        c,
        &[
            ("controller.apf.eta", a.eta),
            ("controller.apf.eta_agent", a.eta_agent),
        ],
        "",
    );
}

/// Each `(key, value)` a number > 0 within [`GAIN_RANGE`].
fn gains(c: &mut Checker, gains: &[(&str, f64)]) {
    for &(key, value) in gains {
        c.positive(key, value);
        c.within(key, value, GAIN_RANGE, "");
    }
}

/// Each `(key, value)` a number ≥ 0 within [`GAIN_RANGE`] (in `unit`);
/// whether every one is ≥ 0.
fn non_negative_gains(c: &mut Checker, gains: &[(&str, f64)], unit: &str) -> bool {
    let mut all = true;
    for &(key, value) in gains {
        all &= c.non_negative(key, value);
        c.within(key, value, GAIN_RANGE, unit);
    }
    all
}

/// `[controller.orca]`: checked whatever the kind, like `[controller.apf]`.
fn orca(c: &mut Checker, o: &super::OrcaParams) {
    let key = |field: &str| format!("controller.orca.{field}");
    for (field, value, range) in [
        ("time_horizon", o.time_horizon, DT_RANGE),
        ("obstacle_time_horizon", o.obstacle_time_horizon, DT_RANGE),
        ("neighbour_distance", o.neighbour_distance, LENGTH_RANGE),
        ("max_speed", o.max_speed, SPEED_RANGE),
        ("gain", o.gain, GAIN_RANGE),
    ] {
        c.positive(&key(field), value);
        c.within(&key(field), value, range, "");
    }
    for (field, value) in [
        ("agent_margin", o.agent_margin),
        ("obstacle_margin", o.obstacle_margin),
    ] {
        c.non_negative(&key(field), value);
        c.within(&key(field), value, (0.0, LENGTH_RANGE.1), "m");
    }
    if o.max_neighbours == 0 {
        c.fail(
            key("max_neighbours"),
            "is 0, expected at least 1 (0 would let agents run into each other)",
        );
    }
}

/// What the `orca` kind cannot use, refused rather than ignored: ORCA's
/// static obstacles cannot move, and a moving wall is no disc; its agents
/// steer to their own `P_i(t)`, so there is no distributed motion mission.
fn orca_world(c: &mut Checker, w: &World) {
    if w.controller.kind != super::ControllerKind::Orca {
        return;
    }
    for (i, (o, m)) in w.obstacles.iter().zip(&w.motions).enumerate() {
        if matches!(o, Obstacle::Polyline { .. }) && !m.is_fixed() {
            let field = if m.path.is_some() { "path" } else { "velocity" };
            c.fail(
                format!("obstacles[{i}].{field}"),
                "moves a polyline, which kind = \"orca\" cannot avoid (it treats a moving obstacle as a disc); expected a fixed polyline, or a moving point, circle, rectangle or polygon",
            );
        }
    }
    let net = &w.network;
    if net.is_distributed() {
        let key = if net.kind != super::GraphKind::Complete {
            "network.kind"
        } else if net.drop_rate > 0.0 {
            "network.drop_rate"
        } else {
            "network.phases"
        };
        c.fail(
            key,
            "makes the motion mission distributed, which kind = \"orca\" does not have (each agent steers to its own P_i(t)); expected no communication graph (kind = \"complete\", no drop_rate), or another controller kind",
        );
    }
}

/// `[controller.cbf]`: checked whatever the kind, like `[controller.apf]`.
fn cbf(c: &mut Checker, b: &super::CbfParams) {
    gains(
        c,
        &[
            ("controller.cbf.kp", b.kp),
            ("controller.cbf.kd", b.kd),
            ("controller.cbf.gamma", b.gamma),
            ("controller.cbf.reach", b.reach),
        ],
    );
    let safe = non_negative_gains(
        c,
        &[
            ("controller.cbf.safe_distance", b.safe_distance),
            ("controller.cbf.safe_distance_agent", b.safe_distance_agent),
        ],
        "m",
    );
    // A barrier first seen inside its safe distance starts already violated.
    let widest = b.safe_distance.max(b.safe_distance_agent);
    if safe && b.reach > 0.0 && b.reach <= widest {
        c.fail(
            "controller.cbf.reach",
            format!(
                "is {} m, not beyond the safe distance {} m; expected reach > safe_distance and > safe_distance_agent",
                show(b.reach),
                show(widest)
            ),
        );
    }
}

fn missions(c: &mut Checker, w: &World) {
    let m = &w.missions;
    for (i, mission) in m.priority.iter().enumerate() {
        if m.priority[..i].contains(mission) {
            c.fail(
                "missions.priority",
                format!("names {mission:?} twice; expected each mission at most once")
                    .to_lowercase(),
            );
        }
    }
    match m.priority.iter().position(|&k| k == MissionKind::Motion) {
        None => c.fail(
            "missions.priority",
            "has no \"motion\"; expected the motion mission in the list",
        ),
        // The motion task uses both dimensions of every agent: a mission ranked
        // below it is projected onto nothing and never acts.
        Some(at) => {
            // A repeated "motion" is reported as a repeat above.
            if let Some(below) = m.priority[at + 1..]
                .iter()
                .find(|&&k| k != MissionKind::Motion)
            {
                c.fail(
                    "missions.priority",
                    format!(
                        "ranks {} below \"motion\", where it can never act (the motion task uses both dimensions of every agent); expected \"motion\" last",
                        format!("{below:?}").to_lowercase()
                    ),
                );
            }
        }
    }
    c.positive("missions.formation.gain", m.formation.gain);
    c.positive("missions.barycenter.gain", m.barycenter.gain);
    c.within("missions.formation.gain", m.formation.gain, GAIN_RANGE, "");
    c.within(
        "missions.barycenter.gain",
        m.barycenter.gain,
        GAIN_RANGE,
        "",
    );
    repulsion(c, "missions.avoidance", &m.avoidance);
    repulsion(c, "missions.separation", &m.separation);
    let f = &w.formation;
    c.finite("formation.velocity", &f.velocity);
    for v in f.velocity {
        c.within("formation.velocity", v, SPEED_RANGE, "m/s");
    }
    for (i, p) in f.points.iter().enumerate() {
        c.finite(&format!("formation.points[{i}]"), p);
        c.coordinates(&format!("formation.points[{i}]"), p);
    }
    if f.points.len() != w.agents.len() {
        c.fail(
            "formation.points",
            format!(
                "has {} points for {} agents; expected one point per agent, in agent order",
                f.points.len(),
                w.agents.len()
            ),
        );
    }
    if let Some(n) = &w.noise {
        c.non_negative("noise.position", n.position);
        c.within("noise.position", n.position, (0.0, LENGTH_RANGE.1), "m");
        c.non_negative("noise.velocity", n.velocity);
        c.within("noise.velocity", n.velocity, (0.0, SPEED_RANGE.1), "m/s");
    }
    if let Some(d) = &w.disturbance {
        c.finite("disturbance.amplitude", &d.amplitude);
        c.finite("disturbance.frequency", &d.frequency);
    }
}

/// `[[formation.phases]]` and `waypoints`/`speed`/`rotate`.
fn formation_changes(c: &mut Checker, w: &World) {
    let f = &w.formation;
    let n = w.agents.len();
    let mut previous: Option<(usize, f64)> = None;
    for (k, phase) in f.phases.iter().enumerate() {
        let key = |field: &str| format!("formation.phases[{k}].{field}");
        // > 0: the formation as written is the phase from t = 0.
        if c.positive(&key("at"), phase.at) {
            if let Some((j, before)) = previous.filter(|&(_, b)| phase.at <= b) {
                c.fail(
                    key("at"),
                    format!(
                        "is {} s, not after `formation.phases[{j}].at` = {} s; expected phases in increasing `at`",
                        show(phase.at),
                        show(before)
                    ),
                );
            }
            previous = Some((k, phase.at));
        }
        if phase.points.is_none() && phase.velocity.is_none() {
            c.fail(
                format!("formation.phases[{k}]"),
                "changes nothing; expected new `points` and/or `velocity`",
            );
        }
        if let Some(points) = &phase.points {
            c.finite(&key("points"), &points.concat());
            if points.len() != n {
                c.fail(
                    key("points"),
                    format!(
                        "has {} points for {n} agents; expected one point per agent, in agent order",
                        points.len()
                    ),
                );
            }
        }
        if let Some(v) = &phase.velocity {
            if c.finite(&key("velocity"), v) && f.waypoints.is_some() && *v != [0.0, 0.0] {
                c.fail(
                    key("velocity"),
                    format!(
                        "is {v:?} with `formation.waypoints`; expected no velocity: the waypoints and `speed` move the formation"
                    ),
                );
            }
        }
    }
    let Some(waypoints) = &f.waypoints else {
        if let Some(speed) = f.speed {
            c.fail(
                "formation.speed",
                format!("is {} m/s without `formation.waypoints`; expected waypoints to follow, or `velocity` instead", show(speed)),
            );
        }
        if f.rotate {
            c.fail(
                "formation.rotate",
                "is true without `formation.waypoints`; expected waypoints whose heading to turn with",
            );
        }
        return;
    };
    if f.velocity != [0.0, 0.0] && f.velocity.iter().all(|v| v.is_finite()) {
        c.fail(
            "formation.velocity",
            format!(
                "is {:?} with `formation.waypoints`; expected no velocity (or [0.0, 0.0]): the waypoints and `speed` move the formation",
                f.velocity
            ),
        );
    }
    match f.speed {
        Some(speed) => {
            c.positive("formation.speed", speed);
            c.within("formation.speed", speed, SPEED_RANGE, "m/s");
        }
        None => c.fail(
            "formation.waypoints",
            "has no `speed`; expected `speed = …` (m/s) in [formation]",
        ),
    }
    c.coordinates("formation.waypoints", &waypoints.concat());
    if !c.finite("formation.waypoints", &waypoints.concat()) {
        return;
    }
    if waypoints.len() < 2 {
        c.fail(
            "formation.waypoints",
            format!("has {} point(s), expected at least 2", waypoints.len()),
        );
    }
    for (j, pair) in waypoints.windows(2).enumerate() {
        if pair[0] == pair[1] {
            c.fail(
                format!("formation.waypoints[{}]", j + 1),
                format!(
                    "repeats waypoint {j} {:?}; expected consecutive waypoints to differ",
                    pair[1]
                ),
            );
        }
    }
}

/// The hysteresis band and the sidestep of an avoidance-like mission.
/// `[missions.avoidance]` or `[missions.separation]` (`section`).
fn repulsion<D: RepulsionDefaults>(c: &mut Checker, section: &str, p: &RepulsionParams<D>) {
    let key = |field: &str| format!("{section}.{field}");
    let safe_ok = c.non_negative(&key("safe_distance"), p.safe_distance);
    let act_ok = c.non_negative(&key("activation_distance"), p.activation_distance);
    for (field, d) in [
        ("safe_distance", p.safe_distance),
        ("activation_distance", p.activation_distance),
    ] {
        c.within(&key(field), d, (0.0, LENGTH_RANGE.1), "m");
    }
    if safe_ok && act_ok && p.activation_distance < p.safe_distance {
        c.fail(
            key("activation_distance"),
            format!(
                "is {} m, below `safe_distance` = {} m; expected activation_distance ≥ safe_distance",
                show(p.activation_distance),
                show(p.safe_distance)
            ),
        );
    }
    c.non_negative(&key("robustness"), p.robustness);
    let (activation, release) = (p.activation_distance, p.release());
    if c.non_negative(&key("release_distance"), release)
        && activation.is_finite()
        && release < activation
    {
        c.fail(
            key("release_distance"),
            format!(
                "is {} m, below `activation_distance` = {} m; expected release_distance ≥ activation_distance",
                show(release),
                show(activation)
            ),
        );
    }
    if !(0.0..=1.0).contains(&p.sidestep) {
        c.fail(
            key("sidestep"),
            format!("is {}, expected a fraction in [0, 1]", show(p.sidestep)),
        );
    }
    match (p.max_active, D::MAX_ACTIVE) {
        (Some(0), Some(_)) => c.fail(
            key("max_active"),
            "is 0, expected at least 1 obstacle at once",
        ),
        (Some(_), None) => c.fail(
            key("max_active"),
            "is for `[missions.avoidance]` only (each agent has one nearest other agent); remove it here",
        ),
        _ => {}
    }
}

/// Returns, per agent, whether its start and radius are valid (placement needs both).
fn agents(c: &mut Checker, w: &World) -> Vec<bool> {
    if w.agents.is_empty() {
        c.fail("agents", "is empty; expected at least one [[agents]] entry");
    }
    let k = &w.controller;
    let mut placeable = Vec::with_capacity(w.agents.len());
    for (i, a) in w.agents.iter().enumerate() {
        let key = |field: &str| format!("agents[{i}].{field}");
        let start_ok = c.finite(&key("start"), &a.start);
        let radius_ok = c.non_negative(&key("radius"), a.radius);
        let before = c.problems.len();
        c.coordinates(&key("start"), &a.start);
        c.within(&key("radius"), a.radius, LENGTH_RANGE, "m");
        placeable.push(start_ok && radius_ok && c.problems.len() == before);
        c.positive(&key("mass"), a.mass);
        c.within(&key("mass"), a.mass, MASS_RANGE, "kg");
        c.non_negative(&key("damping"), a.damping);
        c.within(&key("damping"), a.damping, FORCE_RANGE, "N·s/m");
        c.finite(&key("bias"), &a.bias);
        for b in a.bias {
            c.within(&key("bias"), b, FORCE_RANGE, "N");
        }
        c.positive(&key("max_force"), a.max_force);
        c.within(&key("max_force"), a.max_force, FORCE_RANGE, "N");
        let bounds_ok = k
            .theta_min
            .iter()
            .chain(&k.theta_max)
            .all(|b| b.is_finite())
            && (0..4).all(|j| k.theta_min[j] <= k.theta_max[j]);
        // With bad bounds the estimate cannot be judged: that error is reported on its own.
        if c.finite(&key("estimate"), &a.estimate) && bounds_ok {
            if let Some(j) =
                (0..4).find(|&j| !(k.theta_min[j]..=k.theta_max[j]).contains(&a.estimate[j]))
            {
                c.fail(
                    key("estimate"),
                    format!(
                        "component {j} is {}, outside [theta_min, theta_max] = [{}, {}]; expected an estimate within the bounds",
                        show(a.estimate[j]),
                        show(k.theta_min[j]),
                        show(k.theta_max[j])
                    ),
                );
            }
        }
        if let Some(t) = a.fail_at {
            c.non_negative(&key("fail_at"), t);
        }
    }
    if !w.agents.is_empty() && w.agents.iter().all(|a| a.fail_at == Some(0.0)) {
        c.fail(
            "agents",
            "all fail at t = 0 (`fail_at = 0`); expected at least one agent alive at the start",
        );
    }
    placeable
}

/// Returns, per obstacle, whether its shape is valid.
fn obstacles(c: &mut Checker, w: &World) -> Vec<bool> {
    let mut valid = Vec::with_capacity(w.obstacles.len());
    for (i, o) in w.obstacles.iter().enumerate() {
        let before = c.problems.len();
        let key = |field: &str| format!("obstacles[{i}].{field}");
        match o {
            Obstacle::Point { at } => {
                c.finite(&key("at"), at);
                c.coordinates(&key("at"), at);
            }
            Obstacle::Circle { at, radius } => {
                c.finite(&key("at"), at);
                c.coordinates(&key("at"), at);
                c.positive(&key("radius"), *radius);
                c.within(&key("radius"), *radius, LENGTH_RANGE, "m");
            }
            Obstacle::Rectangle { at, size, angle } => {
                c.finite(&key("at"), at);
                c.coordinates(&key("at"), at);
                c.finite(&key("angle"), &[*angle]);
                c.within(&key("angle"), *angle, (0.0, 1e6), "rad");
                for v in size {
                    c.within(&key("size"), *v, LENGTH_RANGE, "m");
                }
                if c.finite(&key("size"), size) && (size[0] <= 0.0 || size[1] <= 0.0) {
                    c.fail(
                        key("size"),
                        format!("is {size:?}, expected a width and height > 0"),
                    );
                }
            }
            Obstacle::Polygon { points } => {
                c.coordinates(&key("points"), &points.concat());
                if c.finite(&key("points"), &points.concat()) {
                    if let Err(why) = check_convex_polygon(points) {
                        c.fail(key("points"), why);
                    }
                }
            }
            Obstacle::Polyline { points } => {
                c.coordinates(&key("points"), &points.concat());
                if c.finite(&key("points"), &points.concat()) && points.len() < 2 {
                    c.fail(
                        key("points"),
                        format!("has {} point(s), expected at least 2", points.len()),
                    );
                } else if let Some(k) = (1..points.len()).find(|&k| {
                    points[k] == points[k - 1] && points[k].iter().all(|v| v.is_finite())
                }) {
                    // A segment of length 0 has no direction to be avoided along.
                    c.fail(
                        format!("obstacles[{i}].points[{k}]"),
                        format!(
                            "repeats point {} {:?}; expected consecutive points to differ",
                            k - 1,
                            points[k]
                        ),
                    );
                }
            }
        }
        motion(c, &w.motions[i], &key);
        valid.push(c.problems.len() == before);
    }
    valid
}

/// The motion keys of one obstacle: `velocity` or `path` (+ `speed`, `loop`), not both.
fn motion(c: &mut Checker, m: &Motion, key: &dyn Fn(&str) -> String) {
    if let Some(v) = &m.velocity {
        // A faster obstacle leaves the coordinates nsbsim simulates within a tick.
        if c.finite(&key("velocity"), v) {
            for s in v {
                c.within(&key("velocity"), *s, SPEED_RANGE, "m/s");
            }
        }
    }
    let Some(path) = &m.path else {
        for (name, given) in [("speed", m.speed.is_some()), ("loop", m.looped.is_some())] {
            if given {
                c.fail(
                    key(name),
                    format!(
                        "is given without `path`; expected `{name}` only with `path = [[x, y], …]`"
                    ),
                );
            }
        }
        return;
    };
    if m.velocity.is_some() {
        c.fail(
            key("path"),
            "is given with `velocity`; expected one of `velocity = [vx, vy]` or `path = [[x, y], …]` with `speed`",
        );
    }
    match m.speed {
        Some(speed) => {
            c.positive(&key("speed"), speed);
            c.within(&key("speed"), speed, SPEED_RANGE, "m/s");
        }
        None => c.fail(
            key("path"),
            "has no `speed`; expected `speed = …` (m/s, > 0) with a path",
        ),
    }
    if !c.finite(&key("path"), &path.concat()) {
        return;
    }
    if path.len() < 2 {
        c.fail(
            key("path"),
            format!("has {} point(s), expected at least 2", path.len()),
        );
    } else if let Some(k) = (1..path.len()).find(|&k| path[k] == path[k - 1]) {
        c.fail(
            key("path"),
            format!(
                "repeats point {k} ({:?}) right after point {}; expected consecutive points to differ",
                path[k],
                k - 1
            ),
        );
    }
}

/// Every agent that overlaps another, and every obstacle each agent starts in or
/// too near (one problem per pair), among the agents and obstacles valid on their own.
///
/// O(n + m) expected, not O(n·m): overlapping agents are found in a hash grid of
/// cells as wide as the largest diameter, and each agent's obstacles within
/// `min_clearance` in one BVH over every valid obstacle.
fn placement(c: &mut Checker, w: &World, agents_ok: &[bool], obstacles_ok: &[bool]) {
    let largest = w
        .agents
        .iter()
        .zip(agents_ok)
        .filter(|(_, ok)| **ok)
        .map(|(a, _)| a.radius)
        .fold(0.0, f64::max);
    let mut overlaps: Vec<(usize, usize, f64, f64)> = Vec::new();
    if largest > 0.0 {
        let cell = 2.0 * largest;
        let key = |p: [f64; 2]| ((p[0] / cell).floor() as i64, (p[1] / cell).floor() as i64);
        let mut cells: std::collections::HashMap<(i64, i64), Vec<usize>> =
            std::collections::HashMap::new();
        for (j, b) in w.agents.iter().enumerate() {
            if !agents_ok[j] {
                continue;
            }
            let (cx, cy) = key(b.start);
            for x in cx - 1..=cx + 1 {
                for y in cy - 1..=cy + 1 {
                    for &i in cells.get(&(x, y)).map_or(&[][..], |v| v.as_slice()) {
                        let a = &w.agents[i];
                        let d = ((a.start[0] - b.start[0]).powi(2)
                            + (a.start[1] - b.start[1]).powi(2))
                        .sqrt();
                        if d < a.radius + b.radius {
                            overlaps.push((i, j, d, a.radius + b.radius));
                        }
                    }
                }
            }
            cells.entry((cx, cy)).or_default().push(j);
        }
    }
    overlaps.sort_by_key(|&(i, j, _, _)| (i, j));
    for (i, j, d, sum) in overlaps {
        c.fail(
            format!("agents[{j}].start"),
            format!(
                "overlaps agent {i}: centres {} m apart, expected at least the sum of radii {sum:.3} m",
                crate::math::show_past(d, sum, true, 3)
            ),
        );
    }
    // One map of every valid obstacle: each obstacle's own clearance, not only the nearest's.
    let valid: Vec<usize> = (0..w.obstacles.len())
        .filter(|&j| obstacles_ok[j])
        .collect();
    if valid.is_empty() {
        return;
    }
    let shapes: Vec<Obstacle> = valid.iter().map(|&j| w.obstacles[j].clone()).collect();
    let map = ObstacleMap::new(&shapes);
    let min_clearance = w.checks.min_clearance;
    let reach = if min_clearance.is_finite() {
        min_clearance.max(0.0)
    } else {
        0.0
    };
    let mut near = Vec::new();
    for (i, a) in w.agents.iter().enumerate() {
        if !agents_ok[i] {
            continue;
        }
        map.within(crate::math::Vec2::from(a.start), a.radius, reach, &mut near);
        near.sort_by_key(|n| n.obstacle);
        let key = format!("agents[{i}].start");
        for n in &near {
            let j = valid[n.obstacle];
            if n.clearance < 0.0 {
                c.fail(
                    key.clone(),
                    format!(
                        "is inside obstacle {j} ({}); expected a start outside every obstacle",
                        w.obstacles[j].kind()
                    ),
                );
            } else if min_clearance.is_finite() && n.clearance < min_clearance {
                c.fail(
                    key.clone(),
                    format!(
                        "is {} m from obstacle {j}, expected at least `checks.min_clearance` = {} m",
                        crate::math::show_past(n.clearance, min_clearance, true, 3),
                        show(min_clearance)
                    ),
                );
            }
        }
    }
}

fn checks(c: &mut Checker, w: &World) {
    let k = &w.checks;
    c.finite("checks.min_clearance", &[k.min_clearance]);
    if let Some(s) = k.min_separation {
        c.non_negative("checks.min_separation", s);
    }
    c.positive("checks.max_force", k.max_force);
    c.positive("checks.formation_tolerance", k.formation_tolerance);
    if let Some(t) = k.settle_by {
        // Not bounded by the duration: `--duration` may shorten a run below it, and
        // the resolved world the log keeps must still load (for check and replay).
        c.non_negative("checks.settle_by", t);
    }
    c.non_negative("checks.settle_window", k.settle_window);
    if let Some(s) = k.max_stall {
        c.positive("checks.max_stall", s);
    }
    if let Some(s) = k.max_saturated_share {
        c.number(
            "checks.max_saturated_share",
            s,
            |v| (0.0..=1.0).contains(&v),
            "in [0, 1]",
        );
    }
    if let Some(s) = k.max_switch_rate {
        c.non_negative("checks.max_switch_rate", s);
    }
    if let Some(s) = k.max_speed {
        c.positive("checks.max_speed", s);
    }
    if let Some(s) = k.settle_within {
        c.positive("checks.settle_within", s);
    }
    if let Some(s) = k.min_connectivity {
        c.non_negative("checks.min_connectivity", s);
    }
    if let Some(s) = k.max_disconnected {
        c.non_negative("checks.max_disconnected", s);
    }
}

/// `[network]`: each graph's own keys, leaders, rates and the delay in whole ticks.
fn network(c: &mut Checker, w: &World) {
    let net = &w.network;
    let n = w.agents.len();
    graph_keys(c, "network", n, (net.kind, net.range, &net.edges, net.k));
    let mut before = 0.0;
    for (p, phase) in net.phases.iter().enumerate() {
        let key = format!("network.phases[{p}]");
        if c.positive(&format!("{key}.at"), phase.at) && phase.at <= before {
            c.fail(
                format!("{key}.at"),
                format!(
                    "is {}, expected a time after the previous phase's {} s",
                    show(phase.at),
                    show(before)
                ),
            );
        }
        before = phase.at.max(before);
        graph_keys(c, &key, n, (phase.kind, phase.range, &phase.edges, phase.k));
    }
    if c.non_negative("network.drop_rate", net.drop_rate) {
        c.within("network.drop_rate", net.drop_rate, GAIN_RANGE, "1/s");
    }
    if c.positive("network.outage", net.outage) {
        c.within("network.outage", net.outage, (DT_RANGE.0, MAX_TICKS), "s");
    }
    for (i, &l) in net.leaders.iter().enumerate() {
        if l >= n {
            c.fail(
                format!("network.leaders[{i}]"),
                format!("is {l}, expected an agent index below {n}"),
            );
        }
    }
    if net.is_distributed() && net.leaders.is_empty() {
        c.fail(
            "network.leaders",
            "is empty, expected at least one agent that knows the formation's velocity and barycenter",
        );
    }
    if c.positive("network.estimator_gain", net.estimator_gain) {
        c.within(
            "network.estimator_gain",
            net.estimator_gain,
            GAIN_RANGE,
            "1/s",
        );
    }
    let dt = w.simulation.dt;
    if c.non_negative("network.delay", net.delay) {
        let ticks = net.delay / dt;
        if (ticks - ticks.round()).abs() > 1e-6 * ticks.max(1.0) {
            c.fail(
                "network.delay",
                format!(
                    "is {} s, expected a whole number of ticks of dt = {} s",
                    show(net.delay),
                    show(dt)
                ),
            );
        } else if ticks > 1e6 {
            c.fail(
                "network.delay",
                format!("is {} ticks, expected at most 1e6", ticks.round()),
            );
        }
    }
    if net.sensing_range.is_nan() || net.sensing_range <= 0.0 {
        c.fail(
            "network.sensing_range",
            format!(
                "is {}, expected a number > 0 m (or inf: everything is perceived)",
                show(net.sensing_range)
            ),
        );
    }
}

/// One graph's keys: each kind needs its own key and takes no other's.
fn graph_keys(
    c: &mut Checker,
    section: &str,
    n: usize,
    (kind, range, edges, k): (super::GraphKind, Option<f64>, &[[usize; 2]], Option<usize>),
) {
    use super::GraphKind as G;
    let key = |field: &str| format!("{section}.{field}");
    let name = match kind {
        G::Complete => "complete",
        G::Range => "range",
        G::Edges => "edges",
        G::KNearest => "k_nearest",
    };
    let unused = |c: &mut Checker, field: &str, wanted: &str| {
        c.fail(key(field), format!("is set but {section}.kind is \"{name}\"; expected it only with kind = \"{wanted}\""));
    };
    match (kind, range) {
        (G::Range, None) => c.fail(
            key("range"),
            "is missing; expected the communication range in m with kind = \"range\"",
        ),
        (G::Range, Some(r)) if c.positive(&key("range"), r) => {
            c.within(&key("range"), r, LENGTH_RANGE, "m");
        }
        (G::Range, Some(_)) => {}
        (_, Some(_)) => unused(c, "range", "range"),
        _ => {}
    }
    match (kind, k) {
        (G::KNearest, None) => c.fail(
            key("k"),
            "is missing; expected how many nearest agents each hears, with kind = \"k_nearest\"",
        ),
        (G::KNearest, Some(k)) if k == 0 || k >= n.max(1) => c.fail(
            key("k"),
            format!("is {k}, expected at least 1 and fewer than the {n} agents"),
        ),
        (G::KNearest, _) => {}
        (_, Some(_)) => unused(c, "k", "k_nearest"),
        _ => {}
    }
    if kind == G::Edges && edges.is_empty() {
        c.fail(
            key("edges"),
            "is empty; expected [from, to] pairs of agent indices with kind = \"edges\"",
        );
    } else if kind != G::Edges && !edges.is_empty() {
        unused(c, "edges", "edges");
    }
    for (e, &[a, b]) in edges.iter().enumerate() {
        if a >= n || b >= n {
            c.fail(
                format!("{}[{e}]", key("edges")),
                format!("is [{a}, {b}], expected agent indices below {n}"),
            );
        } else if a == b {
            c.fail(
                format!("{}[{e}]", key("edges")),
                format!("is [{a}, {b}], expected two different agents"),
            );
        }
    }
}
