"""Run a world, sweep a gain, plot settle time against it (notebook-style: each
block is a cell).

    python examples/python/sweep_gain.py [--out DIR] [--quick]
"""

import nsbsim
from example_args import setup

quick, out, world = setup(
    "paper-formation", "where the logs and the figure go", "three gains over 20 s (CI)", 20.0
)

# %% Run a world: the paper's formation example, once, and look at its checks.
result = nsbsim.run(world, log=out / "paper-formation.mcap")
for check in result.checks:
    print(f"{check['name']:>20}: {check['measured_text']:>12}  ({'pass' if check['pass'] else 'FAIL'})")


def settle_time(summary):
    """When the last agent settled within the formation tolerance (None: one never did)."""
    times = [a["settled_since"] for a in summary["agents"]]
    return None if None in times else max(times)


# %% Sweep the formation gain (lambda_f) through the same dotted keys as `nsbsim sweep`.
KEY = "missions.formation.gain"
gains = [0.25, 0.5, 1.0] if quick else [0.1, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0]
settle = []
for c in gains:
    r = nsbsim.run(world.with_overrides({KEY: c}), log=out / f"formation-gain-{c}.mcap")
    settle.append(settle_time(r.summary))
    print(f"{KEY} = {c:5.2f}: settled at {settle[-1]} s, peak |tau| = "
          f"{max(a['peak_force']['value'] for a in r.summary['agents']):.2f} N")

# %% Plot settle time against the gain.
try:
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib is not installed (pip install 'nsbsim[plot]'): no figure")
else:
    fig, ax = plt.subplots(figsize=(5, 3.5))
    xs = [g for g, s in zip(gains, settle) if s is not None]
    ax.plot(xs, [s for s in settle if s is not None], "o-")
    ax.set_xlabel(KEY)
    ax.set_ylabel("settle time, s")
    ax.set_title(world.name)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "settle-vs-gain.png", dpi=120)
    print(f"wrote {out / 'settle-vs-gain.png'}")

# %% Read one log back as arrays (and pandas, when installed).
log = nsbsim.read_log(out / "paper-formation.mcap")
print("q:", log.agents["q"].shape, "max error at the end:", log.metrics["max_position_error"][-1])
