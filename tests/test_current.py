"""Current varying with depth and time: the pure models, configuration errors, the vehicle drifting."""

import math

import numpy as np
import pytest

from bulletrov.cli import main
from bulletrov.config import load_scenario_dict
from bulletrov.current import GaussMarkov, profile_current
from bulletrov.simulation import Simulation
from conftest import stderr_lines

PROFILE = [[0.0, 0.3, 0.0], [10.0, 0.2, 0.1], [40.0, 0.0, 0.0]]


def test_profile_is_linear_between_rows_and_constant_beyond():
    p = np.array(PROFILE)
    assert np.allclose(profile_current(p, 25.0), [0.1, 0.05, 0.0])
    assert np.allclose(profile_current(p, -3.0), [0.3, 0.0, 0.0]) and np.allclose(profile_current(p, 90.0), 0.0)


def test_gauss_markov_has_its_stationary_std_and_correlation_time():
    gm = GaussMarkov(0.02, 60.0, 2, np.random.default_rng(5))
    xs = np.array([gm.step(1.0).copy() for _ in range(200_000)])
    assert np.allclose(xs.std(axis=0), 0.02, rtol=0.03)
    lag = 60  # one time constant: correlation 1/e
    r = np.mean(xs[lag:, 0] * xs[:-lag, 0]) / np.var(xs[:, 0])
    assert abs(r - math.exp(-1.0)) < 0.03


@pytest.mark.parametrize("engine", ["bullet", "reference"])
def test_a_drifting_vehicle_takes_the_current_at_its_depth(engine):
    """Minerva, 5 N positive, rises from 30 m through the profile: after the added-mass lag its velocity
    over ground is the current at its depth (to 1 cm/s, the lag of the accelerating current)."""
    sc = load_scenario_dict({"initial": {"position_ned": [0, 0, 30]}, "simulation": {"duration": 400},
                             "output": {"rate": 10}, "environment": {"current": {"profile": PROFILE}}})
    with Simulation(sc, engine=engine) as sim:
        r = sim.run()
    for t in (200.0, 390.0):
        i = int(np.argmin(np.abs(r.times - t)))
        v_ground = (r.data[i + 5, 0:2] - r.data[i - 5, 0:2]) / (r.times[i + 5] - r.times[i - 5])
        assert np.allclose(v_ground, profile_current(np.array(PROFILE), r.data[i, 2])[:2], atol=0.01)


def test_varying_current_is_seeded_and_written(tmp_path):
    base = {"simulation": {"duration": 60, "seed": 4}, "output": {"rate": 10},
            "environment": {"current_ned": [0.1, 0.0, 0.0], "current": {"variation": {"std": 0.03,
                                                                                       "time_constant": 30}}}}
    runs = []
    for _ in range(2):
        with Simulation(load_scenario_dict(base)) as sim:
            runs.append(np.array(sim.run().current))
    assert np.array_equal(runs[0], runs[1])  # the same seed, the same current
    assert len(runs[0]) == 600 and np.all(np.abs(runs[0][:, 1] - 0.1) < 0.2) and np.ptp(runs[0][:, 1]) > 0
    import yaml
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(base))
    assert main(["run", str(tmp_path / "s.yaml"), "--out", str(tmp_path / "o"), "--no-progress", "--no-plots"]) == 0
    c = np.loadtxt(tmp_path / "o" / "current.csv", delimiter=",", skiprows=1)
    assert np.allclose(c, runs[0])


@pytest.mark.parametrize("env, key", [
    ({"current": {"profile": [[10, 0, 0], [5, 0, 0]]}}, "environment.current.profile"),
    ({"current_ned": [0.1, 0, 0], "current": {"profile": PROFILE}}, "environment.current_ned"),
    ({"current": {"variation": {"std": 0.1, "time_constant": 0}}}, "environment.current.variation.time_constant"),
    ({"current": {"update_period": -1}}, "environment.current.update_period"),
])
def test_bad_current_gives_one_line(tmp_path, capsys, env, key):
    import yaml
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({"environment": env}))
    assert main(["run", str(tmp_path / "s.yaml"), "--out", str(tmp_path / "o")]) == 2
    err = stderr_lines(capsys.readouterr().err)
    assert len(err) == 1 and f": {key}: " in err[0], err
