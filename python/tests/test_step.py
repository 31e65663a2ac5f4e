"""Simulation: stepping, its arrays, and a stepped simulation's log."""

import numpy as np
import pytest

import nsbsim
from conftest import WORLDS


def test_step_advances_time_and_the_state(world_a):
    sim = nsbsim.Simulation(world_a)
    assert sim.t == 0.0 and sim.k == 0
    q0 = sim.q
    assert q0.shape == (5, 2) and q0.dtype == np.float64
    np.testing.assert_array_equal(q0[0], [-16.0, 24.0])
    np.testing.assert_array_equal(sim.force, np.zeros((5, 2)))
    sim.step()
    sim.step(n=99)
    assert sim.k == 100
    assert sim.t == pytest.approx(0.5, abs=1e-12)
    assert not np.array_equal(sim.q, q0)
    assert np.all(np.abs(sim.force) <= 20.0)
    assert np.any(sim.force != 0.0)
    # P_i(t) = p_i + V t
    np.testing.assert_allclose(sim.desired[2], [42.0 + 2.0 * sim.t, 0.0], atol=1e-12)
    assert np.all(np.isnan(sim.clearance)) and sim.clearance.shape == (5,)
    assert sim.normal.shape == (5, 2)


def test_stepping_is_the_run_the_cli_logs(world_a, tmp_path):
    w = world_a.with_overrides({"simulation.duration": 1.0})
    log = tmp_path / "r.mcap"
    nsbsim.run(w, log=log)
    logged = nsbsim.read_log(log).agents
    sim = nsbsim.Simulation(w)
    # The log may keep every tick or fewer: line them up by tick index. It
    # keeps per-agent values in float32 (docs/log-format.md): compare to that.
    ks = np.rint(logged["t"] / sim.dt).astype(int)
    assert len(ks) >= 2
    for j, k in enumerate(ks):
        sim.step(int(k) - sim.k) if k > sim.k else None
        np.testing.assert_allclose(sim.q, logged["q"][j], rtol=1e-7, atol=1e-7, err_msg=f"tick {k}")
        sim.step()
        np.testing.assert_allclose(sim.force, logged["force"][j], rtol=1e-7, atol=1e-7, err_msg=f"tick {k}")
        assert np.array_equal(sim.force.astype(np.float32), logged["force"][j].astype(np.float32))


def test_perception_is_the_last_ticks(tmp_path):
    w = nsbsim.World.load(WORLDS / "paper-obstacles.toml").with_overrides({"simulation.duration": 0.1})
    sim = nsbsim.Simulation(w)
    assert np.all(np.isnan(sim.clearance)), "nothing perceived before the first tick"
    sim.step(5)
    c, r = sim.clearance, sim.normal
    assert np.all(np.isfinite(c)) and np.all(c > 0)
    np.testing.assert_allclose(np.linalg.norm(r, axis=1), 1.0, atol=1e-12)


def test_a_logged_simulation_writes_the_runs_log(world_a, tmp_path):
    w = world_a.with_overrides({"simulation.duration": 0.5})
    nsbsim.run(w, log=tmp_path / "run.mcap")
    with nsbsim.Simulation(w, log=tmp_path / "sim.mcap") as sim:
        while not sim.finished:
            sim.step(min(7, 100 - sim.k))
    assert sim.summary["completed"] is True and sim.summary["ticks"] == 100
    a, b = nsbsim.read_log(tmp_path / "run.mcap"), nsbsim.read_log(tmp_path / "sim.mcap")
    assert a.summary == b.summary
    for f in ("q", "v", "force", "theta", "sigma"):
        np.testing.assert_array_equal(a.agents[f], b.agents[f], err_msg=f)
    assert [e["message"] for e in a.events] == [e["message"] for e in b.events]


def test_a_log_closed_early_says_it_stopped(world_a, tmp_path):
    sim = nsbsim.Simulation(world_a, log=tmp_path / "s.mcap")
    sim.step(10)
    summary = sim.close()
    assert summary["completed"] is False and summary["ticks"] == 10
    assert "closed before the end" in summary["stop_reason"]
    assert sim.close() == summary, "closing twice is harmless"
    data = nsbsim.read_log(tmp_path / "s.mcap")
    assert data.truncated is None and data.summary == summary


def test_forces_of_the_wrong_shape_are_refused(world_a):
    sim = nsbsim.Simulation(world_a)
    with pytest.raises(ValueError, match=r"shape \(5, 2\)"):
        sim.step(forces=np.zeros((4, 2)))
    with pytest.raises(ValueError, match="not finite"):
        sim.step(forces=np.full((5, 2), np.nan))
    assert sim.k == 0, "a refused step does not tick"
