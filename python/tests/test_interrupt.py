"""Ctrl-C: a run stops at a tick boundary and leaves a finished log."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import nsbsim
from conftest import WORLDS, nsbsim_binary

SCRIPT = textwrap.dedent(
    """
    import signal, sys, nsbsim
    # Whatever the parent left SIGINT at (a shell's background job ignores it), Ctrl-C raises.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    world = nsbsim.World.load(sys.argv[1]).with_overrides({"simulation.duration": 100000.0})
    print("started", flush=True)
    try:
        nsbsim.run(world, log=sys.argv[2])
    except KeyboardInterrupt as e:
        print("interrupted", e.result.ending, e.result.summary["ticks"], flush=True)
        sys.exit(0)
    print("not interrupted", flush=True)
    """
)


def started(script, log):
    """A child running `script` on paper-obstacles into `log`, once it says it started."""
    p = subprocess.Popen(
        [sys.executable, "-c", script, str(WORLDS / "paper-obstacles.toml"), str(log)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert p.stdout.readline().strip() == "started"
    return p


def interrupted(p):
    """Ctrl-C to the child: the words it printed, once it exited 0."""
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 0, err
    return out.split()


def test_sigint_stops_a_run_with_a_finished_log(tmp_path):
    log = tmp_path / "long.mcap"
    p = started(SCRIPT, log)
    # Let it tick a while, then Ctrl-C.
    deadline = time.time() + 30
    while not (tmp_path / "long.mcap.partial").exists() and time.time() < deadline:
        time.sleep(0.05)
    time.sleep(1.0)
    words = interrupted(p)
    assert words[:2] == ["interrupted", "stopped"], words
    ticks = int(words[2])
    assert ticks > 0
    data = nsbsim.read_log(log)
    assert data.truncated is None, "the log is finished"
    assert data.summary["completed"] is False
    assert data.summary["ticks"] == ticks
    assert "KeyboardInterrupt" in data.summary["stop_reason"]
    assert not os.path.exists(str(log) + ".partial")


def test_sigint_stops_stepping_at_a_tick_boundary(tmp_path):
    script = textwrap.dedent(
        """
        import signal, sys, nsbsim
        signal.signal(signal.SIGINT, signal.default_int_handler)
        world = nsbsim.World.load(sys.argv[1]).with_overrides({"simulation.duration": 100000.0})
        sim = nsbsim.Simulation(world, log=sys.argv[2])
        print("started", flush=True)
        try:
            sim.step(10**9)
        except KeyboardInterrupt:
            s = sim.close()
            print("interrupted", sim.k, s["ticks"], flush=True)
        """
    )
    log = tmp_path / "stepped.mcap"
    p = started(script, log)
    time.sleep(1.5)
    words = interrupted(p)
    assert words[0] == "interrupted", words
    assert int(words[1]) == int(words[2]) > 0
    data = nsbsim.read_log(log)
    assert data.truncated is None and data.summary["ticks"] == int(words[1])


def test_a_partial_log_of_a_killed_run_reads(tmp_path):
    """A run killed hard (SIGKILL) leaves NAME.partial; read_log reads what it has."""
    log = tmp_path / "killed.mcap"
    p = subprocess.Popen(
        [nsbsim_binary(), "run", str(WORLDS / "paper-obstacles.toml"), "-o", str(log), "--chunk-wall", "0.2"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    partial = tmp_path / "killed.mcap.partial"
    deadline = time.time() + 30
    while time.time() < deadline and (not partial.exists() or partial.stat().st_size < 200_000):
        time.sleep(0.05)
    p.kill()
    p.wait()
    data = nsbsim.read_log(partial)
    assert data.truncated is not None
    assert data.summary is None
    ticks = len(data.agents["t"])
    assert ticks > 0 and data.agents["q"].shape == (ticks, 5, 2)
