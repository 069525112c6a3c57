"""Thruster model: K_T(J), thrust with loss factors, allocation, saturation, inversion."""

import math

import numpy as np

from bulletrov import thrusters as th
from bulletrov.config import load_vehicle
from bulletrov.config import EnvironmentConfig
from bulletrov.config import build_vehicle_model
from conftest import thrust_from_rpm

KT_F = np.array([0.5, -0.66, -0.25, 0.24])
KT_R = np.array([0.025, -0.28, 0.17, 0.15])
RHO = 1025.0


def minerva():
    return build_vehicle_model(load_vehicle("minerva"), EnvironmentConfig())


def test_kt_golden():
    assert math.isclose(th.kt_cubic(KT_F, 0.0), 0.24)
    assert math.isclose(th.kt_cubic(KT_F, 0.5), 0.5 * 0.125 - 0.66 * 0.25 - 0.25 * 0.5 + 0.24)
    assert math.isclose(th.kt_cubic(KT_R, -0.3), 0.025 * -0.027 - 0.28 * 0.09 + 0.17 * -0.3 + 0.15)


def test_thrust_golden_bollard_and_moving():
    tp = minerva().thrusters
    rpm = np.array([0.0, 0.0, 0.0, 700.0, -1000.0])
    # at rest: J = 0, K_T(0); thruster 5 in reverse uses the reverse K_T and loss 0.53
    f0 = thrust_from_rpm(rpm, np.zeros(6), tp, RHO)
    n4, n5 = 700 / 60, -1000 / 60
    assert math.isclose(f0[3], 0.24 * RHO * 0.22**4 * n4 * n4 * 0.72, rel_tol=1e-12)
    assert math.isclose(f0[4], -0.15 * RHO * 0.22**4 * n5 * n5 * 0.53, rel_tol=1e-12)
    assert np.all(f0[:3] == 0.0)
    # surging at 0.5 m/s: J = u / (n D) ("surge" advance velocity, thesis ROS model)
    nu = np.array([0.5, 0.0, 0.0, 0.0, 0.0, 0.0])
    f1 = thrust_from_rpm(rpm, nu, tp, RHO)
    j4 = 0.5 / (n4 * 0.22)
    assert math.isclose(f1[3], th.kt_cubic(KT_F, j4) * RHO * 0.22**4 * n4 * n4 * 0.72, rel_tol=1e-12)
    assert f1[3] < f0[3]  # thrust falls with advance ratio


def test_saturation():
    tp = minerva().thrusters
    f_max = thrust_from_rpm(np.array([0, 0, 0, 1500.0, 0]), np.zeros(6), tp, RHO)
    f_over = thrust_from_rpm(np.array([0, 0, 0, 5000.0, 0]), np.zeros(6), tp, RHO)
    assert f_over[3] == f_max[3]
    assert np.allclose(th.saturate_rpm(np.array([-9e9, 10.0]), np.array([1500.0, 1500.0])), [-1500, 10])


def test_allocation_golden():
    alloc = minerva().thrusters.allocation
    tau = th.allocate(alloc, np.array([0.0, 0.0, 0.0, 100.0, 100.0]))
    assert np.allclose(tau, [197.0, 0, 0, 0, 0, 0])  # equal main thrusters: straight ahead, no yaw
    tau = th.allocate(alloc, np.array([0.0, 10.0, 0.0, 0.0, 0.0]))
    assert np.allclose(tau, [0, 0, 10.0, 2.0, 0, 0])  # vertical thruster 2 rolls the vehicle (K = 0.2 f2)


def test_axial_advance_velocity_equals_inflow_at_thruster():
    """d . (v + w x r) at the thruster position equals the unit allocation column times nu."""
    d = np.array([math.cos(0.3), math.sin(0.3), 0.0])
    r = np.array([-0.5, 0.25, 0.1])
    col = np.concatenate([d, np.cross(r, d)]).reshape(6, 1)
    nu = np.array([0.4, -0.1, 0.05, 0.02, -0.03, 0.2])
    va = th.advance_velocities(th.ADVANCE_AXIAL, th.unit_axes(2.0 * col), nu)
    assert math.isclose(va[0], d @ (nu[:3] + np.cross(nu[3:], r)), rel_tol=1e-12)
    assert np.all(th.advance_velocities(th.ADVANCE_SURGE, col, nu) == 0.4)
    assert np.all(th.advance_velocities(th.ADVANCE_NONE, col, nu) == 0.0)


def test_rpm_for_thrust_inverts_thrust():
    for thrust, va in [(50.0, 0.0), (120.0, 0.6), (-40.0, 0.0), (-40.0, 0.3)]:
        rpm = th.rpm_for_thrust(thrust, va, 0.22, KT_F, KT_R, 0.72, 0.53, RHO)
        n = rpm / 60
        kt = th.kt_cubic(KT_F if n > 0 else KT_R, va / (n * 0.22))
        f = kt * RHO * 0.22**4 * abs(n) * n * (0.72 if n > 0 else 0.53)
        assert math.isclose(f, thrust, rel_tol=1e-6)
    assert th.rpm_for_thrust(0.0, 0.5, 0.22, KT_F, KT_R, 0.72, 0.53, RHO) == 0.0


def test_pack_unpack_round_trip():
    tp = minerva().thrusters
    q = th.unpack_thrusters(th.pack_thrusters(tp))
    for a, b in zip(tp, q):
        assert np.allclose(a, b)


def test_motor_lag_is_a_first_order_step_response():
    """tau = 0.5 s, 1000 RPM commanded from rest: 1 - 1/e of it after one time constant, on both engines;
    tau = 0 leaves the command as it is (the thesis)."""
    from bulletrov.config import load_scenario_dict
    from bulletrov.simulation import Simulation
    from bulletrov.thrusters import motor_lag, motor_rpm

    assert np.array_equal(motor_lag(np.array([0.0, 0.5]), 0.01), [1.0, 1.0 - math.exp(-0.02)])
    motor = np.zeros(2)
    out = motor_rpm(np.array([2000.0, -100.0]), motor, np.array([1.0, 0.5, 1500.0, 1500.0]), False, np.zeros(2))
    assert np.array_equal(out, [1500.0, -50.0]) and not motor.any()  # saturated; sampling leaves the state
    for engine in ("bullet", "reference"):
        sc = load_scenario_dict({"vehicle": {"base": "minerva", "thrusters": {"time_constant": 0.5}},
                                 "simulation": {"duration": 2.0}, "inputs": {"rpm": [0, 0, 0, 1000, 1000]}})
        with Simulation(sc, engine=engine) as sim:
            r = sim.run()
        rpm4 = r.column("rpm_4")
        # the row at step k holds the shaft speed over that step: 1 - exp(-(k + 1) dt / tau) of the command
        expected = 1000.0 * (1.0 - np.exp(-(np.arange(len(rpm4)) + 1) * 0.01 / 0.5))
        assert np.allclose(rpm4[:-1], expected[:-1], rtol=1e-9), engine
        i = int(np.argmin(np.abs(r.times - 0.5)))
        assert abs(rpm4[i] / 1000.0 - (1.0 - math.exp(-1.0))) < 0.01  # one time constant
