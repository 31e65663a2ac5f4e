"""Shared fixtures: the repository's worlds and the `nsbsim` command."""

import os
import pathlib
import shutil
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
WORLDS = ROOT / "worlds"


def nsbsim_binary() -> str:
    """The CLI built from this checkout ($NSBSIM_BIN, else target/release, else PATH)."""
    env = os.environ.get("NSBSIM_BIN")
    if env:
        return env
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    built = target / "release" / "nsbsim"
    if built.exists():
        return str(built)
    found = shutil.which("nsbsim")
    if found:
        return found
    pytest.skip("no nsbsim binary: set NSBSIM_BIN or build it with cargo build --release")


@pytest.fixture
def cli():
    binary = nsbsim_binary()

    def run(*args, check=True):
        return subprocess.run([binary, *map(str, args)], capture_output=True, text=True, check=check)

    return run


@pytest.fixture
def world_a():
    import nsbsim

    return nsbsim.World.load(WORLDS / "paper-formation.toml")
