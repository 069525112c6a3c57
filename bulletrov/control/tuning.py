"""Controller gains from the vehicle model: pole placement on the linearised model of each degree of
freedom (pure functions, no simulator).

Per degree of freedom i (surge, sway, heave, roll, pitch, yaw) the vehicle is taken as the decoupled
mass-damper(-spring)

    m_i x'' + d_i x' + k_i x = u,    m_i = M_RB[i, i] + M_A[i, i],    d_i = D_L[i, i] + 2 D_q[i, i] |v_op|

(the quadratic damping linearised at the operating speed ``v_op``; k_i the restoring stiffness, 0 for
surge, sway, heave at depth and yaw). A PID ``u = -kp e - kd e' - ki int e`` closes it to

    m s^3 + (d + kd) s^2 + (k + kp) s + ki = m (s^2 + 2 zeta w_n s + w_n^2) (s + w_i)

which places the poles exactly at -zeta w_n +- j w_n sqrt(1 - zeta^2) and -w_i with

    kp = m (w_n^2 + 2 zeta w_n w_i) - k,    kd = m (2 zeta w_n + w_i) - d,    ki = m w_n^2 w_i.

The bandwidth w_n is the largest that keeps a design step ``step`` of the error within a share
``thrust_share`` of the thrust the vehicle has in that degree of freedom (kp step <= share F_max: the
PID's largest force is its first, kp times the step, for zeta >= 0.7), capped below the thrusters'
own bandwidth and the controller's sample rate:

    w_n = min( sqrt(share F_max / (m step (1 + 2 zeta r))),  w_thruster / THRUSTER_MARGIN,
               2 pi rate / SAMPLE_MARGIN ),    w_i = r w_n.

A speed loop (the path controller's surge PI, ``u = -kp e - ki int e`` on m v' + d v = u) places its two
real poles at -w_c and -w_i: kp = m (w_c + w_i) - d, ki = m w_c w_i.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from bulletrov.thrusters import ADVANCE_NONE, MODEL_KT, ThrusterParams, command_span, thrust_from_rps

if TYPE_CHECKING:
    from bulletrov.vehicle import VehicleModel

#: the closed loop's bandwidth at most the thrusters' (their slowest pole) over this: the thruster lag
#: then costs atan(1/4) = 14 deg of phase at w_n
THRUSTER_MARGIN = 4.0
#: the closed loop's bandwidth at most the control rate's angular frequency over this (20 samples per
#: period of w_n: the hold of one tick costs w_n T / 2 = 9 deg of phase)
SAMPLE_MARGIN = 20.0
#: the allocator's switch-off threshold as a share of the weakest thruster's thrust, for thrusters whose
#: thrust depends on the advance velocity (K_T(J) with inflow: small thrusts need a jump in RPM)
MIN_THRUST_SHARE = 0.01


@dataclass(frozen=True)
class Axis:
    """One degree of freedom, linearised: m x'' + d x' + k x = u, |u| <= force."""

    mass: float  #: m + m_a [kg or kg m^2]
    damping: float  #: linearised damping d [N s/m or N m s/rad]
    force: float  #: the largest force / moment available in both directions [N or N m]
    stiffness: float = 0.0  #: restoring stiffness k [N/m or N m/rad]


@dataclass(frozen=True)
class Design:
    """What the gains are designed for."""

    damping_ratio: float = 1.0  #: zeta of the dominant pair
    integral_ratio: float = 0.1  #: r = w_i / w_n
    thrust_share: float = 0.5  #: share of F_max a step may ask for
    step: float = 1.0  #: the design step of the error [m or rad]
    max_bandwidth: float = math.inf  #: cap on w_n [rad/s] (thrusters, sample rate)


@dataclass(frozen=True)
class PidGains:
    """u = -kp e - kd e' - ki int e, with |ki int e| <= integral_limit."""

    kp: float
    kd: float
    ki: float
    bandwidth: float  #: w_n [rad/s] the gains were placed for
    integral_limit: float


def linear_damping(d_lin: float, d_quad: float, speed: float) -> float:
    """Slope of d_l v + d_q v |v| at |v| = ``speed``: d_l + 2 d_q |speed|."""
    return float(d_lin) + 2.0 * float(d_quad) * abs(float(speed))


def axis_model(mass_matrix: np.ndarray, d_lin: np.ndarray, d_quad: np.ndarray, dof: int, force: float,
               speed: float = 0.0, stiffness: float = 0.0) -> Axis:
    """The linearised axis ``dof`` of a vehicle: diagonal of (M_RB + M_A), damping at ``speed``."""
    return Axis(float(mass_matrix[dof, dof]), linear_damping(abs(d_lin[dof, dof]), abs(d_quad[dof, dof]), speed),
                float(force), float(stiffness))


def dof_thrust_limits(allocation: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(6,) the largest force/moment per degree of freedom, alone and in both directions, that the
    least-squares allocation f = T^+ tau keeps within every thruster's range [lo, hi]:
    F_i = min over the two signs s and thrusters j of (limit_j in the direction of s T^+[j, i]) / |T^+[j, i]|
    (0 for a degree of freedom the thrusters cannot produce alone, such as Minerva's pitch)."""
    t = np.asarray(allocation, dtype=float)
    pinv = np.linalg.pinv(t)
    out = np.zeros(6)
    for i in range(6):
        col = pinv[:, i]
        if abs(float((t @ col)[i]) - 1.0) > 1e-6:  # T T^+ e_i != e_i: not reachable alone
            continue
        reach = math.inf
        for sign in (1.0, -1.0):
            for c, a_lo, a_hi in zip(sign * col, lo, hi):
                if c > 1e-12:
                    reach = min(reach, a_hi / c)
                elif c < -1e-12:
                    reach = min(reach, a_lo / c)
        out[i] = reach if math.isfinite(reach) else 0.0
    return out


def thruster_limits(tp: ThrusterParams, water_density: float) -> tuple[np.ndarray, np.ndarray]:
    """(most negative, most positive) thrust [N] per thruster at full command, at rest (K_T(0) with the
    loss factors; for the command model the curve's steady range)."""
    if tp.model != MODEL_KT:
        spans = [command_span(tp, i) for i in range(tp.allocation.shape[1])]
        return np.minimum([sp[1] for sp in spans], 0.0), np.maximum([sp[3] for sp in spans], 0.0)
    n = tp.max_rpm / 60.0
    va = np.zeros(tp.allocation.shape[1])
    return (np.minimum(thrust_from_rps(-n, va, tp, water_density), 0.0),
            np.maximum(thrust_from_rps(n, va, tp, water_density), 0.0))


def bandwidth(axis: Axis, design: Design) -> float:
    """w_n [rad/s]: kp step = share F_max (kp = m w_n^2 (1 + 2 zeta r) - k), capped at
    ``design.max_bandwidth``."""
    z, r = design.damping_ratio, design.integral_ratio
    w2 = (design.thrust_share * axis.force / design.step + axis.stiffness) / (axis.mass * (1.0 + 2.0 * z * r))
    return float(min(math.sqrt(max(w2, 0.0)), design.max_bandwidth))


def place_pid(axis: Axis, w_n: float, damping_ratio: float = 1.0, integral_ratio: float = 0.1) -> tuple[float, float, float]:
    """(kp, kd, ki) placing the closed-loop poles of the axis at the pair (w_n, zeta) and -r w_n; kp and
    kd are not made negative (then the vehicle's own damping or stiffness exceeds the design's, and the
    loop is more damped than asked)."""
    m, z, w_i = axis.mass, damping_ratio, integral_ratio * w_n
    kp = m * (w_n ** 2 + 2.0 * z * w_n * w_i) - axis.stiffness
    kd = m * (2.0 * z * w_n + w_i) - axis.damping
    ki = m * w_n ** 2 * w_i
    return max(kp, 0.0), max(kd, 0.0), ki


def design_pid(axis: Axis, design: Design, integral_share: float) -> PidGains:
    """PID gains of one axis by :func:`bandwidth` and :func:`place_pid`; the integral term bounded by
    ``integral_share`` F_max (what it may take of the thrust to cancel a steady disturbance)."""
    w_n = bandwidth(axis, design)
    kp, kd, ki = place_pid(axis, w_n, design.damping_ratio, design.integral_ratio)
    return PidGains(kp, kd, ki, w_n, integral_share * axis.force)


def place_pi_speed(axis: Axis, w_c: float, w_i: float) -> tuple[float, float]:
    """(kp, ki) of a speed PI on m v' + d v = u with real closed-loop poles -w_c and -w_i:
    kp = m (w_c + w_i) - d (not below 0), ki = m w_c w_i."""
    return max(axis.mass * (w_c + w_i) - axis.damping, 0.0), axis.mass * w_c * w_i


def max_bandwidth(thruster_poles: np.ndarray | None, control_rate: float | None) -> float:
    """Cap on w_n [rad/s]: the slowest thruster pole / THRUSTER_MARGIN and 2 pi rate / SAMPLE_MARGIN."""
    cap = math.inf
    if thruster_poles is not None and len(thruster_poles):
        cap = min(cap, float(np.min(np.abs(thruster_poles))) / THRUSTER_MARGIN)
    if control_rate is not None and control_rate > 0:
        cap = min(cap, 2.0 * math.pi * control_rate / SAMPLE_MARGIN)
    return cap


def thruster_poles(time_constants: np.ndarray, dynamics: tuple[np.ndarray, np.ndarray] | None) -> np.ndarray:
    """Poles [rad/s, magnitudes] of the thrusters: 1/T of each first-order lag, the roots of the command
    model's transfer-function denominator."""
    poles = [1.0 / float(t) for t in np.ravel(time_constants) if t > 0]
    if dynamics is not None:
        poles += [float(abs(p)) for p in np.roots(np.asarray(dynamics[1], dtype=float)) if abs(p) > 0]
    return np.array(poles)


def min_thrust(tp: ThrusterParams, lo: np.ndarray, hi: np.ndarray) -> float:
    """The allocator's switch-off threshold [N]: MIN_THRUST_SHARE of the weakest thruster's weaker
    direction when the thrust depends on the advance velocity (K_T(J) with surge or axial inflow: near
    zero thrust the inverse jumps between RPM branches and chatters); 0 otherwise (thrust continuous
    and monotonic through zero: every thruster may take a small share)."""
    if tp.model != MODEL_KT or tp.advance == ADVANCE_NONE:
        return 0.0
    return MIN_THRUST_SHARE * float(np.min(np.minimum(-lo, hi)))


# ---- a vehicle's axes and the built-in controllers' gains -----------------------------------------

def vehicle_axes(vehicle: "VehicleModel", speed: float = 0.0) -> tuple[Axis, ...]:
    """The six linearised axes of a vehicle (:class:`~bulletrov.vehicle.VehicleModel`): inertia
    M_RB + M_A, damping at ``speed`` [m/s or rad/s], the thrust per degree of freedom at rest
    (:func:`dof_thrust_limits`), the restoring stiffness in roll and pitch (metacentric heights)."""
    from bulletrov.stability import restoring_stiffness

    h = vehicle.hydro
    mass = h.m_rb + h.m_a
    lo, hi = thruster_limits(vehicle.thrusters, vehicle.water_density)
    force = dof_thrust_limits(vehicle.thrusters.allocation, lo, hi)
    g = restoring_stiffness(h)
    return tuple(axis_model(mass, h.d_lin, h.d_quad, i, float(force[i]), speed,
                            float(g[i, i]) if i in (3, 4) else 0.0) for i in range(6))


def horizontal_axis(surge: Axis, sway: Axis) -> Axis:
    """One axis for north and east (the DP applies one gain to both through R(psi), whatever the
    heading): the larger inertia, the smaller damping and thrust of surge and sway."""
    return Axis(max(surge.mass, sway.mass), min(surge.damping, sway.damping), min(surge.force, sway.force))


def bandwidth_cap(vehicle: "VehicleModel", control_rate: float | None) -> float:
    """:func:`max_bandwidth` of a vehicle's thrusters at this control rate [Hz]."""
    return max_bandwidth(thruster_poles(vehicle.thruster_time_constant, vehicle.thruster_dynamics), control_rate)


def allocator_threshold(vehicle: "VehicleModel") -> float:
    """:func:`min_thrust` of a vehicle's thrusters."""
    lo, hi = thruster_limits(vehicle.thrusters, vehicle.water_density)
    return min_thrust(vehicle.thrusters, lo, hi)


def _capped(vehicle: "VehicleModel", design: Design, speed: float, control_rate: float | None
            ) -> tuple[tuple[Axis, ...], Design]:
    """The vehicle's axes at ``speed``, and ``design`` with its bandwidth capped by the thrusters and the
    control rate (:func:`bandwidth_cap`)."""
    cap = min(design.max_bandwidth, bandwidth_cap(vehicle, control_rate))
    return vehicle_axes(vehicle, speed), replace(design, max_bandwidth=cap)


@dataclass(frozen=True)
class DpDesign:
    """Gains of the DP PID (per axis north, east, down, heading) and the bandwidths they are placed at."""

    kp: list[float]
    kd: list[float]
    ki: list[float]
    integral_limit: list[float]
    bandwidth: list[float]  #: w_n per axis [rad/s]


def dp_gains(vehicle: "VehicleModel", design: Design, heading_step: float, integral_share: float,
             speed: float = 0.0, control_rate: float | None = None) -> DpDesign:
    """The DP gains of eq. 4.24 by pole placement: north and east on :func:`horizontal_axis`, down on
    heave, heading on yaw (``design.step`` is the position step [m], ``heading_step`` [rad])."""
    axes, pos = _capped(vehicle, design, speed, control_rate)
    yaw = replace(pos, step=heading_step)
    h = horizontal_axis(axes[0], axes[1])
    g = [design_pid(h, pos, integral_share), design_pid(h, pos, integral_share),
         design_pid(axes[2], pos, integral_share), design_pid(axes[5], yaw, integral_share)]
    return DpDesign([x.kp for x in g], [x.kd for x in g], [x.ki for x in g], [x.integral_limit for x in g],
                    [x.bandwidth for x in g])


@dataclass(frozen=True)
class PathDesignGains:
    """Gains of the path controller: heading PID, depth PID, speed PI (each kp, ki, kd, limit)."""

    heading: PidGains
    depth: PidGains
    speed: PidGains  #: kd 0; bandwidth: w_c


def path_gains(vehicle: "VehicleModel", design: Design, heading_step: float, integral_share: float,
               cruise_speed: float, speed: float = 0.0, control_rate: float | None = None) -> PathDesignGains:
    """Heading and depth PIDs placed as the DP's heading and down axes; the speed PI with the DP surge
    loop's velocity feedback: w_c = 2 zeta w_n (so kp + d(u_d) = kd_surge + d(0) up to the integral
    term), w_i = r w_n, on the surge axis linearised at ``cruise_speed``."""
    axes, pos = _capped(vehicle, design, speed, control_rate)
    yaw = replace(pos, step=heading_step)
    heading = design_pid(axes[5], yaw, integral_share)
    depth = design_pid(axes[2], pos, integral_share)
    surge = axes[0]
    w_n = bandwidth(horizontal_axis(surge, axes[1]), pos)
    cruise = vehicle_axes(vehicle, cruise_speed)[0]
    w_c, w_i = 2.0 * design.damping_ratio * w_n, design.integral_ratio * w_n
    kp, ki = place_pi_speed(cruise, w_c, w_i)
    return PathDesignGains(heading, depth, PidGains(kp, 0.0, ki, w_c, integral_share * surge.force))


def attitude_gains(vehicle: "VehicleModel", design: Design, integral_share: float, speed: float = 0.0,
                   control_rate: float | None = None) -> tuple[PidGains, PidGains]:
    """Roll and pitch PIDs holding the vehicle level (``design.step`` the attitude step [rad]), placed on
    the axes with their restoring stiffness k: kp = m w_n^2 (1 + 2 zeta r) - k, so a vehicle whose
    metacentric height already gives the bandwidth gets kp = 0 and only damping. All zero about an
    axis the thrusters cannot turn alone."""
    axes, att = _capped(vehicle, design, speed, control_rate)
    out = []
    for axis in (axes[3], axes[4]):
        out.append(design_pid(axis, att, integral_share) if axis.force > 0.0 else PidGains(0.0, 0.0, 0.0, 0.0, 0.0))
    return out[0], out[1]
