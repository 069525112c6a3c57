"""Thruster models (pure functions): K_T(J) or a command curve, loss factors, allocation, inversion.

Two thrust models (``thrusters.model`` of the vehicle file):

- ``kt`` (thesis eq. 4.5-4.8): the command is the shaft speed [RPM]; ``F = K_T(J) rho D^4 |n| n theta``
  with n in rev/s and the advance ratio ``J = V_a / (n D)``; K_T from the forward (n > 0) or reverse
  (n < 0) cubic, theta the thrust-loss factor of that direction; optionally a first-order shaft lag.
- ``command``: the command c is normalised to [-1, 1] (ArduSub's PWM = 1500 + 400 c microseconds);
  the steady thrust is a curve F(c) (a polynomial in c, or a table interpolated linearly), times theta;
  optionally the thrust follows the steady thrust through a transfer function K(s) of unit DC gain,
  discretised exactly (zero-order hold at the physics step) and run as a state-space update.

Body wrench at the CO in FRD: ``tau = T f``; T may follow from the thruster geometry as the columns
``[d_i; r_i x d_i]`` (:func:`geometry_allocation`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from bulletrov._jit import ahead, kernel

#: K_T(J) is evaluated with J clamped to this range: the cubic fits describe open-water tests of
#: moderate advance ratios, and evaluated far outside (a vehicle moving fast against a slow propeller)
#: a cubic grows without bound and would feed thrust back into the motion.
J_LIMIT = 1.0

#: Advance-velocity models (``thrusters.advance_velocity`` in the vehicle file).
ADVANCE_SURGE = 0  #: V_a = u_r (water-relative surge) for every thruster, as the thesis' ROS model
ADVANCE_AXIAL = 1  #: V_a = water-relative inflow along each thruster's axis at its position
ADVANCE_NONE = 2  #: V_a = 0 (bollard-pull K_T(0))
ADVANCE_MODES = {"surge": ADVANCE_SURGE, "axial": ADVANCE_AXIAL, "none": ADVANCE_NONE}

#: Thrust models (``thrusters.model`` in the vehicle file).
MODEL_KT = 0  #: command = shaft speed [RPM], thrust by K_T(J)
MODEL_COMMAND = 1  #: command = normalised c in [-1, 1], thrust by a curve F(c) and transfer-function dynamics
THRUST_MODELS = {"kt": MODEL_KT, "command": MODEL_COMMAND}

#: Command curves of the ``command`` model.
CURVE_POLYNOMIAL = 0  #: curve = coefficients of F(c) [N], highest power first
CURVE_TABLE = 1  #: curve = [c_1..c_m, F_1..F_m], c increasing; linear between points, held beyond the ends

#: ArduSub's PWM convention: c = (PWM - neutral) / range, PWM in microseconds.
PWM_NEUTRAL_US = 1500.0
PWM_RANGE_US = 400.0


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
    max_rpm: np.ndarray  #: (N,) RPM saturation (``kt`` model)
    model: int = MODEL_KT  #: MODEL_KT or MODEL_COMMAND
    curve_kind: int = CURVE_POLYNOMIAL  #: CURVE_POLYNOMIAL or CURVE_TABLE (``command`` model)
    curve: np.ndarray = np.zeros(0)  #: the command curve (see CURVE_*); empty for ``kt``
    #: (N,) command saturation in the model's unit: max_rpm [RPM] (``kt``), |c| limit (``command``)
    command_limit: np.ndarray = np.zeros(0)


def geometry_allocation(positions: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """(6, N) allocation T with columns [d_i; r_i x d_i] from thruster positions r_i [m] (N, 3) and
    thrust directions d_i (N, 3, normalised here), both body FRD at the CO."""
    r = np.asarray(positions, dtype=float)
    d = np.asarray(directions, dtype=float)
    d = d / np.linalg.norm(d, axis=1)[:, None]
    return np.vstack([d.T, np.cross(r, d).T])


def pwm_to_command(pwm_us: np.ndarray) -> np.ndarray:
    """Normalised command c from ArduSub PWM [us]: c = (PWM - 1500) / 400."""
    return (np.asarray(pwm_us, dtype=float) - PWM_NEUTRAL_US) / PWM_RANGE_US


@kernel
def curve_thrust(kind: int, curve: np.ndarray, c: float) -> float:
    """Steady thrust [N] of the command curve at normalised command ``c`` (before the loss factor)."""
    if kind == CURVE_POLYNOMIAL:
        f = 0.0
        for a in curve:
            f = f * c + a
        return f
    m = curve.shape[0] // 2
    if c <= curve[0]:
        return curve[m]
    if c >= curve[m - 1]:
        return curve[2 * m - 1]
    j = 1
    while curve[j] < c:
        j += 1
    w = (c - curve[j - 1]) / (curve[j] - curve[j - 1])
    return curve[m + j - 1] + w * (curve[m + j] - curve[m + j - 1])


@kernel
def state_space_step(dyn: np.ndarray, x: np.ndarray, u: float, update: bool) -> float:
    """Output y = C x + D u of a single-input single-output discrete state-space system of order k;
    with ``update`` the state (k,) moves to A x + B u. ``dyn`` = [k, A (k x k, row-major), B (k), C (k), D]
    (:func:`discrete_dynamics`)."""
    k = int(dyn[0])
    a = dyn[1:1 + k * k]
    b = dyn[1 + k * k:1 + k * k + k]
    c = dyn[1 + k * k + k:1 + k * k + 2 * k]
    y = dyn[1 + k * k + 2 * k] * u
    for j in range(k):
        y += c[j] * x[j]
    if update:
        nxt = np.empty(k)
        for r in range(k):
            s = b[r] * u
            for j in range(k):
                s += a[r * k + j] * x[j]
            nxt[r] = s
        x[:] = nxt
    return y


def discrete_dynamics(numerator: np.ndarray | None, denominator: np.ndarray | None, dt: float) -> np.ndarray:
    """[k, A, B, C, D] for :func:`state_space_step`: K(s) = numerator / denominator (highest power of
    s first) discretised exactly at step ``dt`` [s] under a zero-order hold; [0, 1] without dynamics."""
    if numerator is None or denominator is None or len(denominator) <= 1:
        gain = 1.0 if numerator is None or denominator is None else float(numerator[-1]) / float(denominator[-1])
        return np.array([0.0, gain])
    from scipy.signal import cont2discrete, tf2ss

    a, b, c, d = tf2ss(np.asarray(numerator, dtype=float), np.asarray(denominator, dtype=float))
    ad, bd, cd, dd, _ = cont2discrete((a, b, c, d), dt, method="zoh")
    k = ad.shape[0]
    return np.concatenate([[float(k)], ad.ravel(), bd.ravel(), cd.ravel(), dd.ravel()]).astype(float)


@kernel
def command_thrust(command: np.ndarray, state: np.ndarray, dyn: np.ndarray, tp: CommandView, update: bool,
                   out_command: np.ndarray, out_thrust: np.ndarray) -> None:
    """``command`` model: saturated command and thrust [N] per thruster into ``out_command`` /
    ``out_thrust``. The steady thrust is F(c) theta; with dynamics (``dyn`` of order k > 0) the thrust
    is the output of K(s) driven by it, the state of thruster i in ``state[i k:(i + 1) k]``."""
    k = int(dyn[0])
    for i in range(command.shape[0]):
        lim = tp.command_limit[i]
        c = min(lim, max(-lim, command[i]))
        out_command[i] = c
        f = curve_thrust(tp.curve_kind, tp.curve, c)
        f *= tp.loss_forward[i] if c > 0.0 else tp.loss_reverse[i]
        out_thrust[i] = state_space_step(dyn, state[i * k:(i + 1) * k], f, update) if k > 0 else dyn[1] * f


def command_span(tp: ThrusterParams, i: int, samples: int = 4001) -> tuple[float, float, float, float]:
    """(c at the most negative thrust, that thrust [N], c at the most positive thrust, that thrust [N]) of
    thruster ``i`` of a ``command`` model over its command range, loss factors included (steady)."""
    lim = float(tp.command_limit[i])
    cs = np.linspace(-lim, lim, samples)
    f = np.array([curve_thrust(tp.curve_kind, tp.curve, float(c)) for c in cs])
    f = np.where(cs > 0.0, f * tp.loss_forward[i], f * tp.loss_reverse[i])
    lo, hi = int(np.argmin(f)), int(np.argmax(f))
    ahead(_invert_curve, 1.0, tp.curve_kind, tp.curve, 1.0, 1.0, 1.0)  # command_for_thrust's, before the loop
    return float(cs[lo]), float(f[lo]), float(cs[hi]), float(f[hi])


def command_for_thrust(thrust: float, tp: ThrusterParams, i: int,
                       span: tuple[float, float, float, float] | None = None) -> float:
    """Normalised command of the smallest magnitude whose steady thrust is ``thrust`` [N] (thruster ``i``
    of a ``command`` model), by bisection between 0 and the command of the largest thrust in that
    direction; a thrust beyond reach gives that command. ``span``: :func:`command_span` of the thruster
    (computed when not given; pass it when inverting often)."""
    if thrust == 0.0:
        return 0.0
    c_lo, f_lo, c_hi, f_hi = span if span is not None else command_span(tp, i)
    end, f_end = (c_hi, f_hi) if thrust > 0.0 else (c_lo, f_lo)
    theta = float(tp.loss_forward[i] if thrust > 0.0 else tp.loss_reverse[i])
    return _invert_curve(float(thrust), tp.curve_kind, tp.curve, theta, end, f_end)


@kernel
def _invert_curve(thrust: float, kind: int, curve: np.ndarray, theta: float, end: float, f_end: float) -> float:
    """The command in [0, end] where |F(c) theta| first reaches |thrust| (``end`` if it never does)."""
    if abs(thrust) >= abs(f_end):
        return end
    a, b = 0.0, end  # |F| rises from 0 at a to |f_end| at b (the curve's sign follows the command)
    for _ in range(80):
        mid = 0.5 * (a + b)
        if abs(curve_thrust(kind, curve, mid) * theta) < abs(thrust):
            a = mid
        else:
            b = mid
    return 0.5 * (a + b)


@kernel
def kt_cubic(coeffs: np.ndarray, j: float) -> float:
    """K_T(J) = c0 J^3 + c1 J^2 + c2 J + c3 (Horner)."""
    return ((coeffs[0] * j + coeffs[1]) * j + coeffs[2]) * j + coeffs[3]


def unit_axes(allocation: np.ndarray) -> np.ndarray:
    """Allocation columns scaled so that their force part is a unit vector ([d; r x d] per thruster);
    set-up math in plain NumPy."""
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
        d2 = d * d  # d^4 as numba computes it (two products; Python's ** would call pow)
        f[i] = kt * water_density * (d2 * d2) * abs(n) * n * theta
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
def allocate(allocation: np.ndarray, thrust: np.ndarray) -> np.ndarray:
    """Body wrench tau = T f [N, N m] (eq. 4.8)."""
    tau = np.zeros(6)
    for k in range(6):
        for i in range(thrust.shape[0]):
            tau[k] += allocation[k, i] * thrust[i]
    return tau


class KtView(NamedTuple):
    """What the per-step kernels read of a ``kt`` thruster set: the first nine fields of
    :class:`ThrusterParams`, views into the packed buffer (a smaller tuple is cheaper to pass)."""

    diameter: np.ndarray
    kt_forward: np.ndarray
    kt_reverse: np.ndarray
    loss_forward: np.ndarray
    loss_reverse: np.ndarray
    allocation: np.ndarray
    axis: np.ndarray
    advance: int
    max_rpm: np.ndarray


class CommandView(NamedTuple):
    """What the per-step kernels read of a ``command`` thruster set (views into the packed buffer)."""

    curve_kind: int
    curve: np.ndarray
    command_limit: np.ndarray
    loss_forward: np.ndarray
    loss_reverse: np.ndarray
    allocation: np.ndarray


def pack_thrusters(tp: ThrusterParams) -> np.ndarray:
    """ThrusterParams -> one contiguous float64 array: [N, advance, model], the ``kt`` part (see
    :func:`unpack_thrusters`), then [curve kind, curve length m, curve (m), command limit (N)]
    (:func:`unpack_command`)."""
    n = tp.allocation.shape[1]
    limit = tp.command_limit if len(tp.command_limit) == n else tp.max_rpm
    return np.concatenate([
        [float(n), float(tp.advance), float(tp.model)], tp.diameter, tp.kt_forward, tp.kt_reverse, tp.loss_forward,
        tp.loss_reverse, np.ravel(tp.allocation), np.ravel(tp.axis), tp.max_rpm,
        [float(tp.curve_kind), float(len(tp.curve))], tp.curve, limit,
    ]).astype(float)


#: the header of :func:`pack_thrusters` (N, advance, model); ``buf[PACKED_MODEL]`` is the thrust model
PACKED_HEADER = 3
PACKED_MODEL = 2


@kernel
def unpack_thrusters(buf: np.ndarray) -> KtView:
    """Flat array of :func:`pack_thrusters` -> the ``kt`` fields as views (no copies)."""
    n = int(buf[0])
    o = PACKED_HEADER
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
    return KtView(diameter, kt_f, kt_r, loss_f, loss_r, alloc, axis, int(buf[1]), buf[o:o + n])


@kernel
def unpack_command(buf: np.ndarray) -> CommandView:
    """Flat array of :func:`pack_thrusters` -> the ``command`` fields as views (no copies)."""
    n = int(buf[0])
    o = PACKED_HEADER + 8 + 16 * n  # past the kt part: diameter, 2 cubics, 2 losses, 2 (6, N), max_rpm
    m = int(buf[o + 1])
    loss = PACKED_HEADER + n + 8
    alloc = buf[loss + 2 * n:loss + 8 * n].reshape((6, n))
    return CommandView(int(buf[o]), buf[o + 2:o + 2 + m], buf[o + 2 + m:o + 2 + m + n], buf[loss:loss + n],
                       buf[loss + n:loss + 2 * n], alloc)


@kernel
def _directed_thrust(n_abs: float, sign: float, coeffs: np.ndarray, v_advance: float, diameter: float,
                     theta: float, water_density: float) -> float:
    """Thrust [N] in the direction ``sign`` at shaft speed sign * n_abs [rev/s]."""
    n = sign * n_abs
    j = min(J_LIMIT, max(-J_LIMIT, v_advance / (n * diameter)))
    d2 = diameter * diameter  # d^4 as numba computes it (two products)
    return sign * kt_cubic(coeffs, j) * water_density * (d2 * d2) * n_abs * n * theta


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
