"""Navigation sensors: NED/FRD outputs, DVL/altimeter against the seabed, IMU, noise and faults."""

import math

import numpy as np
import pytest

from bulletrov.sensors.base import Output, Sensor
from bulletrov.simulation import Simulation
from conftest import scenario


def sensor_rows(sim, name):
    s = next(s for s in sim.sensors if s.name == name)
    return s.header(), sim.result().sensor_rows[name]


def col(header, rows, name):
    return rows[:, header.index(name)]


@pytest.mark.parametrize("engine", ["bullet", "reference"])
def test_pose_and_velocity_sensors_report_ned_frd(engine):
    """Heading east, pitched 5 deg up, moving and turning: the same NED/FRD values on both engines."""
    s = scenario(initial={"position_ned": [10, -3, 7], "euler_deg": [2, 5, 90],
                          "velocity_body": [0.5, 0.1, 0.05, 0.01, 0.02, 0.1]},
                 simulation={"duration": 1}, sensors=[{"type": "pose", "rate": 100}, {"type": "velocity", "rate": 100}])
    with Simulation(s, engine=engine) as sim:
        r = sim.run()
        h, rows = sensor_rows(sim, "pose")
        assert np.allclose(rows[0, 1:4], [10, -3, 7], atol=1e-9)
        assert np.allclose(rows[0, [h.index(f"euler_{i}") for i in (1, 2, 3)]], np.radians([2, 5, 90]), atol=1e-9)
        hv, rv = sensor_rows(sim, "velocity")
        assert np.allclose(rv[0, 1:7], [0.5, 0.1, 0.05, 0.01, 0.02, 0.1], atol=1e-9)
        # the sensor stream agrees with the logged state at every sample
        assert np.allclose(rows[:, 1:4], r.data[:, 0:3], atol=1e-9)
        if engine == "bullet":  # Bullet itself is ENU: east is +x, up is +z
            assert np.allclose(sim.engine.state_enu()[0:3], r.data[-1, [1, 0, 2]] * [1, 1, -1], atol=1e-9)


def test_dvl_altitude_on_flat_seabed_and_out_of_range_beams():
    s = scenario(world="flat_seabed", initial={"position_ned": [0, 0, 12]}, simulation={"duration": 4, "seed": 5},
                 vehicle={"base": "minerva", "buoyancy": 460 * 9.81},
                 sensors=[{"type": "dvl", "rate": 10, "noise": {"altitude": {"std": 0.02}}},
                          {"type": "dvl", "name": "short", "rate": 10, "max_range": 5.0},
                          {"type": "altimeter", "rate": 10}])
    with Simulation(s, engine="bullet") as sim:
        sim.run()
        h, rows = sensor_rows(sim, "dvl")
        mount_z = 0.38  # Minerva's DVL mount, below the CO
        true_alt = 20.0 - (12.0 + mount_z)
        assert np.allclose(col(h, rows, "true_altitude"), true_alt, atol=1e-6)
        err = col(h, rows, "altitude") - true_alt
        assert np.all(np.abs(err) < 4 * 0.02) and np.std(err) > 0.005  # noisy, within the configured noise
        assert np.all(col(h, rows, "valid") == 1) and np.all(rows[:, h.index("beam_valid_1")] == 1)
        beam = true_alt / math.cos(math.radians(30))
        assert np.allclose(col(h, rows, "true_range_1"), beam, atol=1e-6)
        hs, rs = sensor_rows(sim, "short")  # 7.6 m altitude, 8.8 m beams: beyond 5 m max range
        assert np.all(col(hs, rs, "valid") == 0)
        assert all(np.all(rs[:, hs.index(f"beam_valid_{i}")] == 0) for i in range(1, 5))
        assert np.all(np.isnan(col(hs, rs, "altitude")))
        ha, ra = sensor_rows(sim, "altimeter")
        assert np.allclose(col(ha, ra, "true_altitude"), 20.0 - 12.38, atol=1e-6)


def test_dvl_on_reference_engine_uses_the_seabed_function():
    s = scenario(world="flat_seabed", initial={"position_ned": [0, 0, 12]}, simulation={"duration": 1},
                 vehicle={"base": "minerva", "buoyancy": 460 * 9.81}, sensors=[{"type": "dvl", "rate": 10}])
    with Simulation(s, engine="reference") as sim:
        sim.run()
        h, rows = sensor_rows(sim, "dvl")
        assert np.allclose(col(h, rows, "true_altitude"), 20.0 - 12.38, atol=1e-6)


def test_dvl_velocity_over_ground():
    s = scenario(world="flat_seabed", initial={"position_ned": [0, 0, 12], "velocity_body": [0.5, 0, 0, 0, 0, 0]},
                 inputs={"wrench_body": [29 * 0.5 + 292 * 0.25, 0, 0, 0, 0, 0]},
                 vehicle={"base": "minerva", "buoyancy": 460 * 9.81, "cob": [0, 0, -0.12]},
                 simulation={"duration": 2}, sensors=[{"type": "dvl", "rate": 10}])
    with Simulation(s, engine="bullet") as sim:
        sim.run()
        h, rows = sensor_rows(sim, "dvl")
        assert np.allclose(col(h, rows, "true_velocity_1"), 0.5, atol=1e-3)
        assert np.all(np.abs(col(h, rows, "velocity_1") - 0.5) < 0.02)


@pytest.mark.parametrize("engine", ["bullet", "reference"])
def test_imu_at_rest_measures_gravity_reaction(engine):
    s = scenario(vehicle={"base": "minerva", "buoyancy": 460 * 9.81, "cob": [0, 0, -0.12]},
                 simulation={"duration": 10, "seed": 2},
                 sensors=[{"type": "imu", "rate": 100}])
    with Simulation(s, engine=engine) as sim:
        sim.run()
        h, rows = sensor_rows(sim, "imu")
        true_f = rows[:, [h.index(f"true_specific_force_{i}") for i in (1, 2, 3)]]
        assert np.allclose(true_f, [0, 0, -9.81], atol=1e-9)
        f = rows[:, 1:4]
        w = rows[:, 4:7]
        std_f = 0.002 * math.sqrt(100)  # noise density x sqrt(rate)
        assert np.allclose(f.mean(axis=0), [0, 0, -9.81], atol=0.01)
        assert 0.5 * std_f < np.std(f[:, 2] - true_f[:, 2]) < 2 * std_f
        assert np.allclose(w.mean(axis=0), 0, atol=1e-3)


def test_imu_specific_force_under_acceleration():
    """Accelerating from rest with 200 N: f_x = X / (m + A11) at the start, by Newton."""
    s = scenario(vehicle={"base": "minerva", "buoyancy": 460 * 9.81, "cob": [0, 0, -0.12]},
                 inputs={"wrench_body": [200, 0, 0, 0, 0, 0]}, simulation={"duration": 0.5},
                 sensors=[{"type": "imu", "rate": 100, "mount": {"position": [0, 0, 0]}}])
    with Simulation(s, engine="reference") as sim:
        sim.run()
        h, rows = sensor_rows(sim, "imu")
        fx = col(h, rows, "true_specific_force_1")
        assert math.isclose(fx[2], 200 / (460 + 293), rel_tol=0.05)


def test_depth_heading_usbl():
    s = scenario(initial={"position_ned": [30, 40, 8], "euler_deg": [0, 0, 135]}, simulation={"duration": 2},
                 vehicle={"base": "minerva", "buoyancy": 460 * 9.81, "cob": [0, 0, -0.12]},
                 sensors=[{"type": "depth", "rate": 10, "mount": {"position": [0, 0, 0]}},
                          {"type": "heading", "rate": 10},
                          {"type": "usbl", "rate": 1, "mount": {"position": [0, 0, 0]}, "std_base": 0.0,
                           "std_per_range": 0.01}])
    with Simulation(s, engine="reference") as sim:
        sim.run()
        h, rows = sensor_rows(sim, "depth")
        assert np.allclose(col(h, rows, "true_depth"), 8.0, atol=1e-6)
        assert np.allclose(col(h, rows, "true_pressure"), 101325 + 1025 * 9.81 * 8.0, rtol=1e-9)
        h, rows = sensor_rows(sim, "heading")
        assert np.allclose(col(h, rows, "true_attitude_3"), math.radians(135), atol=1e-9)
        h, rows = sensor_rows(sim, "usbl")
        rng = math.sqrt(30**2 + 40**2 + 8**2)
        assert np.allclose(col(h, rows, "true_range"), rng, atol=1e-6)


def test_usbl_noise_grows_with_range():
    errs = {}
    for dist in (10.0, 200.0):
        s = scenario(initial={"position_ned": [dist, 0, 5]}, simulation={"duration": 200, "dt": 0.05, "seed": 1},
                     vehicle={"base": "minerva", "buoyancy": 460 * 9.81, "cob": [0, 0, -0.12]},
                     sensors=[{"type": "usbl", "rate": 1, "std_base": 0.05, "std_per_range": 0.01}])
        with Simulation(s, engine="reference") as sim:
            sim.run()
            h, rows = sensor_rows(sim, "usbl")
            errs[dist] = np.std(rows[:, 1] - col(h, rows, "true_position_1"))
    assert 0.5 * (0.05 + 0.1) < errs[10.0] < 2 * (0.05 + 0.1)
    assert 0.5 * (0.05 + 2.0) < errs[200.0] < 2 * (0.05 + 2.0)


def run_velocity_sensor(seed, faults, duration=60.0, noise=None):
    s = scenario(simulation={"duration": duration, "seed": seed, "dt": 0.05},
                 vehicle={"base": "minerva", "buoyancy": 460 * 9.81, "cob": [0, 0, -0.12]},
                 sensors=[{"type": "velocity", "rate": 10, "noise": noise or {"std": 0.01}, "faults": faults}])
    with Simulation(s, engine="reference") as sim:
        sim.run()
        return sensor_rows(sim, "velocity")


def test_dropout_leaves_no_samples():
    h, rows = run_velocity_sensor(0, [{"type": "dropout", "start": 30, "end": 40}])
    t = rows[:, 0]
    assert not np.any((t >= 30) & (t < 40))
    assert np.any(t < 30) and np.any(t >= 40)
    assert len(t) == 601 - 100


def test_wild_points_at_the_configured_rate():
    h, rows = run_velocity_sensor(0, [{"type": "wild_points", "probability": 0.05, "magnitude": 2.0}], duration=200)
    err = rows[:, 1] - col(h, rows, "true_linear_1")
    rate = np.mean(np.abs(err) > 1.0)
    assert 0.03 < rate < 0.07  # 2001 samples at p = 0.05: about 100 outliers
    assert np.all(np.abs(err[np.abs(err) > 1.0]) > 1.9)


def test_increased_variance_from_a_time_on():
    h, rows = run_velocity_sensor(0, [{"type": "variance", "start": 30, "factor": 9.0}], duration=60)
    err = rows[:, 1] - col(h, rows, "true_linear_1")
    t = rows[:, 0]
    assert 2.0 < np.std(err[t >= 30]) / np.std(err[t < 30]) < 4.5  # std x 3


def test_latency_delays_the_measurement():
    s = scenario(inputs={"wrench_body": [100, 0, 0, 0, 0, 0]}, simulation={"duration": 10},
                 sensors=[{"type": "velocity", "rate": 10, "latency": 0.5, "noise": {"std": 0.0}}])
    with Simulation(s, engine="reference") as sim:
        sim.run()
        h, rows = sensor_rows(sim, "velocity")
    assert rows[0, 0] == pytest.approx(0.5)
    # the value delivered at t is the truth of t - 0.5
    t = rows[:, 0]
    true_by_t = dict(zip(np.round(t, 6), col(h, rows, "true_linear_1")))
    for ti, meas in zip(t[5:], rows[5:, 1]):
        assert meas == pytest.approx(true_by_t[round(ti - 0.5, 6)], abs=1e-12)


def test_same_seed_same_noise_other_seed_other_noise():
    a = run_velocity_sensor(1, [{"type": "wild_points", "probability": 0.1, "magnitude": 1.0}], duration=10)[1]
    b = run_velocity_sensor(1, [{"type": "wild_points", "probability": 0.1, "magnitude": 1.0}], duration=10)[1]
    c = run_velocity_sensor(2, [{"type": "wild_points", "probability": 0.1, "magnitude": 1.0}], duration=10)[1]
    assert np.array_equal(a, b)
    assert not np.array_equal(a[:, 1:7], c[:, 1:7])


def test_output_declarations_are_checked():
    with pytest.raises(TypeError):
        class Bad(Sensor):  # noqa: F811
            outputs = (Output("a", (3,), "m", "ned"), Output("a", (3,), "m", "ned"))
    with pytest.raises(TypeError):
        Output("x", (3,), "m", "north-ish")


def test_dvl_water_track_is_the_velocity_through_the_water():
    """Drifting in a 0.3 m/s current with a yaw rate: bottom track = v + w x r, water track = that minus
    the current, in the sensor axes (Minerva's DVL mount)."""
    s = scenario(world="flat_seabed", initial={"position_ned": [0, 0, 12], "euler_deg": [0, 0, 30],
                                                "velocity_body": [0.2, 0, 0, 0, 0, 0.05]},
                 environment={"current_ned": [0.3, 0.0, 0.0]}, simulation={"duration": 2, "seed": 1},
                 sensors=[{"type": "dvl", "rate": 10, "noise": {"velocity": {"std": 0.0},
                                                                "water_velocity": {"std": 0.0}}}])
    with Simulation(s, engine="bullet") as sim:
        sim.run()
        h, rows = sensor_rows(sim, "dvl")
    bottom = np.column_stack([col(h, rows, f"true_velocity_{i}") for i in (1, 2, 3)])
    water = np.column_stack([col(h, rows, f"true_water_velocity_{i}") for i in (1, 2, 3)])
    # the current in body axes at the logged yaw (level vehicle): what separates the two
    assert np.all(np.linalg.norm(bottom - water, axis=1) > 0.29) and np.allclose(
        np.linalg.norm(bottom - water, axis=1), 0.3, atol=1e-3)
    assert np.allclose(water, np.column_stack([col(h, rows, f"water_velocity_{i}") for i in (1, 2, 3)]))
