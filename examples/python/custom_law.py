"""Step a custom control law written in NumPy: a PD law towards the formation's
desired points with a repulsion from the nearest obstacle, in the same physics,
perception, log and checks as the built-in controller.

    python examples/python/custom_law.py [--out DIR] [--quick]
"""

import numpy as np

import nsbsim
from example_args import setup

_, out, world = setup("paper-obstacles", "where the log goes", "10 s only (CI)", 10.0)

KP, KD, V = 1.0, 2.0, np.array([2.0, 0.0])  # gains, and the formation's velocity
K_REP, REACH, MAX_FORCE = 40.0, 8.0, 20.0  # repulsion gain, N·m; its reach, m; |tau|_inf bound


def law(sim):
    """tau = kp (P - q) + kd (V - v) + repulsion within REACH of the nearest obstacle."""
    tau = KP * (sim.desired - sim.q) + KD * (V - sim.v)
    c, r = sim.clearance, sim.normal  # what the last tick perceived (NaN: nothing yet)
    near = np.isfinite(c) & (c < REACH)
    push = K_REP * (1.0 / np.maximum(c[near], 0.1) - 1.0 / REACH)
    tau[near] += push[:, None] * r[near]
    return np.clip(tau, -MAX_FORCE, MAX_FORCE)


# %% Step it, logged like a run, and read the summary.
with nsbsim.Simulation(world, log=out / "custom-law.mcap") as sim:
    while not sim.finished:
        sim.step(forces=law(sim))
s = sim.summary
print(f"{s['ticks']} ticks; final errors:",
      ", ".join(f"{a['final_position_error']:.3f}" for a in s["agents"]), "m")
clearances = [a["min_clearance"]["value"] for a in s["agents"] if a["min_clearance"]]
print(f"least clearance to an obstacle: {min(clearances):.2f} m")
