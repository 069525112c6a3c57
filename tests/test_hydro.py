"""Fossen model terms against hand-derived values (thesis appendix D, minerva.md)."""

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from bulletrov import frames as f
from bulletrov import hydro as h

M = 460.0
R_G = np.array([0.0, 0.0, 0.15])
R_B = np.array([0.0, 0.0, -0.12])
I_CO = np.diag([105.26, 104.02, 50.31])
M_A = np.diag([293.0, 302.0, 326.0, 52.0, 52.0, 57.0])
D_L = np.diag([29.0, 41.0, 254.0, 34.0, 59.0, 45.0])
D_Q = np.diag([292.0, 584.0, 635.0, 84.0, 148.0, 100.0])
W = M * 9.81
B = W + 5.0


def coriolis_rigid_body(mass: float, r_g: np.ndarray, inertia_co: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """C_RB(nu) (eq. D.3): [[0, -m S(v1) - m S(v2) S(r_g)], [-m S(v1) + m S(r_g) S(v2), -S(I_co v2)]]."""
    s_v1, s_v2, s_rg = f.skew(nu[:3].copy()), f.skew(nu[3:].copy()), f.skew(r_g)
    c = np.zeros((6, 6))
    c[:3, 3:] = -mass * s_v1 - mass * s_v2 @ s_rg
    c[3:, :3] = -mass * s_v1 + mass * s_rg @ s_v2
    c[3:, 3:] = -f.skew(inertia_co @ nu[3:])
    return c


def coriolis_added_mass(m_a: np.ndarray, nu_r: np.ndarray) -> np.ndarray:
    """C_A(nu_r) (eq. D.4), including the Munk moment."""
    ab = m_a @ nu_r
    c = np.zeros((6, 6))
    c[:3, 3:] = c[3:, :3] = -f.skew(ab[:3].copy())
    c[3:, 3:] = -f.skew(ab[3:].copy())
    return c


def restoring_force_euler(roll, pitch, w, b, r_g, r_b):  # type: ignore[no-untyped-def]
    """g(eta) written out in Euler angles exactly as eq. D.7."""
    sphi, cphi, sth, cth = math.sin(roll), math.cos(roll), math.sin(pitch), math.cos(pitch)
    (xg, yg, zg), (xb, yb, zb) = r_g, r_b
    return np.array([(w - b) * sth, -(w - b) * cth * sphi, -(w - b) * cth * cphi,
                     -(yg * w - yb * b) * cth * cphi + (zg * w - zb * b) * cth * sphi,
                     (zg * w - zb * b) * sth + (xg * w - xb * b) * cth * cphi,
                     -(xg * w - xb * b) * cth * sphi - (yg * w - yb * b) * sth])

nu_st = st.tuples(*[st.floats(-3, 3, allow_nan=False)] * 6).map(np.array)


def test_rigid_body_mass_minerva_golden():
    m_rb = h.rigid_body_mass(M, R_G, I_CO)
    expected = np.array([
        [460, 0, 0, 0, 69, 0],      # -m S(r_g): m z_g = 460 * 0.15 = 69
        [0, 460, 0, -69, 0, 0],
        [0, 0, 460, 0, 0, 0],
        [0, -69, 0, 105.26, 0, 0],  # m S(r_g)
        [69, 0, 0, 0, 104.02, 0],
        [0, 0, 0, 0, 0, 50.31],
    ])
    assert np.allclose(m_rb, expected, atol=1e-12)
    assert np.allclose(m_rb, m_rb.T)


def test_inertia_about_cog_parallel_axis():
    i_cg = h.inertia_about_cog(M, R_G, I_CO)
    assert np.allclose(i_cg, np.diag([105.26 - 460 * 0.0225, 104.02 - 460 * 0.0225, 50.31]))


@given(nu_st)
def test_coriolis_rigid_body_matrix_equals_newton_euler(nu):
    c = coriolis_rigid_body(M, R_G, I_CO, nu)
    v, w = nu[:3], nu[3:]
    # Newton-Euler about the CO written out by hand
    f_lin = M * (np.cross(w, v) + np.cross(w, np.cross(w, R_G)))
    f_ang = np.cross(w, I_CO @ w) + M * np.cross(R_G, np.cross(w, v))
    assert np.allclose(c @ nu, np.concatenate([f_lin, f_ang]), atol=1e-9)
    assert np.allclose(h.coriolis_rigid_body_force(M, R_G, I_CO, nu), c @ nu, atol=1e-9)
    assert abs(nu @ c @ nu) < 1e-8  # Coriolis forces do no work


@given(nu_st)
def test_coriolis_added_mass_skew_and_vector_form(nu):
    c = coriolis_added_mass(M_A, nu)
    assert np.allclose(c, -c.T)
    assert np.allclose(h.coriolis_added_mass_force(M_A, nu), c @ nu, atol=1e-9)


def test_munk_moment_golden():
    """Surge + sway only: C_A nu_r = [0, 0, 0, 0, 0, (A11 - A22)(-u v)] = 9 u v in yaw for Minerva."""
    u, v = 0.6, 0.2
    f_ca = coriolis_added_mass(M_A, np.array([u, v, 0, 0, 0, 0])) @ np.array([u, v, 0, 0, 0, 0])
    assert np.allclose(f_ca[:5], 0.0)
    assert math.isclose(f_ca[5], (302.0 - 293.0) * u * v, rel_tol=1e-12)


def test_damping_golden():
    nu = np.array([0.5, -0.2, 0.1, 0.0, 0.3, -0.4])
    d = h.damping_force(D_L, D_Q, nu)
    expected = np.diag(D_L) * nu + np.diag(D_Q) * np.abs(nu) * nu
    assert np.allclose(d, expected)
    assert math.isclose(d[0], 29 * 0.5 + 292 * 0.25)


@given(st.floats(-1.5, 1.5), st.floats(-1.4, 1.4), st.floats(-3.1, 3.1))
def test_restoring_force_equals_d7(roll, pitch, yaw):
    r = f.quat_to_rotation(f.quat_from_euler(roll, pitch, yaw))
    rg = np.array([0.01, -0.02, 0.15])
    rb = np.array([-0.03, 0.01, -0.12])
    assert np.allclose(h.restoring_force(r, W, B, rg, rb), restoring_force_euler(roll, pitch, W, B, rg, rb),
                       atol=1e-9)


def test_restoring_force_level_and_rolled_golden():
    g = h.restoring_force(np.eye(3), W, B, R_G, R_B)
    assert np.allclose(g, [0, 0, 5.0, 0, 0, 0])  # B - W = 5 N up: g_z = -(W - B) = +5
    phi = math.radians(10)
    g = h.restoring_force(f.quat_to_rotation(f.quat_from_euler(phi, 0, 0)), W, B, R_G, R_B)
    # righting moment K = (z_g W - z_b B) sin(phi) (D.7, row 4)
    assert math.isclose(g[3], (0.15 * W + 0.12 * B) * math.sin(phi), rel_tol=1e-12)


def test_current_body_frame():
    r = f.quat_to_rotation(f.quat_from_euler(0, 0, math.pi / 2))  # heading east
    nu_c = h.current_body(r, np.array([1.0, 0.0, 0.0]))  # current to the north = from the port side
    assert np.allclose(nu_c, [0, -1, 0, 0, 0, 0], atol=1e-12)


def _params(mass=M, m_a=M_A):
    m_rb = h.rigid_body_mass(mass, R_G, I_CO)
    return h.HydroParams(mass, R_G, R_B, I_CO, m_rb, m_a, np.linalg.inv(m_rb + m_a), D_L, D_Q, mass * 9.81,
                         mass * 9.81 + 5.0)


def test_body_acceleration_at_rest_is_the_net_buoyancy():
    """At rest, level, no thrust: nu_dot = (M_RB + M_A)^-1 [0, 0, -5, 0, 0, 0]."""
    p = _params()
    acc = h.body_acceleration(p, np.eye(3), np.zeros(6), np.zeros(6), np.zeros(6))
    assert np.allclose(acc, np.linalg.solve(p.m_rb + p.m_a, [0, 0, -5.0, 0, 0, 0]))
    assert acc[2] < 0  # rises


def test_pack_unpack_round_trip():
    p = _params()
    q = h.unpack_hydro(h.pack_hydro(p))
    for a, b in zip(p, q):
        assert np.allclose(a, b)


def test_sway_skid_of_a_turning_vehicle():
    """Steady skid at surge u and yaw rate r with no sway force: (m + M_A,uu) u r + d_v v + d_vv |v| v = 0,
    Minerva: 753 u r = -(41 v - 584 v^2) for v < 0 -> v = -0.1478 m/s at u = 0.5 m/s, r = 0.05 rad/s."""
    from scipy.optimize import brentq

    from bulletrov.config import EnvironmentConfig, load_vehicle
    from bulletrov.hydro import sway_skid_rate
    from bulletrov.config import build_vehicle_model

    p = build_vehicle_model(load_vehicle("minerva"), EnvironmentConfig()).hydro
    u, r = 0.5, 0.05
    v = brentq(lambda v: sway_skid_rate(p, u, v, r), -1.0, 0.0)
    x = (-41.0 + math.sqrt(41.0**2 + 4 * 584.0 * 753.0 * u * r)) / (2 * 584.0)
    assert math.isclose(v, -x, rel_tol=1e-9) and math.isclose(v, -0.1478, abs_tol=1e-4)
    assert sway_skid_rate(p, u, 0.0, 0.0) == 0.0  # going straight: no skid
    assert math.isclose(sway_skid_rate(p, u, 0.0, r), -753.0 * u * r / (460.0 + 302.0), rel_tol=1e-12)


def test_buoyancy_scales_with_the_submerged_share_of_the_hull():
    """A hull reaching 0.4 m below and 0.4 m above the CO: fully wet below 0.4 m CO depth, dry above -0.4 m."""
    p = _params()._replace(hull_bottom=0.4, hull_height=0.8)
    assert h.submerged_fraction(p, 5.0) == 1.0 and h.submerged_fraction(p, -1.0) == 0.0
    assert math.isclose(h.submerged_fraction(p, 0.0), 0.5)
    heave = [h.fluid_force(p, np.eye(3), np.zeros(6), d)[2] for d in (5.0, 0.0, -1.0)]
    assert math.isclose(heave[0], -5.0) and math.isclose(heave[1], p.weight - p.buoyancy / 2)  # FRD: + is down
    assert math.isclose(heave[2], p.weight)  # out of the water: its whole weight
    assert h.submerged_fraction(_params(), -100.0) == 1.0  # hull_height 0: always submerged (old behaviour)
