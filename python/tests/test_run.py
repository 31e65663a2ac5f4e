"""run(): summary and checks as Python objects, its log read back, the CLI's log read the same."""

import json

import numpy as np
import pytest

import nsbsim
from conftest import WORLDS


def short(world, seconds):
    return world.with_overrides({"simulation.duration": seconds})


def test_run_returns_the_summary_and_the_checks(world_a, tmp_path):
    log = tmp_path / "a.mcap"
    r = nsbsim.run(short(world_a, 2.0), log=log)
    assert r.ending == "completed" and r.stop_reason is None
    assert r.summary["ticks"] == 400 and r.summary["completed"] is True
    assert len(r.summary["agents"]) == 5
    names = {c["name"] for c in r.checks}
    assert "max_force" in names
    by_name = {c["name"]: c for c in r.checks}
    assert by_name["max_force"]["pass"] is True
    assert by_name["max_force"]["measured"] <= 20.0
    assert r.log == str(log) and log.exists()


def test_read_log_gives_arrays_shaped_ticks_by_agents(world_a, tmp_path):
    log = tmp_path / "a.mcap"
    r = nsbsim.run(short(world_a, 1.0), log=log)
    data = nsbsim.read_log(log)
    a, m = data.agents, data.metrics
    ticks = len(a["t"])
    assert ticks >= 1
    assert a["q"].shape == (ticks, 5, 2) and a["q"].dtype == np.float64
    assert a["theta"].shape == (ticks, 5, 4)
    assert a["position_error"].shape == (ticks, 5)
    assert a["avoiding"].dtype == np.bool_
    assert np.all(np.isnan(a["clearance"])), "world A has no obstacles"
    assert np.all(a["obstacle"] == -1)
    assert m["max_position_error"].shape == (len(m["t"]),)
    # The logged error is the logged distance to the desired point (the
    # log keeps per-agent values in float32: docs/log-format.md).
    err = np.linalg.norm(a["q"] - a["desired"], axis=2)
    np.testing.assert_allclose(err, a["position_error"], rtol=1e-6, atol=1e-5)
    assert data.summary == r.summary
    assert data.truncated is None
    assert data.world.name == "paper-formation"
    assert data.world.duration == 1.0
    assert data.events[-1]["kind"] == "run"
    assert "completed" in data.events[-1]["message"]


def test_read_log_reads_the_clis_log_and_agrees_with_its_check(cli, tmp_path):
    log = tmp_path / "b.mcap"
    cli("run", WORLDS / "paper-obstacles.toml", "--duration", "3", "-o", log)
    data = nsbsim.read_log(log)
    s = data.summary
    assert s["ticks"] == 600 and s["world"] == "paper-obstacles"
    # The min clearance the summary reports is the least logged clearance.
    logged = np.nanmin(data.agents["clearance"], axis=0)
    for i, agent in enumerate(s["agents"]):
        assert agent["min_clearance"]["value"] <= logged[i] * (1 + 1e-6)  # float32 in the log
    out = cli("check", "--json", log, check=False)
    cli_checks = json.loads(out.stdout)
    results = cli_checks["checks"] if isinstance(cli_checks, dict) else cli_checks
    again = nsbsim.run(data.world, log=tmp_path / "again.mcap")
    assert again.checks == results
    assert again.summary == s


def test_to_pandas_is_one_row_per_tick_and_agent(world_a, tmp_path):
    pd = pytest.importorskip("pandas")
    log = tmp_path / "p.mcap"
    nsbsim.run(short(world_a, 0.5), log=log)
    frames = nsbsim.read_log(log).to_pandas()
    agents = frames["agents"]
    assert isinstance(agents, pd.DataFrame)
    assert {"t", "agent", "q_x", "q_y", "theta_3", "clearance"} <= set(agents.columns)
    assert len(agents) == 5 * len(frames["metrics"])


def test_a_log_that_is_not_mcap_is_a_log_error(tmp_path):
    p = tmp_path / "not.mcap"
    p.write_text("hello")
    with pytest.raises(nsbsim.LogError, match="not an MCAP file"):
        nsbsim.read_log(p)


def test_the_laws_own_values_are_read_by_name(world_a, tmp_path):
    log = tmp_path / "c.mcap"
    nsbsim.run(short(world_a, 0.5), log=log)
    data = nsbsim.read_log(log)
    c = data.controller
    assert data.controller_law == "nftsm"
    ticks = len(c["t"])
    np.testing.assert_array_equal(c["t"], data.agents["t"])
    assert c["sigma.x"].shape == (ticks, 5) and c["theta.mass"].dtype == np.float64
    # Step 1 of the law: q̃ = q − q_r (no noise in world A; float32 in the log).
    q = data.agents["q"]
    np.testing.assert_allclose(c["q_tilde.x"], q[:, :, 0] - c["q_r.x"], atol=1e-4)
    np.testing.assert_allclose(c["q_tilde.y"], q[:, :, 1] - c["q_r.y"], atol=1e-4)
    # The groups under /agents' old names, in the law's order.
    assert data.agents["theta"].shape == (ticks, 5, 4)
    np.testing.assert_array_equal(data.agents["theta"][:, :, 3], c["theta.bias_y"])
    # The summary's final values are the last tick's, by the summary's names.
    s = data.summary
    j = s["controller_values"].index("sigma.y")
    for i, agent in enumerate(s["agents"]):
        np.testing.assert_allclose(agent["final_values"][j], c["sigma.y"][-1, i], rtol=1e-6, atol=1e-7)
