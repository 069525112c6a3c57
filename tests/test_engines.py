"""The Bullet engine against the reference engine, inertia, added mass, stability, induced motion."""

import math

import numpy as np
import pytest

from bulletrov import frames as f
from bulletrov._pybullet import pb
from bulletrov.result import compare_results
from bulletrov.config import load_vehicle
from bulletrov.engines.bullet import BulletEngine
from bulletrov.config import EnvironmentConfig
from bulletrov.config import build_vehicle_model
from conftest import run

MINERVA_MA = [293, 302, 326, 52, 52, 57]

CASES = {
    "surge_200N_yaw_3Nm": dict(initial={"position_ned": [1, 0, 5]}, inputs={"wrench_body": [200, 0, 0, 0, 0, 3]}),
    "current_1ms_northeast": dict(environment={"current_ned": [math.sqrt(0.5), math.sqrt(0.5), 0]}),
    "thrusters_4_5_at_700_1000": dict(inputs={"rpm": [0, 0, 0, 700, 1000]}),
    "thruster_2_at_1000": dict(inputs={"rpm": [0, 1000, 0, 0, 0]}),
}


def assert_engines_agree(a, b):
    """Position within 1% of the distance travelled (or 5 cm), attitude 0.5 deg, velocities 2% of peak."""
    t, diff, _ = compare_results(a, b)
    assert len(t) == a.data.shape[0] == b.data.shape[0]
    path = np.sum(np.linalg.norm(np.diff(b.data[:, 0:3], axis=0), axis=1))
    pos_err = np.max(np.linalg.norm(diff[:, 0:3], axis=1))
    assert pos_err <= max(0.01 * path, 0.05), (pos_err, path)
    assert np.degrees(np.max(np.abs(diff[:, 3:6]))) <= 0.5
    peak = np.max(np.abs(b.data[:, 7:13]), axis=0)
    vel_err = np.max(np.abs(diff[:, 6:12]), axis=0)
    assert np.all(vel_err <= 0.02 * peak + 1e-12), (vel_err, peak)


@pytest.mark.parametrize("case", sorted(CASES))
def test_bullet_matches_reference_120s(case):
    sections = dict(CASES[case], simulation={"duration": 120})
    a = run("bullet", **sections)
    b = run("reference", **sections)
    assert_engines_agree(a, b)
    moved = np.linalg.norm(b.data[-1, 0:3] - b.data[0, 0:3])
    assert moved > 1.0  # every case really goes somewhere


def test_current_northeast_settles_smoothly():
    """Thesis Fig. 5.7/5.8: with C_A on the relative velocity, the vehicle drifts with the current
    without the spurious ~100 deg swing the thesis' bug produced; it ends moving with the water."""
    r = run("reference", environment={"current_ned": [math.sqrt(0.5), math.sqrt(0.5), 0]},
            simulation={"duration": 120})
    yaw = np.unwrap(r.euler()[:, 2])
    assert np.max(np.abs(yaw)) < math.radians(30)
    v_ned = np.diff(r.data[:, 0:2], axis=0)[-100:].mean(axis=0) / r.dt
    assert np.allclose(v_ned, [math.sqrt(0.5), math.sqrt(0.5)], atol=0.01)


def minerva_engine(**vehicle):
    cfg = load_vehicle({"base": "minerva", **vehicle}) if vehicle else load_vehicle("minerva")
    model = build_vehicle_model(cfg, EnvironmentConfig())
    return model, BulletEngine(model, np.zeros(3), 0.01)


def spatial_inertia_co(eng: BulletEngine) -> np.ndarray:
    """6x6 spatial inertia of the Bullet body about the CO in body FRD (compare with M_RB)."""
    info = pb.getDynamicsInfo(eng.body, -1, physicsClientId=eng.client)
    mass = info[0]
    r_q = f.quat_to_rotation(f.quat_from_xyzw(np.array(info[4], dtype=float)))
    i_com = r_q @ np.diag(info[2]) @ r_q.T  # about the COM, link FLU axes
    c_frd = f.R_FLU_FRD @ np.array(info[3])
    i_frd = f.R_FLU_FRD @ i_com @ f.R_FLU_FRD.T
    s = f.skew(c_frd)
    m = np.zeros((6, 6))
    m[:3, :3] = mass * np.eye(3)
    m[:3, 3:] = -mass * s
    m[3:, :3] = mass * s
    m[3:, 3:] = i_frd - mass * s @ s
    return m


def test_bullet_spatial_inertia_equals_m_rb():
    model, eng = minerva_engine()
    try:
        assert np.max(np.abs(spatial_inertia_co(eng) - model.hydro.m_rb)) < 1e-9
    finally:
        eng.close()


def test_bullet_spatial_inertia_with_products_of_inertia():
    """Off-diagonal inertia and an off-axis COG: Bullet diagonalises, the 6x6 at the CO stays M_RB."""
    model, eng = minerva_engine(inertia_co=[[105.26, -3.0, 2.0], [-3.0, 104.02, 1.5], [2.0, 1.5, 50.31]],
                                cog=[0.02, -0.01, 0.15])
    try:
        m_rb = model.hydro.m_rb
        assert abs(m_rb[0, 5]) > 1 and abs(m_rb[3, 4]) > 1  # the test case really has coupling terms
        assert np.max(np.abs(spatial_inertia_co(eng) - m_rb)) < 1e-9
    finally:
        eng.close()


def rise_time(r, threshold=0.0185):
    """First time the heave speed reaches the thesis' 3-decimal terminal value -0.019 (|w| >= 0.0185)."""
    w = r.column("w")
    i = int(np.argmax(w <= -threshold))
    assert w[i] <= -threshold
    return r.times[i]


def test_added_mass_scaling_changes_rise_time_as_reference():
    times = {}
    for scale in (0.5, 1.0, 1.5):
        sections = dict(vehicle={"base": "minerva", "added_mass": [scale * a for a in MINERVA_MA]},
                        simulation={"duration": 40})
        tb = rise_time(run("bullet", **sections))
        tr = rise_time(run("reference", **sections))
        assert abs(tb - tr) <= 0.01 * tr, (scale, tb, tr)
        times[scale] = tr
    assert times[0.5] < times[1.0] < times[1.5]  # more added mass, slower (thesis Table 5.2)
    # first-order heave: the rise time scales with the total heave inertia m + A33 to good accuracy
    ratio = times[1.5] / times[0.5]
    assert abs(ratio - (460 + 1.5 * 326) / (460 + 0.5 * 326)) < 0.1 * ratio


def test_triple_added_mass_is_stable_600s():
    """M_A x 3 (A33 = 978 kg, about twice the rigid-body mass): case (iii) stays bounded and exact."""
    sections = dict(vehicle={"base": "minerva", "added_mass": [3 * a for a in MINERVA_MA]},
                    inputs={"rpm": [0, 0, 0, 700, 1000]}, simulation={"duration": 600},
                    initial={"position_ned": [0, 0, 20]})  # rising ~9 m in 600 s: stays below the surface
    a = run("bullet", **sections)
    b = run("reference", **sections)
    assert np.all(np.isfinite(a.data))
    assert np.max(np.abs(a.data[:, 7:13])) < 2.0
    assert_engines_agree(a, b)


@pytest.mark.parametrize("engine", ["bullet", "reference"])
def test_neutral_vehicle_at_rest_does_not_move_600s(engine):
    r = run(engine, vehicle={"base": "minerva", "buoyancy": 460 * 9.81, "cob": [0, 0, -0.12]},
            simulation={"duration": 600})
    drift = np.max(np.linalg.norm(r.data[:, 0:3] - r.data[0, 0:3], axis=1))
    assert drift < 1e-5
    assert np.max(np.abs(r.data[:, 7:13])) < 1e-6


def test_reference_integrators_converge_to_the_same_motion():
    """Euler (thesis Method 1) is first order, RK4 fourth: at dt = 1 ms both agree with RK4 at 10 ms."""
    base = dict(inputs={"rpm": [0, 0, 0, 700, 1000]})
    rk4 = run("reference", simulation={"duration": 30, "dt": 0.01, "integrator": "rk4"}, **base)
    fine = run("reference", simulation={"duration": 30, "dt": 0.001, "integrator": "euler"}, **base)
    coarse = run("reference", simulation={"duration": 30, "dt": 0.01, "integrator": "euler"}, **base)
    err_fine = np.linalg.norm(fine.data[-1, 0:3] - rk4.data[-1, 0:3])
    err_coarse = np.linalg.norm(coarse.data[-1, 0:3] - rk4.data[-1, 0:3])
    assert err_fine < 0.2 * err_coarse  # first-order convergence of Euler towards the RK4 answer
    assert err_coarse < 0.05


@pytest.mark.parametrize("engine", ["bullet", "reference"])
def test_a_positively_buoyant_vehicle_floats_at_the_surface(engine):
    """Minerva (5 N positive) rises from 2 m and floats where the submerged share of its 0.8 m hull
    (0.4 m below the CO) carries its weight: CO depth = 0.8 W / B - 0.4 m = 0.3991 m, at rest."""
    r = run(engine, initial={"position_ned": [0, 0, 2]}, simulation={"duration": 400})
    w, b = 460 * 9.81, 460 * 9.81 + 5.0
    assert abs(r.data[-1, 2] - (0.8 * w / b - 0.4)) < 1e-4
    assert np.all(r.data[:, 2] > 0.39) and abs(r.data[-1, 9]) < 1e-5
