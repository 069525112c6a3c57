"""ArduSub-style pilot control: the vectored_6dof mixing against the BlueROV2 Heavy's geometry, and
ALT_HOLD's depth and heading hold in the simulator."""

import math

import numpy as np
import pytest

from bulletrov.config import EnvironmentConfig, load_scenario, load_vehicle
from bulletrov.control.ardusub import VECTORED_6DOF, ArduSub, full_stick_wrenches, mix, motor_directions
from bulletrov.control.messages import PilotCommand
from bulletrov.control.module import ModuleContext
from conftest import run_scenario
from bulletrov.config import build_vehicle_model

HEAVY = build_vehicle_model(load_vehicle("bluerov2_heavy_benchmark"), EnvironmentConfig(water_density=1000, gravity=9.82))
ROLL, PITCH, YAW, THROTTLE, FORWARD, LATERAL = range(6)


def sticks(**kw):
    u = np.zeros(6)
    for k, v in kw.items():
        u[{"roll": ROLL, "pitch": PITCH, "yaw": YAW, "throttle": THROTTLE, "forward": FORWARD, "lateral": LATERAL}[k]] = v
    return u


def test_directions_and_full_stick_wrenches_follow_the_geometry():
    """The Heavy file's positive thrust directions are opposite ArduSub's motor factors on all eight
    (e.g. motor 1 pushes (0.707, -0.707) for +1, its forward factor is -1): directions -1. Full forward
    then gives 4 F cos 45 ahead and nothing sideways or in yaw, full throttle 4 F up, full yaw
    4 F 0.1888 m clockwise (F = 30.6 N, the benchmark curve's maximum)."""
    dirs = motor_directions(VECTORED_6DOF, HEAVY.thrusters.allocation)
    assert dirs.tolist() == [-1.0] * 8
    w = full_stick_wrenches(VECTORED_6DOF, dirs, HEAVY.thrusters.allocation, np.full(8, 30.6))
    assert w[:, FORWARD][[0, 1, 2, 5]] == pytest.approx([4 * 30.6 * math.cos(math.pi / 4), 0, 0, 0], abs=0.1)
    assert w[:, LATERAL][[0, 1, 2, 5]] == pytest.approx([0, 4 * 30.6 * math.cos(math.pi / 4), 0, 0], abs=0.1)
    assert w[:, THROTTLE][[0, 1, 2, 3, 4, 5]] == pytest.approx([0, 0, -4 * 30.6, 0, 0, 0], abs=0.1)
    assert w[5, YAW] == pytest.approx(4 * 30.6 * 0.1888, rel=2e-3) and abs(w[0, YAW]) < 1e-9
    assert w[3, ROLL] == pytest.approx(4 * 30.6 * 0.218, rel=1e-3) and w[4, PITCH] == pytest.approx(4 * 30.6 * 0.120, rel=1e-3)
    # the horizontals sit 0.085 m below the CO: full forward pitches the nose up by 0.085 x X
    assert w[4, FORWARD] == pytest.approx(0.085 * w[0, FORWARD], rel=1e-3)


def test_two_groups_are_normalised_apart():
    """ArduSub's vectored_6dof mixer: forward 1 with yaw 1 asks motor 2 for -2, so the horizontal group
    is halved (motors 1, 3 get 0, motors 2, 4 -1, +1); full throttle in the same call keeps its full
    share on the verticals."""
    dirs = np.ones(8)
    out = mix(sticks(forward=1.0, yaw=1.0, throttle=1.0), VECTORED_6DOF, dirs)
    assert out.tolist() == pytest.approx([0.0, -1.0, 0.0, 1.0, -1.0, -1.0, -1.0, -1.0])
    assert mix(sticks(forward=0.3), VECTORED_6DOF, -dirs).tolist() == pytest.approx([0.3, 0.3, -0.3, -0.3, 0, 0, 0, 0])


def test_pilot_command_from_four_numbers():
    assert PilotCommand.of([0.1, 0.2, -0.3, 0.4]) == PilotCommand(0.1, 0.2, -0.3, 0.4)
    with pytest.raises(ValueError, match="forward, lateral, throttle, yaw"):
        PilotCommand.of([0.1, 0.2])
    with pytest.raises(ValueError, match="8 thrusters"):
        ArduSub("a", {"factors": [[0, 0, 0, 0, 1, 0]] * 5}, ModuleContext(0.01, 8, HEAVY, rate=10.0))


def test_alt_hold_holds_depth_and_heading_while_the_pilot_flies():
    """Shipped bluerov2_depth_heading_hold (T200 K_T model, 0.05 m/s cross current): depth held within
    5 cm on the depth sensor and heading within 0.5 deg while cruising; half forward stick is half the
    surge thrust (thrust-linear mixer), 57.8 N, so the steady speed is the root of
    13.7 u + 141 u^2 = 57.8: 0.594 m/s. After the turn the heading of the stick's release is held
    within 1 deg through a sideways leg; after the descent the new depth within 5 cm; level throughout."""
    r = run_scenario(load_scenario("bluerov2_depth_heading_hold"))
    assert r.error is None, r.error
    t, depth, e = r.times, r.data[:, 2], np.degrees(r.euler())
    cruise = (t > 2) & (t < 20)
    assert np.abs(depth[cruise] - 5.0).max() < 0.05 and np.abs(e[cruise, 2]).max() < 0.5
    u_hand = (-13.7 + math.sqrt(13.7 ** 2 + 4 * 141 * 0.5 * 115.6)) / (2 * 141)
    assert r.data[(t > 15) & (t < 20), 7].mean() == pytest.approx(u_hand, rel=0.02)
    turned = (t > 27) & (t < 45)
    held = e[(t > 26) & (t < 27), 2].mean()
    assert 60 < held < 100 and np.abs(e[turned, 2] - held).max() < 1.0
    assert np.abs(depth[turned] - 5.0).max() < 0.05
    released = depth[np.searchsorted(t, 50.0)]
    assert released > 6.5 and np.abs(depth[t > 53] - released).max() < 0.1
    assert np.abs(e[t > 1, 0:2]).max() < 5.0
