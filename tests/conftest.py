"""Shared helpers for the test suite."""

from __future__ import annotations

import copy
import signal
from typing import Any

import numpy as np
import pytest

import xml.etree.ElementTree as ET
from pathlib import Path

from bulletrov.config import load_scenario_dict
from bulletrov.frames import quat_from_euler, quat_to_rotation
from bulletrov.thrusters import ThrusterParams, advance_velocities, saturate_rpm, thrust_from_rps

pytest_plugins = ["rosmaster"]  # the ros_env fixture: a real rosmaster for the ROS tests

# A suite started in the background (`cmd &` in a script, nohup, some CI runners) inherits SIGINT
# ignored, and an ignored signal stays ignored across exec: the tests' Ctrl-C to a run they started
# would be lost. With a handler here (in every xdist worker) the runs start with SIGINT at its default.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
from bulletrov.simulation import RunResult, Simulation


def run_scenario(sc: Any, engine: str | None = None) -> RunResult:
    """Build, run and close a simulation of ``sc`` (the result kept in memory)."""
    with Simulation(sc, engine=engine) as sim:
        return sim.run()


def scenario(**sections: Any):  # type: ignore[no-untyped-def]
    """A scenario from keyword sections (``inputs={...}``, ``simulation={...}``), vehicle Minerva by default."""
    return load_scenario_dict(copy.deepcopy(sections))


def thrust_from_rpm(rpm: np.ndarray, nu_r: np.ndarray, tp: ThrusterParams, water_density: float) -> np.ndarray:
    """Thrust [N] per thruster for commanded RPM (saturated) at water-relative body velocity nu_r."""
    n_rps = saturate_rpm(rpm, tp.max_rpm) / 60.0
    return thrust_from_rps(n_rps, advance_velocities(tp.advance, tp.axis, nu_r), tp, water_density)


def read_inertial(path: str | Path) -> tuple[np.ndarray, float, np.ndarray]:
    """(origin xyz, mass, inertia matrix in the link axes) of a URDF's root link <inertial> (FLU)."""
    inertial = ET.parse(path).getroot().find("link").find("inertial")  # type: ignore[union-attr]
    assert inertial is not None, f"{path}: the root link has no <inertial>"
    origin = inertial.find("origin")
    xyz = np.array([float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()])
    mass = float(inertial.find("mass").get("value"))  # type: ignore[union-attr]
    i = inertial.find("inertia")
    assert i is not None
    g = lambda k: float(i.get(k, "0"))  # noqa: E731
    inertia = np.array([[g("ixx"), g("ixy"), g("ixz")], [g("ixy"), g("iyy"), g("iyz")], [g("ixz"), g("iyz"), g("izz")]])
    rpy = [float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()]
    r = quat_to_rotation(quat_from_euler(rpy[0], rpy[1], rpy[2]))
    return xyz, mass, r @ inertia @ r.T


def run(engine: str, **sections: Any) -> RunResult:
    """Run a scenario built from sections on one engine; fail the test on a run error."""
    r = run_scenario(scenario(**sections), engine=engine)
    assert r.error is None, r.error
    return r


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)

from hypothesis import settings  # noqa: E402

# The first call of a kernel compiles it (or loads it from the cache): no per-example deadline.
settings.register_profile("bulletrov", deadline=None, max_examples=100)
settings.load_profile("bulletrov")


#: the kernel families the suite needs, each compiled (or loaded from the cache) by one process of
#: :func:`pytest_configure`, both at once: the Bullet engine's step with the EKF's kernels; the reference
#: engine's with the batched engine's (a gym vector environment)
_WARM_UPS = (
    "from bulletrov.config import load_scenario\n"
    "from bulletrov.simulation import Simulation\n"
    "with Simulation(load_scenario('lawnmower_ekf', ['simulation.duration=0.05']), keep=False) as s:\n"
    "    s.run()\n",
    "from bulletrov.config import load_scenario\n"
    "from bulletrov.simulation import Simulation\n"
    "with Simulation(load_scenario('dp_current', ['simulation.duration=0.05']), engine='reference', keep=False) as s:\n"
    "    s.run()\n"
    "try:\n"
    "    import gymnasium as gym, bulletrov.gym\n"
    "except ImportError:\n"
    "    raise SystemExit(0)\n"
    "e = gym.make_vec('bulletrov/StationKeeping-v0', num_envs=2, vectorization_mode='vector_entry_point')\n"
    "e.reset(seed=0)\n"
    "e.step(e.action_space.sample())\n"
    "e.close()\n",
)


def pytest_configure(config: pytest.Config) -> None:
    """In the main process, before xdist starts its workers: the kernels compiled into the cache the
    workers read, by two processes at once. Otherwise every worker compiles the same kernels at its
    start (a fresh clone: about 100 s of processor time each, done twice)."""
    import os
    import subprocess
    import sys

    if hasattr(config, "workerinput") or config.option.collectonly:
        return
    procs = [subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                              text=True, env=dict(os.environ, PYTHONWARNINGS="ignore")) for code in _WARM_UPS]
    for proc in procs:
        _, err = proc.communicate()
        if proc.returncode != 0:  # (the tests then compile what they need themselves, and say what fails)
            print(f"conftest: warming the kernel cache failed: {err.strip().splitlines()[-1:]}", file=sys.stderr)


@pytest.fixture(scope="session", autouse=True)
def compiled_kernels() -> None:
    """Compile (or load) the core kernels once, in this process, before any test: a subprocess test
    then never meets the first-run compile notice on stderr, whichever tests are selected."""
    run("bullet", simulation={"duration": 0.02})
    run("reference", simulation={"duration": 0.02})


#: what a run prints on stderr when numba compiles a kernel the cache does not hold yet: whether it appears
#: depends on what ran before (a fresh machine, the order of the tests), not on the behaviour tested
COMPILING = "bulletrov: compiling numerical kernels"


def stderr_lines(text: str) -> list[str]:
    """The non-empty lines of a command's stderr, without the compile announcement (see COMPILING)."""
    return [ln for ln in text.strip().splitlines() if ln.strip() and not ln.startswith(COMPILING)]
