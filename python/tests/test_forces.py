"""step(forces=...): the spec's asymptotic law written in NumPy, driven
through the step API, is the built-in `asymptotic` run (pins the step API to
the spec's tick: read, act, physics, in that order)."""

import numpy as np

try:
    import tomllib
except ImportError:  # Python < 3.11
    import tomli as tomllib

import nsbsim


def clamp_length(v, limit):
    """Rows of v longer than limit scaled to it (the spec's speed and acceleration limits)."""
    n = np.linalg.norm(v, axis=1, keepdims=True)
    scale = np.where(n > limit, limit / np.where(n > 0, n, 1.0), 1.0)
    return v * scale


class Asymptotic:
    """Spec steps 1, 3, 5-9 and the q_r update of 10, with c2 = 0 and c_s = 0,
    for a world without obstacles (step 4 is then vr = vm)."""

    def __init__(self, world, q0, v0):
        cfg = tomllib.loads(world.to_toml())
        c, m = cfg["controller"], cfg["missions"]
        self.dt = cfg["simulation"]["dt"]
        self.c1, self.c_sigma = c["c1"], c["c_sigma"]
        self.gain, self.leak = c["adapt_gain"], c["leakage"]
        self.lo, self.hi = np.array(c["theta_min"]), np.array(c["theta_max"])
        self.freeze = c["freeze_on_saturation"]
        self.accel, self.speed = c["accel_limit"], c["speed_limit"]
        self.lf, self.lb = m["formation"]["gain"], m["barycenter"]["gain"]
        f = cfg["formation"]
        self.p = np.array(f["points"], dtype=float)
        self.V = np.array(f["velocity"], dtype=float)
        self.max_force = np.array([a["max_force"] for a in cfg["agents"]])[:, None]
        self.theta = np.array([a["estimate"] for a in cfg["agents"]], dtype=float)
        self.q_r, self.vr_prev = q0.copy(), v0.copy()

    def forces(self, t, q, v):
        # Step 1.
        q_tilde = q - self.q_r
        # Step 3: formation (centred) and barycenter missions.
        b = q.mean(axis=0)
        bd = self.p.mean(axis=0) + self.V * t
        vf = self.lf * ((self.p - self.p.mean(axis=0)) - (q - b))
        vf = vf - vf.mean(axis=0)
        vb = self.V + self.lb * (bd - b)
        vr = clamp_length(vf + vb, self.speed)
        # Step 5: reference shaping.
        vr = self.vr_prev + clamp_length(vr - self.vr_prev, self.accel * self.dt)
        ar = (vr - self.vr_prev) / self.dt
        # Step 6 with c2 = 0.
        q_tilde_dot = v - vr
        v_nu = vr - self.c1 * q_tilde
        a_nu = ar - self.c1 * q_tilde_dot
        sigma = v - v_nu
        # Steps 7-8: Y Θ = m a_nu + d v_nu + g; c_s = 0.
        th = self.theta
        y_theta = th[:, :1] * a_nu + th[:, 1:2] * v_nu + th[:, 2:]
        raw = -self.c_sigma * sigma + y_theta
        tau = np.clip(raw, -self.max_force, self.max_force)
        saturated = np.any(tau != raw, axis=1)
        # Step 9: adaptive law, explicit Euler, frozen while saturated.
        grad = np.column_stack(
            [np.sum(a_nu * sigma, axis=1), np.sum(v_nu * sigma, axis=1), sigma[:, 0], sigma[:, 1]]
        )
        step = self.dt * (-self.gain * grad - self.leak * th)
        if self.freeze:
            step[saturated] = 0.0
        self.theta = np.clip(th + step, self.lo, self.hi)
        self.vr_prev = vr
        # Step 10's reference update (after the physics step; nothing reads q_r before it).
        self.q_r = self.q_r + self.dt * vr
        return tau


def test_the_spec_asymptotic_law_in_numpy_is_the_builtin_run(world_a):
    w = world_a.with_overrides({"controller.kind": "asymptotic", "simulation.duration": 10.0})
    builtin = nsbsim.Simulation(w)
    custom = nsbsim.Simulation(w)
    law = Asymptotic(w, custom.q, custom.v)
    worst = 0.0
    start = custom.q
    while not custom.finished:
        tau = law.forces(custom.t, custom.q, custom.v)
        custom.step(forces=tau)
        builtin.step()
        worst = max(worst, float(np.max(np.abs(custom.q - builtin.q))))
    assert custom.k == builtin.k == 2000
    assert worst <= 1e-9, f"positions differ by {worst} m"
    np.testing.assert_allclose(custom.force, builtin.force, atol=1e-9)
    # The run was not trivial: the formation travelled 20 m and closed its errors.
    assert np.min(np.linalg.norm(custom.q - start, axis=1)) > 10.0
    assert np.max(np.linalg.norm(custom.q - custom.desired, axis=1)) < 1.0


def test_custom_forces_are_what_the_tick_records(world_a):
    sim = nsbsim.Simulation(world_a)
    push = np.tile([[1.5, -2.0]], (5, 1))
    sim.step(forces=push)
    np.testing.assert_array_equal(sim.force, push)
    # A unit mass pushed by 1.5 N for one tick from rest: v = F dt.
    np.testing.assert_allclose(sim.v, push * sim.dt, rtol=1e-9)
