"""What the examples share: their command line (`--out DIR`, `--quick`) and
the shipped world each starts from."""

import argparse
import pathlib

import nsbsim

WORLDS = pathlib.Path(__file__).resolve().parents[2] / "worlds"


def setup(world, out_help, quick_help, quick_duration):
    """Parse `--out` and `--quick`; make the output folder; load
    `worlds/WORLD.toml`, run for `quick_duration` s only with `--quick` (CI).
    Returns (quick, out folder, world)."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--out", default="logs/python", help=out_help)
    parser.add_argument("--quick", action="store_true", help=quick_help)
    args = parser.parse_args()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    loaded = nsbsim.World.load(WORLDS / f"{world}.toml")
    if args.quick:
        loaded = loaded.with_overrides({"simulation.duration": quick_duration})
    return args.quick, out, loaded
