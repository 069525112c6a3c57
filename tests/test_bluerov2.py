"""The BlueROV2 Heavy (shared/reference/bluerov2-heavy.md) and the command thrust model it brought.

Expected numbers come from the reference data (von Benzon et al. 2022, the T200 datasheet), solved by
hand here, never from the simulator's own output."""

import math

import numpy as np
import pytest
import yaml
from scipy.signal import residue

from bulletrov import thrusters as th
from bulletrov.actuators.thrust_forces import ThrustForces
from bulletrov.cli import main
from bulletrov.config import EnvironmentConfig, load_scenario, load_vehicle
from bulletrov.control.allocation import ThrustAllocator
from bulletrov.control.paths import distance_to_path
from bulletrov.errors import ConfigError
from bulletrov.resources import data_dir
from conftest import run_scenario
from bulletrov.stability import max_thrust_wrench
from bulletrov.urdf import inertial_flu
from bulletrov.urdf_geometry import hull_extent
from bulletrov.config import build_vehicle_model
from conftest import read_inertial, run, stderr_lines
from test_engines import assert_engines_agree

ENGINES = ["bullet", "reference"]
FRESH = {"water_density": 1000.0, "gravity": 9.82}  # the paper's pool
# the reference file's geometry (body FRD): positions [m] and thrust directions
POSITIONS = np.array([[0.156, 0.111, 0.085], [0.156, -0.111, 0.085], [-0.156, 0.111, 0.085], [-0.156, -0.111, 0.085],
                      [0.120, 0.218, 0], [0.120, -0.218, 0], [-0.120, 0.218, 0], [-0.120, -0.218, 0]])
S = 0.7071
DIRECTIONS = np.array([[S, -S, 0], [S, S, 0], [-S, -S, 0], [-S, S, 0], [0, 0, -1], [0, 0, -1], [0, 0, -1], [0, 0, -1]])
# the paper's thrust curve (eq. 18) and thruster dynamics (eq. 19)
CURVE = [-140.3, 0, 389.9, 0, -404.1, 0, 176.0, 0, 8.9, 0]
K_NUM, K_DEN = [6136.0, 108700.0], [1.0, 89.0, 9258.0, 108700.0]
# identified damping (Table A1): linear and quadratic, surge, sway, heave
D_L = {"u": 13.7, "v": 0.0, "w": 33.0}
D_Q = {"u": 141.0, "v": 217.0, "w": 190.0}
EXCESS_WEIGHT = 13.5 * 9.82 - 1000.0 * 9.82 * 0.0134  # W - B in the pool [N], +0.98


def model(name="bluerov2_heavy"):
    return build_vehicle_model(load_vehicle(name), EnvironmentConfig(**FRESH))


def bluerov(engine, vehicle="bluerov2_heavy", **sections):
    return run(engine, vehicle=vehicle, environment=dict(FRESH), **sections)


def test_vehicle_file_is_the_identified_set():
    m = model()
    h = m.hydro
    assert h.mass == 13.5 and np.allclose(np.diag(h.inertia_co), [0.26, 0.23, 0.37])
    assert np.allclose(h.r_g, 0) and np.allclose(h.r_b, [0, 0, -0.01])
    assert np.allclose(np.diag(h.m_a), [6.36, 7.12, 18.68, 0.189, 0.135, 0.222])
    assert np.allclose(np.diag(h.d_lin), [13.7, 0, 33.0, 0, 0.8, 0])
    assert np.allclose(np.diag(h.d_quad), [141, 217, 190, 1.19, 0.47, 1.5])
    assert math.isclose(h.weight - h.buoyancy, EXCESS_WEIGHT, rel_tol=1e-12)  # slightly heavy in the pool
    sea = build_vehicle_model(load_vehicle("bluerov2_heavy"), EnvironmentConfig(water_density=1025, gravity=9.81))
    assert 2.2 < sea.hydro.buoyancy - sea.hydro.weight < 2.4  # 2.3 N buoyant in sea water


def test_allocation_is_the_geometry_columns():
    """T = [d; r x d] of the reference geometry; spot values of the reference file."""
    d = DIRECTIONS / np.linalg.norm(DIRECTIONS, axis=1)[:, None]
    expected = np.vstack([d.T, np.cross(POSITIONS, d).T])
    for name in ("bluerov2_heavy", "bluerov2_heavy_benchmark"):
        t = model(name).thrusters.allocation
        assert np.allclose(t, expected, atol=1e-12)
    t = model().thrusters.allocation
    assert np.allclose(np.abs(t[5, :4]), 0.1888, atol=5e-5)  # yaw arm of the horizontals
    assert np.allclose(np.abs(t[3, 4:]), 0.218) and np.allclose(np.abs(t[4, 4:]), 0.120)
    # hand value of thruster 1: r x d = (0.085 s, 0.085 s, -(0.156 + 0.111) s), s = 1/sqrt(2)
    s = 1 / math.sqrt(2)
    assert np.allclose(t[3:, 0], [0.085 * s, 0.085 * s, -0.267 * s], atol=1e-12)


def test_full_command_forward_gives_four_f1_cos45():
    """Benchmark variant: the four horizontals at full command, each pushing forward, give 4 F(1) cos 45
    of surge force (F(1) = 30.4 N) and nothing else, once the thruster dynamics have settled."""
    f1 = sum(CURVE)  # F(1) = the sum of the coefficients
    assert math.isclose(f1, 30.4, rel_tol=1e-12)
    expected_x = 4 * f1 * math.cos(math.radians(45))
    cmd = [1.0, 1.0, -1.0, -1.0, 0, 0, 0, 0]  # 3 and 4 point aft: a negative command pushes them forward
    x = np.zeros(13)
    x[3] = 1.0
    tau, _, thrust = ThrustForces(model("bluerov2_heavy_benchmark"), np.zeros(3)).wrench(x, np.array(cmd))
    assert np.allclose(np.abs(thrust[:4]), f1, rtol=1e-12)
    assert math.isclose(tau[0], expected_x, rel_tol=1e-12)  # the file's (0.7071, 0.7071) normalised: 45 deg
    assert np.allclose(tau[[1, 2, 3, 5]], 0.0, atol=1e-9)
    assert math.isclose(tau[4], 4 * f1 * 0.085 / math.sqrt(2), rel_tol=1e-12)  # 8.5 cm below the CG: pitch
    for engine in ENGINES:  # in the engines: through the dynamics, held on the vehicle by the wrench
        r = bluerov(engine, vehicle="bluerov2_heavy_benchmark", simulation={"duration": 1.0},
                    inputs={"command": cmd})
        tau_x = r.data[:, r.layout.tau][:, 0]
        assert math.isclose(tau_x[-1], expected_x, rel_tol=1e-6), engine
        assert r.columns[13:21] == [f"command_{i}" for i in range(1, 9)]


def test_t200_datasheet_thrust_at_max_rpm():
    """Default model: K_T fitted to the datasheet; at 3533 RPM a horizontal gives the datasheet's 51.4 N
    within the fit's 2 %, and the horizontals forward give 4 F cos 45 of surge force."""
    m = model()
    assert model().command_name == "rpm" and np.all(m.thrusters.max_rpm == 3533)
    x = np.zeros(13)
    x[3] = 1.0
    tau, rpm, thrust = ThrustForces(m, np.zeros(3)).wrench(x, np.array([9999, 3533, -3465, -3465, 0, 0, 0, 0.0]))
    assert rpm[0] == 3533 and abs(thrust[0] - 51.4) <= 0.02 * 51.4
    assert abs(-thrust[2] - 39.9) <= 0.02 * 39.9  # reverse at its datasheet speed
    assert math.isclose(tau[0], (thrust[0] + thrust[1] - thrust[2] - thrust[3]) / math.sqrt(2), rel_tol=1e-12)


def test_thruster_dynamics_step_response_is_the_transfer_function():
    """Benchmark variant, a full-command step on thruster 1 from rest: the logged thrust equals F(1) times
    the step response of K(s) at every sample time (partial fractions, by hand), on both engines."""
    r_, p_, _ = residue(K_NUM, np.polymul(K_DEN, [1.0, 0.0]))  # K(s)/s

    def step(t):
        return np.real(sum(ri * np.exp(pi * t) for ri, pi in zip(r_, p_)))

    f1 = 30.4
    for engine in ENGINES:
        r = bluerov(engine, vehicle="bluerov2_heavy_benchmark", simulation={"duration": 0.5},
                    inputs={"command": [1.0, 0, 0, 0, 0, 0, 0, 0]})
        thrust = r.column("thrust_1")
        assert thrust[0] == 0.0  # strictly proper: nothing yet in the first step
        assert np.allclose(thrust, f1 * step(r.times), rtol=1e-9, atol=1e-9 * f1), engine
        assert np.all(r.column("command_1") == 1.0)
        # the tail is the real pole's: time constant 76 ms (the complex pair has decayed by 0.3 s)
        i, j = int(np.searchsorted(r.times, 0.3 - 1e-9)), int(np.searchsorted(r.times, 0.45 - 1e-9))
        ratio = (f1 - thrust[j]) / (f1 - thrust[i])
        assert math.isclose(-0.15 / math.log(ratio), 0.076, rel_tol=0.01), engine


def test_discretisation_is_exact_at_any_step():
    """ZOH of K(s) at dt = 0.05 s (coarser than the dynamics): still the sampled step response."""
    dyn = th.discrete_dynamics(np.array(K_NUM), np.array(K_DEN), 0.05)
    assert int(dyn[0]) == 3
    r_, p_, _ = residue(K_NUM, np.polymul(K_DEN, [1.0, 0.0]))
    x = np.zeros(3)
    for k in range(40):
        y = th.state_space_step(dyn, x, 1.0, True)
        assert math.isclose(y, np.real(sum(ri * np.exp(pi * 0.05 * k) for ri, pi in zip(r_, p_))), abs_tol=1e-12)
    assert np.array_equal(th.discrete_dynamics(None, None, 0.01), [0.0, 1.0])


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("dof,force", [("u", 20.0), ("u", -8.0), ("v", 20.0), ("v", -5.0), ("w", 20.0), ("w", -15.0)])
def test_steady_speed_under_constant_body_force(engine, dof, force):
    """Thrusters off, a constant body force: the speed settles where d_l s + d_q s |s| = force. Solved by
    hand from the identified damping. Heave: the vehicle as shipped, the excess weight W - B added to the
    force. Surge and sway: trimmed neutral (B = W), since sinking at its 0.98 N would couple them through
    the Munk moment (X_udot != Z_wdot pitches it, and the weight then has a surge component)."""
    k = "uvw".index(dof)
    wrench = [0.0] * 6
    wrench[k] = force
    vehicle = "bluerov2_heavy" if dof == "w" else {"base": "bluerov2_heavy", "volume": None,
                                                     "buoyancy": 13.5 * 9.82}
    r = bluerov(engine, vehicle=vehicle, simulation={"duration": 20}, inputs={"wrench_body": wrench})
    total = force + (EXCESS_WEIGHT if dof == "w" else 0.0)
    dl, dq = D_L[dof], D_Q[dof]
    sign = math.copysign(1.0, total)
    expected = sign * (-dl + math.sqrt(dl * dl + 4 * dq * abs(total))) / (2 * dq)
    s = r.column(dof)
    assert math.isclose(s[-1], expected, rel_tol=1e-4), (s[-1], expected)
    assert np.ptp(s[-500:]) < 1e-6  # steady


@pytest.mark.parametrize("scenario", ["bluerov2_demo", "bluerov2_benchmark_demo"])
def test_bullet_matches_reference_on_a_turning_manoeuvre(scenario):
    """The shipped open-loop demos (pitched, rolled, circling): Bullet within 1 % of the path of the
    reference engine, attitude within 0.5 deg, velocities within 2 % of their peaks."""
    runs = [run_scenario(load_scenario(scenario), engine=e) for e in ENGINES]
    assert_engines_agree(*runs)
    b = runs[1]
    yaw = np.unwrap(b.euler()[:, 2])
    assert np.ptp(yaw) > math.radians(180) and np.max(np.abs(b.euler()[:, 1])) > math.radians(10)  # it turns


def test_allocator_inverts_both_thrust_models():
    """A feasible wrench -> commands -> the steady thrusters give that wrench back."""
    tau = np.array([20.0, 5.0, -10.0, 0.5, 0.3, 1.0])
    x = np.zeros(13)
    x[3] = 1.0
    for name in ("bluerov2_heavy", "bluerov2_heavy_benchmark"):
        m = model(name)
        cmd = ThrustAllocator(m.thrusters, m.water_density).rpm(tau, np.zeros(6))
        got, _, _ = ThrustForces(m, np.zeros(3)).wrench(x, cmd)
        assert np.allclose(got, tau, atol=1e-6), name
    m = model("bluerov2_heavy_benchmark")
    a = ThrustAllocator(m.thrusters, m.water_density)
    lo, hi = a.thrust_limits(np.zeros(6))
    peak = max(np.polyval(CURVE, c) for c in np.linspace(0, 1, 100001))  # 30.62 N at c = 0.97
    assert np.allclose(hi, peak, rtol=1e-5) and np.allclose(lo, -peak, rtol=1e-5)
    # the rising branch: 30.5 N is reached below c = 0.97, never on the falling part beyond
    c = th.command_for_thrust(30.5, m.thrusters, 0)
    assert c < 0.972 and math.isclose(np.polyval(CURVE, c), 30.5, rel_tol=1e-9)
    assert th.command_for_thrust(-5.0, m.thrusters, 0) == -th.command_for_thrust(5.0, m.thrusters, 0)


def test_max_thrust_wrench_of_the_command_curve():
    m = model("bluerov2_heavy_benchmark")
    peak = max(np.polyval(CURVE, c) for c in np.linspace(0, 1, 100001))
    w = max_thrust_wrench(m.thrusters, m.water_density)
    assert math.isclose(w[0], 4 * peak * S, rel_tol=1e-5) and math.isclose(w[2], 4 * peak, rel_tol=1e-5)
    # the datasheet model: K_T(0) rho n^2 D^4 at 3533 RPM forward for the verticals
    kt = build_vehicle_model(load_vehicle("bluerov2_heavy"), EnvironmentConfig(**FRESH))
    f_max = 0.4395 * 1000 * (3533 / 60) ** 2 * 0.076**4
    assert math.isclose(max_thrust_wrench(kt.thrusters, 1000.0)[2], 4 * f_max, rel_tol=1e-12)


def test_urdf_hull_guards_and_inertial():
    """Collision boxes give a 0.38 m tall hull, 0.20 m below the CO; a guard box at every thruster."""
    path = data_dir("urdf") / "bluerov2_heavy.urdf"
    bottom, height = hull_extent(path)
    assert math.isclose(height, 0.38, abs_tol=1e-9) and math.isclose(bottom, 0.20, abs_tol=1e-9)
    import xml.etree.ElementTree as ET

    link = ET.parse(path).getroot().find("link")
    guards = {c.get("name"): [float(v) for v in c.find("origin").get("xyz").split()]
              for c in link.findall("collision") if c.get("name", "").startswith("guard_")}
    for i, r in enumerate(POSITIONS):
        assert np.allclose(guards[f"guard_{i + 1}"], [r[0], -r[1], -r[2]])  # FRD -> FLU
    m = model()
    xyz, mass, inertia = read_inertial(path)
    cog, mass_v, inertia_v = inertial_flu(m)
    assert np.allclose(xyz, cog) and mass == mass_v and np.allclose(inertia, inertia_v, atol=1e-12)


def test_command_table_in_pwm_microseconds():
    """A command curve given as the T200 datasheet table in ArduSub PWM: linear between the points,
    the dead band at zero."""
    pwm = [1100, 1200, 1300, 1400, 1472, 1528, 1600, 1700, 1800, 1900]
    thrust = [-39.9, -26.6, -14.1, -4.7, 0, 0, 5.9, 17.9, 33.5, 51.4]
    v = load_vehicle({"base": "bluerov2_heavy", "thrusters": {"model": "command",
                                                               "command": {"table": {"pwm_us": pwm, "thrust": thrust}}}})
    tp = build_vehicle_model(v, EnvironmentConfig(**FRESH)).thrusters
    for us, f in zip(pwm, thrust):
        assert math.isclose(th.curve_thrust(tp.curve_kind, tp.curve, (us - 1500) / 400), f, abs_tol=1e-12)
    assert math.isclose(th.curve_thrust(tp.curve_kind, tp.curve, (1750 - 1500) / 400), (17.9 + 33.5) / 2)
    assert th.curve_thrust(tp.curve_kind, tp.curve, 0.05) == 0.0 and th.curve_thrust(tp.curve_kind, tp.curve, 2) == 51.4


@pytest.mark.parametrize("thrusters,key", [
    ({"model": "command"}, "thrusters.command"),
    ({"model": "command", "command": {"polynomial": [-1.0, 0.0]}}, "thrusters.command.polynomial"),
    ({"model": "command", "command": {"polynomial": [1.0, 0.5]}}, "thrusters.command.polynomial"),
    ({"model": "command", "command": {"polynomial": [1.0, 0], "dynamics": {"numerator": [2.0],
                                                                           "denominator": [1.0, 1.0]}}},
     "thrusters.command.dynamics.numerator"),
    ({"model": "command", "command": {"polynomial": [1.0, 0], "dynamics": {"numerator": [1.0],
                                                                           "denominator": [1.0, -1.0]}}},
     "thrusters.command.dynamics.denominator"),
    ({"allocation": [[1.0]] * 6}, "thrusters.allocation"),
    ({"directions": [[1.0, 0, 0]]}, "thrusters.directions"),
    ({"directions": [[0.0, 0, 0]] * 8}, "thrusters.directions"),
])
def test_bad_thruster_sections_are_one_line_errors(thrusters, key):
    with pytest.raises(ConfigError) as e:
        load_vehicle({"base": "bluerov2_heavy", "thrusters": thrusters}, file_label="v.yaml")
    assert f"v.yaml: vehicle.{key}:" in str(e.value) and "\n" not in str(e.value)


def test_kt_model_needs_its_keys(tmp_path, capsys):
    f = tmp_path / "v.yaml"
    f.write_text(f"name: x\nurdf: {data_dir('urdf') / 'bluerov2_heavy.urdf'}\nmass: 1\ninertia_co: "
                 "[[1,0,0],[0,1,0],[0,0,1]]\ncog: [0,0,0]\ncob: [0,0,0]\nvolume: 0.001\nadded_mass: [0,0,0,0,0,0]\n"
                 "linear_damping: [1,1,1,1,1,1]\nquadratic_damping: [0,0,0,0,0,0]\nthrusters:\n"
                 "  positions: [[0,0,0]]\n  directions: [[1,0,0]]\n  diameter: 0.1\n")
    s = tmp_path / "s.yaml"
    s.write_text(f"vehicle: {f}\n")
    assert main(["run", str(s), "--out", str(tmp_path / "out"), "--no-plots", "--no-progress"]) == 2
    err = stderr_lines(capsys.readouterr().err)
    assert len(err) == 1 and "thrusters.kt_forward: missing required key (thruster model 'kt')" in err[0]


def test_pack_unpack_command_round_trip():
    tp = model("bluerov2_heavy_benchmark").thrusters
    buf = th.pack_thrusters(tp)
    assert buf[th.PACKED_MODEL] == th.MODEL_COMMAND
    cv = th.unpack_command(buf)
    for f in th.CommandView._fields:
        assert np.array_equal(getattr(cv, f), getattr(tp, f)), f
    kv = th.unpack_thrusters(buf)
    for f in th.KtView._fields:
        assert np.array_equal(getattr(kv, f), getattr(tp, f)), f


def test_inputs_command_is_inputs_rpm():
    """``inputs.command`` (and a schedule entry's ``command``) is the same key as ``rpm``; both at once
    are a one-line error."""
    from bulletrov.config import load_scenario_dict

    sc = load_scenario_dict({"vehicle": "bluerov2_heavy_benchmark",
                             "inputs": {"command": [0.5] * 8, "schedule": [{"t": 1.0, "command": [0.1] * 8}]}})
    assert sc.config.inputs.rpm == [0.5] * 8 and sc.config.inputs.schedule[0].rpm == [0.1] * 8
    with pytest.raises(ConfigError, match="inputs.command: give 'rpm' or 'command'"):
        load_scenario_dict({"vehicle": "bluerov2_heavy", "inputs": {"rpm": [0] * 8, "command": [0] * 8}})
    with pytest.raises(ConfigError, match="inputs.command: 3 values for 8 thrusters"):
        load_scenario_dict({"vehicle": "bluerov2_heavy", "inputs": {"command": [0] * 3}})


@pytest.mark.parametrize("engine, vehicle", [("bullet", "bluerov2_heavy_benchmark"),
                                             ("reference", "bluerov2_heavy_benchmark"), ("bullet", "bluerov2_heavy")])
def test_dp_holds_the_bluerov2_against_current_with_derived_gains(engine, vehicle):
    """Issue 13: station keeping against 0.1 m/s of current within 0.1 m, with the gains the DP derives
    from the vehicle file (shipped bluerov2_dp_current gives none), on both thrust models; once the
    integrators have taken the drag (2.8 N = 13.7 x 0.1 + 141 x 0.1^2), within 1 cm after 30 s."""
    sc = load_scenario("bluerov2_dp_current", ["simulation.duration=60", f"vehicle={vehicle}"])
    r = run_scenario(sc, engine=engine)
    assert r.error is None, r.error
    err = np.linalg.norm(r.data[:, 0:3] - [0.0, 0.0, 5.0], axis=1)
    assert err.max() < 0.1 and err[r.times > 30].max() < 0.01, (err.max(), err[r.times > 30].max())
    assert np.degrees(np.abs(r.euler()[:, 2])).max() < 1.0
    c = r.data[:, r.layout.rpm]
    limit = 1.0 if vehicle.endswith("benchmark") else 3533
    assert np.all(np.abs(c) <= limit) and np.abs(c[-1]).max() > 0.01 * limit  # holding, within range


def _rms_to_path(scenario, sets=()):
    r = run_scenario(load_scenario(scenario, list(sets)))
    assert r.error is None, r.error
    reach = np.linalg.norm(r.data[:, 0:2] - r.path[-1, :2], axis=1)
    end = int(np.argmin(reach))
    d = distance_to_path(r.data[:end:10, 0:2], r.path[:, :2])
    return float(np.sqrt(np.mean(d ** 2))), float(reach.min()), r


def test_lawn_mower_los_b_with_derived_gains(tmp_path):
    """Issue 13: the BlueROV2 on a 20 m x 5 m lawn mower across a 0.1 m/s current (shipped
    bluerov2_lawnmower_los_b, no gains given). LOS A (no sideslip compensation) keeps an offset of about
    lookahead x tan(asin(c / U)) = 2.5 m x 0.2 = 0.5 m on each leg; LOS B stays within 0.25 m RMS of
    the path, at most half LOS A's, reaches the last waypoint and holds depth and attitude (the
    derived roll and pitch hold keeps the Munk moment, (Z_wdot - X_udot) u^2 = 3.1 N m/rad at 0.5 m/s
    against 1.3 N m/rad of metacentric stiffness, from pitching the vehicle up)."""
    rms_b, reach_b, r = _rms_to_path("bluerov2_lawnmower_los_b")
    a = yaml.safe_load((data_dir("scenarios") / "bluerov2_lawnmower_los_b.yaml").read_text())
    mods = a["control"]["modules"]
    mods[1] = {**mods[1], "type": "los_a"}
    mods.insert(1, {"type": "waypoint_publisher", "rate": 10, "acceptance_radius": 1.0})
    mods[-1]["inputs"] = {"guidance": "guidance/los_a"}
    (tmp_path / "a.yaml").write_text(yaml.safe_dump(a))
    rms_a, _, _ = _rms_to_path(tmp_path / "a.yaml")
    assert rms_a > 0.35 and rms_b < 0.25 and rms_b <= 0.5 * rms_a, (rms_a, rms_b)
    assert reach_b < 1.0
    assert np.abs(r.data[:, 2] - 5.0).max() < 0.05 and np.degrees(np.abs(r.euler()[:, 0:2])).max() < 3.0
