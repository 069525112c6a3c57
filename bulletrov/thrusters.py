"""Thruster model (pure functions): K_T(J), thrust with loss factors, allocation, RPM <-> thrust.

Per thruster (thesis eq. 4.5-4.8): ``F = K_T(J) rho D^4 |n| n theta`` with n in rev/s and the advance
ratio ``J = V_a / (n D)``; K_T from the forward (n > 0) or reverse (n < 0) cubic, theta the thrust-loss
factor of that direction. Body wrench at the CO in FRD: ``tau = T f``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from bulletrov._jit import kernel

#: K_T(J) is evaluated with J clamped to this range: the cubic fits describe open-water tests of
#: moderate advance ratios, and evaluated far outside (a vehicle moving fast against a slow propeller)
#: a cubic grows without bound and would feed thrust back into the motion.
J_LIMIT = 1.0

#: Advance-velocity models (``thrusters.advance_velocity`` in the vehicle file).
ADVANCE_SURGE = 0  #: V_a = u_r (water-relative surge) for every thruster, as the thesis' ROS model
ADVANCE_AXIAL = 1  #: V_a = water-relative inflow along each thruster's axis at its position
ADVANCE_NONE = 2  #: V_a = 0 (bollard-pull K_T(0))
ADVANCE_MODES = {"surge": ADVANCE_SURGE, "axial": ADVANCE_AXIAL, "none": ADVANCE_NONE}


class ThrusterParams(NamedTuple):
    """Numerical thruster set of one vehicle (N thrusters)."""

    diameter: np.ndarray  #: (N,) propeller diameters [m]
    kt_forward: np.ndarray  #: (4,) cubic coefficients of K_T(J) for n > 0, highest power first
    kt_reverse: np.ndarray  #: (4,) the same for n < 0
    loss_forward: np.ndarray  #: (N,) thrust-loss factors theta for n > 0
    loss_reverse: np.ndarray  #: (N,) thrust-loss factors theta for n < 0
    allocation: np.ndarray  #: (6, N) T: body wrench per unit thrust
    axis: np.ndarray  #: (6, N) allocation columns scaled to a unit force direction
    advance: int  #: one of ADVANCE_SURGE, ADVANCE_AXIAL, ADVANCE_NONE
    max_rpm: np.ndarray  #: (N,) RPM saturation


@kernel
def kt_cubic(coeffs: np.ndarray, j: float) -> float:
    """K_T(J) = c0 J^3 + c1 J^2 + c2 J + c3 (Horner)."""
    return ((coeffs[0] * j + coeffs[1]) * j + coeffs[2]) * j + coeffs[3]


@kernel
def unit_axes(allocation: np.ndarray) -> np.ndarray:
    """Allocation columns scaled so that their force part is a unit vector ([d; r x d] per thruster)."""
    axis = allocation.copy()
    for i in range(allocation.shape[1]):
        n = math.sqrt(allocation[0, i] ** 2 + allocation[1, i] ** 2 + allocation[2, i] ** 2)
        if n > 0.0:
            axis[:, i] = allocation[:, i] / n
    return axis


@kernel
def advance_velocities(mode: int, axis: np.ndarray, nu_r: np.ndarray) -> np.ndarray:
    """Advance velocity V_a [m/s] per thruster from the water-relative body velocity nu_r.

    For ``ADVANCE_AXIAL`` the inflow at thruster i along its axis d_i is d_i . (v + omega x r_i)
    = d_i . v + (r_i x d_i) . omega, which the unit allocation column [d_i; r_i x d_i] gives directly.
    """
    n = axis.shape[1]
    va = np.zeros(n)
    if mode == ADVANCE_SURGE:
        va[:] = nu_r[0]
    elif mode == ADVANCE_AXIAL:
        for i in range(n):
            s = 0.0
            for k in range(6):
                s += axis[k, i] * nu_r[k]
            va[i] = s
    return va


@kernel
def thrust_from_rps(
    n_rps: np.ndarray, v_advance: np.ndarray, tp: ThrusterParams, water_density: float
) -> np.ndarray:
    """Thrust [N] per thruster, F = K_T(J) rho D^4 |n| n theta, for shaft speeds n [rev/s]."""
    f = np.zeros(n_rps.shape[0])
    for i in range(n_rps.shape[0]):
        n = n_rps[i]
        if n == 0.0:
            continue
        d = tp.diameter[i]
        j = min(J_LIMIT, max(-J_LIMIT, v_advance[i] / (n * d)))
        if n > 0.0:
            kt = kt_cubic(tp.kt_forward, j)
            theta = tp.loss_forward[i]
        else:
            kt = kt_cubic(tp.kt_reverse, j)
            theta = tp.loss_reverse[i]
        f[i] = kt * water_density * d**4 * abs(n) * n * theta
    return f


@kernel
def saturate_rpm(rpm: np.ndarray, max_rpm: np.ndarray) -> np.ndarray:
    """Clip each commanded RPM to [-max_rpm, max_rpm]."""
    out = np.empty(rpm.shape[0])
    for i in range(rpm.shape[0]):
        out[i] = min(max_rpm[i], max(-max_rpm[i], rpm[i]))
    return out


def motor_lag(time_constant: np.ndarray, dt: float) -> np.ndarray:
    """Per-step factor a = 1 - exp(-dt / tau) of a first-order shaft-speed lag (1 where tau = 0)."""
    tc = np.asarray(time_constant, dtype=float)
    return np.where(tc > 0.0, 1.0 - np.exp(-dt / np.where(tc > 0.0, tc, 1.0)), 1.0)


@kernel
def motor_rpm(rpm_command: np.ndarray, motor: np.ndarray, params: np.ndarray, update: bool,
              out: np.ndarray) -> np.ndarray:
    """Shaft speeds [RPM] over the coming step, written into ``out`` (N,): motor + a (saturated
    command - motor), the exact discretisation of a first-order lag; ``params`` = [a (N), max_rpm (N)]
    (:func:`motor_params`). With ``update`` the motor state (N,) moves there."""
    n = motor.shape[0]
    for i in range(n):
        target = min(params[n + i], max(-params[n + i], rpm_command[i]))
        out[i] = motor[i] + params[i] * (target - motor[i])
        if update:
            motor[i] = out[i]
    return out


def motor_params(time_constant: np.ndarray, max_rpm: np.ndarray, dt: float) -> np.ndarray:
    """[a (N), max_rpm (N)] for :func:`motor_rpm` (a of :func:`motor_lag`)."""
    return np.concatenate([motor_lag(time_constant, dt), np.asarray(max_rpm, dtype=float)])


@kernel
def thrust_from_rpm(
    rpm: np.ndarray, nu_r: np.ndarray, tp: ThrusterParams, water_density: float
) -> np.ndarray:
    """Thrust [N] per thruster for commanded RPM (saturated) at water-relative body velocity nu_r."""
    n_rps = saturate_rpm(rpm, tp.max_rpm) / 60.0
    va = advance_velocities(tp.advance, tp.axis, nu_r)
    return thrust_from_rps(n_rps, va, tp, water_density)


@kernel
def allocate(allocation: np.ndarray, thrust: np.ndarray) -> np.ndarray:
    """Body wrench tau = T f [N, N m] (eq. 4.8)."""
    tau = np.zeros(6)
    for k in range(6):
        for i in range(thrust.shape[0]):
            tau[k] += allocation[k, i] * thrust[i]
    return tau


def pack_thrusters(tp: ThrusterParams) -> np.ndarray:
    """ThrusterParams -> one contiguous float64 array (see :func:`unpack_thrusters`)."""
    n = tp.allocation.shape[1]
    return np.concatenate([
        [float(n), float(tp.advance)], tp.diameter, tp.kt_forward, tp.kt_reverse, tp.loss_forward,
        tp.loss_reverse, np.ravel(tp.allocation), np.ravel(tp.axis), tp.max_rpm,
    ]).astype(float)


@kernel
def unpack_thrusters(buf: np.ndarray) -> ThrusterParams:
    """Flat array of :func:`pack_thrusters` -> ThrusterParams of views (no copies)."""
    n = int(buf[0])
    o = 2
    diameter = buf[o:o + n]
    o += n
    kt_f = buf[o:o + 4]
    kt_r = buf[o + 4:o + 8]
    o += 8
    loss_f = buf[o:o + n]
    loss_r = buf[o + n:o + 2 * n]
    o += 2 * n
    alloc = buf[o:o + 6 * n].reshape((6, n))
    o += 6 * n
    axis = buf[o:o + 6 * n].reshape((6, n))
    o += 6 * n
    return ThrusterParams(diameter, kt_f, kt_r, loss_f, loss_r, alloc, axis, int(buf[1]), buf[o:o + n])


@kernel
def _directed_thrust(n_abs: float, sign: float, coeffs: np.ndarray, v_advance: float, diameter: float,
                     theta: float, water_density: float) -> float:
    """Thrust [N] in the direction ``sign`` at shaft speed sign * n_abs [rev/s]."""
    n = sign * n_abs
    j = min(J_LIMIT, max(-J_LIMIT, v_advance / (n * diameter)))
    return sign * kt_cubic(coeffs, j) * water_density * diameter**4 * n_abs * n * theta


@kernel
def rpm_for_thrust(
    thrust: float, v_advance: float, diameter: float, kt_forward: np.ndarray, kt_reverse: np.ndarray,
    loss_forward: float, loss_reverse: float, water_density: float,
) -> float:
    """Shaft speed [RPM] that gives ``thrust`` [N] at advance velocity ``v_advance`` [m/s].

    Inverts F(n) = K_T(V_a/(n D)) rho D^4 |n| n theta by bisection on the largest root: from a speed
    high enough (small J, where the K_T fit is valid and F grows with n) down to where F falls below
    the target. Returns 0 for zero thrust.
    """
    if thrust == 0.0:
        return 0.0
    sign = 1.0 if thrust > 0.0 else -1.0
    coeffs = kt_forward if sign > 0 else kt_reverse
    theta = loss_forward if sign > 0 else loss_reverse
    target = abs(thrust)
    hi = 1.0
    while _directed_thrust(hi, sign, coeffs, v_advance, diameter, theta, water_density) < target and hi < 1e4:
        hi *= 2.0
    lo = hi
    while _directed_thrust(lo, sign, coeffs, v_advance, diameter, theta, water_density) >= target and lo > 1e-6:
        lo *= 0.5
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if _directed_thrust(mid, sign, coeffs, v_advance, diameter, theta, water_density) < target:
            lo = mid
        else:
            hi = mid
    return sign * 60.0 * hi
