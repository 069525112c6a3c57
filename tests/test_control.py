"""Control system: modules as blocks, DP, switches, planners followed to the end, plug-ins, EKF."""

import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from bulletrov.cli import main
from bulletrov.config import EnvironmentConfig, load_scenario, load_vehicle
from bulletrov.control import NavState
from bulletrov.control import paths
from bulletrov.control.allocation import ThrustAllocator
from bulletrov.control.controllers import DpController, PathController
from bulletrov.control.estimators import Ekf
from bulletrov.control.guidance import LosB, LosLaw
from bulletrov.control.messages import Guidance, PathMsg
from bulletrov.control.module import ModuleContext, SensorInfo
from bulletrov.control.planners import WaypointPublisher
from bulletrov.simulation import Simulation
from bulletrov.config import build_vehicle_model
from conftest import stderr_lines

ROOT = Path(__file__).resolve().parent.parent
MODEL = build_vehicle_model(load_vehicle("minerva"), EnvironmentConfig())


def nav(p=(0, 0, 5), yaw=0.0, nu=(0, 0, 0, 0, 0, 0)):
    return NavState(np.array(p, float), np.array([0, 0, yaw], float), np.array(nu, float))


def ctx():
    return ModuleContext(dt=0.01, n_thrusters=5, vehicle=MODEL, initial=nav())


# ---- blocks, no simulator ------------------------------------------------------------------------

def test_los_law_steers_back_to_the_path():
    law = LosLaw(lookahead=5.0)
    # path along north (alpha = 0); vehicle 5 m to starboard (e = +5): steer 45 deg to port
    assert math.isclose(law.course(0.0, 5.0, 0.1), -math.pi / 4)
    alpha, s, e, length = paths.along_cross_track(np.array([0, 0]), np.array([10, 0]), np.array([4.0, 2.0]))
    assert (alpha, s, e, length) == (0.0, 4.0, 2.0, 10.0)  # eq. 4.19


def test_los_b_switches_on_along_track_and_compensates_sideslip():
    los = LosB("los_b", {"lookahead": 5.0, "acceptance_radius": 2.0, "sideslip_filter": 0.0}, ctx())
    path = PathMsg(np.array([[0, 0, 5], [20, 0, 5], [20, 20, 6]], float))
    g = los.step(0.0, {"path": path, "nav": nav((5, 0, 5))})["guidance"]
    assert g.index == 1 and abs(g.heading) < 1e-12 and g.depth == 5
    g = los.step(0.1, {"path": path, "nav": nav((18.5, 0, 5))})["guidance"]
    assert g.index == 2 and g.depth == 6  # 1.5 m before the corner, inside R: the next leg
    # drifting to starboard at 0.1 m/s while surging at 0.5 m/s: heading turned by -asin(v / U) (eq. 4.20)
    los2 = LosB("los_b", {"sideslip_filter": 0.0}, ctx())
    g = los2.step(0.0, {"path": path, "nav": nav((5, 0, 5), nu=(0.5, 0.1, 0, 0, 0, 0))})["guidance"]
    assert math.isclose(g.heading, -math.asin(0.1 / math.hypot(0.5, 0.1)), rel_tol=1e-9)


def test_los_b_latches_at_the_last_waypoint():
    """Arrived: speed 0 and the arrival heading from then on, also when the current carries the vehicle
    out of the circle again (no creeping back and forth)."""
    los = LosB("los_b", {"sideslip": False}, ctx())
    path = PathMsg(np.array([[0, 0, 5], [20, 0, 5]], float))
    g = los.step(0.0, {"path": path, "nav": nav((10, 0.5, 5))})["guidance"]
    assert not g.done and g.speed == 0.5
    arrived = los.step(1.0, {"path": path, "nav": nav((19, 0.5, 5))})["guidance"]
    assert arrived.done and arrived.speed == 0.0
    later = los.step(2.0, {"path": path, "nav": nav((15, 4.0, 5))})["guidance"]
    assert later.done and later.speed == 0.0 and later.heading == arrived.heading


def test_los_b_takes_the_drift_from_a_known_current():
    """nav with a current (an EKF with a DVL water track): beta = asin(v_c / U), v_c the current across
    the body, at once and without the sway filter; ``sideslip_source: sway`` ignores it."""
    path = PathMsg(np.array([[0, 0, 5], [50, 0, 5]], float))
    state = NavState(np.array([5.0, 0, 5]), np.zeros(3), np.array([0.5, 0.0, 0, 0, 0, 0]), 0.0,
                     np.array([0.0, 0.05, 0.0]))
    g = LosB("los_b", {"skid_model": False}, ctx()).step(0.0, {"path": path, "nav": state})["guidance"]
    assert math.isclose(g.heading, -math.asin(0.05 / math.hypot(0.5, 0.05)), rel_tol=1e-9)
    g = LosB("los_b", {"skid_model": False, "sideslip_source": "sway"}, ctx()).step(
        0.0, {"path": path, "nav": state})["guidance"]
    assert g.heading == 0.0


def test_controllers_allocate_at_the_water_relative_velocity_when_the_current_is_known():
    dp = DpController("dp", {}, ctx())
    tau = np.array([50.0, 0, 0, 0, 0, 0])
    moving = NavState(np.zeros(3), np.zeros(3), np.array([0.2, 0, 0, 0, 0, 0]), 0.0, np.array([0.2, 0.0, 0.0]))
    still = NavState(np.zeros(3), np.zeros(3), np.zeros(6))
    assert np.allclose(dp.to_rpm(tau, moving), dp.to_rpm(tau, still))  # drifting with the water: u_r = 0
    assert not np.allclose(dp.to_rpm(tau, NavState(np.zeros(3), np.zeros(3), moving.nu)), dp.to_rpm(tau, still))


def test_waypoint_publisher_circle_of_acceptance():
    wp = WaypointPublisher("wp", {"acceptance_radius": 2.0}, ctx())
    path = PathMsg(np.array([[0, 0, 5], [10, 0, 5], [10, 10, 5]], float))
    assert wp.step(0, {"path": path, "nav": nav((7.5, 0, 5))})["waypoints"].index == 1
    out = wp.step(0, {"path": path, "nav": nav((8.5, 0.5, 5))})["waypoints"]
    assert out.index == 2 and out.last and np.allclose(out.previous, [10, 0, 5])


def test_dp_pid_pushes_towards_the_setpoint_in_body_axes():
    dp = DpController("dp", {"setpoint": {"position_ned": [0, 0, 5], "heading_deg": 0}}, ctx())
    # 2 m north of the setpoint, heading east: the way back (south) is the vehicle's starboard side
    tau = dp.step(0.0, {"nav": nav((2, 0, 5), yaw=math.pi / 2)})["tau"]
    assert tau[1] > 0 and abs(tau[0]) < 1e-6 * abs(tau[1])
    assert tau[5] < 0  # and turn back to north (yaw error +90 deg)


def test_dp_hold_at_switch_takes_the_position_of_that_moment():
    dp = DpController("dp", {"setpoint": {"hold_at_switch": True}}, ctx())
    dp.step(0.0, {"nav": nav((3, 4, 6), yaw=0.5)})
    assert np.allclose(dp.position, [0, 0, 5]) and dp.integral.any()  # before: the initial pose
    dp.activated(10.0, nav((3, 4, 6), yaw=0.5))
    assert np.allclose(dp.position, [3, 4, 6]) and dp.heading == 0.5 and not dp.integral.any()
    tau = dp.step(10.1, {"nav": nav((3, 4, 6), yaw=0.5)})["tau"]
    assert np.allclose(tau, 0.0, atol=1e-9)  # on the spot, at rest: nothing to do


def test_path_controller_reduces_speed_with_heading_error():
    pc = PathController("pc", {}, ctx())
    g = Guidance(heading=math.radians(45), depth=5, speed=0.6, index=1, cross_track=0, along_track=0)
    pc.step(0.0, {"guidance": g, "nav": nav()})
    assert math.isclose(pc.desired_speed, 0.3)  # eq. 4.29: linear to 0 at 90 deg
    g = Guidance(heading=math.radians(100), depth=5, speed=0.6, index=1, cross_track=0, along_track=0)
    pc.step(0.1, {"guidance": g, "nav": nav()})
    assert pc.desired_speed == 0.0


def test_heading_integrator_does_not_charge_in_a_turn():
    """Conditional integration: a 90 deg heading step leaves the integrator empty, a 5 deg error fills
    it at ki * e per second."""
    pc = PathController("pc", {}, ctx())
    turn = Guidance(heading=math.radians(90), depth=5, speed=0.5, index=1, cross_track=0, along_track=0)
    for k in range(100):
        pc.step(0.1 * k, {"guidance": turn, "nav": nav()})
    assert pc.heading.integral == 0.0
    near = Guidance(heading=math.radians(5), depth=5, speed=0.5, index=1, cross_track=0, along_track=0)
    for k in range(100, 110):
        pc.step(0.1 * k, {"guidance": near, "nav": nav()})
    assert math.isclose(pc.heading.integral, -math.radians(5) * 1.0, rel_tol=1e-9)  # 10 steps of 0.1 s


def test_ekf_block_undoes_the_lever_arms():
    """A depth cell 0.3 m below the CO reading 5.3 m, a heading reference at 30 deg: after a few updates
    the CO is at 5.0 m and the heading at 30 deg; a DVL mounted 1 m forward of the CO sees the yaw rate
    as sway, v_dvl = v + omega x r, which the filter attributes to r, not to v."""
    c = ModuleContext(dt=0.01, n_thrusters=5, vehicle=MODEL, initial=nav((0, 0, 4)),
                      sensors=(SensorInfo("d", "depth", np.array([0, 0, 0.3]), np.eye(3)),
                               SensorInfo("h", "heading", np.zeros(3), np.eye(3)),
                               SensorInfo("v", "dvl", np.array([1.0, 0, 0]), np.eye(3)),
                               SensorInfo("g", "imu", np.zeros(3), np.eye(3))))
    ekf = Ekf("ekf", {"sensors": ["sensors/d", "sensors/h", "sensors/v", "sensors/g"]}, c)
    for k in range(50):
        t = 0.1 * k
        yaw = math.radians(30) + 0.1 * t
        est = ekf.step(t, {"sensor_0": (t, {"depth": np.array([5.3])}, True),
                           "sensor_1": (t, {"attitude": np.array([0.0, 0.0, yaw])}, True),
                           "sensor_2": (t, {"velocity": np.array([0.0, 0.1, 0.0])}, True),
                           "sensor_3": (t, {"angular_rate": np.array([0.0, 0.0, 0.1])}, True)})["estimate"]
    assert abs(est.p_ned[2] - 5.0) < 0.01
    assert abs(est.yaw - yaw) < 0.01
    assert abs(est.nu[5] - 0.1) < 0.005 and abs(est.nu[1]) < 0.01  # omega x r = 0.1 m/s of the DVL's sway


def test_allocation_keeps_the_yaw_moment_when_saturating():
    alloc = ThrustAllocator(MODEL.thrusters, MODEL.water_density)
    tau = np.array([5000.0, 0, 0, 0, 0, 30.0])  # far more surge than the thrusters give
    f = alloc.thrusts(tau, np.zeros(6))
    achieved = MODEL.thrusters.allocation @ f
    assert math.isclose(achieved[5], 30.0, rel_tol=1e-9)  # the yaw moment survives
    assert 0 < achieved[0] < 5000.0
    lo, hi = alloc.thrust_limits(np.zeros(6))
    assert np.all(f <= hi + 1e-9) and np.all(f >= lo - 1e-9)
    # an unsaturated wrench comes out exactly, and RPM reproduce the thrust through K_T
    tau = np.array([80.0, 10.0, 20.0, 0.0, 0.0, 5.0])
    f = alloc.thrusts(tau, np.zeros(6))
    assert np.allclose(MODEL.thrusters.allocation @ f, [80, 10, 20, 0, 0, 5], atol=1e-9)
    from conftest import thrust_from_rpm

    assert np.allclose(thrust_from_rpm(alloc.rpm(tau, np.zeros(6)), np.zeros(6), MODEL.thrusters, 1025.0), f,
                       rtol=1e-6, atol=1e-6)


def test_small_thruster_shares_are_switched_off_and_reallocated():
    """Cruising with a 1 N m yaw command: thruster 1's share (~0.5 N) would need ~+-260 RPM under the
    surge-inflow K_T model; it is switched off and thrusters 4/5 give surge and moment alone (least
    squares with the yaw moment weighted first: their 10 deg toe-in leaves 0.5 N of sway)."""
    tau = np.array([87.5, 0, 0, 0, 0, 1.0])
    nu = np.array([0.5, 0, 0, 0, 0, 0])
    pure = ThrustAllocator(MODEL.thrusters, MODEL.water_density, min_thrust=0.0).thrusts(tau, nu)
    assert 0.0 < abs(pure[0]) < 1.0  # the pseudo-inverse share
    f = ThrustAllocator(MODEL.thrusters, MODEL.water_density).thrusts(tau, nu)
    assert f[0] == 0.0 and f[1] == 0.0 and f[2] == 0.0
    got = MODEL.thrusters.allocation @ f
    assert np.allclose(got[[0, 5]], tau[[0, 5]], rtol=0.01) and abs(got[1]) < 0.6
    # hysteresis: off below 1 N, back on only above 2 N (a share of ~0.48 N per N m here)
    alloc = ThrustAllocator(MODEL.thrusters, MODEL.water_density)
    share = {n: alloc.thrusts(np.array([87.5, 0, 0, 0, 0, n]), nu)[0] for n in (3.1,)}
    assert share[3.1] > 1.0  # 1.5 N: on
    assert alloc.thrusts(tau, nu)[0] == 0.0  # 0.5 N: off
    assert alloc.thrusts(np.array([87.5, 0, 0, 0, 0, 3.1]), nu)[0] == 0.0  # 1.5 N: stays off
    assert alloc.thrusts(np.array([87.5, 0, 0, 0, 0, 5.2]), nu)[0] > 2.0  # 2.5 N: on again


def test_path_shapes_start_at_the_vehicle():
    start = np.array([3.0, 4.0, 6.0])
    for wp in (paths.straight(start, 0.5, 30, 2), paths.sine(start, 0.5, 60, 5, 30, 2),
               paths.lawn_mower(start, 0.5, 40, 10, 4), paths.spiral(start, 0.5, 10, 2, 5, 2)):
        assert np.allclose(wp[0], start)
    sp = paths.spiral(start, 0.0, 10.0, 1.0, 5.0, 1.0)
    centre = start[:2] + [0.0, 10.0]  # to starboard of a northward heading
    assert np.allclose(np.linalg.norm(sp[:, :2] - centre, axis=1), 10.0)
    assert math.isclose(sp[-1, 2] - sp[0, 2], 5.0)
    lm = paths.lawn_mower(np.zeros(3), 0.0, 40, 10, 4)
    assert np.allclose(lm[:, :2], [[0, 0], [40, 0], [40, 10], [0, 10], [0, 20], [40, 20], [40, 30], [0, 30]])
    h = paths.hermite(lm, 1.0)
    assert np.allclose(h[0], lm[0]) and np.allclose(h[-1], lm[-1]) and len(h) > 150


# ---- in the simulator ---------------------------------------------------------------------------

def test_dp_holds_position_against_current():
    with Simulation(load_scenario("dp_current")) as sim:
        r = sim.run()
    late = r.times > 100
    assert np.max(np.linalg.norm(r.data[late, 0:2], axis=1)) < 0.25
    assert np.degrees(np.max(np.abs(r.euler()[late, 2]))) < 2.0


def test_scheduled_switch_path_to_dp(tmp_path):
    """Path controller until t = 60 s, then DP (setpoint: hold_at_switch): the thrusters follow rpm/dp
    from that control tick on, and the vehicle holds the position it had then."""
    from bulletrov.recording.topics import read_topics

    out = tmp_path / "o"
    assert main(["run", "switch_path_to_dp", "--out", str(out), "--no-progress", "--no-plots", "--topics"]) == 0
    topics = read_topics(out / "topics.mcap", ["rpm/dp", "rpm/path", "nav/truth"])
    ts = np.genfromtxt(out / "timeseries.csv", delimiter=",", names=True)
    rpm_cols = [f"rpm_{i}" for i in range(1, 6)]

    def applied(t):  # the RPM the thrusters ran at in the step starting at tick t (that row)
        i = int(np.argmin(np.abs(ts["t"] - t)))
        return np.array([ts[c][i] for c in rpm_cols])

    for topic, window in (("rpm/path", (50.0, 60.0)), ("rpm/dp", (60.0, 70.0))):
        for t, msg in topics[topic]:
            if window[0] <= t < window[1] - 1e-9:
                assert np.allclose(applied(t), np.clip(msg["value"], -1500, 1500), atol=1e-6), (topic, t)
    t60, nav60 = next((t, m) for t, m in topics["nav/truth"] if t >= 60.0 - 1e-9)
    assert abs(t60 - 60.0) < 1e-9 and ts["u"][ts["t"] < 60].max() > 0.4  # cruising when it switched
    hold = ts["t"] > 60
    off = np.hypot(ts["north"][hold] - nav60["p_ned"][0], ts["east"][hold] - nav60["p_ned"][1])
    assert off.max() < 1.5  # it brakes from 0.5 m/s ...
    assert off[ts["t"][hold] > 100].max() < 0.25  # ... and holds the spot



@pytest.mark.parametrize("shape", ["straight", "sine", "lawn_mower", "spiral", "waypoints"])
def test_every_planner_shape_is_followed_to_its_last_waypoint(shape, tmp_path):
    specs = {"straight": {"type": "straight", "to_ned": [40, 10, 5], "spacing": 5},
             "sine": {"type": "sine", "length": 60, "amplitude": 4, "wavelength": 30},
             "lawn_mower": {"type": "lawn_mower", "length": 30, "width": 10, "legs": 3},
             "spiral": {"type": "spiral", "radius": 10, "turns": 1, "depth_change": 3},
             "waypoints": {"type": "waypoints", "file": "wp.csv"}}
    (tmp_path / "wp.csv").write_text("# north,east,down\n0,0,5\n15,5,6\n25,-5,6\n35,0,5\n")
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({
        "simulation": {"duration": 300}, "output": {"rate": 10},
        "control": {"thrusters": "rpm/path", "modules": [
            {"type": "planner", "rate": 1, "path": specs[shape]},
            {"type": "los_b", "rate": 10, "speed": 0.5},
            {"type": "path_controller", "rate": 10}]}}))
    with Simulation(load_scenario(tmp_path / "s.yaml")) as sim:
        r = sim.run()
        path = r.path
    assert r.error is None
    closest = np.min(np.linalg.norm(r.data[:, 0:3] - path[-1], axis=1))
    assert closest < 2.5  # reaches the last waypoint (within the acceptance radius and some)
    log = r.control_log
    assert log[-1, 4] == len(path) - 1  # the guidance got to the last segment


def test_run_outputs_path_and_guidance_columns(tmp_path):
    out = tmp_path / "o"
    assert main(["run", "thesis_scenario_1", "--out", str(out), "--no-progress", "--set", "simulation.duration=20"]) == 0
    header = (out / "timeseries.csv").read_text().splitlines()[0].split(",")
    for c in ("heading_desired", "depth_desired", "speed_desired", "waypoint_index", "cross_track_error"):
        assert c in header
    assert (out / "path.csv").read_text().startswith("north,east,down")
    assert (out / "control.png").stat().st_size > 10000


def test_graph_command(tmp_path):
    assert main(["graph", "thesis_scenario_3", "--out", str(tmp_path / "g.png")]) == 0
    assert (tmp_path / "g.png").stat().st_size > 5000


def test_ekf_estimate_beats_the_noisy_measurements():
    s = load_scenario("dp_current", ["simulation.duration=60", "simulation.seed=3",
                                     "sensors=[{type: pose, rate: 10, noise: {position: {std: 0.2}, euler: {std: 0.02}}},"
                                     " {type: velocity, rate: 10, noise: {linear: {std: 0.03}, angular: {std: 0.005}}}]",
                                     "control.modules=[{type: ekf, rate: 10, sensors: [sensors/pose, sensors/velocity],"
                                     " measurement_std: {pose: {position: 0.2, euler: 0.02}, velocity: {linear: 0.03}}},"
                                     " {type: dp, rate: 10, inputs: {nav: nav/estimate}}]"])
    with Simulation(s) as sim:
        errs, raw = [], []
        ekf = sim.control.slots[0].module
        orig = ekf.step

        def step(t, ins):
            out = orig(t, ins)
            truth = sim.control.bus.value("nav/truth")
            if t > 10:
                errs.append(out["estimate"].p_ned[0] - truth.p_ned[0])
                m = sim.control.bus.value("sensors/pose")
                raw.append(m[1]["position"][0] - truth.p_ned[0])
            return out

        ekf.step = step
        r = sim.run()
    assert r.error is None
    assert np.std(errs) < 0.6 * np.std(raw)  # filtered position is better than the measurement
    assert np.max(np.linalg.norm(r.data[r.times > 40, 0:2], axis=1)) < 0.6  # DP on the estimate holds


def test_ekf_with_mounted_navigation_sensors_closes_the_path_loop():
    """USBL (1 Hz), DVL, depth cell, heading reference and IMU at Minerva's mounts, the path controller
    on the estimate: the 0.2 m lever arm of the depth cell (and the USBL's 0.4 m) do not bias the
    estimate, and roll, pitch and heading come out within a fraction of a degree."""
    s = load_scenario("lawnmower_ekf", ["simulation.duration=150"])
    rows = []
    with Simulation(s) as sim:
        ekf = next(slot.module for slot in sim.control.slots if slot.module.type_name == "ekf")
        orig = ekf.step

        def step(t, ins):
            out = orig(t, ins)
            truth, est = sim.control.bus.value("nav/truth"), out["estimate"]
            cell = sim.control.bus.value("sensors/depth")[1]["depth"][0] if t > 0 else math.nan
            rows.append([t, *(est.p_ned - truth.p_ned), *np.arctan2(np.sin(est.euler - truth.euler),
                                                                     np.cos(est.euler - truth.euler)),
                         cell - truth.p_ned[2]])
            return out

        ekf.step = step
        r = sim.run()
    assert r.error is None
    e = np.array(rows)
    e = e[e[:, 0] > 20]
    assert abs(np.mean(e[:, 7]) - 0.2) < 0.02  # the depth cell reads 0.2 m deeper than the CO ...
    assert abs(np.mean(e[:, 3])) < 0.01 and np.max(np.abs(e[:, 3])) < 0.03  # ... the estimate does not
    assert np.sqrt(np.mean(np.sum(e[:, 1:3] ** 2, axis=1))) < 0.15  # horizontal position RMS [m]
    assert np.max(np.abs(e[:, 4:7])) < math.radians(2.0) and np.max(np.abs(e[:, 4:6])) < math.radians(0.3)
    assert np.max(paths.distance_to_path(r.data[:, 0:2], r.path[:, :2])) < 1.5  # the loop holds


# ---- plug-ins -----------------------------------------------------------------------------------

def test_example_plugin_runs_from_a_copy(tmp_path):
    shutil.copytree(ROOT / "examples/custom_controller", tmp_path / "ex")
    p = subprocess.run([sys.executable, "-m", "bulletrov", "run", str(tmp_path / "ex/scenario.yaml"), "--out",
                        str(tmp_path / "o"), "--no-plots", "--no-progress", "--set", "simulation.duration=60"],
                       capture_output=True, text=True, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    import json

    final = json.loads((tmp_path / "o/summary.json").read_text())["final_state"]
    assert abs(math.degrees(final["yaw"]) - 45) < 2 and abs(final["down"] - 8) < 0.1


def test_example_controller_as_a_block():
    sys.path.insert(0, str(ROOT / "examples/custom_controller"))
    try:
        from my_controller import HeadingDepthHold
    finally:
        sys.path.pop(0)
    ctrl = HeadingDepthHold("hold", {"heading_deg": 90}, ctx())
    out = ctrl.step(0.0, {"nav": nav()})
    assert out["rpm"][3] > out["rpm"][4]  # turning to starboard: the port main thruster pushes harder


BAD = {
    "missing file": ("nothere.py:X", None, 2, "not found"),
    "import error": ("bad.py:X", "import nosuchmodule_xyz\n", 2, "cannot import"),
    "wrong base": ("bad.py:X", "class X:\n    pass\n", 2, "not a subclass"),
    "no class": ("bad.py:Y", "x = 1\n", 2, "no class"),
    "raises": ("bad.py:X", "from bulletrov.control import Module\nclass X(Module):\n    outputs = {'rpm': 'rpm/x'}\n"
               "    def step(self, t, inputs):\n        raise RuntimeError('boom')\n", 1, "raised RuntimeError: boom"),
    "wrong rpm length": ("bad.py:X", "from bulletrov.control import Module\nclass X(Module):\n"
                         "    outputs = {'rpm': 'rpm/x'}\n    def step(self, t, inputs):\n        return {'rpm': [1, 2]}\n",
                         2, "shape (2,)"),
    "non-finite rpm": ("bad.py:X", "from bulletrov.control import Module\nclass X(Module):\n"
                       "    outputs = {'rpm': 'rpm/x'}\n    def step(self, t, inputs):\n"
                       "        return {'rpm': [0, 0, 0, float('nan') if t > 0.15 else 500, 500]}\n",
                       1, "module mine published a non-finite RPM at t = 0.2 s"),
    "parameter model": ("bad.py:X", "from bulletrov.control import Module\nfrom bulletrov.fields import Number, Strict\n"
                        "class P(Strict):\n    gain: Number\nclass X(Module):\n    Params = P\n"
                        "    outputs = {'rpm': 'rpm/x'}\n", 2, "control.modules.0.gain: missing required key"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_plugins_give_one_line(tmp_path, case):
    spec, code, exit_code, what = BAD[case]
    if code is not None:
        (tmp_path / "bad.py").write_text(code)
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({"simulation": {"duration": 5}, "control": {
        "thrusters": "rpm/x", "modules": [{"type": spec, "name": "mine", "rate": 10}]}}))
    out = tmp_path / "o"
    p = subprocess.run([sys.executable, "-m", "bulletrov", "run", str(tmp_path / "s.yaml"), "--out", str(out),
                        "--no-plots", "--no-progress"], capture_output=True, text=True)
    err = stderr_lines(p.stderr)
    assert p.returncode == exit_code, p.stderr
    assert len(err) == 1 and what in err[0] and "Traceback" not in p.stderr
    assert ("mine" in err[0]) or ("control.modules.0" in err[0])
    if exit_code == 2 and case in ("missing file", "import error", "wrong base", "no class", "parameter model"):
        assert not out.exists()
    else:  # stopped while running: the log so far is kept
        assert (out / "timeseries.csv").is_file() and (out / "summary.json").is_file()


def mean_cross_track_after(scenario_name, t_from):
    with Simulation(load_scenario(scenario_name)) as sim:
        r = sim.run()
        path = r.path
        log = r.control_log
    reach = np.linalg.norm(r.data[:, 0:2] - path[-1, :2], axis=1)
    t_end = r.times[int(np.argmin(reach))]
    sel = (log[:, 0] > t_from) & (log[:, 0] < t_end)
    return float(np.mean(np.abs(log[sel, 5]))), float(reach.min())


def test_sideslip_compensation_removes_the_current_offset_on_a_straight_line():
    """Thesis Fig. 5.22: with 0.05 m/s across the line, LOS A settles beside it, at about
    lookahead * tan(asin(c / U)) = 5 m * 0.1 = 0.5 m; LOS B (sideslip compensated) gets back on it."""
    e_a, reach_a = mean_cross_track_after("straight_current_los_a", 100.0)
    e_b, reach_b = mean_cross_track_after("straight_current_los_b", 100.0)
    assert 0.3 < e_a < 0.7
    assert e_b < 0.4 * e_a
    assert reach_a < 2.5 and reach_b < 2.5


def rms_distance_to_path(scenario_name):
    """RMS horizontal distance [m] of the track (1 s samples) to the path until the closest approach to
    the last waypoint, and that approach [m]."""
    with Simulation(load_scenario(scenario_name)) as sim:
        r = sim.run()
        path = r.path
    reach = np.linalg.norm(r.data[:, 0:2] - path[-1, :2], axis=1)
    end = int(np.argmin(reach))
    d = paths.distance_to_path(r.data[:end:10, 0:2], path[:, :2])
    return float(np.sqrt(np.mean(d**2))), float(reach.min())


def test_sideslip_compensation_halves_the_lawn_mower_error_in_a_cross_current():
    """Thesis Fig. 5.21b/c: 0.05 m/s to the east across the 40 m legs. LOS A crabs by keeping an offset
    (about lookahead * tan(asin(c / U)) = 0.5 m on each long leg); LOS B, compensating the sideslip, stays
    on the path: at most half LOS A's RMS distance, and it reaches the last waypoint."""
    rms_a, _ = rms_distance_to_path("lawnmower_current_los_a")
    rms_b, reach_b = rms_distance_to_path("lawnmower_current_los_b")
    assert rms_a > 0.35  # the offset LOS A cannot remove
    assert rms_b <= 0.5 * rms_a
    assert reach_b < 2.0  # inside the circle of acceptance of the last waypoint


def test_sideslip_compensation_does_not_hurt_on_a_curved_path():
    """Thesis scenarios 1 and 2 (sine, no current): Minerva skids outwards in every bend (~0.15 m/s at
    r = 0.05 rad/s), which a sideslip estimate must not take for current. LOS B predicts the skid with
    the sway model and follows the sine at least as well as LOS A (measured: 0.23 against 0.39 m RMS)."""
    rms_a, _ = rms_distance_to_path("thesis_scenario_2")
    rms_b, reach_b = rms_distance_to_path("thesis_scenario_1")
    assert rms_b <= rms_a and reach_b < 2.0


def test_line_and_arc_smoothing():
    lm = paths.lawn_mower(np.zeros(3), 0.0, 40, 10, 2)  # (0,0) (40,0) (40,10) (0,10)
    a = paths.line_and_arc(lm, radius=8.0, spacing=0.5)  # a 10 m shift allows at most a 5 m radius
    assert np.allclose(a[0], lm[0]) and np.allclose(a[-1], lm[-1])
    assert np.all(np.linalg.norm(np.diff(a[:, :2], axis=0), axis=1) > 1e-9)  # no repeated points
    # the U-turn is a half circle of radius 5 about (35, 5)
    turn = a[(a[:, 0] > 35.0 + 1e-6)]
    assert np.allclose(np.linalg.norm(turn[:, :2] - [35.0, 5.0], axis=1), 5.0, atol=1e-9)
    assert abs(turn[:, 0].max() - 40.0) < 1e-6


def test_two_modules_of_one_type_need_their_own_topics(tmp_path, capsys):
    base = {"simulation": {"duration": 2}, "control": {"thrusters": "rpm/path", "modules": [
        {"type": "planner", "rate": 1, "path": {"type": "straight", "length": 20}},
        {"type": "los_b", "name": "slow", "rate": 10, "speed": 0.3},
        {"type": "los_b", "name": "fast", "rate": 10, "speed": 0.6},
        {"type": "path_controller", "rate": 10, "inputs": {"guidance": "guidance/fast"}}]}}
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(base))
    assert main(["run", str(tmp_path / "s.yaml"), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    assert "both publish on 'guidance/los_b'" in capsys.readouterr().err
    base["control"]["modules"][2]["outputs"] = {"guidance": "guidance/fast"}
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(base))
    with Simulation(load_scenario(tmp_path / "s.yaml")) as sim:
        sim.run()
        assert sim.control.bus.value("guidance/fast").speed == 0.6
        assert sim.control.bus.value("guidance/los_b").speed == 0.3


BAD_PARAMS = {  # module entry edit -> (key, words of the message)
    "typo": ({"los_b": {"lookahed": 3}}, "control.modules.1.lookahed", "unknown key"),
    "not positive": ({"los_b": {"lookahead": 0}}, "control.modules.1.lookahead", "must be positive, got 0"),
    "not a number": ({"los_b": {"speed": "fast"}}, "control.modules.1.speed", "expected a number"),
    "gain typo": ({"path_controller": {"gains": {"heading": {"kpp": 1}}}},
                  "control.modules.2.gains.heading.kpp", "unknown key"),
    "dp gains": ({"dp": {"gains": {"kp": [1, 2, 3]}}}, "control.modules.3.gains.kp", "expected 4 numbers"),
    "path shape": ({"planner": {"path": {"type": "circle"}}}, "control.modules.0.path.type", "'lawn_mower'"),
    "path key": ({"planner": {"path": {"type": "straight", "lenght": 20}}}, "control.modules.0.path.lenght",
                 "unknown key"),
    "ekf std": ({"ekf": {"measurement_std": {"pose": {"positon": 0.1}}}},
                "control.modules.4.measurement_std.pose.positon", "position"),
    "hold and setpoint": ({"dp": {"setpoint": {"hold_at_switch": True, "heading_deg": 3}}},
                          "control.modules.3.setpoint.hold_at_switch", "either"),
    "nested typo": ({"los_b": {"params": {"lookahed": 3}}}, "control.modules.1.params.lookahed", "unknown key"),
    "given twice": ({"los_b": {"lookahead": 4, "params": {"lookahead": 3}}}, "control.modules.1.params.lookahead",
                    "given both"),
}


@pytest.mark.parametrize("case", sorted(BAD_PARAMS))
def test_bad_module_parameters_give_one_line(tmp_path, capsys, case):
    edit, key, words = BAD_PARAMS[case]
    modules = [{"type": "planner", "rate": 1, "path": {"type": "straight", "length": 20}},
               {"type": "los_b", "rate": 10}, {"type": "path_controller", "rate": 10}, {"type": "dp", "rate": 10},
               {"type": "ekf", "rate": 10, "sensors": []}]
    for m in modules:
        m.update(edit.get(m["type"], {}))
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({"simulation": {"duration": 1}, "control": {
        "thrusters": "rpm/path", "modules": modules}}))
    out = tmp_path / "o"
    assert main(["run", str(tmp_path / "s.yaml"), "--out", str(out), "--no-progress"]) == 2
    err = stderr_lines(capsys.readouterr().err)
    assert len(err) == 1 and f"s.yaml: {key}: " in err[0] and words in err[0], err
    assert not out.exists()


def test_module_parameters_may_be_nested_under_params(tmp_path):
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({"simulation": {"duration": 0.5}, "control": {
        "thrusters": "rpm/path", "modules": [
            {"type": "planner", "rate": 1, "params": {"path": {"type": "straight", "length": 20}}},
            {"type": "los_b", "rate": 10, "params": {"lookahead": 3.0, "speed": 0.4}},
            {"type": "path_controller", "rate": 10}]}}))
    with Simulation(load_scenario(tmp_path / "s.yaml")) as sim:
        los = sim.control.slots[1].module
        assert los.settings.lookahead == 3.0 and los.speed == 0.4


def test_planner_count_gives_that_many_waypoints():
    from bulletrov.control.params import PathSpec
    from bulletrov.control.planners import make_path

    start = np.array([0.0, 0.0, 5.0])
    for spec, end in ((dict(type="sine", length=80, amplitude=5, wavelength=40, count=200), [80, 0, 5]),
                      (dict(type="straight", to_ned=[0, 120, 5], count=25), [0, 120, 5]),
                      (dict(type="spiral", radius=10, turns=2, depth_change=5, count=200), [0, 0, 10])):
        wp = make_path(PathSpec.model_validate(spec), start, 0.0)
        assert len(wp) == spec["count"] and np.allclose(wp[-1], end, atol=1e-9)


@pytest.mark.parametrize("edit, key", [
    ({"thrusters": "rpm/pth"}, "control.thrusters"),
    ({"modules.2.inputs": {"guidance": "guidance/los_c"}}, "control.modules.2.inputs.guidance"),
    ({"modules.1.type": "los_a"}, "control.modules.1"),  # reads 'waypoints': no waypoint publisher
    ({"modules.3.sensors": ["sensors/sonar"]}, "control.modules.3.sensors"),
    ({"switches": [{"t": 5, "thrusters": "rpm/dpp"}]}, "control.switches.0.thrusters"),
])
def test_a_topic_nobody_publishes_is_a_configuration_error(tmp_path, capsys, edit, key):
    """A typo in a topic name would leave a module reading None for the whole run: refused at load."""
    control = {"thrusters": "rpm/path", "modules": [
        {"type": "planner", "rate": 1, "path": {"type": "straight", "length": 20}},
        {"type": "los_b", "rate": 10}, {"type": "path_controller", "rate": 10},
        {"type": "ekf", "rate": 10, "sensors": []}], "switches": []}
    for k, v in edit.items():
        parts = k.split(".")
        node = control
        for part in parts[:-1]:
            node = node[int(part)] if isinstance(node, list) else node[part]
        node[parts[-1]] = v
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({"simulation": {"duration": 1}, "control": control}))
    assert main(["run", str(tmp_path / "s.yaml"), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    err = stderr_lines(capsys.readouterr().err)
    assert len(err) == 1 and f"s.yaml: {key}: " in err[0] and "nothing publishes" in err[0], err
    assert not (tmp_path / "o").exists()


def test_ekf_estimates_the_current_from_the_dvl_water_track():
    """lawnmower_ekf: 0.05 m/s to the east; bottom and water track together give the current (to 5 mm/s
    after 30 s), the estimate carries it, and LOS B on it follows the path better than on the truth's
    filtered sway (measured 0.107 against 0.164 m RMS)."""
    with Simulation(load_scenario("lawnmower_ekf", ["simulation.duration=150"])) as sim:
        ekf = next(slot.module for slot in sim.control.slots if slot.module.type_name == "ekf")
        orig, seen = ekf.step, []

        def step(t, ins):
            out = orig(t, ins)
            seen.append((t, out["estimate"].current_ned))
            return out

        ekf.step = step
        sim.run()
    late = np.array([c for t, c in seen if t > 30 and c is not None])
    assert len(late) > 1000 and np.max(np.abs(late - [0.0, 0.05, 0.0]), axis=0).max() < 0.005


def test_graph_layout_layers_by_longest_path():
    from bulletrov.recording.graph import COLUMN_WIDTH, layered_layout

    pos = layered_layout([("nav", "ekf"), ("ekf", "est"), ("est", "ctrl"), ("nav", "ctrl"), ("ctrl", "rpm"),
                          ("rpm", "ctrl")])  # with a feedback edge: must still terminate
    assert pos["nav"][0] == 0.0 and pos["ekf"][0] == COLUMN_WIDTH and pos["est"][0] == 2 * COLUMN_WIDTH
    assert pos["ctrl"][0] > pos["est"][0]  # one layer right of its furthest predecessor
    assert len(set(pos.values())) == len(pos)  # no two nodes on one spot


def test_ekf_compensates_a_late_usbl():
    """A USBL fix arriving 1 s late at 0.5 m/s is 0.5 m behind: the EKF compares it with its state carried
    back by 1 s and keeps the along-track error small (measured 0.03 m; taken as current, 0.47 m)."""
    sets = ["world=flat_seabed", "simulation.duration=90", "environment.current_ned=[0,0,0]",
            "sensors=[{type: usbl, rate: 1, latency: 1.0}, {type: dvl, rate: 5}, {type: heading, rate: 10},"
            " {type: depth, rate: 10}]",
            "control.modules=[{type: planner, rate: 1, path: {type: straight, length: 100}},"
            " {type: ekf, rate: 10, sensors: [sensors/usbl, sensors/dvl, sensors/heading, sensors/depth]},"
            " {type: los_b, rate: 10, lookahead: 5.0, kd: 1.0}, {type: path_controller, rate: 10}]"]
    with Simulation(load_scenario("lawnmower_ekf", sets)) as sim:
        ekf = next(slot.module for slot in sim.control.slots if slot.module.type_name == "ekf")
        orig, err = ekf.step, []

        def step(t, ins):
            out = orig(t, ins)
            err.append((t, out["estimate"].p_ned[0] - sim.control.bus.value("nav/truth").p_ned[0]))
            return out

        ekf.step = step
        sim.run()
    e = np.array(err)
    assert abs(np.mean(e[e[:, 0] > 30, 1])) < 0.1
