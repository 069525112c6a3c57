"""The engine's output row (one sample of a physics step), defined once with named views.

Every engine fills a row of :attr:`SampleLayout.size` floats per physics step, at the *start* of that
step, in this order (NED/FRD, SI)::

    x (13: CO position NED [m], attitude quaternion w x y z, nu = u v w [m/s] p q r [rad/s])
    rpm (N: applied shaft speeds [RPM], or applied normalised commands)      thrust (N: [N])
    tau (6: external body wrench FRD at the CO: thrusters + wrench_body [N, N m])
    accel_ned (3: CO acceleration [m/s^2])   alpha_frd (3: angular acceleration [rad/s^2])

The last two are taken over the step that led to the sample. Nobody slices offsets by hand: use the
slices here (``layout.rpm``) or :meth:`SampleLayout.views` of a buffer.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from bulletrov import state

STATE_SIZE = state.SIZE  #: [p (3), q (4), nu (6)] (see :mod:`bulletrov.state`)


class SampleViews(NamedTuple):
    """Writable views of one sample buffer (they share its memory)."""

    x: np.ndarray  #: (13,) NED/FRD state of the CO
    rpm: np.ndarray  #: (N,) applied RPM
    thrust: np.ndarray  #: (N,) thrust [N]
    tau: np.ndarray  #: (6,) external body wrench FRD at the CO [N, N m]
    accel: np.ndarray  #: (6,) [CO acceleration NED (3) [m/s^2], angular acceleration FRD (3) [rad/s^2]]


@dataclass(frozen=True)
class SampleLayout:
    """Where each quantity sits in the sample row of a vehicle with ``n_thrusters`` thrusters."""

    n_thrusters: int
    #: what the thruster slots hold, as the columns name it: ``rpm`` (K_T model, shaft speed [RPM]) or
    #: ``command`` (command model, normalised command)
    command_name: str = "rpm"

    # -- the 13-state -------------------------------------------------------------------------------
    x = slice(0, state.SIZE)
    p_ned = state.P
    q_ned_frd = state.Q
    nu = state.NU
    v_frd = state.V
    w_frd = state.W

    # -- actuators and accelerations ----------------------------------------------------------------
    @property
    def rpm(self) -> slice:
        return slice(STATE_SIZE, STATE_SIZE + self.n_thrusters)

    @property
    def thrust(self) -> slice:
        return slice(STATE_SIZE + self.n_thrusters, STATE_SIZE + 2 * self.n_thrusters)

    @property
    def tau(self) -> slice:
        k = STATE_SIZE + 2 * self.n_thrusters
        return slice(k, k + 6)

    @property
    def accel(self) -> slice:
        """Both accelerations: [a_ned (3), alpha_frd (3)]."""
        k = STATE_SIZE + 2 * self.n_thrusters + 6
        return slice(k, k + 6)

    @property
    def accel_ned(self) -> slice:
        k = self.accel.start
        return slice(k, k + 3)

    @property
    def alpha_frd(self) -> slice:
        k = self.accel.start + 3
        return slice(k, k + 3)

    @property
    def size(self) -> int:
        return STATE_SIZE + 2 * self.n_thrusters + 12

    @property
    def columns(self) -> list[str]:
        n = self.n_thrusters
        return (["north", "east", "down", "q_w", "q_x", "q_y", "q_z", "u", "v", "w", "p", "q", "r"]
                + [f"{self.command_name}_{i + 1}" for i in range(n)] + [f"thrust_{i + 1}" for i in range(n)]
                + ["tau_x", "tau_y", "tau_z", "tau_k", "tau_m", "tau_n"]
                + ["a_north", "a_east", "a_down", "alpha_p", "alpha_q", "alpha_r"])

    def empty(self) -> np.ndarray:
        """A zeroed sample buffer."""
        return np.zeros(self.size)

    def views(self, buf: np.ndarray) -> SampleViews:
        """Named views of a sample buffer (1-D, :attr:`size` long)."""
        if buf.shape != (self.size,):
            raise ValueError(f"a sample of {self.n_thrusters} thrusters has {self.size} values, got {buf.shape}")
        return SampleViews(buf[self.x], buf[self.rpm], buf[self.thrust], buf[self.tau], buf[self.accel])
