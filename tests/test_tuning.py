"""Gains from the vehicle model (bulletrov.control.tuning): pole placement checked against hand
algebra, thrust limits against the vehicles' numbers, and the controllers using what it derives."""

import math

import numpy as np
import pytest
import yaml

from bulletrov.cli import main
from bulletrov.config import EnvironmentConfig, load_vehicle
from bulletrov.control import NavState, tuning
from bulletrov.control.controllers import DpController, PathController
from bulletrov.control.module import ModuleContext
from bulletrov.config import build_vehicle_model

MINERVA = build_vehicle_model(load_vehicle("minerva"), EnvironmentConfig())
POOL = EnvironmentConfig(water_density=1000, gravity=9.82)
BLUEROV = build_vehicle_model(load_vehicle("bluerov2_heavy"), POOL)
BENCHMARK = build_vehicle_model(load_vehicle("bluerov2_heavy_benchmark"), POOL)


def closed_loop_poles(axis: tuning.Axis, kp: float, kd: float, ki: float) -> np.ndarray:
    """Roots of m s^3 + (d + kd) s^2 + (k + kp) s + ki (the PID loop of one axis)."""
    return np.roots([axis.mass, axis.damping + kd, axis.stiffness + kp, ki])


def test_pid_places_the_requested_poles_of_a_mass_damper():
    """m = 10, d = 2, w_n = 1, zeta = 0.8, w_i = 0.1: by hand kp = 10 (1 + 2 0.8 0.1) = 11.6,
    kd = 10 (1.6 + 0.1) - 2 = 15, ki = 10 * 0.1 = 1; poles -0.8 +- 0.6j and -0.1."""
    axis = tuning.Axis(mass=10.0, damping=2.0, force=100.0)
    kp, kd, ki = tuning.place_pid(axis, 1.0, 0.8, 0.1)
    assert (kp, kd, ki) == pytest.approx((11.6, 15.0, 1.0))
    poles = sorted(closed_loop_poles(axis, kp, kd, ki), key=lambda p: (p.real, p.imag))
    assert np.allclose(poles, [-0.8 - 0.6j, -0.8 + 0.6j, -0.1])


def test_pid_with_a_restoring_stiffness():
    """Roll-like axis m = 1, k = 2 (metacentric), w_n = 2, zeta 1, r 0.1 (w_i 0.2): kp = 4 + 0.8 - 2 = 2.8; poles -2, -2, -0.2."""
    axis = tuning.Axis(mass=1.0, damping=0.0, force=10.0, stiffness=2.0)
    kp, kd, ki = tuning.place_pid(axis, 2.0, 1.0, 0.1)
    assert kp == pytest.approx(2.8) and kd == pytest.approx(4.2) and ki == pytest.approx(0.8)
    assert np.allclose(np.sort_complex(closed_loop_poles(axis, kp, kd, ki)), [-2, -2, -0.2], atol=1e-6)


def test_bandwidth_asks_the_thrust_share_for_the_design_step_and_is_capped():
    """m 20, F 100 N, half of it for a 1 m step: kp = 50 N/m = m w_n^2 (1 + 2 zeta r) -> w_n^2 = 50/24."""
    axis = tuning.Axis(mass=20.0, damping=0.0, force=100.0)
    w = tuning.bandwidth(axis, tuning.Design(step=1.0))
    assert w == pytest.approx(math.sqrt(50.0 / 24.0))
    kp, _, _ = tuning.place_pid(axis, w)
    assert kp * 1.0 == pytest.approx(50.0)
    assert tuning.bandwidth(axis, tuning.Design(step=1.0, max_bandwidth=1.0)) == 1.0
    # a derivative the vehicle's damping already exceeds is not made negative
    assert tuning.place_pid(tuning.Axis(20.0, 1000.0, 100.0), w)[1] == 0.0


def test_speed_pi_poles():
    """m 20, d 5, poles -1 and -0.1: kp = 20 * 1.1 - 5 = 17, ki = 2 -> 20 s^2 + 22 s + 2 = 20 (s + 1)(s + 0.1)."""
    kp, ki = tuning.place_pi_speed(tuning.Axis(20.0, 5.0, 100.0), 1.0, 0.1)
    assert (kp, ki) == pytest.approx((17.0, 2.0))
    assert np.allclose(np.sort(np.roots([20.0, 5.0 + kp, ki])), [-1.0, -0.1])


def test_quadratic_damping_linearised_at_a_speed():
    assert tuning.linear_damping(13.7, 141.0, 0.5) == pytest.approx(13.7 + 141.0)
    assert tuning.linear_damping(13.7, 141.0, 0.0) == 13.7


def test_thrust_per_degree_of_freedom_from_the_geometry():
    """Benchmark BlueROV2: four horizontals at 45 deg, F_max 30.6 N each way (the curve's maximum):
    surge = sway = 4 x 30.6 x cos 45, heave 4 x 30.6, yaw 4 x 30.6 x 0.1888 m. Minerva: surge from the
    two aft thrusters in reverse (K_T(0) 0.15, loss 0.53, 1500 RPM) x 0.985 each; pitch: none."""
    lo, hi = tuning.thruster_limits(BENCHMARK.thrusters, BENCHMARK.water_density)
    f = tuning.dof_thrust_limits(BENCHMARK.thrusters.allocation, lo, hi)
    assert f[0] == pytest.approx(4 * 30.6 * math.cos(math.pi / 4), rel=2e-3)
    assert f[1] == pytest.approx(f[0], rel=1e-6) and f[2] == pytest.approx(4 * 30.6, rel=2e-3)
    assert f[5] == pytest.approx(4 * 30.6 * 0.1888, rel=3e-3)
    lo, hi = tuning.thruster_limits(MINERVA.thrusters, MINERVA.water_density)
    f = tuning.dof_thrust_limits(MINERVA.thrusters.allocation, lo, hi)
    reverse = 0.15 * 0.53 * 1025 * 0.22 ** 4 * (1500 / 60) ** 2
    assert f[0] == pytest.approx(2 * 0.985 * reverse, rel=1e-3) and f[4] == 0.0


def test_allocator_threshold_and_bandwidth_cap_from_the_thrusters():
    """Minerva (K_T with surge inflow): 1 % of its weakest thrust, the aft thrusters in reverse; the
    BlueROV2s: none. The benchmark's thruster dynamics have their slowest pole at 13.2 rad/s (76 ms):
    the cap is min(13.2 / 4, 2 pi 10 Hz / 20) = pi rad/s at 10 Hz."""
    reverse = 0.15 * 0.53 * 1025 * 0.22 ** 4 * (1500 / 60) ** 2
    assert tuning.allocator_threshold(MINERVA) == pytest.approx(0.01 * reverse)
    assert tuning.allocator_threshold(BLUEROV) == 0.0 and tuning.allocator_threshold(BENCHMARK) == 0.0
    poles = tuning.thruster_poles(BENCHMARK.thruster_time_constant, BENCHMARK.thruster_dynamics)
    assert poles.min() == pytest.approx(13.16, abs=0.01)
    assert tuning.bandwidth_cap(BENCHMARK, 10.0) == pytest.approx(math.pi)
    assert tuning.bandwidth_cap(BENCHMARK, 100.0) == pytest.approx(13.16 / 4, abs=0.01)


def test_minerva_dp_heave_poles_are_the_designed_ones():
    """Minerva heave by hand: m = 460 + 326, d_l = 254 (at rest), F = 2 x 130.6 N (the two verticals
    in reverse); kp x 1 m = F / 2 and the closed loop has the double pole at -w_n and -w_n / 10."""
    dp = DpController("dp", {}, ModuleContext(0.01, 5, MINERVA, rate=10.0))
    f = 2 * 0.15 * 0.58 * 1025 * 0.22 ** 4 * (1500 / 60) ** 2
    kp, kd, ki = dp.kp[2], dp.kd[2], dp.ki[2]
    assert kp == pytest.approx(f / 2, rel=1e-3)
    w_n = math.sqrt(f / 2 / (786 * 1.2))
    poles = np.sort(np.roots([786.0, 254.0 + kd, kp, ki]).real)
    assert np.allclose(poles, [-w_n, -w_n, -w_n / 10], rtol=2e-2)


def test_explicit_gains_win_and_the_rest_is_derived():
    ctx = ModuleContext(0.01, 8, BLUEROV, rate=10.0)
    derived = DpController("dp", {}, ctx)
    mixed = DpController("dp", {"gains": {"kp": [1.0, 2.0, 3.0, 4.0]}, "min_thrust": 0.5}, ctx)
    assert mixed.kp.tolist() == [1.0, 2.0, 3.0, 4.0] and mixed.allocator.min_thrust == 0.5
    assert np.array_equal(mixed.kd, derived.kd) and np.array_equal(mixed.ki, derived.ki)
    path = PathController("p", {"gains": {"heading": {"kp": 9.0}}}, ctx)
    auto = PathController("p", {}, ctx)
    assert path.heading.kp == 9.0 and path.heading.kd == auto.heading.kd and path.depth.kp == auto.depth.kp
    assert auto.settings.gains.heading.kp == auto.heading.kp  # the settings hold the gains used
    with pytest.raises(ValueError, match="derived from the vehicle model"):
        DpController("dp", {}, ModuleContext(0.01, 5, None, initial=NavState(np.zeros(3), np.zeros(3), np.zeros(6))))


def test_resolved_scenario_shows_the_gains_used(tmp_path):
    out = tmp_path / "o"
    assert main(["run", "bluerov2_dp_current", "--out", str(out), "--no-plots", "--no-progress",
                 "--set", "simulation.duration=0.2"]) == 0
    dp = yaml.safe_load((out / "scenario.resolved.yaml").read_text())["control"]["modules"][0]
    expect = DpController("dp", {}, ModuleContext(0.01, 8, BENCHMARK, rate=10.0)).settings.gains
    assert dp["type"] == "dp" and dp["rate"] == 10 and dp["gains"]["kp"] == expect.kp
    assert dp["min_thrust"] == 0.0 and dp["design"]["damping_ratio"] == 1.0
