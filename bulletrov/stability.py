"""The largest stable time step of a vehicle and integrator, from its linearised model.

Both engines integrate the body velocity explicitly and the pose with the new velocity (semi-implicit
Euler; Bullet's integrator and the thesis' Method 1); the reference engine also offers classic RK4. A
step is stable when every eigenvalue of the step map of the model linearised about an operating point
lies in the unit circle. The linear model is

    (M_RB + M_A) dnu = -(D_L + 2 D_q |nu_op|) dnu - G deta,    deta' = dnu

with G the restoring stiffness about level attitude (roll and pitch from the metacentric heights, heave
from the buoyancy a hull gains per metre of draught at the free surface). Two operating points bound it:
rest, and the top speed in every degree of freedom (the steady speed that the thrusters' summed maximum
thrust holds against the damping, plus the current). Coriolis and Munk terms are left out: at these
speeds they move the eigenvalues far less than the damping slope and the restoring moments do.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bulletrov.hydro import HydroParams
from bulletrov.thrusters import MODEL_KT, ThrusterParams, command_span

DOF_NAMES = ("surge", "sway", "heave", "roll", "pitch", "yaw")
#: the share of the estimate a scenario may use: the couplings left out (Coriolis, Munk) lowered the
#: measured limit by up to 2 % (RK4, surge and yaw at full thrust)
STEP_MARGIN = 0.9
#: eigenvalues of modulus up to this are stable (the pose of a free body is marginal: modulus 1)
TOLERANCE = 1e-7


@dataclass(frozen=True)
class StepLimit:
    """The largest stable step [s] and the degree of freedom whose mode sets it."""

    dt: float
    dof: str


def restoring_stiffness(p: HydroParams) -> np.ndarray:
    """(6, 6) dg/deta about level attitude (Fossen 2021, eq. 4.37), plus the free-surface heave stiffness
    B / hull height of a hull that is partly out of the water (the model's linear submerged share)."""
    w, b = p.weight, p.buoyancy
    xg, yg, zg = p.r_g
    xb, yb, zb = p.r_b
    g = np.zeros((6, 6))
    g[0, 4] = w - b
    g[1, 3] = -(w - b)
    g[3, 3] = zg * w - zb * b
    g[4, 4] = zg * w - zb * b
    g[5, 3] = -(xg * w - xb * b)
    g[5, 4] = -(yg * w - yb * b)
    if p.hull_height > 0.0:
        g[2, 2] = b / p.hull_height
    return g


def max_thrust_wrench(tp: ThrusterParams, water_density: float) -> np.ndarray:
    """(6,) the largest body force/moment per degree of freedom, every thruster at full RPM at rest
    (K_T(0) in the better direction, with its loss factor); for the command model, the largest steady
    thrust of the curve over the command range in the better direction."""
    if tp.model != MODEL_KT:
        spans = [command_span(tp, i) for i in range(tp.allocation.shape[1])]
        best = np.array([max(-sp[1], sp[3]) for sp in spans])
        return np.abs(tp.allocation) @ np.maximum(best, 0.0)
    n = tp.max_rpm / 60.0
    base = water_density * tp.diameter ** 4 * n * n
    thrust = np.maximum(tp.kt_forward[-1] * tp.loss_forward, tp.kt_reverse[-1] * tp.loss_reverse) * base
    return np.abs(tp.allocation) @ np.maximum(thrust, 0.0)


def top_speed(p: HydroParams, wrench: np.ndarray) -> np.ndarray:
    """(6,) the steady speed per degree of freedom where D_L nu + D_q nu |nu| equals ``wrench``
    (diagonal damping; 0 where a degree of freedom has no damping)."""
    dl, dq = np.abs(np.diag(p.d_lin)), np.abs(np.diag(p.d_quad))
    speed = np.zeros(6)
    for i in range(6):
        if dq[i] > 0.0:
            speed[i] = (-dl[i] + np.sqrt(dl[i] ** 2 + 4.0 * dq[i] * wrench[i])) / (2.0 * dq[i])
        elif dl[i] > 0.0:
            speed[i] = wrench[i] / dl[i]
    return speed


def linear_model(p: HydroParams, nu_op: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(A_eta, A_nu): dnu' = A_eta deta + A_nu dnu about level attitude at body velocity ``nu_op``."""
    damping = p.d_lin + p.d_quad * (2.0 * np.abs(np.asarray(nu_op, dtype=float)))[None, :]
    return -p.m_inv @ restoring_stiffness(p), -p.m_inv @ damping


def step_map(a_eta: np.ndarray, a_nu: np.ndarray, dt: float, integrator: str) -> np.ndarray:
    """(12, 12) the linear map [eta; nu]_k -> [eta; nu]_k+1 of one step."""
    eye = np.eye(6)
    if integrator == "rk4":
        a = np.block([[np.zeros((6, 6)), eye], [a_eta, a_nu]]) * dt
        a2 = a @ a
        return np.eye(12) + a + a2 / 2.0 + a2 @ a / 6.0 + a2 @ a2 / 24.0
    vel = np.hstack([dt * a_eta, eye + dt * a_nu])  # nu+ = nu + dt (A_eta eta + A_nu nu)
    pos = np.hstack([eye, np.zeros((6, 6))]) + dt * vel  # eta+ = eta + dt nu+
    return np.vstack([pos, vel])


def _unstable_dof(a_eta: np.ndarray, a_nu: np.ndarray, dt: float, integrator: str) -> str | None:
    """The degree of freedom of the mode that grows at this step (None: stable)."""
    values, vectors = np.linalg.eig(step_map(a_eta, a_nu, dt, integrator))
    worst = int(np.argmax(np.abs(values)))
    if abs(values[worst]) <= 1.0 + TOLERANCE:
        return None
    v = np.abs(vectors[:, worst])
    return DOF_NAMES[int(np.argmax(v[:6] + v[6:]))]


def operating_points(p: HydroParams, tp: ThrusterParams, water_density: float,
                     current_speed: float = 0.0) -> list[tuple[np.ndarray, np.ndarray]]:
    """The linear models at rest and at top speed (thrusters at full RPM, plus the current)."""
    speed = top_speed(p, max_thrust_wrench(tp, water_density))
    speed[:3] += current_speed
    return [linear_model(p, np.zeros(6)), linear_model(p, speed)]


def largest_stable_step(models: list[tuple[np.ndarray, np.ndarray]], integrator: str = "euler") -> StepLimit:
    """The largest step [s] stable for every linear model (A_eta, A_nu), by bisection to 0.1 %."""

    def unstable(dt: float) -> str | None:
        for a_eta, a_nu in models:
            dof = _unstable_dof(a_eta, a_nu, dt, integrator)
            if dof is not None:
                return dof
        return None

    lo, hi = 0.0, 1.0
    while unstable(hi) is None:
        if hi > 1e4:
            return StepLimit(float("inf"), "")
        lo, hi = hi, hi * 2.0
    while hi - lo > 1e-3 * hi:
        mid = 0.5 * (lo + hi)
        if unstable(mid) is None:
            lo = mid
        else:
            hi = mid
    return StepLimit(lo, unstable(hi) or "")


def stable_step(p: HydroParams, tp: ThrusterParams, water_density: float, current_speed: float = 0.0,
                integrator: str = "euler") -> StepLimit:
    """The largest stable step [s] of the vehicle with this integrator."""
    return largest_stable_step(operating_points(p, tp, water_density, current_speed), integrator)


def is_stable(p: HydroParams, tp: ThrusterParams, water_density: float, dt: float, current_speed: float = 0.0,
              integrator: str = "euler") -> bool:
    """Whether ``dt`` is a stable step (two eigenvalue problems; no bisection)."""
    models = operating_points(p, tp, water_density, current_speed)
    return all(_unstable_dof(a_eta, a_nu, dt, integrator) is None for a_eta, a_nu in models)
