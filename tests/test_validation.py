"""Validation against the thesis' published results (Table 5.3, section 5.1.1) on both engines,
and the physics that the numbers follow from."""

import math

import numpy as np
import pytest

from conftest import run

ENGINES = ["bullet", "reference"]
TABLE_5_3 = {50: 0.37, 100: 0.54, 150: 0.67, 200: 0.78, 250: 0.88, 300: 0.97}


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("force,speed", sorted(TABLE_5_3.items()))
def test_table_5_3_steady_surge_speed(engine, force, speed):
    r = run(engine, simulation={"duration": 60}, inputs={"wrench_body": [force, 0, 0, 0, 0, 0]})
    u = r.column("u")
    assert abs(u[-1] - speed) <= 0.02 * speed
    # steady: the last 10 s do not change any more
    assert np.ptp(u[-1000:]) < 1e-4
    # and it is the root of X = D_L u + D_q u^2 (Minerva: 29 u + 292 u^2)
    assert math.isclose(u[-1], (-29 + math.sqrt(29**2 + 4 * 292 * force)) / (2 * 292), rel_tol=1e-4)


@pytest.mark.parametrize("engine", ENGINES)
def test_rise_from_rest_settles_at_thesis_heave_speed(engine):
    r = run(engine, simulation={"duration": 40})
    w = r.column("w")
    assert abs(w[-1] - (-0.019)) <= 0.001
    assert np.ptp(w[-500:]) < 1e-5
    # the vehicle starts at rest: no spurious initial velocity (the MORSE bug)
    assert np.all(r.data[0, 7:13] == 0.0)
    assert abs(w[1]) < 1e-3  # the first step moves by (5 N / (m + A33)) dt only
    assert math.isclose(w[1], -5.0 / (460 + 326) * 0.01, rel_tol=0.05)


@pytest.mark.parametrize("engine", ENGINES)
def test_mass_change_flips_rise_and_sink(engine):
    """Section 5.1.3: 1% more mass (buoyancy unchanged) makes Minerva sink, 1% less makes it rise faster."""
    ws = {}
    for scale in (0.99, 1.0, 1.01):
        r = run(engine, vehicle={"base": "minerva", "mass": 460 * scale}, simulation={"duration": 30})
        ws[scale] = r.column("w")[-1]
    assert ws[1.01] > 0 > ws[1.0] > ws[0.99]
