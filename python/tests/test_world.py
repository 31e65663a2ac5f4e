"""Worlds from files, text and dicts; overrides; located errors."""

import pytest

import nsbsim
from conftest import WORLDS

SMALL = """
name = "small"
[simulation]
dt = 0.01
duration = 1.0
[formation]
points = [[0.0, 0.0], [4.0, 0.0]]
velocity = [1.0, 0.0]
[[agents]]
start = [0.0, 0.0]
[[agents]]
start = [4.0, 0.0]
"""


def test_load_reads_a_shipped_world(world_a):
    assert world_a.name == "paper-formation"
    assert world_a.n_agents == 5
    assert world_a.dt == 0.005
    assert world_a.file.endswith("paper-formation.toml")


def test_from_toml_and_from_dict_give_the_same_world():
    a = nsbsim.World.from_toml(SMALL)
    b = nsbsim.World.from_dict(
        {
            "name": "small",
            "simulation": {"dt": 0.01, "duration": 1.0},
            "formation": {"points": [[0.0, 0.0], [4.0, 0.0]], "velocity": [1.0, 0.0]},
            "agents": [{"start": [0.0, 0.0]}, {"start": (4.0, 0.0)}],
        }
    )
    assert a.to_toml() == b.to_toml()
    assert b.file == "<dict>"


def test_overrides_go_through_the_dotted_keys_of_sweeps(world_a):
    w = world_a.with_overrides({"controller.c_s": 3.0, "controller.kind": "asymptotic", "simulation.duration": 2})
    assert w.controller == "asymptotic"
    assert w.duration == 2.0
    assert "c_s = 3.0" in w.to_toml()
    # The original is unchanged.
    assert world_a.controller == "nftsm"


def test_a_bad_value_in_a_file_is_located(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text(SMALL.replace("dt = 0.01", "dt = -0.01"))
    with pytest.raises(nsbsim.WorldError) as e:
        nsbsim.World.load(p)
    err = e.value
    assert err.file == str(p)
    assert (err.line, err.column) == (4, 6)
    assert err.key == "simulation.dt"
    assert "> 0" in err.message or "positive" in err.message, err.message
    assert str(p) + ":4:6: `simulation.dt`" in str(err)
    assert len(err.errors) >= 1 and err.errors[0]["key"] == "simulation.dt"


def test_a_misspelt_key_in_text_is_located():
    with pytest.raises(nsbsim.WorldError) as e:
        nsbsim.World.from_toml(SMALL.replace("duration", "duraton"), "typo.toml")
    assert e.value.file == "typo.toml"
    assert e.value.line == 5
    assert "duration" in str(e.value)


def test_a_bad_override_names_its_key(world_a):
    with pytest.raises(nsbsim.WorldError) as e:
        world_a.with_overrides({"simulation.seed": 1, "controller.c_sigma": -1.0})
    assert e.value.key == "controller.c_sigma"
    assert e.value.line is None
    assert "> 0" in e.value.message
    with pytest.raises(nsbsim.WorldError) as e:
        world_a.with_overrides({"controller.c_sigmaa": 1.0})
    assert "did you mean `c_sigma`" in str(e.value)


def test_an_unreadable_file_is_a_world_error_without_a_line(tmp_path):
    with pytest.raises(nsbsim.WorldError) as e:
        nsbsim.World.load(tmp_path / "missing.toml")
    assert e.value.line is None
    assert "cannot read" in str(e.value)


def test_a_value_python_cannot_express_in_toml_is_a_type_error():
    with pytest.raises(TypeError, match="simulation.dt"):
        nsbsim.World.from_dict({"simulation": {"dt": object()}})


def test_every_shipped_world_loads():
    for p in sorted(WORLDS.glob("*.toml")):
        assert nsbsim.World.load(p).n_agents >= 1, p
