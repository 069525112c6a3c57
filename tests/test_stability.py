"""The stable-step estimate (bulletrov.stability): textbook limits of the step maps, and Minerva's
estimate against runs of both engines just below and just above it."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from bulletrov.config import load_scenario
from bulletrov.engines import create_engine
from bulletrov.stability import largest_stable_step, stable_step
from bulletrov.state import make_state
from bulletrov.config import build_vehicle_model
from bulletrov.world.seabed import Seabed


def one_dof(stiffness: float, damping: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """x'' = -stiffness x - damping x' in every degree of freedom."""
    return [(-stiffness * np.eye(6), -damping * np.eye(6))]


@pytest.mark.parametrize("integrator, tau, limit", [
    ("euler", 0.5, 1.0),  # explicit Euler on a decay of time constant tau: dt < 2 tau
    ("rk4", 0.5, 0.5 * 2.785293563),  # RK4's stability interval on the real axis
])
def test_a_pure_decay_has_the_textbook_limit(integrator, tau, limit):
    assert largest_stable_step(one_dof(0.0, 1.0 / tau), integrator).dt == pytest.approx(limit, rel=2e-3)


def test_an_undamped_oscillator_has_the_symplectic_euler_limit():
    omega = 3.0  # semi-implicit Euler on x'' = -omega^2 x: |trace| < 2 until dt = 2 / omega
    assert largest_stable_step(one_dof(omega ** 2, 0.0), "euler").dt == pytest.approx(2.0 / omega, rel=2e-3)


def test_damping_lowers_the_oscillator_limit():
    """Semi-implicit Euler on x'' + c x' + k x = 0 is stable while 4 - 2 c dt - k dt^2 > 0."""
    k, c = 7.76, 0.22  # about Minerva's roll at rest
    root = (-2 * c + np.sqrt(4 * c * c + 16 * k)) / (2 * k)
    assert largest_stable_step(one_dof(k, c), "euler").dt == pytest.approx(root, rel=2e-3)


def minerva_limit(integrator: str) -> float:
    sc = load_scenario("demo")
    m = build_vehicle_model(sc.vehicle, sc.config.environment)
    return stable_step(m.hydro, m.thrusters, m.water_density, 0.0, integrator).dt


def stays_bounded(engine: str, integrator: str, dt: float, rpm: list[float], duration: float = 600.0) -> bool:
    """Whether the engine alone (no load-time check) keeps speeds and rates below 50 at this step."""
    sc = load_scenario("demo")
    model = build_vehicle_model(sc.vehicle, sc.config.environment)
    eng = create_engine(engine, model=model, current_ned=np.zeros(3), dt=dt, integrator=integrator,
                        world=sc.world, seabed=Seabed.from_config(sc.world.seabed))
    try:
        eng.reset(make_state(np.array([0.0, 0.0, 50.0]), np.zeros(3), np.zeros(6)))
        for _ in range(int(duration / dt)):
            x = eng.step(np.array(rpm, dtype=float), np.zeros(6))[0:13]
            if not np.isfinite(x).all() or np.abs(x[7:13]).max() > 50.0:
                return False
        return True
    finally:
        eng.close()


#: full thrust on the vertical pair (heave, roll) and the horizontal pair (surge, yaw), each sign
PATTERNS = [[0, a, b, c, d] for a, b, c, d in itertools.product((1500, -1500), repeat=4)][::3]


@pytest.mark.parametrize("engine, integrator", [("reference", "euler"), ("bullet", "euler"), ("reference", "rk4")])
def test_minervas_estimate_separates_stable_from_diverging_runs(engine, integrator):
    """Below the estimate every full-thrust pattern stays bounded for 10 minutes; 15 % above it, the
    pattern that excites the limiting mode diverges."""
    limit = minerva_limit(integrator)
    assert 0.3 < limit < 1.5
    below, above = 0.95 * limit, 1.15 * limit
    assert all(stays_bounded(engine, integrator, below, rpm) for rpm in PATTERNS)
    assert not all(stays_bounded(engine, integrator, above, rpm) for rpm in PATTERNS)
