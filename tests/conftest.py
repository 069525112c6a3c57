"""Shared helpers for the test suite."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pytest

from bulletrov.config import load_scenario_dict

pytest_plugins = ["rosmaster"]  # the ros_env fixture: a real rosmaster for the ROS tests
from bulletrov.simulation import RunResult, Simulation


def run_scenario(sc: Any, engine: str | None = None) -> RunResult:
    """Build, run and close a simulation of ``sc`` (the result kept in memory)."""
    with Simulation(sc, engine=engine) as sim:
        return sim.run()


def scenario(**sections: Any):  # type: ignore[no-untyped-def]
    """A scenario from keyword sections (``inputs={...}``, ``simulation={...}``), vehicle Minerva by default."""
    return load_scenario_dict(copy.deepcopy(sections))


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
