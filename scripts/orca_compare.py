"""nsbsim's swarm worlds against ORCA (RVO2, through pyrvo) on the same agents
and obstacles, in one run on one machine: wall seconds per simulated second
and microseconds per agent per simulated second. Run by scripts/orca-compare.sh
(which makes the venv and builds nsbsim); arguments: the nsbsim binary, then
world files.

ORCA's side mirrors each world as `nsbsim validate --expand` resolves it: the
same agent starts and radii, each point obstacle as a 1 m square centred on
it (RVO2's obstacles are polygons; a point has none), every agent preferring
the formation's velocity, dt 0.1 s, 10 neighbours within 15 m, time horizons
5 s (agents) and 2 s (obstacles), top speed the controller's speed_limit.
Only `do_step` is timed (not building the agents or RVO2's obstacle tree).
nsbsim's side is the whole `nsbsim run` process (start-up, simulation and
log) over the world's duration."""

import subprocess
import sys
import tempfile
import time
import tomllib

import pyrvo

ORCA_DT = 0.1
NEIGHBOURS = 10
NEIGHBOUR_DIST = 15.0
HORIZON = 5.0
HORIZON_OBST = 2.0
HALF_SIDE = 0.5


def expand(nsbsim, world):
    out = subprocess.run(
        [nsbsim, "validate", world, "--expand"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    return tomllib.loads(out)


def orca(w):
    """Wall s of ORCA's steps over the world's duration, and the step count."""
    agents, obstacles = w["agents"], w["obstacles"]
    speed = w["controller"]["speed_limit"]
    velocity = tuple(w["formation"]["velocity"])
    sim = pyrvo.RVOSimulator()
    sim.set_time_step(ORCA_DT)
    for o in obstacles:
        if o["shape"] != "point":
            raise SystemExit(f"{w['name']}: only point obstacles are mirrored")
        x, y = o["at"]
        h = HALF_SIDE
        # Counter-clockwise, as RVO2 wants a solid polygon.
        sim.add_obstacle([(x - h, y - h), (x + h, y - h), (x + h, y + h), (x - h, y + h)])
    sim.process_obstacles()
    for a in agents:
        i = sim.add_agent(
            tuple(a["start"]),
            NEIGHBOUR_DIST,
            NEIGHBOURS,
            HORIZON,
            HORIZON_OBST,
            a["radius"],
            speed,
            velocity,
        )
        sim.set_agent_pref_velocity(i, velocity)
    steps = round(w["simulation"]["duration"] / ORCA_DT)
    start = time.perf_counter()
    for _ in range(steps):
        sim.do_step()
    return time.perf_counter() - start, steps


def nsbsim_run(nsbsim, world):
    with tempfile.TemporaryDirectory() as d:
        start = time.perf_counter()
        subprocess.run(
            [nsbsim, "run", world, "--check", "-o", f"{d}/run.mcap"],
            check=True,
            stdout=subprocess.DEVNULL,
        )
        return time.perf_counter() - start


def row(name, n, sim_s, wall, dt):
    per_sim = wall / sim_s
    return f"| {name} | {n:,} | {dt} | {per_sim:.3f} | {per_sim / n * 1e6:.1f} |"


def main():
    nsbsim, worlds = sys.argv[1], sys.argv[2:]
    print("| tool | agents | dt [s] | wall s / sim s | µs / agent / sim s |")
    print("| --- | ---: | ---: | ---: | ---: |")
    ratios = []
    for world in worlds:
        w = expand(nsbsim, world)
        n, sim_s = len(w["agents"]), w["simulation"]["duration"]
        label = f"{w['name']} ({n:,} agents × {len(w['obstacles']):,} obstacles)"
        wall_orca, _ = orca(w)
        wall_nsb = nsbsim_run(nsbsim, world)
        print(row(f"ORCA, {label}", n, sim_s, wall_orca, ORCA_DT), flush=True)
        print(row(f"nsbsim, {label}", n, sim_s, wall_nsb, w["simulation"]["dt"]), flush=True)
        ratios.append((w["name"], wall_nsb / wall_orca))
    for name, r in ratios:
        print(f"{name}: nsbsim / ORCA = {r:.2f} (wall time per simulated second)")


if __name__ == "__main__":
    main()
