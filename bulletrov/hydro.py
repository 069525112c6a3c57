"""Terms of the 6-DOF equation of motion of an ROV (thesis eq. 4.3, appendix D; Fossen 2011).

    (M_RB + M_A) nu_dot + C_RB(nu) nu + C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta) = tau

All quantities are in body FRD at the CO (centre of origin): ``nu = [u, v, w, p, q, r]`` in m/s and
rad/s, forces in N, moments in N m, ``r_g``/``r_b`` the COG/COB in m from the CO. Rotation matrices
``r_ned_frd`` map body FRD vectors into world NED. Pure functions: arrays in, new arrays out.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from bulletrov._jit import kernel
from bulletrov.frames import cross, skew
from bulletrov.smallmat import matvec


class HydroParams(NamedTuple):
    """Numerical model of one vehicle in one environment (SI, body FRD at the CO)."""

    mass: float  #: rigid-body mass m [kg]
    r_g: np.ndarray  #: (3,) centre of gravity [m]
    r_b: np.ndarray  #: (3,) centre of buoyancy [m]
    inertia_co: np.ndarray  #: (3, 3) inertia about the CO [kg m^2]
    m_rb: np.ndarray  #: (6, 6) rigid-body mass matrix M_RB (eq. D.1)
    m_a: np.ndarray  #: (6, 6) added mass M_A (symmetric)
    m_inv: np.ndarray  #: (6, 6) (M_RB + M_A)^-1
    d_lin: np.ndarray  #: (6, 6) linear damping D_L
    d_quad: np.ndarray  #: (6, 6) quadratic damping D_q (acts on |nu_r| * nu_r)
    weight: float  #: W = m g [N]
    buoyancy: float  #: B [N], fully submerged
    hull_bottom: float = 0.0  #: depth of the hull's lowest point below the CO [m] (body FRD z)
    hull_height: float = 0.0  #: vertical extent of the hull [m]; 0: always fully submerged


#: :func:`bulletrov.frames.skew` as plain Python, for the set-up math below (no compile on a first run)
_skew_np = getattr(skew, "py_func", skew)


def rigid_body_mass(mass: float, r_g: np.ndarray, inertia_co: np.ndarray) -> np.ndarray:
    """M_RB = [[m I, -m S(r_g)], [m S(r_g), I_co]] (eq. D.1), I_co the inertia about the CO. Plain NumPy:
    it is set-up math, called from Python (a first run then compiles nothing for it)."""
    s = float(mass) * _skew_np(np.asarray(r_g, dtype=float))
    return np.block([[float(mass) * np.eye(3), -s], [s, np.asarray(inertia_co, dtype=float)]])


def inertia_about_cog(mass: float, r_g: np.ndarray, inertia_co: np.ndarray) -> np.ndarray:
    """Inertia about the COG from the inertia about the CO (parallel-axis theorem); plain NumPy."""
    s = _skew_np(np.asarray(r_g, dtype=float))
    return np.asarray(inertia_co, dtype=float) + float(mass) * (s @ s)


@kernel
def coriolis_rigid_body_force(mass: float, r_g: np.ndarray, inertia_co: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """C_RB(nu) nu in vector form (Newton-Euler about the CO; equals C_RB(nu) of eq. D.3 times nu).

    [m (w x v + w x (w x r_g)),  w x (I_co w) + m r_g x (w x v)]
    """
    v = nu[:3]
    w = nu[3:]
    f = np.empty(6)
    f[:3] = mass * (cross(w, v) + cross(w, cross(w, r_g)))
    f[3:] = cross(w, matvec(inertia_co, w)) + mass * cross(r_g, cross(w, v))
    return f


@kernel
def coriolis_added_mass_force(m_a: np.ndarray, nu_r: np.ndarray) -> np.ndarray:
    """C_A(nu_r) nu_r in vector form: [-a x w, -a x v - b x w], [a; b] = M_A nu_r (Munk moment included)."""
    ab = matvec(m_a, nu_r)
    a = ab[:3]
    b = ab[3:]
    v = nu_r[:3]
    w = nu_r[3:]
    f = np.empty(6)
    f[:3] = -cross(a, w)
    f[3:] = -cross(a, v) - cross(b, w)
    return f


@kernel
def damping_force(d_lin: np.ndarray, d_quad: np.ndarray, nu_r: np.ndarray) -> np.ndarray:
    """D(nu_r) nu_r = D_L nu_r + D_q (|nu_r| * nu_r) (eq. 4.4); resists the motion for positive D."""
    return matvec(d_lin, nu_r) + matvec(d_quad, np.abs(nu_r) * nu_r)


def sway_skid_rate(p: HydroParams, u_r: float, v_r: float, r: float) -> float:
    """d v_r / dt [m/s^2] of a vehicle turning at yaw rate r [rad/s] with surge u_r [m/s] and no sway
    force: the sway row of -(C_RB + C_A) nu - D nu over (M_RB + M_A)_vv, heave, roll and pitch at rest.
    It keeps moving the way it was going while it turns, so it skids outwards: with Minerva's
    (m - X_udot) u r against the sway damping, v_r ~ -0.15 m/s at u = 0.5 m/s, r = 0.05 rad/s."""
    nu = np.array([u_r, v_r, 0.0, 0.0, 0.0, r])
    f = coriolis_rigid_body_force(p.mass, p.r_g, p.inertia_co, nu) + coriolis_added_mass_force(p.m_a, nu) \
        + damping_force(p.d_lin, p.d_quad, nu)
    return float(-f[1] / (p.m_rb[1, 1] + p.m_a[1, 1]))


@kernel
def restoring_force(
    r_ned_frd: np.ndarray, weight: float, buoyancy: float, r_g: np.ndarray, r_b: np.ndarray
) -> np.ndarray:
    """g(eta): restoring forces and moments of weight at r_g and buoyancy at r_b (eq. D.7, any attitude)."""
    down_body = r_ned_frd[2, :]  # the NED z axis seen in FRD (row 3 of R = column of R^T)
    f_g = weight * down_body
    f_b = -buoyancy * down_body
    g = np.empty(6)
    g[:3] = -(f_g + f_b)
    g[3:] = -(cross(r_g, f_g) + cross(r_b, f_b))
    return g


@kernel
def current_body(r_ned_frd: np.ndarray, current_ned: np.ndarray) -> np.ndarray:
    """Generalised current velocity nu_c = [R^T v_c, 0, 0, 0] of a uniform, irrotational current."""
    nu_c = np.zeros(6)
    nu_c[:3] = matvec(r_ned_frd.T, current_ned)
    return nu_c


@kernel
def submerged_fraction(p: HydroParams, depth: float) -> float:
    """Share of the hull below the sea surface at CO depth ``depth`` [m] (level hull, by its vertical
    extent): buoyancy scales with it, so a positively buoyant vehicle floats instead of flying off."""
    if p.hull_height <= 0.0:
        return 1.0
    return min(1.0, max(0.0, (depth + p.hull_bottom) / p.hull_height))


@kernel
def fluid_force(p: HydroParams, r_ned_frd: np.ndarray, nu_r: np.ndarray, depth: float = 1e9) -> np.ndarray:
    """Everything the water does except added-mass inertia: -(C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta)),
    the buoyancy scaled by the submerged fraction at CO depth ``depth`` [m]."""
    return -(
        coriolis_added_mass_force(p.m_a, nu_r)
        + damping_force(p.d_lin, p.d_quad, nu_r)
        + restoring_force(r_ned_frd, p.weight, p.buoyancy * submerged_fraction(p, depth), p.r_g, p.r_b)
    )


@kernel
def body_acceleration(
    p: HydroParams, r_ned_frd: np.ndarray, nu: np.ndarray, nu_r: np.ndarray, tau: np.ndarray, depth: float = 1e9
) -> np.ndarray:
    """nu_dot of eq. 4.9: (M_RB + M_A)^-1 (tau - C_RB(nu) nu - C_A(nu_r) nu_r - D(nu_r) nu_r - g(eta))."""
    rhs = tau - coriolis_rigid_body_force(p.mass, p.r_g, p.inertia_co, nu) + fluid_force(p, r_ned_frd, nu_r, depth)
    return matvec(p.m_inv, rhs)


# Packing: kernels take the parameters as one flat float64 array (fast to pass from Python), and
# unpack it into a HydroParams of views inside compiled code.
_HYDRO_LAYOUT = (("mass", ()), ("r_g", (3,)), ("r_b", (3,)), ("inertia_co", (3, 3)), ("m_rb", (6, 6)),
                 ("m_a", (6, 6)), ("m_inv", (6, 6)), ("d_lin", (6, 6)), ("d_quad", (6, 6)), ("weight", ()),
                 ("buoyancy", ()), ("hull_bottom", ()), ("hull_height", ()))


def pack_hydro(p: HydroParams) -> np.ndarray:
    """HydroParams -> one contiguous float64 array (see :func:`unpack_hydro`)."""
    return np.concatenate([np.ravel(np.asarray(getattr(p, name), dtype=float)) for name, _ in _HYDRO_LAYOUT])


@kernel
def unpack_hydro(buf: np.ndarray) -> HydroParams:
    """Flat array of :func:`pack_hydro` -> HydroParams of views (no copies)."""
    mats = buf[16:196].reshape((5, 6, 6))
    return HydroParams(buf[0], buf[1:4], buf[4:7], buf[7:16].reshape((3, 3)), mats[0], mats[1], mats[2],
                       mats[3], mats[4], buf[196], buf[197], buf[198], buf[199])
