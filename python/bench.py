"""The Python package's overhead, measured (a benchmark, not a timed test).

    python python/bench.py [--nsbsim PATH] [--quick]

For worlds of 5, 1,024 and 10,000 agents it prints the wall time of one tick
  - inside `nsbsim run` (the CLI, start-up cancelled out; its log is encoded on a second thread),
  - `sim.step(n)` from Python (ticks in one call: the library's tick, no per-call cost),
  - `sim.step()` called once per tick (adds the Python call),
  - `sim.step()` plus reading `q`, `v` (the array copies a law needs),
  - `sim.step(forces=F)` with F computed by a NumPy PD law from `q`, `v`, `desired`,
and, for the NumPy law, simulated seconds per wall minute.
"""

import argparse
import os
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np

import nsbsim

ROOT = pathlib.Path(__file__).resolve().parents[1]
WORLDS = [("paper-obstacles", 5, 400), ("swarm-1k", 1024, 40), ("swarm-10k", 10000, 5)]


REPEATS = 5


def per_tick(fn, ticks):
    """The least per-tick time over REPEATS batches of `ticks` (the least is
    the least disturbed by other work on the machine)."""
    best = float("inf")
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        fn(ticks)
        best = min(best, (time.perf_counter() - t0) / ticks)
    return best


def fresh(world, warm=5):
    sim = nsbsim.Simulation(world)
    sim.step(warm)  # past start-up (first-tick allocations)
    return sim


def pd_law(sim, v_formation):
    tau = 1.0 * (sim.desired - sim.q) + 2.0 * (v_formation - sim.v)
    return np.clip(tau, -20.0, 20.0)


def cli_run(binary, path, ticks, dt):
    with tempfile.TemporaryDirectory() as d:
        log = os.path.join(d, "b.mcap")
        args = [binary, "run", str(path), "--duration", str(ticks * dt), "-o", log]
        t0 = time.perf_counter()
        subprocess.run(args, check=True, capture_output=True)
        return time.perf_counter() - t0


def cli_tick(binary, path, ticks, dt):
    """One tick inside `nsbsim run`: (wall of 2N ticks − wall of N ticks) / N,
    so start-up (world generation, log creation) cancels out."""
    return (cli_run(binary, path, 2 * ticks, dt) - cli_run(binary, path, ticks, dt)) / ticks


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--nsbsim", default=os.environ.get("NSBSIM_BIN", str(ROOT / "target/release/nsbsim")))
    ap.add_argument("--quick", action="store_true", help="a tenth of the ticks")
    args = ap.parse_args()
    rows = []
    for name, n, ticks in WORLDS:
        if args.quick:
            ticks = max(5, ticks // 10)
        path = ROOT / "worlds" / f"{name}.toml"
        world = nsbsim.World.load(path)
        assert world.n_agents == n, (name, world.n_agents)
        v = np.array([2.0, 0.0])
        cli = cli_tick(args.nsbsim, path, ticks * REPEATS, world.dt) if os.path.exists(args.nsbsim) else float("nan")
        sim = fresh(world)
        batched = per_tick(sim.step, ticks)
        sim = fresh(world)
        single = per_tick(lambda k: [sim.step() for _ in range(k)], ticks)
        sim = fresh(world)

        def with_arrays(k):
            for _ in range(k):
                sim.step()
                sim.q, sim.v

        arrays = per_tick(with_arrays, ticks)
        sim = fresh(world)

        def law(k):
            for _ in range(k):
                sim.step(forces=pd_law(sim, v))

        numpy_law = per_tick(law, ticks)
        rows.append((name, n, ticks, cli, batched, single, arrays, numpy_law, world.dt))
    head = ("world", "agents", "ticks", "nsbsim run", "step(n)", "step()", "step()+q,v", "NumPy law", "call cost", "law sim-s/wall-min")
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    us = lambda s: f"{s * 1e6:,.1f} µs"
    for name, n, ticks, cli, batched, single, arrays, numpy_law, dt in rows:
        cells = [name, f"{n:,}", str(ticks), us(cli), us(batched), us(single), us(arrays), us(numpy_law),
                 us(single - batched), f"{dt / numpy_law * 60:,.0f}"]
        print("| " + " | ".join(cells) + " |")
    print(f"\n(python {sys.version.split()[0]}, numpy {np.__version__}, {os.cpu_count()} cores)")


if __name__ == "__main__":
    main()
