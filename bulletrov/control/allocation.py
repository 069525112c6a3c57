"""From desired body forces to thruster RPM through the thruster model (not RPM = T^+ tau).

1. Thrust per thruster by least squares, f = T^+ tau (the pseudo-inverse of the allocation matrix).
2. Saturation that keeps the yaw moment for any layout: the yaw part f_N = T^+ [0 0 0 0 0 N] is kept
   (scaled down only if it alone exceeds a thruster's range) and the rest f_r = T^+ [X Y Z K M 0] is
   scaled by the largest alpha in [0, 1] that keeps f_N + alpha f_r inside every thruster's range.
   Thrusters with a share below ``min_thrust`` are switched off (back on above twice that) and the
   wrench solved again without them.
3. The command per thruster that gives that thrust: RPM at the current advance velocity (inverting
   K_T(J)), or for the ``command`` model the normalised command on the rising branch of the curve F(c)
   (steady thrust; the thruster dynamics are left to the feedback loop).
"""

from __future__ import annotations

import numpy as np

from bulletrov._jit import ahead
from bulletrov.thrusters import MODEL_KT, ThrusterParams, advance_velocities, command_for_thrust, command_span, \
    rpm_for_thrust, thrust_from_rps


#: row weights X Y Z K M N of the re-allocation without the switched-off thrusters: the fewer thrusters
#: may not give the whole wrench, and the yaw moment (what steers) goes first
REDUCED_WEIGHTS = (1.0, 1.0, 1.0, 1.0, 1.0, 10.0)


class ThrustAllocator:
    """Desired body wrench (FRD at the CO) -> RPM per thruster for one vehicle.

    A thruster whose share is below ``min_thrust`` [N] is switched off (and back on above twice that)
    and the wrench re-allocated to the others: with the surge-inflow K_T model a thruster can only give a small thrust by jumping
    to the speed where K_T(J) crosses zero (about +-260 RPM for Minerva at 0.5 m/s), so small shares
    made the lateral thruster chatter between +-260 RPM on noise.
    """

    def __init__(self, thrusters: ThrusterParams, water_density: float, min_thrust: float = 1.0) -> None:
        self.tp = thrusters
        self.rho = float(water_density)
        self.pinv = np.linalg.pinv(thrusters.allocation)
        self.min_thrust = float(min_thrust)
        self._pinv_of: dict[tuple[bool, ...], np.ndarray] = {}
        self._off = np.zeros(thrusters.allocation.shape[1], dtype=bool)  #: switched off at the last call
        self._command_limits: tuple[np.ndarray, np.ndarray] | None = None
        self._spans: list[tuple[float, float, float, float]] = []
        if thrusters.model != MODEL_KT:  # steady thrust range of the command curve (velocity-independent)
            self._spans = [command_span(thrusters, i) for i in range(thrusters.allocation.shape[1])]
            self._command_limits = (np.minimum([sp[1] for sp in self._spans], 0.0),
                                    np.maximum([sp[3] for sp in self._spans], 0.0))
        else:  # compiled before the loop (command_span notes the command model's inversion)
            ahead(rpm_for_thrust, 1.0, 0.0, 0.1, thrusters.kt_forward, thrusters.kt_reverse, 1.0, 1.0, self.rho)

    def thrust_limits(self, nu_r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(most negative, most positive) thrust [N] per thruster at full command and this velocity."""
        if self._command_limits is not None:
            return self._command_limits
        va = advance_velocities(self.tp.advance, self.tp.axis, np.asarray(nu_r, dtype=float))
        n_max = self.tp.max_rpm / 60.0
        hi = thrust_from_rps(n_max, va, self.tp, self.rho)
        lo = thrust_from_rps(-n_max, va, self.tp, self.rho)
        return np.minimum(lo, 0.0), np.maximum(hi, 0.0)

    def thrusts(self, tau: np.ndarray, nu_r: np.ndarray) -> np.ndarray:
        """Thrust per thruster [N] for a desired wrench, saturated keeping the yaw moment."""
        tau = np.asarray(tau, dtype=float)
        lo, hi = self.thrust_limits(nu_r)
        # shares of the plain least-squares solution; hysteresis: a thruster that is off comes back
        # above twice the threshold
        small = np.abs(self.pinv @ tau) < np.where(self._off, 2.0 * self.min_thrust, self.min_thrust)
        self._off = small
        if not small.any() or small.all():
            return _saturated(self.pinv, tau, lo, hi)
        keep = ~small
        key = tuple(bool(k) for k in keep)
        if key not in self._pinv_of:  # least squares with the yaw moment weighted first
            w = np.diag(REDUCED_WEIGHTS)
            self._pinv_of[key] = np.linalg.pinv(w @ self.tp.allocation[:, keep]) @ w
        f = np.zeros(len(keep))
        f[keep] = _saturated(self._pinv_of[key], tau, lo[keep], hi[keep])
        return f

    def rpm(self, tau: np.ndarray, nu_r: np.ndarray) -> np.ndarray:
        """Command per thruster for a desired wrench at the water-relative body velocity nu_r: RPM (K_T
        model) or normalised command (command model)."""
        return self.commands(self.thrusts(tau, nu_r), nu_r)

    def commands(self, f: np.ndarray, nu_r: np.ndarray) -> np.ndarray:
        """Command per thruster for a thrust per thruster [N] at the water-relative body velocity nu_r:
        RPM (K_T model, within +-max_rpm) or normalised command (command model), steady."""
        f = np.asarray(f, dtype=float)
        if self.tp.model != MODEL_KT:
            return np.array([command_for_thrust(float(fi), self.tp, i, self._spans[i]) for i, fi in enumerate(f)])
        va = advance_velocities(self.tp.advance, self.tp.axis, np.asarray(nu_r, dtype=float))
        out = np.zeros(len(f))
        for i, fi in enumerate(f):
            out[i] = rpm_for_thrust(float(fi), float(va[i]), float(self.tp.diameter[i]), self.tp.kt_forward,
                                    self.tp.kt_reverse, float(self.tp.loss_forward[i]),
                                    float(self.tp.loss_reverse[i]), self.rho)
        return np.clip(out, -self.tp.max_rpm, self.tp.max_rpm)


def _saturated(pinv: np.ndarray, tau: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Least-squares thrusts pinv tau within [lo, hi], the yaw part kept (scaled only if it alone does
    not fit), the rest scaled to fit."""
    yaw = np.zeros(6)
    yaw[5] = tau[5]
    f_n = pinv @ yaw
    f_r = pinv @ (tau - yaw)
    f_n = _fit(np.zeros_like(f_n), f_n, lo, hi) * f_n
    return f_n + _fit(f_n, f_r, lo, hi) * f_r


def _fit(base: np.ndarray, extra: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    """Largest alpha in [0, 1] with lo <= base + alpha extra <= hi (base assumed inside)."""
    alpha = 1.0
    for b, e, a_lo, a_hi in zip(base, extra, lo, hi):
        if e > 1e-12:
            alpha = min(alpha, max(0.0, (a_hi - b) / e))
        elif e < -1e-12:
            alpha = min(alpha, max(0.0, (a_lo - b) / e))
    return alpha
