"""nsbsim from Python: run, step and read formation-control simulations.

The Rust library does the work (the same code as the ``nsbsim`` command);
this package converts its results to Python objects and NumPy arrays.

>>> import nsbsim
>>> world = nsbsim.World.load("worlds/paper-formation.toml")
>>> result = nsbsim.run(world.with_overrides({"simulation.duration": 5.0}), log="out.mcap")
>>> result.summary["ticks"]
1000
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Union

import numpy as np

from . import _nsbsim
from ._nsbsim import LogError, SimulationError, WorldError, World

__all__ = [
    "World",
    "WorldError",
    "LogError",
    "SimulationError",
    "Simulation",
    "RunResult",
    "Log",
    "run",
    "read_log",
]

PathLike = Union[str, "os.PathLike[str]"]


@dataclass
class RunResult:
    """What ``run`` returns: the run's summary and the world's checks, as Python objects."""

    #: The ``/summary`` record (the same fields as ``nsbsim check --json`` reads).
    summary: Dict[str, Any]
    #: One dict per ``[checks]`` entry: name, comparison, limit, measured, unit, pass, ...
    checks: List[Dict[str, Any]]
    #: ``"completed"``, ``"stopped"`` or ``"non-finite"``.
    ending: str
    #: Why the run stopped early (None for a completed run).
    stop_reason: Optional[str]
    #: The log written.
    log: str
    #: The run was stopped by Ctrl-C (KeyboardInterrupt).
    interrupted: bool = False

    @property
    def passed(self) -> bool:
        """Whether every check passed."""
        return all(c["pass"] for c in self.checks)


def _run_result(d: Dict[str, Any]) -> RunResult:
    return RunResult(
        summary=json.loads(d["summary"]),
        checks=json.loads(d["checks"]),
        ending=d["ending"],
        stop_reason=d["stop_reason"],
        log=str(d["log"]),
        interrupted=d["interrupted"],
    )


def run(world: World, log: PathLike = "run.mcap", threads: Optional[int] = None) -> RunResult:
    """Runs ``world`` to its end into the MCAP log ``log`` and returns its summary and checks.

    Ctrl-C (KeyboardInterrupt) stops the run at a tick boundary and finishes
    the log (its summary says where it stopped); the KeyboardInterrupt is then
    raised again, with the ``RunResult`` as its ``result`` attribute.
    """
    result = _run_result(_nsbsim.run(world, os.fspath(log), threads))
    if result.interrupted:
        err = KeyboardInterrupt(f"run stopped, log finished: {result.log}")
        err.result = result  # type: ignore[attr-defined]
        raise err
    return result


class Simulation:
    """One world stepped tick by tick from Python.

    ``step(n)`` advances ``n`` ticks with the world's controller;
    ``step(forces=F)`` advances one tick with the control forces ``F``
    (shape ``(n_agents, 2)``, N) in its place: same physics, perception,
    records, log and checks. With ``log``, every tick goes into that MCAP
    file; ``close()`` (or leaving a ``with`` block) finishes it.

    ``t``, ``q`` and ``v`` are the state now (what the next tick reads);
    ``desired`` is ``P_i(t)`` now; ``clearance``, ``normal`` and ``force``
    are what the last tick perceived and applied.
    """

    def __init__(self, world: World, log: Optional[PathLike] = None):
        self._sim = _nsbsim.Simulation(world, None if log is None else os.fspath(log))
        self.summary: Optional[Dict[str, Any]] = None

    def step(self, n: int = 1, forces: Optional[np.ndarray] = None) -> "Simulation":
        if forces is not None:
            forces = np.ascontiguousarray(forces, dtype=np.float64)
        self._sim.step(n, forces)
        return self

    def close(self) -> Optional[Dict[str, Any]]:
        """Finishes the log; returns its summary (None without a log, or when closed already)."""
        text = self._sim.close()
        if text is not None:
            self.summary = json.loads(text)
        return self.summary

    def __enter__(self) -> "Simulation":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def __repr__(self) -> str:
        return repr(self._sim)

    t = property(lambda self: self._sim.t, doc="Time now, s (the next tick's k·dt).")
    k = property(lambda self: self._sim.k, doc="Ticks stepped so far.")
    dt = property(lambda self: self._sim.dt, doc="The tick, s.")
    finished = property(lambda self: self._sim.finished, doc="The world's duration has been simulated.")
    n_agents = property(lambda self: self._sim.n_agents)
    world = property(lambda self: self._sim.world)
    q = property(lambda self: self._sim.q, doc="Positions now, (n, 2) float64, m.")
    v = property(lambda self: self._sim.v, doc="Velocities now, (n, 2) float64, m/s.")
    desired = property(lambda self: self._sim.desired, doc="Desired points P_i(t) now, (n, 2), m.")
    clearance = property(
        lambda self: self._sim.clearance,
        doc="Clearance to the nearest obstacle at the last tick, (n,), m; NaN without one.",
    )
    normal = property(
        lambda self: self._sim.normal,
        doc="Unit vectors from the nearest obstacle towards each agent at the last tick, (n, 2); NaN without one.",
    )
    force = property(lambda self: self._sim.force, doc="Control forces τ of the last tick, (n, 2), N.")


@dataclass
class Log:
    """A run's log read back: ``agents``, ``metrics`` and ``controller`` are
    dicts of NumPy arrays.

    ``agents[f]`` has shape ``(ticks, agents)`` or ``(ticks, agents, width)``
    (``q``, ``v``, ``force``: width 2), with ``agents["t"]`` of shape
    ``(ticks,)``; missing values (no obstacle, no noise) are NaN and
    ``obstacle`` is -1. ``metrics[f]`` has shape ``(ticks,)``.

    ``controller`` holds the law's own values (``/controller``) by name:
    ``controller["sigma.x"]`` of shape ``(ticks, agents)``, ``controller["t"]``
    ``(ticks,)``; only ``t`` for a law that logs none. A group of values
    (``sigma.x``, ``sigma.y``) is also in ``agents`` under the group's name,
    stacked in the law's order (``agents["sigma"]``: width 2; the NSB law's
    ``theta``: mass, damping, bias_x, bias_y, width 4), when its ticks are
    ``agents``' ticks.
    """

    agents: Dict[str, np.ndarray]
    metrics: Dict[str, np.ndarray]
    controller: Dict[str, np.ndarray]
    #: The law that logged ``controller`` (None without ``/controller``).
    controller_law: Optional[str]
    events: List[Dict[str, Any]]
    #: The ``/summary`` record; None in a log cut off before its end.
    summary: Optional[Dict[str, Any]]
    #: The world as it ran (``resolved.toml``).
    world_toml: Optional[str]
    #: The world file as written (``world.toml``).
    world_text: Optional[str]
    metadata: Dict[str, str]
    #: Set when the file ends early (a ``.partial`` of a killed run): what was cut.
    truncated: Optional[str]
    path: str = ""
    _world: Optional[World] = field(default=None, repr=False)

    @property
    def world(self) -> World:
        """The world as it ran, validated."""
        if self._world is None:
            text = self.world_toml if self.world_toml is not None else self.world_text
            if text is None:
                raise LogError(f"{self.path} holds no world")
            self._world = World.from_toml(text, f"{self.path} (embedded world)")
        return self._world

    def to_pandas(self) -> Dict[str, Any]:
        """``{"agents": DataFrame, "metrics": DataFrame, "events": DataFrame}``
        (``agents`` long: one row per tick and agent, vectors split into ``_x``/``_y``
        or ``_0``…). Needs pandas."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("Log.to_pandas needs pandas: pip install 'nsbsim[pandas]'") from e
        ticks = len(self.agents["t"])
        n = self.agents["q"].shape[1] if ticks else 0
        cols: Dict[str, np.ndarray] = {
            "t": np.repeat(self.agents["t"], n),
            "agent": np.tile(np.arange(n), ticks),
        }
        for name, a in self.agents.items():
            if name == "t":
                continue
            if a.ndim == 2:
                cols[name] = a.reshape(-1)
            else:
                width = a.shape[2]
                suffixes = ["_x", "_y"] if width == 2 else [f"_{i}" for i in range(width)]
                for i, s in enumerate(suffixes):
                    cols[name + s] = a[:, :, i].reshape(-1)
        return {
            "agents": pd.DataFrame(cols),
            "metrics": pd.DataFrame(self.metrics),
            "events": pd.DataFrame(self.events, columns=["t", "level", "kind", "message"]),
        }


def read_log(path: PathLike) -> Log:
    """Reads a log written by ``nsbsim run``, ``nsbsim.run`` or a logged
    ``Simulation``; a ``.partial`` of a killed run reads up to its last
    finished chunk (``truncated`` says so)."""
    d = _nsbsim.read_log(os.fspath(path))
    agents, controller = d["agents"], d["controller"]
    if np.array_equal(controller["t"], agents["t"]):
        groups: Dict[str, List[str]] = {}
        for name in controller:
            if "." in name:
                groups.setdefault(name.split(".")[0], []).append(name)
        for group, names in groups.items():
            if group not in agents:
                agents[group] = np.stack([controller[n] for n in names], axis=-1)
    return Log(
        agents=agents,
        metrics=d["metrics"],
        controller=controller,
        controller_law=d["controller_law"],
        events=d["events"],
        summary=None if d["summary"] is None else json.loads(d["summary"]),
        world_toml=d["world"],
        world_text=d["world_text"],
        metadata=d["metadata"],
        truncated=d["truncated"],
        path=str(d["path"]),
    )
